#include "rl/league/faults.h"

#include <chrono>
#include <csignal>
#include <cstdlib>
#include <cstring>
#include <thread>

namespace foos {

void fault_point(const std::string& where, int rank) {
  static const char* kill_at = std::getenv("FOOS_LEAGUE_KILL_AT");
  static const char* hang_at = std::getenv("FOOS_LEAGUE_HANG_AT");
  static const char* only = std::getenv("FOOS_LEAGUE_FAULT_RANK");
  const bool kill = kill_at && where == kill_at, hang = hang_at && where == hang_at;
  if (!kill && !hang) return;
  if (only && std::atoi(only) != rank) return;
  if (kill) std::raise(SIGKILL);
  for (;;) std::this_thread::sleep_for(std::chrono::seconds(1));
}

void slow_point(int rank) {
  static const char* slow = std::getenv("FOOS_LEAGUE_SLOW_RANK");
  if (!slow) return;
  const char* colon = std::strchr(slow, ':');
  if (!colon || std::atoi(slow) != rank) return;
  std::this_thread::sleep_for(std::chrono::duration<double>(std::atof(colon + 1)));
}

}  // namespace foos
