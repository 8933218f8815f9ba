// The counts of ended episodes as foos sim and foos play print them (--json): the same keys,
// so that the two commands' outputs compare key by key.
#pragma once

#include <nlohmann/json.hpp>

#include "engine/env.h"

namespace foos::cli {

// Ended episodes and how many ended by each outcome (EpisodeTally's counts, by their names).
inline void put_episode_counts(nlohmann::json& j, const EpisodeTally& t) {
  j["episodes"] = t.episodes;
  j["goals"] = t.goals;
  j["behind_striker"] = t.behind_striker;
  j["stopped"] = t.stopped;
  j["timeouts"] = t.timeouts;
  j["striker_fouls"] = t.fouls[int(Role::striker)];
  j["goalkeeper_fouls"] = t.fouls[int(Role::goalkeeper)];
}

}  // namespace foos::cli
