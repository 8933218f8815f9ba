#include "rl/search/planner.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <numeric>
#include <stdexcept>

#include "rl/agents/episode_runner.h"
#include "rl/nets/rng.h"
#include "rl/nets/seeds.h"

namespace foos {

namespace {

void check(const PlanConfig& pc) {
  auto bad = [](const char* field, const std::string& why) {
    throw std::invalid_argument(fmt::format("plan: {} {}", field, why));
  };
  if (pc.population < 2) bad("population", "must be at least 2");
  if (pc.horizon < 1) bad("horizon", "must be at least 1 step");
  if (pc.iterations < 1) bad("iterations", "must be at least 1");
  if (!(pc.elite_fraction > 0 && pc.elite_fraction <= 1))
    bad("elite_fraction", "must be in (0, 1]");
  if (!(pc.smoothing >= 0 && pc.smoothing < 1)) bad("smoothing", "must be in [0, 1)");
  if (!(pc.min_probability >= 0 && pc.min_probability < 0.5))
    bad("min_probability", "must be in [0, 0.5)");
  if (!(pc.min_std >= 0)) bad("min_std", "must be >= 0");
  if (pc.goals_kept < 1) bad("goals_kept", "must be at least 1");
  if (!(pc.prior_probability > 0 && pc.prior_probability < 1))
    bad("prior_probability", "must be in (0, 1)");
  if (!(pc.change_cost >= 0)) bad("change_cost", "must be >= 0");
}

// The search distribution over sequences of `horizon` steps of 2 axes.
struct SequenceDistribution {
  ActionSpace space;
  int horizon, bins;
  std::vector<double> p;          // [horizon][2][bins] (multi_discrete)
  std::vector<double> mean, std;  // [horizon][2] (continuous)

  SequenceDistribution(ActionSpace s, int h, int b) : space(s), horizon(h), bins(b) {
    if (s == ActionSpace::multi_discrete)
      p.assign(size_t(h) * 2 * b, 1.0 / b);
    else
      mean.assign(size_t(h) * 2, 0.0), std.assign(size_t(h) * 2, 1.0);
  }

  // The first distribution about a prior of `horizon` steps (planner.h; multi_discrete):
  // weight w on each of its bins, the rest spread evenly, then the floor.
  void centre_on(const ActionSequence& prior, double w, const PlanConfig& pc) {
    for (int k = 0; k < horizon * 2; ++k) {
      double* q = &p[size_t(k) * bins];
      double sum = 0;
      for (int j = 0; j < bins; ++j) {
        q[j] = std::max(pc.min_probability,
                        j == prior.bins[size_t(k)] ? w : (1 - w) / double(bins - 1));
        sum += q[j];
      }
      for (int j = 0; j < bins; ++j) q[j] /= sum;
    }
  }

  // Planner.h's prefixes: the first prefix.steps() steps become the prefix's actions, with
  // certainty (no floor), so that every sample plays it. Again after every refit.
  void pin(const ActionSequence& prefix) {
    for (int k = 0; k < prefix.steps() * 2; ++k) {
      if (space == ActionSpace::multi_discrete) {
        double* q = &p[size_t(k) * bins];
        for (int j = 0; j < bins; ++j) q[j] = j == prefix.bins[size_t(k)] ? 1.0 : 0.0;
      } else {
        mean[size_t(k)] = prefix.values[size_t(k)], std[size_t(k)] = 0.0;
      }
    }
  }

  void sample(Rng& rng, ActionSequence& out) const {
    out.space = space;
    if (space == ActionSpace::multi_discrete) {
      out.bins.resize(size_t(horizon) * 2);
      for (int k = 0; k < horizon * 2; ++k) {
        const double* q = &p[size_t(k) * bins];
        double u = rng.uniform(), c = 0;
        int b = bins - 1;
        for (int j = 0; j < bins; ++j) {
          c += q[j];
          if (u < c) {
            b = j;
            break;
          }
        }
        out.bins[size_t(k)] = b;
      }
    } else {
      out.values.resize(size_t(horizon) * 2);
      for (int k = 0; k < horizon * 2; ++k)
        out.values[size_t(k)] =
            float(std::clamp(mean[size_t(k)] + std[size_t(k)] * rng.normal(), -1.0, 1.0));
    }
  }

  // Moves towards the elites' empirical distribution: new = s old + (1 - s) elite, then the
  // floors.
  void refit(const std::vector<ActionSequence>& pop, const std::vector<int>& elite,
             const PlanConfig& pc) {
    const double s = pc.smoothing, n = double(elite.size());
    if (space == ActionSpace::multi_discrete) {
      std::vector<double> f(p.size(), 0.0);
      for (int e : elite)
        for (int k = 0; k < horizon * 2; ++k)
          f[size_t(k) * bins + size_t(pop[size_t(e)].bins[size_t(k)])] += 1.0 / n;
      for (int k = 0; k < horizon * 2; ++k) {
        double* q = &p[size_t(k) * bins];
        double sum = 0;
        for (int j = 0; j < bins; ++j) {
          q[j] = std::max(pc.min_probability, s * q[j] + (1 - s) * f[size_t(k) * bins + j]);
          sum += q[j];
        }
        for (int j = 0; j < bins; ++j) q[j] /= sum;
      }
    } else {
      for (int k = 0; k < horizon * 2; ++k) {
        double m = 0, v = 0;
        for (int e : elite) m += pop[size_t(e)].values[size_t(k)] / n;
        for (int e : elite) {
          const double d = pop[size_t(e)].values[size_t(k)] - m;
          v += d * d / n;
        }
        mean[size_t(k)] = s * mean[size_t(k)] + (1 - s) * m;
        std[size_t(k)] = std::max(pc.min_std, s * std[size_t(k)] + (1 - s) * std::sqrt(v));
      }
    }
  }
};

ActionSequence truncated(ActionSequence q, int steps) {
  if (q.space == ActionSpace::multi_discrete)
    q.bins.resize(size_t(steps) * 2);
  else
    q.values.resize(size_t(steps) * 2);
  return q;
}

bool same(const ActionSequence& a, const ActionSequence& b) {
  return a.space == b.space && a.bins == b.bins && a.values == b.values;
}

// The first episode of every environment, or the steps played when it ran past them.
struct Outcome {
  bool goal = false;
  int steps = 0;
  double ret = 0;
  uint8_t events = 0;
  int changes = 0;         // entries of the played steps that differ from the prior
  double change_cost = 0;  // PlanConfig::change_cost with a prior, else 0
  double score() const { return goal ? 10.0 - 0.01 * steps - change_cost * changes : ret; }
};

// Whether q is a sequence of [steps][2] actions of cfg's action space: bins in [0, bins),
// or commands in [-1, 1].
bool valid_sequence(const ActionSequence& q, const EnvConfig& cfg) {
  if (q.space != cfg.action_space) return false;
  if (q.space == ActionSpace::multi_discrete)
    return q.bins.size() % 2 == 0 && std::all_of(q.bins.begin(), q.bins.end(), [&](int32_t b) {
             return b >= 0 && b < cfg.action_bins;
           });
  return q.values.size() % 2 == 0 &&
         std::all_of(q.values.begin(), q.values.end(), [](float v) { return v >= -1 && v <= 1; });
}

// The ranking of the search: every goal before every miss, then by score (a goal's score
// can fall below a miss's return with a large change cost or horizon).
bool better(const Outcome& a, const Outcome& b) {
  if (a.goal != b.goal) return a.goal;
  return a.score() > b.score();
}

// Entries (a step's bin on one axis) of q's first `steps` steps that differ from `prior`'s
// (multi_discrete; both of at least as many steps).
int changes(const ActionSequence& q, const ActionSequence& prior, int steps) {
  int n = 0;
  for (size_t k = 0; k < size_t(steps) * 2; ++k) n += q.bins[k] != prior.bins[k];
  return n;
}

// Plays pop[e] in environment e of `env` (reset to the spawn) for at most `horizon` steps.
std::vector<Outcome> play(BatchEnv& env, SequencePolicy& me, Policy* them,
                          const std::vector<ActionSequence>& pop, int horizon) {
  const int P = env.num_envs();
  me.set_sequences(&pop);
  EpisodeRunner runner = first_episode_runner(env, &me, them);
  std::vector<Outcome> out(static_cast<size_t>(P));
  std::vector<uint8_t> ended(size_t(P), 0);
  for (int t = 0; t < horizon && !runner.quota_met(); ++t) {
    runner.play_step();
    for (const EndedEpisode& e : runner.ended()) {
      if (ended[size_t(e.env)]) continue;
      ended[size_t(e.env)] = 1;
      Outcome& o = out[size_t(e.env)];
      o.goal = (e.events & kEventGoal) != 0;
      o.steps = e.steps;
      o.ret = e.returns[int(Role::striker)];
      o.events = e.events;
    }
  }
  for (int e = 0; e < P; ++e) {
    if (ended[size_t(e)]) continue;
    out[size_t(e)].steps = int(runner.episode_steps()[size_t(e)]);
    out[size_t(e)].ret = runner.episode_returns(Role::striker)[size_t(e)];
  }
  return out;
}

// The neutral entry of an axis: the centre bin, or command 0.
bool neutral(const ActionSequence& q, size_t k, int centre) {
  return q.space == ActionSpace::multi_discrete ? q.bins[k] == centre : q.values[k] == 0.0f;
}

// q cut or extended to `steps`; the steps added are neutral (what SequencePolicy plays past
// a sequence's end).
ActionSequence resized(ActionSequence q, int steps, int centre) {
  if (q.space == ActionSpace::multi_discrete)
    q.bins.resize(size_t(steps) * 2, centre);
  else
    q.values.resize(size_t(steps) * 2, 0.0f);
  return q;
}

// PlanConfig::simplify, in place (planner.h); the first `fixed` steps (a prefix) stay as
// they are. `env` is reset to the spawn by play().
void simplify_goals(BatchEnv& env, SequencePolicy& me, Policy* them,
                    std::vector<ActionSequence>& goals, int horizon, int centre, int fixed) {
  std::vector<uint8_t> done(goals.size(), 0);
  for (;;) {
    std::vector<ActionSequence> pop;
    std::vector<int> owner;  // the goal of each candidate
    for (size_t g = 0; g < goals.size(); ++g) {
      if (done[g]) continue;
      const ActionSequence& q = goals[g];
      for (size_t k = size_t(fixed) * 2; k < size_t(q.steps()) * 2; ++k) {
        if (neutral(q, k, centre)) continue;
        ActionSequence c = q;
        if (c.space == ActionSpace::multi_discrete)
          c.bins[k] = centre;
        else
          c.values[k] = 0.0f;
        pop.push_back(std::move(c));
        owner.push_back(int(g));
      }
      if (owner.empty() || owner.back() != int(g)) done[g] = 1;  // nothing left to remove
    }
    if (pop.empty()) break;
    // a round never has more candidates than the first (each accepted one removes an entry)
    if (int(pop.size()) > env.num_envs())
      throw std::logic_error("plan: simplify: more candidates than environments");
    const size_t n = pop.size();
    while (int(pop.size()) < env.num_envs()) pop.push_back(pop.front());
    const std::vector<Outcome> o = play(env, me, them, pop, horizon);
    std::vector<int> pick(goals.size(), -1);
    for (size_t i = 0; i < n; ++i) {
      if (!o[i].goal) continue;
      int& b = pick[size_t(owner[i])];
      if (b < 0 || o[i].steps < o[size_t(b)].steps) b = int(i);  // ties: the earliest entry
    }
    for (size_t g = 0; g < goals.size(); ++g) {
      if (done[g]) continue;
      if (pick[g] < 0) {
        done[g] = 1;
        continue;
      }
      goals[g] = resized(pop[size_t(pick[g])], o[size_t(pick[g])].steps, centre);
    }
  }
  // goals that became equal are kept once, in their order
  std::vector<ActionSequence> distinct;
  for (ActionSequence& q : goals) {
    bool seen = false;
    for (const ActionSequence& h : distinct) seen = seen || same(h, q);
    if (!seen) distinct.push_back(std::move(q));
  }
  goals = std::move(distinct);
}

}  // namespace

void SequencePolicy::act(const ActRequest& req, int32_t* bins, float* actions) {
  const int centre = (bins_ - 1) / 2;
  int row = 0;
  for (const EnvSlice& s : req.slices)
    for (int e = s.begin; e < s.begin + s.count; ++e, ++row) {
      const ActionSequence* q = seqs_ && e < int(seqs_->size()) ? &(*seqs_)[size_t(e)] : nullptr;
      const bool in = q && t_ < q->steps();
      for (int a = 0; a < 2; ++a) {
        if (space_ == ActionSpace::multi_discrete)
          bins[row * 2 + a] = in ? q->bins[size_t(t_) * 2 + a] : centre;
        else
          actions[row * 2 + a] = in ? q->values[size_t(t_) * 2 + a] : 0.0f;
      }
    }
  ++t_;
}

std::vector<BallStart> sample_spawns(const EnvConfig& cfg, int count, uint64_t seed) {
  if (count < 1) throw std::invalid_argument("plan: the number of spawns must be at least 1");
  BatchEnv env(cfg, count, seed, 1);
  env.reset(nullptr, nullptr);
  std::vector<BallStart> out(static_cast<size_t>(count));
  for (int i = 0; i < count; ++i) {
    const EnvSnapshot s = env.snapshot(i);
    for (int a = 0; a < 3; ++a)
      out[size_t(i)].pos[a] = s.ball_pos[a], out[size_t(i)].vel[a] = s.ball_vel[a];
  }
  return out;
}

int spawn_class(const TableDesc& t, const BallStart& s) {
  const auto& f = t.striker.figure_offsets;
  int best = 0;
  for (int i = 1; i < int(f.size()); ++i)
    if (std::abs(s.pos[2] - f[size_t(i)]) < std::abs(s.pos[2] - f[size_t(best)])) best = i;
  return 2 * best + (s.pos[2] > f[size_t(best)] ? 1 : 0);
}

std::string spawn_class_name(const TableDesc&, int c) {
  return fmt::format("figure {} {}z", c / 2, c % 2 ? "+" : "-");
}

std::vector<SpawnPlan> plan_spawns(const EnvConfig& cfg, const std::vector<BallStart>& starts,
                                   const OpponentFactory& opponent, const PlanConfig& pc,
                                   const std::function<void(int, const SpawnPlan&)>& progress,
                                   const std::vector<ActionSequence>* priors,
                                   const std::vector<ActionSequence>* prefixes) {
  check(pc);
  if (prefixes) {
    if (priors)
      throw std::invalid_argument(
          "plan: priors and prefixes do not go together (a prior is searched about, a prefix "
          "is played as given)");
    if (prefixes->size() != starts.size())
      throw std::invalid_argument(
          fmt::format("plan: {} prefixes for {} spawns", prefixes->size(), starts.size()));
    for (size_t i = 0; i < prefixes->size(); ++i)
      if (!valid_sequence((*prefixes)[i], cfg))
        throw std::invalid_argument(fmt::format(
            "plan: the prefix of spawn {} is not a sequence of [steps][2] actions of the "
            "table's {} action space",
            i, action_space_name(cfg.action_space)));
  }
  if (priors) {
    if (priors->size() != starts.size())
      throw std::invalid_argument(
          fmt::format("plan: {} priors for {} spawns", priors->size(), starts.size()));
    if (cfg.action_space != ActionSpace::multi_discrete)
      throw std::invalid_argument(
          "plan: a prior needs the multi_discrete action space (a change is a changed bin)");
    if (pc.simplify || pc.goals_kept != 1)
      throw std::invalid_argument(
          "plan: from a prior the search keeps one goal per spawn, the smallest change; leave "
          "out simplify and goals_kept");
    for (size_t i = 0; i < priors->size(); ++i) {
      if (!valid_sequence((*priors)[i], cfg))
        throw std::invalid_argument(fmt::format(
            "plan: the prior of spawn {} is not a sequence of [steps][2] bins in [0, {})", i,
            cfg.action_bins));
    }
  }
  const int centre = (cfg.action_bins - 1) / 2;
  const int P = pc.population;
  const int n_elite = std::max(1, int(std::lround(pc.elite_fraction * P)));
  std::vector<SpawnPlan> plans;
  plans.reserve(starts.size());
  for (size_t si = 0; si < starts.size(); ++si) {
    BatchEnv env(cfg, P, pc.seed, pc.threads);
    env.set_ball_start(starts[si]);
    SequencePolicy me(cfg.action_space, cfg.action_bins);
    std::unique_ptr<Policy> them = opponent ? opponent() : nullptr;
    Rng rng(pc.seed, kRngStreamPlan + si);
    // with a prefix, its steps come first and the search's horizon after them
    const ActionSequence* prefix = prefixes ? &(*prefixes)[si] : nullptr;
    const int fixed = prefix ? prefix->steps() : 0;
    const int horizon = fixed + pc.horizon;
    SequenceDistribution dist(cfg.action_space, horizon, cfg.action_bins);
    if (prefix) dist.pin(*prefix);
    ActionSequence prior;
    if (priors) {
      prior = resized((*priors)[si], pc.horizon, centre);
      dist.centre_on(prior, pc.prior_probability, pc);
    }
    std::vector<ActionSequence> pop(static_cast<size_t>(P));
    SpawnPlan plan;
    plan.start = starts[si];
    plan.spawn_class = spawn_class(cfg.table, starts[si]);
    plan.prefix_steps = fixed;
    Outcome best_o;
    bool have_best = false;
    for (int it = 0; it < pc.iterations; ++it) {
      for (int e = 0; e < P; ++e) dist.sample(rng, pop[size_t(e)]);
      if (have_best) pop[0] = plan.best;  // elitism: the best so far is always re-tried
      if (priors && it == 0) pop[0] = prior;
      std::vector<Outcome> o = play(env, me, them.get(), pop, horizon);
      if (priors) {
        for (int e = 0; e < P; ++e) {
          Outcome& x = o[size_t(e)];
          x.change_cost = pc.change_cost;
          if (x.goal) x.changes = changes(pop[size_t(e)], prior, x.steps);
        }
        if (it == 0) plan.prior_scored = o[0].goal;
      }
      if (it == 0) {
        int g = 0;
        for (const Outcome& x : o) g += x.goal;
        plan.random_goal_fraction = double(g) / P;
      }
      std::vector<int> order(static_cast<size_t>(P));
      std::iota(order.begin(), order.end(), 0);
      // stable: ties go to the lower index, so the result does not depend on the sort
      std::stable_sort(order.begin(), order.end(),
                       [&](int a, int b) { return better(o[size_t(a)], o[size_t(b)]); });
      const Outcome& top = o[size_t(order[0])];
      const bool improved = !have_best || better(top, best_o);
      // a better goal: faster, or (with a prior) a higher score for its speed and changes
      const bool better_goal = have_best && best_o.goal && top.goal && better(top, best_o);
      if (improved) {
        plan.best = pop[size_t(order[0])];
        best_o = top;
        have_best = true;
      }
      plan.iterations = it + 1;
      // the fastest distinct goals of this iteration (order is by score: goals first)
      plan.goals.clear();
      for (int k = 0; k < P && int(plan.goals.size()) < pc.goals_kept; ++k) {
        const Outcome& g = o[size_t(order[size_t(k)])];
        if (!g.goal) break;
        ActionSequence q = truncated(pop[size_t(order[size_t(k)])], g.steps);
        bool seen = false;
        for (const ActionSequence& h : plan.goals) seen = seen || same(h, q);
        if (!seen) plan.goals.push_back(std::move(q));
      }
      if (best_o.goal && have_best && it > 0 && !better_goal) break;
      order.resize(size_t(n_elite));
      dist.refit(pop, order, pc);
      if (prefix) dist.pin(*prefix);
    }
    plan.solved = best_o.goal;
    plan.steps_to_goal = best_o.goal ? best_o.steps : 0;
    plan.best_return = best_o.ret;
    plan.best_events = best_o.events;
    plan.changes = best_o.changes;
    if (plan.solved) {  // the steps after the goal were never played
      plan.best = truncated(plan.best, best_o.steps);
      if (plan.goals.empty() || !same(plan.goals.front(), plan.best))
        plan.goals.insert(plan.goals.begin(), plan.best);
      if (int(plan.goals.size()) > pc.goals_kept) plan.goals.resize(size_t(pc.goals_kept));
      if (pc.simplify) {
        // as many environments as the first round's candidates (two entries per step)
        int entries = 0;
        for (const ActionSequence& q : plan.goals) entries += 2 * q.steps();
        BatchEnv small(cfg, std::max(1, entries), pc.seed, pc.threads);
        small.set_ball_start(starts[si]);
        std::unique_ptr<Policy> them_small = opponent ? opponent() : nullptr;  // per batch
        simplify_goals(small, me, them_small.get(), plan.goals, horizon, centre, fixed);
      }
    }
    plans.push_back(std::move(plan));
    if (progress) progress(int(si), plans.back());
  }
  return plans;
}

namespace {

// Plays `inner` and keeps the actions of each environment's first episode (planner.h,
// policy_sequences); ended[e] is set by the caller once environment e's first episode ends.
class RecordingPolicy : public Policy {
 public:
  RecordingPolicy(Policy& inner, std::vector<ActionSequence>& out,
                  const std::vector<uint8_t>& ended)
      : inner_(inner), out_(out), ended_(ended) {}
  std::string name() const override { return inner_.name(); }
  bool needs_observations() const override { return inner_.needs_observations(); }
  ActionKind action_kind() const override { return inner_.action_kind(); }
  const float* own_observations() const override { return inner_.own_observations(); }
  std::vector<uint64_t> rng_state() const override { return inner_.rng_state(); }
  void set_rng_state(const std::vector<uint64_t>& r) override { inner_.set_rng_state(r); }
  void act(const ActRequest& req, int32_t* bins, float* actions) override {
    inner_.act(req, bins, actions);
    int row = 0;
    for (const EnvSlice& s : req.slices)
      for (int e = s.begin; e < s.begin + s.count; ++e, ++row) {
        if (ended_[size_t(e)]) continue;
        ActionSequence& q = out_[size_t(e)];
        for (int a = 0; a < 2; ++a) {
          if (q.space == ActionSpace::multi_discrete)
            q.bins.push_back(bins[row * 2 + a]);
          else
            q.values.push_back(actions[row * 2 + a]);
        }
      }
  }

 private:
  Policy& inner_;
  std::vector<ActionSequence>& out_;
  const std::vector<uint8_t>& ended_;
};

}  // namespace

std::vector<ActionSequence> policy_sequences(const EnvConfig& cfg, int count, uint64_t seed,
                                             Policy& policy, const OpponentFactory& opponent,
                                             int horizon, int threads,
                                             std::vector<uint8_t>* scored) {
  if (count < 1) throw std::invalid_argument("plan: the number of spawns must be at least 1");
  // what the sequences hold: bins for multi_discrete, commands for continuous
  const ActionKind want =
      cfg.action_space == ActionSpace::multi_discrete ? ActionKind::bins : ActionKind::continuous;
  if (policy.action_kind() != want)
    throw std::invalid_argument(fmt::format("plan: {} does not act in the table's {} action space",
                                            policy.name(), action_space_name(cfg.action_space)));
  BatchEnv env(cfg, count, seed, threads);
  std::vector<ActionSequence> out(static_cast<size_t>(count));
  for (ActionSequence& q : out) q.space = cfg.action_space;
  std::vector<uint8_t> ended(size_t(count), 0), goal(size_t(count), 0);
  RecordingPolicy me(policy, out, ended);
  std::unique_ptr<Policy> them = opponent ? opponent() : nullptr;
  EpisodeRunner runner = first_episode_runner(env, &me, them.get());
  for (int t = 0; t < horizon && !runner.quota_met(); ++t) {
    runner.play_step();
    for (const EndedEpisode& e : runner.ended()) {
      if (ended[size_t(e.env)]) continue;
      ended[size_t(e.env)] = 1;
      goal[size_t(e.env)] = (e.events & kEventGoal) != 0;
    }
  }
  if (scored) *scored = goal;
  return out;
}

}  // namespace foos
