#include "rl/experiments/processes.h"

#include <fcntl.h>
#include <fmt/core.h>
#include <sys/prctl.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <csignal>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <stdexcept>

#include "rl/distributed/mpi_world.h"

namespace foos {

namespace fs = std::filesystem;

namespace {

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

}  // namespace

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

// Starts `args` (argv[0] is this binary) in the folder `cwd` with stdout and stderr appended
// to `log`, in its own process group (a terminal's Ctrl-C reaches the experiment, which
// forwards it once). When the experiment dies the run gets SIGINT, so that an orphaned run
// stops after its rollout and saves its agent.ckpt; under mpirun it gets SIGKILL instead: a
// world that ended leaves nothing writing into DIR while the same command resumes (the run
// continues from its last checkpoint).
pid_t spawn_run(const std::string& exe, const std::vector<std::string>& args,
                const std::string& log, const std::string& cwd) {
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

std::vector<std::string> train_args(const std::string& exe, const ExperimentRun& r,
                                    const ExperimentPlan& plan, int threads) {
  const std::string episodes = std::to_string(plan.eval_episodes);
  if (r.state == ExperimentRun::State::evaluate)
    return {exe, "train", "--resume", r.rel_dir, "--eval-only", "--eval-episodes", episodes};
  std::vector<std::string> args =
      r.state == ExperimentRun::State::resume
          ? std::vector<std::string>{exe,       "train",     "--resume",
                                     r.rel_dir, "--samples", std::to_string(plan.samples)}
          : std::vector<std::string>{exe,          "train",  "--config",
                                     r.rel_config, "--seed", std::to_string(r.seed)};
  args.insert(args.end(), {"--threads", std::to_string(threads)});
  if (r.state != ExperimentRun::State::resume) args.insert(args.end(), {"--out", r.rel_dir});
  args.insert(args.end(), {"--quiet", "--eval-episodes", episodes});
  return args;
}

}  // namespace foos
