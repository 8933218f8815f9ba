#include "rl/experiments/run_queue.h"

#include <fmt/core.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
#include <chrono>
#include <csignal>
#include <cstdlib>
#include <map>
#include <set>
#include <thread>
#include <vector>

#include "rl/experiments/processes.h"
#include "rl/files/clock.h"
#include "rl/files/file_io.h"

namespace foos {

namespace fs = std::filesystem;

namespace {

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

}  // namespace

fs::path checked_relative(const std::string& rel, int from) {
  const fs::path p(rel);
  bool ok = !rel.empty() && p.is_relative();
  for (const auto& part : p) ok = ok && part != "..";
  if (!ok)
    MpiWorld::world().abort(fmt::format(
        "rank {} sent a file named '{}', not a path inside the experiment folder", from, rel));
  return p;
}

void put_run_files(ByteWriter& w, const std::string& dir, const ExperimentRun& r) {
  std::vector<std::pair<std::string, std::vector<uint8_t>>> list;
  const fs::path root(dir);
  for (const char* f : {"train-config.json", "table-config.json"})
    if (const fs::path p = root / r.variant / f; fs::exists(p))
      list.emplace_back(r.variant + "/" + f, read_file_bytes(p.string()));
  if (r.state != ExperimentRun::State::fresh) collect_tree(root, r.rel_dir, &list);
  put_list(w, list);
}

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

namespace {

struct WorkerJob {
  size_t run;
  std::string rel_dir;
};

// The scratch folder of this rank, after removing those of workers that died (killed, or
// their world aborted).
fs::path fresh_scratch(int rank) {
  const std::string prefix = fmt::format("foos-experiment-rank{}-", rank);
  std::error_code ec;
  for (const auto& e : fs::directory_iterator(fs::temp_directory_path(), ec)) {
    const std::string name = e.path().filename().string();
    if (name.rfind(prefix, 0) != 0) continue;
    const long pid = std::atol(name.c_str() + prefix.size());
    if (pid > 0 && kill(pid_t(pid), 0) != 0 && errno == ESRCH) fs::remove_all(e.path(), ec);
  }
  const fs::path scratch = fs::temp_directory_path() / (prefix + std::to_string(getpid()));
  fs::create_directories(scratch);
  return scratch;
}

// Asks rank 0 for runs for `slots` job slots and starts those it gives in `scratch`; returns
// true when rank 0 has no more.
bool ask_for_runs(int slots, int threads, const fs::path& scratch, const std::string& exe,
                  std::map<pid_t, WorkerJob>* running) {
  MpiWorld& world = MpiWorld::world();
  ByteWriter w;
  w.u64(kMsgRequest);
  w.u64(uint64_t(slots));
  world.send(0, MpiWorld::kTagExperimentToRoot, w.out());
  const std::vector<uint8_t> reply =
      world.receive(0, MpiWorld::kTagExperimentToWorker, "runs to train");
  ByteReader in(reply, "runs from rank 0");
  const uint64_t n = in.u64();
  const bool no_more = in.u64() != 0;
  for (uint64_t k = 0; k < n; ++k) {
    WorkerJob job;
    job.run = size_t(in.u64());
    for (uint64_t f = in.u64(); f > 0; --f) {
      const fs::path p = scratch / checked_relative(in.str(), 0);
      fs::create_directories(p.parent_path());
      const std::vector<uint8_t> b = in.bytes();
      write_file_atomic(p.string(), b.data(), b.size());
    }
    std::vector<std::string> args = {exe};
    for (uint64_t m = in.u64(); m > 0; --m) args.push_back(in.str());
    for (size_t m = 0; m + 1 < args.size(); ++m) {
      if (args[m] == "--threads") args[m + 1] = std::to_string(threads);  // this rank's
      if (args[m] == "--out" || args[m] == "--resume") job.rel_dir = args[m + 1];
    }
    checked_relative(job.rel_dir, 0);
    fs::create_directories(scratch / job.rel_dir);
    (*running)[spawn_run(exe, args, (scratch / job.rel_dir / "train.log").string(),
                         scratch.string())] = job;
    worker_fault_point();
  }
  return no_more;
}

// A finished run's folder (and its wait status) back to rank 0.
void send_result(const WorkerJob& job, int status, const fs::path& scratch) {
  std::vector<std::pair<std::string, std::vector<uint8_t>>> list;
  ByteWriter w;
  w.u64(kMsgResult);
  w.u64(job.run);
  w.u64(uint64_t(status));
  collect_tree(scratch, job.rel_dir, &list);
  put_list(w, list);
  MpiWorld::world().send(0, MpiWorld::kTagExperimentToRoot, w.out());
  fs::remove_all(scratch / job.rel_dir);
}

}  // namespace

void experiment_worker(int jobs, int threads) {
  MpiWorld& world = MpiWorld::world();
  const fs::path scratch = fresh_scratch(world.rank());
  const std::string exe = fs::read_symlink("/proc/self/exe").string();
  std::map<pid_t, WorkerJob> running;
  bool no_more = false;
  auto last_beat = Clock::now();
  world.set_phase("the runs");
  while (!no_more || !running.empty()) {
    if (!no_more && int(running.size()) < jobs)
      no_more = ask_for_runs(jobs - int(running.size()), threads, scratch, exe, &running);
    int status = 0;
    const pid_t pid = waitpid(-1, &status, WNOHANG);
    if (pid > 0 && running.count(pid)) {
      const WorkerJob job = running[pid];
      running.erase(pid);
      send_result(job, status, scratch);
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
  std::error_code ec;
  fs::remove_all(scratch, ec);
}

}  // namespace foos
