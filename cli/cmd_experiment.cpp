// foos experiment NAME: one of the paper's experiments (sections 4.3 and 4.4) as a set of
// ordinary foos train runs, J child processes of this binary at a time (scheduled by
// rl/experiments/scheduler.h; under mpirun over the ranks, rl/experiments/run_queue.h),
// resumable, with DIR/summary.json, DIR/summary.csv and DIR/report.html at the end
// (docs/experiments.md).
#include <fmt/core.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <csignal>
#include <filesystem>
#include <fstream>
#include <memory>
#include <optional>

#include "cli/command.h"
#include "cli/progress.h"
#include "rl/distributed/mpi_world.h"
#include "rl/experiments/experiment.h"
#include "rl/experiments/importance.h"
#include "rl/experiments/run_queue.h"
#include "rl/experiments/scheduler.h"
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

// The plan of the experiment the arguments name (obs-drop-worst: the channel its
// --importance folder names as the worst).
ExperimentPlan make_plan(const ExperimentArgs& a, const ExperimentDef& def) {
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
  return plan;
}

// Trains the runs that are not done; throws when interrupted or when a run failed.
void train_runs(const ExperimentArgs& a, const ExperimentDef& def, const ExperimentPlan& plan,
                std::vector<ExperimentRun> runs) {
  const int64_t rollout = variant_config(def.variants[0], plan.samples, "").rollout_transitions();
  const int64_t per_run = (plan.samples + rollout - 1) / rollout * rollout;
  int counts[4] = {0, 0, 0, 0};
  for (const ExperimentRun& r : runs) ++counts[int(r.state)];
  fmt::print(stderr,
             "foos experiment {} ({}): {} variants x {} seeds, {} samples per run, {} job(s) x {} "
             "thread(s); runs: {} done, {} to resume, {} to evaluate, {} fresh\n",
             def.name, def.figures, plan_variants(def, plan).size(), plan.seeds.size(),
             plan.samples, a.jobs, a.threads, counts[int(ExperimentRun::State::done)],
             counts[int(ExperimentRun::State::resume)], counts[int(ExperimentRun::State::evaluate)],
             counts[int(ExperimentRun::State::fresh)]);
  MpiWorld& world = MpiWorld::world();
  ExperimentLine line(def.name);
  g_interrupts.store(0);
  if (!world.distributed()) {  // under mpirun, Ctrl-C ends every rank (docs/distributed.md)
    std::signal(SIGINT, on_experiment_sigint);
    std::signal(SIGTERM, on_experiment_sigint);
  }
  const size_t n = runs.size();
  RunScheduler scheduler(a.out, plan, std::move(runs), per_run, a.jobs, a.threads, g_interrupts,
                         [&](const ScheduleProgress& p, bool force) {
                           line.update(p.done, p.total, p.running, p.samples, p.total_samples,
                                       p.start_samples, force);
                         });
  scheduler.run();
  std::signal(SIGINT, SIG_DFL);
  std::signal(SIGTERM, SIG_DFL);
  line.close();
  if (scheduler.interrupted())
    throw std::runtime_error(fmt::format(
        "interrupted after {:.0f} s with {} of {} runs done; the same command resumes (finished "
        "runs are skipped, stopped ones continue from their checkpoints)",
        line.elapsed(), scheduler.done(), n));
  if (!scheduler.failures().empty()) {
    std::string m = fmt::format("{} of {} runs failed:\n", scheduler.failures().size(), n);
    for (const auto& f : scheduler.failures()) m += "  " + f;
    throw std::runtime_error(m + "  fix the cause and re-run the same command to resume");
  }
  if (world.distributed()) {
    std::string split;
    for (int r = 0; r < world.size(); ++r)
      split += fmt::format("{}rank {}: {}", r ? ", " : "", r, scheduler.runs_on()[size_t(r)]);
    fmt::print(stderr,
               "foos experiment {}: runs per rank ({} ranks): {}; rank 0 sent {} and received {} "
               "bytes\n",
               def.name, world.size(), split, world.bytes_sent(), world.bytes_received());
  }
  fmt::print(stderr, "foos experiment {}: {} runs done in {:.1f} s\n", def.name, n, line.elapsed());
}

// obs-importance: the permutation test over the final agents, DIR/importance.json and .csv.
ImportanceSummary importance_test(const ExperimentArgs& a, const ExperimentDef& def,
                                  const ExperimentPlan& plan) {
  const fs::path out(a.out);
  const auto t0 = Clock::now();
  ImportanceSummary importance = run_importance_test(a.out, plan, a.threads);
  write_text_atomic((out / "importance.json").string(), importance.to_json().dump(2) + "\n");
  write_text_atomic((out / "importance.csv").string(), importance.to_csv());
  fmt::print("{}\n{}\n", (out / "importance.json").string(), (out / "importance.csv").string());
  double baseline = NAN;
  if (!importance.baseline.empty()) {
    baseline = 0;
    for (double b : importance.baseline) baseline += b;
    baseline /= double(importance.baseline.size());
  }
  fmt::print(stderr,
             "foos experiment {}: permutation test, {} agents x {} episodes per perturbation, in "
             "{:.1f} s; baseline return {:.4f}\n",
             def.name, importance.seeds.size(), importance.episodes, seconds_since(t0), baseline);
  for (const auto& e : importance.entries)
    if (e.level == "channel")
      fmt::print(stderr, "  importance {:<18} {:8.4f} [{:.4f}, {:.4f}] (agents {:.4f} to {:.4f})\n",
                 e.name, e.mean, e.ci.lo, e.ci.hi, e.min, e.max);
  fmt::print(stderr, "  worst channel (highest score): {}\n", importance.worst_channel);
  return importance;
}

void run_experiment(const ExperimentArgs& a) {
  const ExperimentDef& def = find_experiment(a.name);
  if (a.out.empty()) throw std::runtime_error("--out DIR is required");
  const ExperimentPlan plan = make_plan(a, def);
  train_runs(a, def, plan, prepare_experiment(a.out, plan));

  const ExperimentSummary summary = summarize_experiment(a.out, plan);
  const fs::path out(a.out);
  write_text_atomic((out / "summary.json").string(), summary.to_json().dump(2) + "\n");
  write_text_atomic((out / "summary.csv").string(), summary.to_csv());
  fmt::print("{}\n{}\n", (out / "summary.json").string(), (out / "summary.csv").string());
  std::optional<ImportanceSummary> importance;
  if (def.importance_test) importance = importance_test(a, def, plan);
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
      experiment_worker(a.jobs, a.threads);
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
