// An experiment under mpirun (docs/distributed.md): rank 0 owns DIR and hands out the runs
// one at a time to whichever rank has a free job slot (so faster machines take more runs): a
// run travels with the files it needs (its variant's configs and, to resume or evaluate, its
// folder), trains on the worker in a scratch folder laid out like DIR, and its whole folder
// comes back to rank 0, which writes it into DIR. Workers send a heartbeat every kHeartbeatS
// seconds with their runs' progress.
#pragma once

#include <cstdint>
#include <filesystem>
#include <string>

#include "rl/distributed/mpi_world.h"
#include "rl/experiments/experiment.h"

namespace foos {

enum : uint64_t { kMsgRequest = 1, kMsgHeartbeat = 2, kMsgResult = 3 };
constexpr double kHeartbeatS = 2.0;

// A path inside the experiment folder, as sent by another rank: relative, without "..".
std::filesystem::path checked_relative(const std::string& rel, int from);
// What a worker needs to run `r`: its variant's configs and its folder so far.
void put_run_files(ByteWriter& w, const std::string& dir, const ExperimentRun& r);
// Rank 0: a finished run's folder from rank `from` into DIR. Every file is written
// atomically, agent.ckpt and then eval.json last (they mark a run done); files the run
// removed (rotated checkpoints) are removed after.
void take_run_files(ByteReader& in, const std::string& dir, const ExperimentRun& r, int from);

// A rank other than 0: asks rank 0 for runs while it has free job slots (`jobs`), trains them
// in its scratch folder with `threads` threads each, sends each finished run's folder back,
// and a heartbeat every kHeartbeatS.
void experiment_worker(int jobs, int threads);

}  // namespace foos
