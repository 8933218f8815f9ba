// Faults the tests of the league inject (docs/league.md, docs/distributed.md), read from the
// environment. Internal to rl/league/.
#pragma once

#include <string>

namespace foos {

// With FOOS_LEAGUE_KILL_AT set to a point's name ("sweep:K" after the sweep of iteration K
// wrote its matrix, "train:K:R" before rollout R of iteration K's training, "strikers:0:R"
// before rollout R of the warm start's strikers' extra rollouts), the process
// kills itself there with SIGKILL, as a crash or kill -9 would. FOOS_LEAGUE_HANG_AT makes
// it stop answering there instead (it sleeps), as a rank cut off from the others would;
// FOOS_LEAGUE_FAULT_RANK limits both to one rank of a distributed league.
void fault_point(const std::string& where, int rank);

// A slower machine, for the tests of the speed-proportional split: FOOS_LEAGUE_SLOW_RANK=R:S
// makes rank R sleep S seconds before each of its training rollouts (its measured speed
// drops accordingly).
void slow_point(int rank);

}  // namespace foos
