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
#include <set>
#include <thread>

#include "cli/command.h"
#include "cli/progress.h"
#include "rl/distributed/mpi_world.h"
#include "rl/experiments/experiment.h"
#include "rl/files/clock.h"
#include "rl/files/file_io.h"
#ifdef FOOS_HAVE_VIEW
#include "view/experiment_report.h"
#endif

namespace foos::cli {

namespace {

namespace fs = std::filesystem;

struct ExperimentArgs {
  std::string name, budget = "quick", out, importance;
  int seeds = 5;
  int64_t samples = 0;
  int threads = 1, jobs = 2;  // the faster schedule on 2 cores (docs/experiments.md)
  int eval_episodes = 100;
  double mpi_timeout = 120;  // a worker's heartbeat comes every 2 s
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

// This process's environment without MPI's variables: a foos train child of a rank is a
// plain process, not a member of the MPI world.
std::vector<std::string> child_environment() {
  std::vector<std::string> env;
  for (char** e = environ; *e; ++e) {
    const std::string v = *e;
    if (v.rfind("OMPI_", 0) == 0 || v.rfind("PMIX_", 0) == 0 || v.rfind("PMI_", 0) == 0) continue;
    env.push_back(v);
  }
  return env;
}

// Starts `args` (argv[0] is this binary) in the folder `cwd` with stdout and stderr appended
// to `log`, in its own process group (a terminal's Ctrl-C reaches the experiment, which
// forwards it once). When the experiment dies the run gets SIGINT, so that an orphaned run
// stops after its rollout and saves its agent.ckpt; under mpirun it gets SIGKILL instead: a
// world that ended leaves nothing writing into DIR while the same command resumes (the run
// continues from its last checkpoint).
pid_t spawn(const std::string& exe, const std::vector<std::string>& args, const std::string& log,
            const std::string& cwd) {
  const int death_signal = MpiWorld::world().distributed() ? SIGKILL : SIGINT;
  std::vector<char*> argv, envp;
  for (const auto& a : args) argv.push_back(const_cast<char*>(a.c_str()));
  argv.push_back(nullptr);
  static const std::vector<std::string> env = child_environment();
  for (const auto& e : env) envp.push_back(const_cast<char*>(e.c_str()));
  envp.push_back(nullptr);
  const pid_t parent = getpid();
  const pid_t pid = fork();
  if (pid < 0) throw std::runtime_error(fmt::format("fork failed: {}", std::strerror(errno)));
  if (pid == 0) {  // only async-signal-safe calls until exec
    setpgid(0, 0);
    prctl(PR_SET_PDEATHSIG, death_signal);
    if (getppid() != parent) _exit(127);
    const int fd = open(log.c_str(), O_WRONLY | O_CREAT | O_APPEND, 0644);
    if (fd >= 0) dup2(fd, 1), dup2(fd, 2), close(fd);
    const int in = open("/dev/null", O_RDONLY);
    if (in >= 0) dup2(in, 0), close(in);
    if (chdir(cwd.c_str()) != 0) _exit(126);
    execve(exe.c_str(), argv.data(), envp.data());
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

// The arguments of a run's foos train, its paths relative to the experiment folder (the
// child's working folder on every rank).
std::vector<std::string> train_args(const std::string& exe, const ExperimentRun& r,
                                    const ExperimentPlan& plan, int threads) {
  const std::string t = std::to_string(threads), e = std::to_string(plan.eval_episodes);
  switch (r.state) {
    case ExperimentRun::State::resume:
      return {exe,
              "train",
              "--resume",
              r.rel_dir,
              "--samples",
              std::to_string(plan.samples),
              "--threads",
              t,
              "--quiet",
              "--eval-episodes",
              e};
    case ExperimentRun::State::evaluate:
      return {exe, "train", "--resume", r.rel_dir, "--eval-only", "--eval-episodes", e};
    default:
      return {exe,
              "train",
              "--config",
              r.rel_config,
              "--seed",
              std::to_string(r.seed),
              "--threads",
              t,
              "--out",
              r.rel_dir,
              "--quiet",
              "--eval-episodes",
              e};
  }
}

// ---- under mpirun (docs/distributed.md) ----------------------------------------------------
// Rank 0 owns DIR and hands out the runs one at a time to whichever rank has a free job slot
// (so faster machines take more runs): a run travels with the files it needs (its variant's
// configs and, to resume or evaluate, its folder), trains on the worker in a scratch folder
// laid out like DIR, and its whole folder comes back to rank 0, which writes it into DIR.
// Workers send a heartbeat every kHeartbeatS seconds with their runs' progress.
enum : uint64_t { kMsgRequest = 1, kMsgHeartbeat = 2, kMsgResult = 3 };
constexpr double kHeartbeatS = 2.0;

// A path inside the experiment folder, as sent by another rank: relative, without "..".
fs::path checked_relative(const std::string& rel, int from) {
  const fs::path p(rel);
  bool ok = !rel.empty() && p.is_relative();
  for (const auto& part : p) ok = ok && part != "..";
  if (!ok)
    MpiWorld::world().abort(fmt::format(
        "rank {} sent a file named '{}', not a path inside the experiment folder", from, rel));
  return p;
}

// Every regular file under root/rel, as (path relative to root, bytes).
void collect_tree(const fs::path& root, const std::string& rel,
                  std::vector<std::pair<std::string, std::vector<uint8_t>>>* list) {
  if (!fs::exists(root / rel)) return;
  for (const auto& e : fs::recursive_directory_iterator(root / rel))
    if (e.is_regular_file())
      list->emplace_back(fs::relative(e.path(), root).generic_string(),
                         read_file_bytes(e.path().string()));
}

void put_list(ByteWriter& w,
              const std::vector<std::pair<std::string, std::vector<uint8_t>>>& list) {
  w.u64(list.size());
  for (const auto& [name, bytes] : list) w.str(name), w.bytes(bytes);
}

// What a worker needs to run `r`: its variant's configs and its folder so far.
void put_run_files(ByteWriter& w, const std::string& dir, const ExperimentRun& r) {
  std::vector<std::pair<std::string, std::vector<uint8_t>>> list;
  const fs::path root(dir);
  for (const char* f : {"train-config.json", "table-config.json"})
    if (const fs::path p = root / r.variant / f; fs::exists(p))
      list.emplace_back(r.variant + "/" + f, read_file_bytes(p.string()));
  if (r.state != ExperimentRun::State::fresh) collect_tree(root, r.rel_dir, &list);
  put_list(w, list);
}

// Rank 0: a finished run's folder from rank `from` into DIR. Every file is written atomically,
// agent.ckpt and then eval.json last (they mark a run done); files the run removed (rotated
// checkpoints) are removed after.
void take_run_files(ByteReader& in, const std::string& dir, const ExperimentRun& r, int from) {
  std::vector<std::pair<fs::path, std::vector<uint8_t>>> files;
  for (uint64_t n = in.u64(); n > 0; --n) {
    const fs::path rel = checked_relative(in.str(), from);
    if (rel.begin()->string() != r.variant)
      MpiWorld::world().abort(fmt::format("rank {} sent {} with the run {}/seed-{}", from,
                                          rel.string(), r.variant, r.seed));
    files.emplace_back(rel, in.bytes());
  }
  auto rank = [](const fs::path& p) {
    return p.filename() == "eval.json" ? 2 : p.filename() == "agent.ckpt" ? 1 : 0;
  };
  std::stable_sort(files.begin(), files.end(),
                   [&](const auto& x, const auto& y) { return rank(x.first) < rank(y.first); });
  std::set<fs::path> kept;
  for (const auto& [rel, bytes] : files) {
    const fs::path p = fs::path(dir) / rel;
    fs::create_directories(p.parent_path());
    write_file_atomic(p.string(), bytes.data(), bytes.size());
    kept.insert(p.lexically_normal());
  }
  const fs::path run = fs::path(dir) / r.rel_dir;
  std::vector<fs::path> stale;
  if (fs::exists(run))
    for (const auto& e : fs::recursive_directory_iterator(run))
      if (e.is_regular_file() && !kept.count(e.path().lexically_normal()))
        stale.push_back(e.path());
  for (const auto& p : stale) fs::remove(p);
}

// Fault injection for the tests (docs/distributed.md): FOOS_EXPERIMENT_FAULT=kill makes a
// worker rank kill itself (SIGKILL) once it has started its first run, =hang makes it stop
// answering there (no heartbeats, no results), as a machine cut off from the others would.
void worker_fault_point() {
  const char* f = std::getenv("FOOS_EXPERIMENT_FAULT");
  if (!f) return;
  if (std::string(f) == "kill") std::raise(SIGKILL);
  if (std::string(f) == "hang")
    for (;;) std::this_thread::sleep_for(std::chrono::seconds(1));
}

// A rank other than 0: asks rank 0 for runs while it has free job slots, trains them in its
// scratch folder, sends each finished run's folder back, and a heartbeat every kHeartbeatS.
void experiment_worker(const ExperimentArgs& a) {
  MpiWorld& world = MpiWorld::world();
  // scratch folders of workers that died (killed, or their world aborted) go first
  const std::string prefix = fmt::format("foos-experiment-rank{}-", world.rank());
  std::error_code ec;
  for (const auto& e : fs::directory_iterator(fs::temp_directory_path(), ec)) {
    const std::string name = e.path().filename().string();
    if (name.rfind(prefix, 0) != 0) continue;
    const long pid = std::atol(name.c_str() + prefix.size());
    if (pid > 0 && kill(pid_t(pid), 0) != 0 && errno == ESRCH) fs::remove_all(e.path(), ec);
  }
  const fs::path scratch = fs::temp_directory_path() / (prefix + std::to_string(getpid()));
  fs::create_directories(scratch);
  const std::string exe = fs::read_symlink("/proc/self/exe").string();
  struct Job {
    size_t run;
    std::string rel_dir;
  };
  std::map<pid_t, Job> running;
  bool no_more = false;
  auto last_beat = Clock::now();
  world.set_phase("the runs");
  while (!no_more || !running.empty()) {
    if (!no_more && int(running.size()) < a.jobs) {
      ByteWriter w;
      w.u64(kMsgRequest);
      w.u64(uint64_t(a.jobs - int(running.size())));
      world.send(0, MpiWorld::kTagExperimentToRoot, w.out());
      const std::vector<uint8_t> reply =
          world.receive(0, MpiWorld::kTagExperimentToWorker, "runs to train");
      ByteReader in(reply, "runs from rank 0");
      const uint64_t n = in.u64();
      no_more = in.u64() != 0;
      for (uint64_t k = 0; k < n; ++k) {
        Job job;
        job.run = size_t(in.u64());
        std::string run_dir;
        for (uint64_t f = in.u64(); f > 0; --f) {
          const fs::path rel = checked_relative(in.str(), 0);
          const fs::path p = scratch / rel;
          fs::create_directories(p.parent_path());
          const std::vector<uint8_t> b = in.bytes();
          write_file_atomic(p.string(), b.data(), b.size());
        }
        std::vector<std::string> args = {exe};
        for (uint64_t m = in.u64(); m > 0; --m) args.push_back(in.str());
        for (size_t m = 0; m + 1 < args.size(); ++m) {
          if (args[m] == "--threads") args[m + 1] = std::to_string(a.threads);  // this rank's
          if (args[m] == "--out" || args[m] == "--resume") job.rel_dir = args[m + 1];
        }
        checked_relative(job.rel_dir, 0);
        fs::create_directories(scratch / job.rel_dir);
        running[spawn(exe, args, (scratch / job.rel_dir / "train.log").string(),
                      scratch.string())] = job;
        worker_fault_point();
      }
    }
    int status = 0;
    const pid_t pid = waitpid(-1, &status, WNOHANG);
    if (pid > 0 && running.count(pid)) {
      const Job job = running[pid];
      running.erase(pid);
      std::vector<std::pair<std::string, std::vector<uint8_t>>> list;
      ByteWriter w;
      w.u64(kMsgResult);
      w.u64(job.run);
      w.u64(uint64_t(status));
      collect_tree(scratch, job.rel_dir, &list);
      put_list(w, list);
      world.send(0, MpiWorld::kTagExperimentToRoot, w.out());
      fs::remove_all(scratch / job.rel_dir);
      continue;
    }
    if (std::chrono::duration<double>(Clock::now() - last_beat).count() >= kHeartbeatS) {
      ByteWriter w;
      w.u64(kMsgHeartbeat);
      w.u64(running.size());
      for (const auto& [p, job] : running)
        w.u64(job.run), w.u64(uint64_t(progress_samples((scratch / job.rel_dir).string())));
      world.send(0, MpiWorld::kTagExperimentToRoot, w.out());
      last_beat = Clock::now();
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  fs::remove_all(scratch, ec);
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
#ifdef FOOS_HAVE_VIEW
  plan.report = true;  // every run's foos train writes report.html
#endif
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
  MpiWorld& world = MpiWorld::world();
  const int K = world.size();
  std::map<pid_t, size_t> running;               // this rank's children
  std::map<size_t, int> remote;                  // run -> the rank training it
  std::map<size_t, int64_t> remote_done;         // run -> samples in its last heartbeat
  std::vector<bool> released(size_t(K), false);  // told that no runs are left
  released[0] = true;
  std::vector<Clock::time_point> heard(size_t(K), Clock::now());
  std::vector<int> runs_on(size_t(K), 0);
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
      s += finished[i]       ? per_run
           : remote.count(i) ? std::min(per_run, std::max(remote_done[i], runs[i].samples_done))
           : started[i]      ? std::min(per_run, progress_samples(runs[i].dir))
                             : runs[i].samples_done;
    return s;
  };
  const int64_t start_samples = samples_of();
  ExperimentLine line(def.name);
  g_interrupts.store(0);
  if (!world.distributed()) {  // under mpirun, Ctrl-C ends every rank (docs/distributed.md)
    std::signal(SIGINT, on_experiment_sigint);
    std::signal(SIGTERM, on_experiment_sigint);
  }
  int forwarded = 0;
  auto count_done = [&] { return int(std::count(finished.begin(), finished.end(), true)); };
  auto in_flight = [&] { return int(running.size() + remote.size()); };
  auto update_line = [&](bool force) {
    line.update(count_done(), int(runs.size()), in_flight(), samples_of(),
                per_run * int64_t(runs.size()), start_samples, force);
  };
  // a run's foos train ended (here or on rank `where`) with wait status `status`
  auto ended = [&](size_t i, int status, int where) {
    started[i] = false;
    int64_t done_samples = 0;
    const auto st = run_state(runs[i].dir, plan, &done_samples);
    runs[i].samples_done = done_samples;
    if (WIFEXITED(status) && WEXITSTATUS(status) == 0 && st == ExperimentRun::State::done) {
      finished[i] = true;
    } else if (forwarded == 0) {
      const std::string log = (fs::path(runs[i].dir) / "train.log").string();
      failures.push_back(fmt::format("{}/seed-{} ({} run{}) {} (state now: {}); the end of {}:\n{}",
                                     runs[i].variant, runs[i].seed, state_name(runs[i].state),
                                     where ? fmt::format(" on rank {}", where) : std::string(),
                                     WIFEXITED(status)
                                         ? fmt::format("exited with status {}", WEXITSTATUS(status))
                                         : fmt::format("was killed by signal {}", WTERMSIG(status)),
                                     state_name(st), log, last_lines(log, 8)));
    }
    update_line(true);
  };
  world.set_phase("the runs");
  while (!queue.empty() || !running.empty() || !remote.empty() ||
         std::count(released.begin(), released.end(), false) > 0) {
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
                    fs::absolute(fs::path(runs[i].dir) / "train.log").string(), a.out)] = i;
      started[i] = true;
      ++runs_on[0];
    }
    // the other ranks: requests for runs, heartbeats, finished runs
    int from = 0;
    std::vector<uint8_t> msg;
    while (world.try_receive(-1, MpiWorld::kTagExperimentToRoot, &from, &msg)) {
      heard[size_t(from)] = Clock::now();
      ByteReader in(msg, fmt::format("a message from rank {}", from));
      const uint64_t type = in.u64();
      if (type == kMsgRequest) {
        const int slots = int(in.u64());
        ByteWriter w;
        std::vector<size_t> give;
        while (forwarded == 0 && int(give.size()) < slots && !queue.empty())
          give.push_back(queue.front()), queue.pop_front();
        w.u64(give.size());
        w.u64(queue.empty() ? 1 : 0);  // nothing left after these
        for (size_t i : give) {
          w.u64(i);
          put_run_files(w, a.out, runs[i]);
          std::vector<std::string> args = train_args(exe, runs[i], plan, a.threads);
          w.u64(args.size() - 1);
          for (size_t k = 1; k < args.size(); ++k) w.str(args[k]);
          remote[i] = from;
          remote_done[i] = runs[i].samples_done;
          ++runs_on[size_t(from)];
        }
        if (queue.empty()) released[size_t(from)] = true;
        world.send(from, MpiWorld::kTagExperimentToWorker, w.out());
      } else if (type == kMsgHeartbeat) {
        for (uint64_t n = in.u64(); n > 0; --n) {
          const size_t i = size_t(in.u64());
          const int64_t done = int64_t(in.u64());
          if (remote.count(i)) remote_done[i] = done;
        }
      } else if (type == kMsgResult) {
        const size_t i = size_t(in.u64());
        const int status = int(in.u64());
        if (i >= runs.size() || !remote.count(i) || remote[i] != from)
          world.abort(
              fmt::format("rank {} sent the result of run {}, which it was not given", from, i));
        take_run_files(in, a.out, runs[i], from);
        remote.erase(i);
        ended(i, status, from);
      } else {
        world.abort(
            fmt::format("rank {} sent a message of unknown type {} (ranks of different "
                        "foos builds?)",
                        from, type));
      }
    }
    for (int r = 1; r < K; ++r)  // a rank with runs, or one still to be released, must be heard
      if ((!released[size_t(r)] || std::any_of(remote.begin(), remote.end(),
                                               [&](const auto& x) { return x.second == r; })) &&
          std::chrono::duration<double>(Clock::now() - heard[size_t(r)]).count() > world.timeout())
        world.abort(fmt::format(
            "no word from rank {} within {:.0f} s (it sends a heartbeat every {:.0f} s); is it "
            "alive and reachable (docs/distributed.md)? Its runs are lost: the same command "
            "resumes them",
            r, world.timeout(), kHeartbeatS));
    int status = 0;
    const pid_t pid = waitpid(-1, &status, WNOHANG);
    if (pid > 0 && running.count(pid)) {
      const size_t i = running[pid];
      running.erase(pid);
      ended(i, status, 0);
      continue;
    }
    update_line(false);
    std::this_thread::sleep_for(std::chrono::milliseconds(world.distributed() ? 20 : 200));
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
  if (world.distributed()) {
    std::string split;
    for (int r = 0; r < K; ++r)
      split += fmt::format("{}rank {}: {}", r ? ", " : "", r, runs_on[size_t(r)]);
    fmt::print(stderr,
               "foos experiment {}: runs per rank ({} ranks): {}; rank 0 sent {} and received {} "
               "bytes\n",
               def.name, K, split, world.bytes_sent(), world.bytes_received());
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

// Under mpirun every rank runs this: rank 0 the experiment, the others its runs. An error on
// any rank ends every rank with a message naming it.
void experiment_command(const ExperimentArgs& a) {
  MpiWorld& world = MpiWorld::world();
  const char* ranks = std::getenv("OMPI_COMM_WORLD_SIZE");
  if (!world.mpi_built() && ranks && std::atoi(ranks) > 1)
    throw std::invalid_argument(fmt::format(
        "started by mpirun as one of {} ranks, but this foos was built without MPI (install "
        "libopenmpi-dev and rebuild; docs/distributed.md)",
        ranks));
  if (!world.distributed()) return run_experiment(a);
  world.set_command("foos experiment", "the same foos experiment command resumes");
  world.set_timeout(a.mpi_timeout);
  try {
    if (world.rank() == 0)
      run_experiment(a);
    else
      experiment_worker(a);
  } catch (const std::exception& e) {
    world.abort(e.what(), kExitUserError);
  }
  world.finalize();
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
  c->add_option("--jobs", a->jobs, "Runs at the same time (child processes; per rank under mpirun)")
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
  c->add_option("--mpi-timeout", a->mpi_timeout,
                "Under mpirun: seconds without a word (a heartbeat comes every 2 s) after which "
                "a rank is taken for lost and the experiment stops")
      ->check(CLI::Range(1.0, 1e7))
      ->capture_default_str();
  c->callback([a] { experiment_command(*a); });
});

}  // namespace

}  // namespace foos::cli
