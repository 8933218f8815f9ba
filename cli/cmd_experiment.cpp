// foos experiment NAME: one of the paper's experiments (sections 4.3 and 4.4) as a set of
// ordinary foos train runs, J child processes of this binary at a time, resumable, with
// DIR/summary.json, DIR/summary.csv and DIR/report.html at the end (docs/experiments.md).
#include <fcntl.h>
#include <fmt/core.h>
#include <sys/prctl.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <csignal>
#include <cstring>
#include <deque>
#include <filesystem>
#include <fstream>
#include <map>
#include <memory>
#include <optional>
#include <thread>

#include "cli/command.h"
#include "cli/progress.h"
#include "rl/experiment.h"
#include "rl/file_io.h"
#ifdef FOOS_HAVE_VIEW
#include "view/experiment_report.h"
#endif

namespace foos::cli {

namespace {

namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;

struct ExperimentArgs {
  std::string name, budget = "quick", out, importance;
  int seeds = 5;
  int64_t samples = 0;
  int threads = 1, jobs = 2;  // the faster schedule on 2 cores (docs/experiments.md)
  int eval_episodes = 100;
};

std::atomic<int> g_interrupts{0};
extern "C" void on_experiment_sigint(int) {
  g_interrupts.fetch_add(1);
}

// The samples in the last row of a run's progress.csv (0 when there is none yet).
int64_t progress_samples(const std::string& run_dir) {
  std::ifstream f(fs::path(run_dir) / "progress.csv", std::ios::binary);
  if (!f) return 0;
  f.seekg(0, std::ios::end);
  const std::streamoff size = f.tellg();
  const std::streamoff from = std::max<std::streamoff>(0, size - 8192);
  f.seekg(from);
  std::string tail(static_cast<size_t>(size - from), '\0');
  f.read(tail.data(), std::streamsize(tail.size()));
  while (!tail.empty() && tail.back() == '\n') tail.pop_back();
  const size_t nl = tail.rfind('\n');
  if (nl == std::string::npos) return 0;  // the header only (or a partial first row)
  try {
    return std::stoll(tail.substr(nl + 1));
  } catch (const std::exception&) {
    return 0;
  }
}

// Starts `args` (argv[0] is this binary) with stdout and stderr appended to `log`, in its
// own process group (a terminal's Ctrl-C reaches the experiment, which forwards it once),
// and SIGINT when the experiment dies, so that an orphaned run stops after its rollout and
// saves its agent.ckpt.
pid_t spawn(const std::string& exe, const std::vector<std::string>& args, const std::string& log) {
  std::vector<char*> argv;
  for (const auto& a : args) argv.push_back(const_cast<char*>(a.c_str()));
  argv.push_back(nullptr);
  const pid_t parent = getpid();
  const pid_t pid = fork();
  if (pid < 0) throw std::runtime_error(fmt::format("fork failed: {}", std::strerror(errno)));
  if (pid == 0) {  // only async-signal-safe calls until exec
    setpgid(0, 0);
    prctl(PR_SET_PDEATHSIG, SIGINT);
    if (getppid() != parent) _exit(127);
    const int fd = open(log.c_str(), O_WRONLY | O_CREAT | O_APPEND, 0644);
    if (fd >= 0) dup2(fd, 1), dup2(fd, 2), close(fd);
    const int in = open("/dev/null", O_RDONLY);
    if (in >= 0) dup2(in, 0), close(in);
    execv(exe.c_str(), argv.data());
    _exit(127);
  }
  return pid;
}

std::string last_lines(const std::string& path, int n) {
  std::ifstream f(path);
  std::vector<std::string> lines;
  std::string l;
  while (std::getline(f, l)) lines.push_back(l);
  std::string s;
  for (size_t i = lines.size() > size_t(n) ? lines.size() - size_t(n) : 0; i < lines.size(); ++i)
    s += "    " + lines[i] + "\n";
  return s;
}

const char* state_name(ExperimentRun::State s) {
  switch (s) {
    case ExperimentRun::State::fresh:
      return "fresh";
    case ExperimentRun::State::resume:
      return "resume";
    case ExperimentRun::State::evaluate:
      return "evaluate";
    case ExperimentRun::State::done:
      return "done";
  }
  return "?";
}

std::vector<std::string> train_args(const std::string& exe, const ExperimentRun& r,
                                    const ExperimentPlan& plan, int threads) {
  const std::string t = std::to_string(threads), e = std::to_string(plan.eval_episodes);
  switch (r.state) {
    case ExperimentRun::State::resume:
      return {exe,
              "train",
              "--resume",
              r.dir,
              "--samples",
              std::to_string(plan.samples),
              "--threads",
              t,
              "--quiet",
              "--eval-episodes",
              e};
    case ExperimentRun::State::evaluate:
      return {exe, "train", "--resume", r.dir, "--eval-only", "--eval-episodes", e};
    default:
      return {exe,
              "train",
              "--config",
              r.config,
              "--seed",
              std::to_string(r.seed),
              "--threads",
              t,
              "--out",
              r.dir,
              "--quiet",
              "--eval-episodes",
              e};
  }
}

// The live progress line over all runs: every 0.25 s on a terminal (rewritten in place),
// every 5 s to a file or pipe.
class ExperimentLine {
 public:
  explicit ExperimentLine(std::string name)
      : name_(std::move(name)), tty_(isatty(fileno(stderr))) {}
  void update(int done, int total, int running, int64_t samples, int64_t total_samples,
              int64_t start_samples, bool force) {
    if (!force && seconds_since(last_) < (tty_ ? 0.25 : 5.0)) return;
    last_ = Clock::now();
    const double el = seconds_since(start_);
    const double sps = el > 0 ? double(samples - start_samples) / el : 0;
    const std::string line = fmt::format(
        "experiment {}: runs {}/{} done, {} running | samples {}/{} ({:.1f}%) | {:.0f} samples/s "
        "| ETA {}",
        name_, done, total, running, samples, total_samples,
        total_samples > 0 ? 100.0 * double(samples) / double(total_samples) : 100.0, sps,
        hms(sps > 0 ? double(total_samples - samples) / sps : NAN));
    if (tty_)
      fmt::print(stderr, "\r{:<110}", line);
    else
      fmt::print(stderr, "{}\n", line);
  }
  void close() const {
    if (tty_) fmt::print(stderr, "\n");
  }
  double elapsed() const { return seconds_since(start_); }

 private:
  static double seconds_since(Clock::time_point t) {
    return std::chrono::duration<double>(Clock::now() - t).count();
  }
  std::string name_;
  bool tty_;
  Clock::time_point start_ = Clock::now(), last_ = Clock::now() - std::chrono::hours(1);
};

void run_experiment(const ExperimentArgs& a) {
  const ExperimentDef& def = find_experiment(a.name);
  if (a.out.empty()) throw std::runtime_error("--out DIR is required");
  ExperimentPlan plan;
  plan.experiment = def.name;
  plan.budget = a.budget;
  plan.samples = budget_samples(def, a.budget, a.samples);
  for (int s = 1; s <= a.seeds; ++s) plan.seeds.push_back(uint64_t(s));
  plan.eval_episodes = a.eval_episodes;
  if (def.importance_test && plan.eval_episodes < 1)
    throw ExperimentError(
        "obs-importance: --eval-episodes must be >= 1 (the episodes of the permutation test per "
        "agent and perturbation; the paper's 100)");
  if (!a.importance.empty() && !def.drop_worst)
    throw ExperimentError(fmt::format("--importance is only for obs-drop-worst, not {}", def.name));
  if (def.drop_worst) {
    plan.drop_channel = worst_channel_of(a.importance, def.variants.at(0).channels);
    plan.importance = fs::absolute(a.importance).lexically_normal().string();
    fmt::print(stderr, "foos experiment {}: dropping '{}', the worst channel of {}\n", def.name,
               plan.drop_channel, (fs::path(a.importance) / "importance.json").string());
  }
  std::vector<ExperimentRun> runs = prepare_experiment(a.out, plan);

  const int64_t rollout = variant_config(def.variants[0], plan.samples, "").rollout_transitions();
  const int64_t per_run = (plan.samples + rollout - 1) / rollout * rollout;
  std::deque<size_t> queue;
  int counts[4] = {0, 0, 0, 0};
  for (size_t i = 0; i < runs.size(); ++i) {
    ++counts[int(runs[i].state)];
    if (runs[i].state != ExperimentRun::State::done) queue.push_back(i);
  }
  fmt::print(stderr,
             "foos experiment {} ({}): {} variants x {} seeds, {} samples per run, {} job(s) x {} "
             "thread(s); runs: {} done, {} to resume, {} to evaluate, {} fresh\n",
             def.name, def.figures, plan_variants(def, plan).size(), plan.seeds.size(),
             plan.samples, a.jobs, a.threads, counts[int(ExperimentRun::State::done)],
             counts[int(ExperimentRun::State::resume)], counts[int(ExperimentRun::State::evaluate)],
             counts[int(ExperimentRun::State::fresh)]);

  const std::string exe = fs::read_symlink("/proc/self/exe").string();
  std::map<pid_t, size_t> running;
  std::vector<bool> finished(runs.size(), false);
  for (size_t i = 0; i < runs.size(); ++i)
    finished[i] = runs[i].state == ExperimentRun::State::done;
  std::vector<std::string> failures;
  // samples of the runs that have not started are their checkpoints' (progress.csv may hold
  // rows past the checkpoint of a killed run)
  std::vector<bool> started(runs.size(), false);
  auto samples_of = [&] {
    int64_t s = 0;
    for (size_t i = 0; i < runs.size(); ++i)
      s += finished[i]  ? per_run
           : started[i] ? std::min(per_run, progress_samples(runs[i].dir))
                        : runs[i].samples_done;
    return s;
  };
  const int64_t start_samples = samples_of();
  ExperimentLine line(def.name);
  g_interrupts.store(0);
  std::signal(SIGINT, on_experiment_sigint);
  std::signal(SIGTERM, on_experiment_sigint);
  int forwarded = 0;
  auto count_done = [&] { return int(std::count(finished.begin(), finished.end(), true)); };
  while (!queue.empty() || !running.empty()) {
    const int interrupts = g_interrupts.load();
    if (interrupts > forwarded) {  // first: the runs stop after their rollout; second: now
      for (const auto& [pid, i] : running) kill(pid, forwarded == 0 ? SIGINT : SIGKILL);
      forwarded = interrupts;
      queue.clear();
    }
    while (forwarded == 0 && int(running.size()) < a.jobs && !queue.empty()) {
      const size_t i = queue.front();
      queue.pop_front();
      fs::create_directories(runs[i].dir);
      running[spawn(exe, train_args(exe, runs[i], plan, a.threads),
                    (fs::path(runs[i].dir) / "train.log").string())] = i;
      started[i] = true;
    }
    int status = 0;
    const pid_t pid = waitpid(-1, &status, WNOHANG);
    if (pid > 0 && running.count(pid)) {
      const size_t i = running[pid];
      running.erase(pid);
      int64_t done_samples = 0;
      const auto st = run_state(runs[i].dir, plan.samples, plan.eval_episodes > 0, &done_samples);
      runs[i].samples_done = done_samples;
      started[i] = false;
      if (WIFEXITED(status) && WEXITSTATUS(status) == 0 && st == ExperimentRun::State::done) {
        finished[i] = true;
      } else if (forwarded == 0) {
        const std::string log = (fs::path(runs[i].dir) / "train.log").string();
        failures.push_back(fmt::format(
            "{}/seed-{} ({} run) {} (state now: {}); the end of {}:\n{}", runs[i].variant,
            runs[i].seed, state_name(runs[i].state),
            WIFEXITED(status) ? fmt::format("exited with status {}", WEXITSTATUS(status))
                              : fmt::format("was killed by signal {}", WTERMSIG(status)),
            state_name(st), log, last_lines(log, 8)));
      }
      line.update(count_done(), int(runs.size()), int(running.size()), samples_of(),
                  per_run * int64_t(runs.size()), start_samples, true);
      continue;
    }
    line.update(count_done(), int(runs.size()), int(running.size()), samples_of(),
                per_run * int64_t(runs.size()), start_samples, false);
    std::this_thread::sleep_for(std::chrono::milliseconds(200));
  }
  std::signal(SIGINT, SIG_DFL);
  std::signal(SIGTERM, SIG_DFL);
  line.close();
  if (forwarded > 0)
    throw std::runtime_error(fmt::format(
        "interrupted after {:.0f} s with {} of {} runs done; the same command resumes (finished "
        "runs are skipped, stopped ones continue from their checkpoints)",
        line.elapsed(), count_done(), runs.size()));
  if (!failures.empty()) {
    std::string m = fmt::format("{} of {} runs failed:\n", failures.size(), runs.size());
    for (const auto& f : failures) m += "  " + f;
    throw std::runtime_error(m + "  fix the cause and re-run the same command to resume");
  }
  fmt::print(stderr, "foos experiment {}: {} runs done in {:.1f} s\n", def.name, runs.size(),
             line.elapsed());

  const ExperimentSummary summary = summarize_experiment(a.out, plan);
  const fs::path out(a.out);
  write_text_atomic((out / "summary.json").string(), summary.to_json().dump(2) + "\n");
  write_text_atomic((out / "summary.csv").string(), summary.to_csv());
  fmt::print("{}\n{}\n", (out / "summary.json").string(), (out / "summary.csv").string());
  std::optional<ImportanceSummary> importance;
  if (def.importance_test) {
    const auto t0 = Clock::now();
    importance = run_importance_test(a.out, plan, a.threads);
    write_text_atomic((out / "importance.json").string(), importance->to_json().dump(2) + "\n");
    write_text_atomic((out / "importance.csv").string(), importance->to_csv());
    fmt::print("{}\n{}\n", (out / "importance.json").string(), (out / "importance.csv").string());
    fmt::print(
        stderr,
        "foos experiment {}: permutation test, {} agents x {} episodes per perturbation, in "
        "{:.1f} s; baseline return {:.4f}\n",
        def.name, importance->seeds.size(), importance->episodes,
        std::chrono::duration<double>(Clock::now() - t0).count(),
        importance->baseline.empty() ? NAN : [&] {
          double m = 0;
          for (double b : importance->baseline) m += b;
          return m / double(importance->baseline.size());
        }());
    for (const auto& e : importance->entries)
      if (e.level == "channel")
        fmt::print(stderr,
                   "  importance {:<18} {:8.4f} [{:.4f}, {:.4f}] (agents {:.4f} to {:.4f})\n",
                   e.name, e.mean, e.ci.lo, e.ci.hi, e.min, e.max);
    fmt::print(stderr, "  worst channel (highest score): {}\n", importance->worst_channel);
  }
#ifdef FOOS_HAVE_VIEW
  fmt::print("{}\n", write_experiment_report(a.out, summary, importance ? &*importance : nullptr));
#endif
  for (const auto& v : summary.variants) {
    const auto& m = v.metrics[0];
    fmt::print(stderr, "  {:<44} max {:8.4f} [{:.4f}, {:.4f}] at rollout {:<5} final {:8.4f}\n",
               v.label, m.max.value, m.max.lo, m.max.hi, m.max_rollout, m.final.value);
  }
}

Registrar reg("", [](CLI::App& app) {
  auto a = std::make_shared<ExperimentArgs>();
  std::string names;
  for (const auto& e : experiments()) names += (names.empty() ? "" : ", ") + e.name;
  CLI::App* c = app.add_subcommand("experiment", "Run one of the paper's experiments (" + names +
                                                     ") over several seeds (docs/experiments.md)");
  c->add_option("name", a->name, "Experiment: " + names)->required();
  c->add_option("--seeds", a->seeds, "Seeds 1..N")
      ->check(CLI::Range(1, 1000))
      ->capture_default_str();
  c->add_option("--budget", a->budget,
                "quick (20 rollouts of 2048 per run) or paper (1050 rollouts; 2100 for "
                "action-space)")
      ->check(CLI::IsMember({"quick", "paper"}))
      ->capture_default_str();
  c->add_option("--samples", a->samples, "Samples per run (overrides the budget's)")
      ->check(CLI::PositiveNumber);
  c->add_option("--threads", a->threads, "Worker threads per run")
      ->check(CLI::Range(1, 1024))
      ->capture_default_str();
  c->add_option("--jobs", a->jobs, "Runs at the same time (child processes)")
      ->check(CLI::Range(1, 256))
      ->capture_default_str();
  c->add_option(
       "--eval-episodes", a->eval_episodes,
       "Evaluation episodes per final agent and opponent (eval.json; 0: none); obs-importance: "
       "also the permutation test's episodes per agent and perturbation (>= 1)")
      ->check(CLI::NonNegativeNumber)
      ->capture_default_str();
  c->add_option("--importance", a->importance,
                "obs-drop-worst: the folder of a finished obs-importance experiment (its "
                "importance.json names the channel to drop)");
  c->add_option("--out", a->out, "Experiment folder")->required();
  c->callback([a] { run_experiment(*a); });
});

}  // namespace

}  // namespace foos::cli
