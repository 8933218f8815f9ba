#include "rl/league/tournament.h"

#include <fmt/format.h>

#include <algorithm>
#include <chrono>
#include <memory>
#include <numeric>
#include <stdexcept>
#include <tuple>

#include "rl/agents/episode_runner.h"
#include "rl/agents/policy_spec.h"
#include "rl/agents/stats.h"
#include "rl/files/clock.h"

namespace foos {

namespace {

int envs_per_pair(int m) {
  return (m + 1) / 2;
}

void check(const EnvConfig& cfg, const std::vector<Policy*>& strikers,
           const std::vector<Policy*>& goalkeepers, const TournamentOptions& opt) {
  if (strikers.empty() || goalkeepers.empty())
    throw std::invalid_argument(
        fmt::format("tournament: needs at least one striker and one goalkeeper (got {} and {})",
                    strikers.size(), goalkeepers.size()));
  if (opt.episodes_per_pair < 1)
    throw std::invalid_argument(
        fmt::format("tournament: episodes per pair must be >= 1, got {}", opt.episodes_per_pair));
  for (Policy* p : strikers)
    if (!p) throw std::invalid_argument("tournament: a striker has no policy");
  for (Policy* p : goalkeepers)
    if (!p) throw std::invalid_argument("tournament: a goalkeeper has no policy (none: no goal)");
  if (cfg.task != Task::game || !cfg.goalkeeper_present)
    throw std::invalid_argument("tournament: plays the game task with both rods");
  const int64_t envs = int64_t(strikers.size()) * int64_t(goalkeepers.size()) *
                       int64_t(envs_per_pair(opt.episodes_per_pair));
  if (envs > (int64_t(1) << 24))
    throw std::invalid_argument(fmt::format(
        "tournament: {} environments are too many for one batch; use fewer episodes", envs));
}

std::vector<double> per_pair(const TournamentResult& r, double (EpisodeTally::*f)() const) {
  std::vector<double> v;
  for (const EpisodeTally& t : r.pairs) v.push_back((t.*f)());
  return v;
}

// Plays `matches` (P environments each) in a batch of `envs` environments numbered 0 to
// P - 1 over and over (BatchEnv's env_period), two episodes per environment: every pair
// plays the same balls. Their tallies go to r.pairs (and their play to r.styles) in match
// order.
void play(const EnvConfig& cfg, int envs, int P, std::vector<Match> matches,
          const TournamentOptions& opt, TournamentResult& r) {
  BatchEnv env(cfg, envs, opt.seed, opt.threads, 0, P);
  RunnerOptions ropt;
  ropt.episodes_per_env = 2;
  EpisodeRunner runner(env, std::move(matches), ropt);
  runner.reset();
  std::unique_ptr<PlayStyleCounter> style;
  if (opt.play_style) {
    style = std::make_unique<PlayStyleCounter>(runner, ropt.episodes_per_env);
    style->start(runner);
  }
  while (!runner.quota_met()) {
    runner.play_step();
    if (style) style->after_step(runner);
  }
  r.env_steps += runner.steps() * envs;
  for (size_t k = 0; k < runner.matches().size(); ++k) r.pairs.push_back(runner.tally(int(k)));
  if (style) r.styles.insert(r.styles.end(), style->per_match().begin(), style->per_match().end());
}

}  // namespace

std::vector<double> TournamentResult::striker_return() const {
  std::vector<double> v;
  for (const EpisodeTally& t : pairs) v.push_back(t.mean_return(Role::striker));
  return v;
}
std::vector<double> TournamentResult::goal_rate() const {
  return per_pair(*this, &EpisodeTally::goal_rate);
}
std::vector<double> TournamentResult::behind_striker_rate() const {
  return per_pair(*this, &EpisodeTally::behind_striker_rate);
}
std::vector<double> TournamentResult::event_return() const {
  std::vector<double> v;
  for (const EpisodeTally& t : pairs) v.push_back(t.event_return(reward));
  return v;
}

nlohmann::json pair_summary(const EpisodeTally& t, const RewardDesc& reward) {
  double lo, hi;
  wilson_interval(long(t.goals), long(t.episodes), &lo, &hi);
  return {{"mean_return", t.mean_return(Role::striker)},
          {"event_return", t.event_return(reward)},
          {"goal_rate", t.goal_rate()},
          {"goal_rate_ci95", {lo, hi}},
          {"behind_striker_rate", t.behind_striker_rate()},
          {"striker_foul_rate", t.foul_rate(Role::striker)},
          {"goalkeeper_foul_rate", t.foul_rate(Role::goalkeeper)},
          {"mean_episode_steps", t.mean_episode_steps()},
          {"episodes", t.episodes}};
}

namespace {

// The pairs in one batch (the sweep) or each in its own batch numbered as in the sweep.
TournamentResult play_pairs(const EnvConfig& cfg, const std::vector<Policy*>& strikers,
                            const std::vector<Policy*>& goalkeepers, const TournamentOptions& opt,
                            bool one_batch) {
  check(cfg, strikers, goalkeepers, opt);
  const auto start = std::chrono::steady_clock::now();
  const int S = int(strikers.size()), G = int(goalkeepers.size());
  const int P = envs_per_pair(opt.episodes_per_pair);
  TournamentResult r;
  r.strikers = S, r.goalkeepers = G, r.episodes_per_pair = 2 * P, r.reward = cfg.reward;
  r.control_hz = cfg.table.control_hz;
  std::vector<Match> matches;
  for (int i = 0; i < S; ++i)
    for (int j = 0; j < G; ++j) {
      const int first = (i * G + j) * P;
      if (one_batch)
        matches.push_back(
            Match(first, P).set(Role::striker, strikers[i]).set(Role::goalkeeper, goalkeepers[j]));
      else
        play(cfg, P, P,
             {Match(0, P).set(Role::striker, strikers[i]).set(Role::goalkeeper, goalkeepers[j])},
             opt, r);
    }
  if (one_batch) play(cfg, S * G * P, P, std::move(matches), opt, r);
  r.seconds = seconds_since(start);
  return r;
}

}  // namespace

TournamentResult run_named_tournament(EnvConfig cfg, const std::vector<std::string>& strikers,
                                      const std::vector<std::string>& goalkeepers,
                                      const TournamentOptions& opt,
                                      const std::string& option_prefix) {
  cfg.task = Task::game;
  cfg.goalkeeper_present = true;
  std::vector<std::unique_ptr<Policy>> owned;
  std::vector<Policy*> s, g;
  for (const auto& [names, role, out] :
       {std::tuple{&strikers, Role::striker, &s}, std::tuple{&goalkeepers, Role::goalkeeper, &g}})
    for (const std::string& spec : *names) {
      if (spec == "none")
        throw std::invalid_argument(fmt::format(
            "{}{} none: the tournament plays the game, both rods (idle, random, tracker, a "
            "mixture or a checkpoint)",
            option_prefix, role == Role::striker ? "strikers" : "goalkeepers"));
      owned.push_back(make_policy(parse_policy_spec(spec), role, cfg, opt.seed));
      out->push_back(owned.back().get());
    }
  return run_tournament(cfg, s, g, opt);
}

nlohmann::json tournament_json(const TournamentResult& r, const std::vector<std::string>& strikers,
                               const std::vector<std::string>& goalkeepers) {
  nlohmann::json j;
  j["strikers"] = strikers;
  j["goalkeepers"] = goalkeepers;
  j["episodes_per_pair"] = r.episodes_per_pair;
  j["seconds"] = r.seconds;
  for (int i = 0; i < r.strikers; ++i)
    for (int k = 0; k < r.goalkeepers; ++k) {
      nlohmann::json p = pair_summary(r.at(i, k), r.reward);
      p["striker"] = strikers[size_t(i)];
      p["goalkeeper"] = goalkeepers[size_t(k)];
      if (!r.styles.empty())
        p["play_style"] =
            r.styles[size_t(i) * size_t(r.goalkeepers) + size_t(k)].to_json(r.control_hz);
      j["pairs"].push_back(p);
    }
  return j;
}

TournamentResult run_tournament(const EnvConfig& cfg, const std::vector<Policy*>& strikers,
                                const std::vector<Policy*>& goalkeepers,
                                const TournamentOptions& opt) {
  return play_pairs(cfg, strikers, goalkeepers, opt, true);
}

TournamentResult run_tournament_pairwise(const EnvConfig& cfg, const std::vector<Policy*>& strikers,
                                         const std::vector<Policy*>& goalkeepers,
                                         const TournamentOptions& opt) {
  return play_pairs(cfg, strikers, goalkeepers, opt, false);
}

TournamentResult run_tournament_slice(const EnvConfig& cfg, const std::vector<Policy*>& strikers,
                                      const std::vector<Policy*>& goalkeepers,
                                      const TournamentOptions& opt, int pair_begin, int pair_end) {
  check(cfg, strikers, goalkeepers, opt);
  const int S = int(strikers.size()), G = int(goalkeepers.size());
  if (pair_begin < 0 || pair_end > S * G || pair_begin > pair_end)
    throw std::invalid_argument(fmt::format(
        "tournament: pairs [{}, {}) are not in the {} x {} sweep", pair_begin, pair_end, S, G));
  const auto start = std::chrono::steady_clock::now();
  const int P = envs_per_pair(opt.episodes_per_pair);
  TournamentResult r;
  r.strikers = S, r.goalkeepers = G, r.episodes_per_pair = 2 * P, r.reward = cfg.reward;
  r.control_hz = cfg.table.control_hz;
  if (pair_begin == pair_end) return r;
  std::vector<Match> matches;
  for (int k = pair_begin; k < pair_end; ++k)
    matches.push_back(Match((k - pair_begin) * P, P)
                          .set(Role::striker, strikers[size_t(k / G)])
                          .set(Role::goalkeeper, goalkeepers[size_t(k % G)]));
  play(cfg, (pair_end - pair_begin) * P, P, std::move(matches), opt, r);
  r.seconds = seconds_since(start);
  return r;
}

OpponentChoice strongest_opponents(const std::vector<double>& striker_return, int strikers,
                                   int goalkeepers, int k) {
  if (strikers < 1 || goalkeepers < 1 ||
      striker_return.size() != size_t(strikers) * size_t(goalkeepers))
    throw std::invalid_argument(
        fmt::format("strongest_opponents: a {} x {} matrix needs {} entries, got {}", strikers,
                    goalkeepers, size_t(strikers) * size_t(goalkeepers), striker_return.size()));
  if (k < 1 || k > strikers || k > goalkeepers)
    throw std::invalid_argument(fmt::format("strongest_opponents: k = {} is not in [1, {}]", k,
                                            std::min(strikers, goalkeepers)));
  auto at = [&](int i, int j) { return striker_return[size_t(i) * goalkeepers + j]; };
  // the first k of `count` candidates in the order `before` (stable: ties keep the lower index)
  auto first_k = [k](int count, const auto& before, std::vector<int>& out) {
    std::vector<int> order(static_cast<size_t>(count));
    std::iota(order.begin(), order.end(), 0);
    std::stable_sort(order.begin(), order.end(), before);
    out.insert(out.end(), order.begin(), order.begin() + k);
  };
  OpponentChoice c;
  for (int i = 0; i < strikers; ++i)
    first_k(
        goalkeepers, [&](int a, int b) { return at(i, a) < at(i, b); }, c.striker_opponents);
  for (int j = 0; j < goalkeepers; ++j)
    first_k(
        strikers, [&](int a, int b) { return at(a, j) > at(b, j); }, c.goalkeeper_opponents);
  return c;
}

}  // namespace foos
