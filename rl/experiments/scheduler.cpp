#include "rl/experiments/scheduler.h"

#include <fmt/core.h>
#include <sys/wait.h>

#include <algorithm>
#include <csignal>
#include <filesystem>
#include <thread>

#include "rl/experiments/processes.h"
#include "rl/experiments/run_queue.h"
#include "rl/files/clock.h"

namespace foos {

namespace fs = std::filesystem;

RunScheduler::RunScheduler(std::string dir, const ExperimentPlan& plan,
                           std::vector<ExperimentRun> runs, int64_t per_run, int jobs, int threads,
                           const std::atomic<int>& interrupts,
                           std::function<void(const ScheduleProgress&, bool)> progress)
    : dir_(std::move(dir)),
      exe_(fs::read_symlink("/proc/self/exe").string()),
      plan_(plan),
      runs_(std::move(runs)),
      per_run_(per_run),
      jobs_(jobs),
      threads_(threads),
      interrupts_(interrupts),
      progress_(std::move(progress)) {
  const size_t K = size_t(MpiWorld::world().size());
  released_.assign(K, false);
  released_[0] = true;
  heard_.assign(K, Clock::now());
  runs_on_.assign(K, 0);
  finished_.assign(runs_.size(), false);
  started_.assign(runs_.size(), false);
  for (size_t i = 0; i < runs_.size(); ++i) {
    finished_[i] = runs_[i].state == ExperimentRun::State::done;
    if (!finished_[i]) queue_.push_back(i);
  }
  start_samples_ = samples();
}

int RunScheduler::done() const {
  return int(std::count(finished_.begin(), finished_.end(), true));
}

// Samples of the runs that have not started are their checkpoints' (progress.csv may hold
// rows past the checkpoint of a killed run).
int64_t RunScheduler::samples() const {
  int64_t s = 0;
  for (size_t i = 0; i < runs_.size(); ++i)
    s += finished_[i] ? per_run_
         : remote_.count(i)
             ? std::min(per_run_, std::max(remote_done_.at(i), runs_[i].samples_done))
         : started_[i] ? std::min(per_run_, progress_samples(runs_[i].dir))
                       : runs_[i].samples_done;
  return s;
}

void RunScheduler::report(bool force) const {
  ScheduleProgress p;
  p.done = done();
  p.total = int(runs_.size());
  p.running = int(running_.size() + remote_.size());
  p.samples = samples();
  p.total_samples = per_run_ * int64_t(runs_.size());
  p.start_samples = start_samples_;
  progress_(p, force);
}

// A run's foos train ended (here or on rank `where`) with wait status `status`.
void RunScheduler::ended(size_t i, int status, int where) {
  started_[i] = false;
  int64_t done_samples = 0;
  const auto st = run_state(runs_[i].dir, plan_, &done_samples);
  runs_[i].samples_done = done_samples;
  if (WIFEXITED(status) && WEXITSTATUS(status) == 0 && st == ExperimentRun::State::done) {
    finished_[i] = true;
  } else if (forwarded_ == 0) {
    const std::string log = (fs::path(runs_[i].dir) / "train.log").string();
    failures_.push_back(fmt::format("{}/seed-{} ({} run{}) {} (state now: {}); the end of {}:\n{}",
                                    runs_[i].variant, runs_[i].seed, state_name(runs_[i].state),
                                    where ? fmt::format(" on rank {}", where) : std::string(),
                                    WIFEXITED(status)
                                        ? fmt::format("exited with status {}", WEXITSTATUS(status))
                                        : fmt::format("was killed by signal {}", WTERMSIG(status)),
                                    state_name(st), log, last_lines(log, 8)));
  }
  report(true);
}

void RunScheduler::start_local() {
  while (forwarded_ == 0 && int(running_.size()) < jobs_ && !queue_.empty()) {
    const size_t i = queue_.front();
    queue_.pop_front();
    fs::create_directories(runs_[i].dir);
    running_[spawn_run(exe_, train_args(exe_, runs_[i], plan_, threads_),
                       fs::absolute(fs::path(runs_[i].dir) / "train.log").string(), dir_)] = i;
    started_[i] = true;
    ++runs_on_[0];
  }
}

// A rank asks for runs for its free job slots: as many as are left, with their files.
void RunScheduler::serve_request(int from, ByteReader& in) {
  const int slots = int(in.u64());
  ByteWriter w;
  std::vector<size_t> give;
  while (forwarded_ == 0 && int(give.size()) < slots && !queue_.empty())
    give.push_back(queue_.front()), queue_.pop_front();
  w.u64(give.size());
  w.u64(queue_.empty() ? 1 : 0);  // nothing left after these
  for (size_t i : give) {
    w.u64(i);
    put_run_files(w, dir_, runs_[i]);
    std::vector<std::string> args = train_args(exe_, runs_[i], plan_, threads_);
    w.u64(args.size() - 1);
    for (size_t k = 1; k < args.size(); ++k) w.str(args[k]);
    remote_[i] = from;
    remote_done_[i] = runs_[i].samples_done;
    ++runs_on_[size_t(from)];
  }
  if (queue_.empty()) released_[size_t(from)] = true;
  MpiWorld::world().send(from, MpiWorld::kTagExperimentToWorker, w.out());
}

// The other ranks: requests for runs, heartbeats, finished runs.
void RunScheduler::serve_ranks() {
  MpiWorld& world = MpiWorld::world();
  int from = 0;
  std::vector<uint8_t> msg;
  while (world.try_receive(-1, MpiWorld::kTagExperimentToRoot, &from, &msg)) {
    heard_[size_t(from)] = Clock::now();
    ByteReader in(msg, fmt::format("a message from rank {}", from));
    const uint64_t type = in.u64();
    if (type == kMsgRequest) {
      serve_request(from, in);
    } else if (type == kMsgHeartbeat) {
      for (uint64_t n = in.u64(); n > 0; --n) {
        const size_t i = size_t(in.u64());
        const int64_t done = int64_t(in.u64());
        if (remote_.count(i)) remote_done_[i] = done;
      }
    } else if (type == kMsgResult) {
      const size_t i = size_t(in.u64());
      const int status = int(in.u64());
      if (i >= runs_.size() || !remote_.count(i) || remote_[i] != from)
        world.abort(
            fmt::format("rank {} sent the result of run {}, which it was not given", from, i));
      take_run_files(in, dir_, runs_[i], from);
      remote_.erase(i);
      ended(i, status, from);
    } else {
      world.abort(
          fmt::format("rank {} sent a message of unknown type {} (ranks of different foos builds?)",
                      from, type));
    }
  }
}

// A rank with runs, or one still to be released, must be heard within the timeout.
void RunScheduler::check_heartbeats() const {
  MpiWorld& world = MpiWorld::world();
  for (int r = 1; r < world.size(); ++r)
    if ((!released_[size_t(r)] || std::any_of(remote_.begin(), remote_.end(),
                                              [&](const auto& x) { return x.second == r; })) &&
        std::chrono::duration<double>(Clock::now() - heard_[size_t(r)]).count() > world.timeout())
      world.abort(fmt::format(
          "no word from rank {} within {:.0f} s (it sends a heartbeat every {:.0f} s); is it "
          "alive and reachable (docs/distributed.md)? Its runs are lost: the same command "
          "resumes them",
          r, world.timeout(), kHeartbeatS));
}

void RunScheduler::run() {
  MpiWorld& world = MpiWorld::world();
  world.set_phase("the runs");
  while (!queue_.empty() || !running_.empty() || !remote_.empty() ||
         std::count(released_.begin(), released_.end(), false) > 0) {
    const int interrupts = interrupts_.load();
    if (interrupts > forwarded_) {  // first: the runs stop after their rollout; second: now
      for (const auto& [pid, i] : running_) kill(pid, forwarded_ == 0 ? SIGINT : SIGKILL);
      forwarded_ = interrupts;
      queue_.clear();
    }
    start_local();
    serve_ranks();
    check_heartbeats();
    int status = 0;
    const pid_t pid = waitpid(-1, &status, WNOHANG);
    if (pid > 0 && running_.count(pid)) {
      const size_t i = running_[pid];
      running_.erase(pid);
      ended(i, status, 0);
      continue;
    }
    report(false);
    std::this_thread::sleep_for(std::chrono::milliseconds(world.distributed() ? 20 : 200));
  }
}

}  // namespace foos
