// Rank 0's schedule of an experiment's runs (docs/experiments.md): `jobs` foos train child
// processes at a time on this machine and, under mpirun, the runs handed to the other ranks
// as they ask (rl/experiments/run_queue.h), until every run has ended or the user
// interrupted. A run that ends without being done is a failure with the end of its log.
#pragma once

#include <sys/types.h>

#include <atomic>
#include <chrono>
#include <cstdint>
#include <deque>
#include <functional>
#include <map>
#include <string>
#include <vector>

#include "rl/distributed/mpi_world.h"
#include "rl/experiments/experiment.h"

namespace foos {

// Where the runs stand, for a progress line.
struct ScheduleProgress {
  int done = 0, total = 0, running = 0;
  int64_t samples = 0, total_samples = 0, start_samples = 0;
};

class RunScheduler {
 public:
  // `runs` of the experiment in DIR `dir`, each `per_run` samples when done; `interrupts`
  // counts the user's Ctrl-C (the first stops the runs after their rollout, the second now);
  // `progress` is called often (force: a run just ended).
  RunScheduler(std::string dir, const ExperimentPlan& plan, std::vector<ExperimentRun> runs,
               int64_t per_run, int jobs, int threads, const std::atomic<int>& interrupts,
               std::function<void(const ScheduleProgress&, bool force)> progress);
  // Runs until every run has ended (or was stopped by an interrupt).
  void run();

  bool interrupted() const { return forwarded_ > 0; }
  int done() const;
  const std::vector<std::string>& failures() const { return failures_; }
  const std::vector<int>& runs_on() const { return runs_on_; }  // per rank

 private:
  int64_t samples() const;
  void report(bool force) const;
  void start_local();
  void serve_ranks();
  void serve_request(int from, ByteReader& in);
  void check_heartbeats() const;
  void ended(size_t i, int status, int where);

  std::string dir_, exe_;
  ExperimentPlan plan_;
  std::vector<ExperimentRun> runs_;
  int64_t per_run_;
  int jobs_, threads_;
  const std::atomic<int>& interrupts_;
  std::function<void(const ScheduleProgress&, bool)> progress_;
  std::deque<size_t> queue_;
  std::map<pid_t, size_t> running_;        // this rank's children
  std::map<size_t, int> remote_;           // run -> the rank training it
  std::map<size_t, int64_t> remote_done_;  // run -> samples in its last heartbeat
  std::vector<bool> released_;             // ranks told that no runs are left
  std::vector<std::chrono::steady_clock::time_point> heard_;
  std::vector<int> runs_on_;
  std::vector<bool> finished_, started_;
  std::vector<std::string> failures_;
  int forwarded_ = 0;
  int64_t start_samples_ = 0;
};

}  // namespace foos
