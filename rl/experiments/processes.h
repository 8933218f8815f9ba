// The runs of an experiment as child processes of this binary: a run's foos train command,
// starting it, and what its files say of it (rl/experiments/scheduler.h schedules them).
#pragma once

#include <sys/types.h>

#include <cstdint>
#include <string>
#include <vector>

#include "rl/experiments/experiment.h"

namespace foos {

// The samples in the last row of a run's progress.csv (0 when there is none yet).
int64_t progress_samples(const std::string& run_dir);

// Starts `args` (argv[0] is this binary) in the folder `cwd` with stdout and stderr appended
// to `log`, in its own process group, without MPI's environment. When this process dies the
// run gets SIGINT (it stops after its rollout and saves agent.ckpt), under mpirun SIGKILL.
pid_t spawn_run(const std::string& exe, const std::vector<std::string>& args,
                const std::string& log, const std::string& cwd);

// The last n lines of a file, indented, for an error message.
std::string last_lines(const std::string& path, int n);

const char* state_name(ExperimentRun::State s);

// The arguments of a run's foos train, its paths relative to the experiment folder (the
// child's working folder on every rank).
std::vector<std::string> train_args(const std::string& exe, const ExperimentRun& r,
                                    const ExperimentPlan& plan, int threads);

}  // namespace foos
