// The league's training phase (rl/league/league.h): all 2n agents of an iteration train at
// once, each against its opponent frozen: one batch, one match per learner (strikers'
// matches first), one collection loop (rl/train/collect.h), the updates in parallel in the
// league's task arena. Each match has its own frozen opponent policy, its sampling stream
// seeded from (league seed, iteration, match): a match's draws do not depend on which other
// matches share its batch, so a distributed league (each rank a contiguous block of the
// matches, its batch numbered as in the whole one) trains the same agents as one process.
#include <fmt/format.h>
#include <tbb/parallel_for.h>

#include <algorithm>

#include "rl/agents/policy_spec.h"
#include "rl/league/faults.h"
#include "rl/league/league_run.h"
#include "rl/nets/seeds.h"
#include "rl/train/collect.h"
#include "rl/train/learner.h"
#include "rl/train/train_progress.h"
#include "rl/train/trainer.h"

namespace foos {

// Every learner's opponents as they entered the iteration, frozen (sampled unless
// opponent_deterministic), strikers' first: its k strongest (strongest_opponents), its h
// drawn ones (history_opponents) and the opponent mix's scripted players, one per
// environment in turn over the learner's environments; the strongest alone when k = 1,
// h = 0 and no mix.
std::vector<PolicySpec> LeagueRun::chosen_opponents(const OpponentChoice& choice) const {
  const int k = opponents_per_agent();
  std::vector<PolicySpec> out;
  for (Role role : {Role::striker, Role::goalkeeper}) {
    const Role opp = other(role);
    const auto& index =
        role == Role::striker ? choice.striker_opponents : choice.goalkeeper_opponents;
    const std::string& mix =
        role == Role::striker ? cfg_.striker_opponent_mix : cfg_.goalkeeper_opponent_mix;
    for (size_t a = 0; a + size_t(k) <= index.size(); a += size_t(k)) {
      std::vector<PolicySpec> parts;
      for (int r = 0; r < k; ++r) parts.push_back(candidate_spec(opp, index[a + size_t(r)]));
      if (!mix.empty()) {
        // scripted names only (validated with the config), never a file of that name
        std::vector<ScriptedKind> extra = scripted_mix_from_name(mix);
        if (extra.empty()) extra = {scripted_kind_from_name(mix)};
        for (ScriptedKind kind : extra) parts.push_back(scripted_policy_spec(kind));
      }
      out.push_back(parts.size() == 1 ? std::move(parts.front())
                                      : mixture_policy_spec(std::move(parts)));
    }
  }
  return out;
}

// This rank's learners (matches [b, e) of the whole batch), each against its opponent.
LeagueRun::Learners LeagueRun::learners(int iteration, const std::vector<PolicySpec>& opponents,
                                        int b, int e, const TrainConfig* ppo,
                                        SeedUse frozen_seed) const {
  const int n = cfg_.ensemble, E = cfg_.train.num_envs;
  const TrainConfig train = agent_train_config(Role::striker, "", ppo);
  Learners out;
  for (int j = 0; j < e - b; ++j) {
    const int k = b + j;
    const Role role = k < n ? Role::striker : Role::goalkeeper;
    const int i = k < n ? k : k - n;
    out.learners.push_back(
        std::make_unique<Learner>(ens_.agents[int(role)][size_t(i)], role, j, j * E, train));
    out.opponents.push_back(
        make_policy(opponents[size_t(k)], other(role), env_cfg_,
                    derive_seed(cfg_.seed, frozen_seed, uint64_t(iteration) * 1000 + uint64_t(k))));
    Match m(j * E, E);
    m.set(role, out.learners.back()->policy());
    m.set(other(role), out.opponents.back().get());
    out.matches.push_back(m);
  }
  return out;
}

bool LeagueRun::train(int iteration, const std::vector<PolicySpec>& opponents, int rollouts,
                      const EnvConfig* table, const TrainConfig* ppo, const TrainPhase& phase) {
  const int E = cfg_.train.num_envs, T = cfg_.train.n_steps_per_env;
  const int L = phase.learners > 0 ? phase.learners : 2 * cfg_.ensemble;
  report(phase.name, iteration, L);
  const auto [b, e] = ranks_->block(L);
  if (root() && progress_)
    if (const std::string s = ranks_->describe_split(L); !s.empty())
      fmt::print(stderr, "foos league: iteration {}, learners per rank by measured speed: {}\n",
                 iteration, s);
  const auto train_start = Clock::now();
  const int M = e - b;
  Learners batch = learners(iteration, opponents, b, e, ppo, phase.frozen_seed);
  std::vector<std::string> csv(size_t(M), phase.append_progress ? "" : kProgressCsvHeader);
  if (M > 0) {
    BatchEnv env(table ? *table : env_cfg_, M * E,
                 derive_seed(cfg_.seed, phase.batch_seed, uint64_t(iteration)), cfg_.threads,
                 b * E);
    // the iterations' strikers (matches k < n, learner j's environments [jE, (j+1)E)) on
    // their own spawns if asked; the warm start (a table of its own) keeps its table's
    if (!table && cfg_.striker_training_spawns == "striker")
      for (int j = 0; j < M && b + j < cfg_.ensemble; ++j)
        env.set_game_spawns(j * E, E, GameSpawns::striker);
    EpisodeRunner runner(env, batch.matches);
    runner.reset();
    std::vector<Learner*> each_learner;
    for (auto& l : batch.learners) {
      l->first_observation(runner.obs(l->role()));
      each_learner.push_back(l.get());
    }
    Collection collection(runner, each_learner);
    std::vector<PpoMetrics> metrics(static_cast<size_t>(M));
    const auto phase_start = Clock::now();
    const EachLearner each = [&](const std::function<void(Learner&, int)>& f) {
      arena_.execute(
          [&] { tbb::parallel_for(0, M, [&](int j) { f(*each_learner[size_t(j)], j); }); });
    };
    for (int rollout = 0; rollout < rollouts; ++rollout) {
      if (stopped()) return false;
      fault_point(fmt::format("{}:{}:{}", phase.fault, iteration, rollout), ranks_->rank());
      slow_point(ranks_->rank());
      const CollectTiming ct = collection.rollout(T, each);
      const auto u0 = Clock::now();
      each([&](Learner& l, int j) { metrics[size_t(j)] = l.update(); });
      const double update_s = seconds_since(u0);
      timing_.sim_s += ct.sim_s, timing_.inference_s += ct.inference_s;
      timing_.update_s += update_s;
      for (int j = 0; j < M; ++j) {
        const Learner& l = *each_learner[size_t(j)];
        RolloutReport r = rollout_report(l, runner.tally(j));
        r.wall_s = seconds_since(phase_start);
        r.ppo = metrics[size_t(j)];
        // the batch's split, shared by its learners
        r.sim_s = ct.sim_s / M, r.inference_s = ct.inference_s / M, r.update_s = update_s / M;
        csv[size_t(j)] += progress_csv_row(r, l.role());
      }
      // progress counts the whole league's learners (the ranks train in lockstep)
      samples_done_ += int64_t(L) * T * E;
      timing_.samples += int64_t(L) * T * E;
      report(phase.name, iteration, L);
    }
  }
  if (ranks_->distributed()) report(phase.name + " results", iteration, L);
  const double train_s = seconds_since(train_start);
  const double speed = M > 0 ? double(M) * rollouts * T * E / std::max(train_s, 1e-9) : 0.0;
  keep_trained(iteration, opponents, batch, csv, speed, L, phase.append_progress);
  return true;
}

// The iteration's agents and their progress: from every rank to rank 0, and the agents from
// rank 0 to every rank; saved with the opponents they trained against.
void LeagueRun::keep_trained(int iteration, const std::vector<PolicySpec>& opponents,
                             const Learners& batch, std::vector<std::string>& csv,
                             double samples_per_s, int L, bool append) {
  const int n = cfg_.ensemble;
  std::vector<Agent> agents;
  std::vector<Role> roles;
  for (const auto& l : batch.learners) agents.push_back(l->agent()), roles.push_back(l->role());
  ranks_->share_trained(agents, roles, csv, samples_per_s, L, iteration, codec());
  for (int k = 0; k < L; ++k)
    ens_.agents[k < n ? int(Role::striker) : int(Role::goalkeeper)][size_t(k < n ? k : k - n)] =
        std::move(agents[size_t(k)]);
  std::vector<std::string> opp[kNumRoles];  // every agent's, trained in this phase or not
  for (int k = 0; k < 2 * n; ++k)
    opp[k < n ? int(Role::striker) : int(Role::goalkeeper)].push_back(opponents[size_t(k)].name());
  save_agents(iteration, opp);
  if (root()) write_progress(iteration, csv, append);
}

}  // namespace foos
