// The league (paper section 5.2, ../shared/spec/training.md "The league"): an ensemble of n
// strikers and n goalkeepers, N iterations. Each iteration:
//   sweep    the round-robin tournament of every striker against every goalkeeper, m
//            episodes per pair, as one batched sweep (rl/league/tournament.h);
//   select   every agent's strongest opponent: the one it did worst against;
//   train    every agent trains l rollouts against its opponent, frozen. All 2n agents train
//            at once: their matches share one engine batch (one match per learner, its
//            opponent frozen), the frozen opponents act once per step over all the
//            environments they play, and the 2n PPO updates share the cores through oneTBB.
// After the last iteration a final sweep rates the final ensembles, and a cross-iteration
// tournament plays every iteration's strikers against every iteration's goalkeepers and the
// scripted baselines.
//
// The folder (docs/league.md): config.json, league.league (the last completed phase),
// iter-K/ (the sweep that opened iteration K, the chosen opponents, every agent after its
// training, their progress.csv), final/, cross/. Every file is written atomically, and
// a league resumes from its last completed phase with the same numbers as an uninterrupted
// one: each phase is a function of the agents' checkpoints and seeds derived from the
// league seed and the iteration.
#pragma once

#include <atomic>
#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include "rl/config/league_config.h"
#include "rl/league/tournament.h"

namespace foos {

// The engine config every league batch plays: the game, both rods, the agents' table,
// action space and gamma.
EnvConfig league_env_config(const LeagueConfig& cfg);

// Live progress of a league run.
struct LeagueProgress {
  int iteration = 0;                       // 1..N; N + 1 for the final sweeps
  std::string phase;                       // "sweep", "train", "final sweep", "cross-iteration"
  int agents = 0;                          // agents in the phase
  int64_t samples = 0, samples_total = 0;  // learner transitions of all agents so far / in all
  double samples_per_s = 0;
  double elapsed_s = 0, eta_s = 0;
};

// Where the time of a run went (foos bench league).
struct LeagueTiming {
  double sweep_s = 0, sim_s = 0, inference_s = 0, update_s = 0, total_s = 0;
  int64_t samples = 0;  // learner transitions of all agents
};

// Runs (or resumes) the league in `dir`. A fresh league needs an empty or missing folder;
// `resume` continues the league there from its last completed phase (its config.json
// wins). Returns when done or when *stop becomes true (after writing the last completed
// phase: nothing half-written). Throws LeagueConfigError / FileError / CheckpointError with
// messages naming the file or key.
LeagueTiming run_league(const LeagueConfig& cfg, const std::string& dir, bool resume,
                        const std::function<void(const LeagueProgress&)>& progress,
                        const std::atomic<bool>* stop);

// Starts a league in `dir` (new or empty) as `from`'s stood after its warm start, for
// ablations of the iterations' keys: `from`'s iter-0/ and warm-start/ are copied, and the
// league file stands at iteration 0, so that run_league(cfg, dir, true, ...) goes on with
// iteration 1. cfg must make the same warm start: the seed, the ensemble, the game, every
// warm_start* key and the warm start's training config must equal from/config.json's
// (threads aside); otherwise LeagueConfigError names the first key that differs.
void start_from_warm_start(const LeagueConfig& cfg, const std::string& from,
                           const std::string& dir);

// Names of a league's agent files, relative to its folder: iter-K/strikers/striker-I.ckpt.
std::string league_agent_path(int iteration, Role role, int index);

}  // namespace foos
