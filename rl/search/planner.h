// The open-loop search (foos plan): the cross-entropy method over the striker's action
// sequences, from one start state at a time. It is the ceiling every learned striker is
// compared with, and the source of the demonstrations that warm-start one
// (rl/search/demonstrations.h, foos train --pretrain).
//
// One spawn, one batch: the `population` sequences of an iteration are the environments of
// one BatchEnv whose episodes all start from the spawn's ball state (BatchEnv::set_ball_start:
// at a spawn the rods are centred and at rest, so the ball state is the whole start state).
// Each environment plays its sequence through the episode runner against the opponent
// policy, which must be deterministic for a found sequence to replay; only the first
// episode counts. Per iteration:
//   sample   `population` sequences of `horizon` actions from the current distribution (a
//            categorical per step and axis for multi_discrete, a clipped Gaussian per step
//            and axis for continuous); the best sequence so far replaces the first sample
//   play     up to `horizon` steps, stopping early once every first episode has ended
//   score    a goal: 10 - 0.01 * steps (a faster goal is better); otherwise the raw
//            striker return of the steps played (the shaping then ranks the misses); every
//            goal ranks before every miss
//   refit    the distribution moves towards the `elite_fraction` best (weight 1 - smoothing)
// The search stops after `iterations`, or once a goal was found and the best sequence did
// not get better (faster, or with a prior: a higher score) in the last iteration.
//
// From a prior (plan_spawns' priors: what a policy already plays from each spawn,
// policy_sequences(); multi_discrete only). The search looks for the smallest change to the
// prior that scores. A change is an entry (one step's bin on one axis) that differs from
// the prior's. The first distribution puts prior_probability on each of the prior's entries
// (the rest spread evenly), the prior itself is the first sample of the first iteration,
// and a goal scores 10 - 0.01 * steps - change_cost * changes over its played steps. So a
// prior that scores is kept unless n changes score 100 * change_cost * n steps sooner, and
// a correction changes as few entries as the search finds. One goal is kept per spawn (no
// simplify: it would hold entries still rather than give them back to the prior).
// Demonstrations made this way equal the policy's own play wherever it scores, and differ
// from its open-loop sequence in a few entries where it does not, unlike independent
// plans, whose every entry carries the search's noise. After the first change the states
// differ from the policy's own, so the entries after it that equal the prior's are the
// open-loop sequence, not necessarily what the policy would play there
// (docs/training.md: the corrections change about one entry, and a fine-tune on them did
// not carry over to other spawns).
//
// From prefixes (closed-loop demonstrations, as in DAgger: Ross, Gordon and Bagnell 2011;
// docs/league.md, "Closed-loop demonstrations"). A clone of open-loop plans drifts from
// them: it holds the rod one step too long, or swings one step early, and then stands in a
// state no plan started from. With prefixes[i], start i's sequences begin with that prefix,
// played as given (the distribution is one-hot there: every sample repeats it), and the
// search plans the `horizon` steps after it. With the policy's own play as the prefix
// (policy_sequences) and a deterministic opponent, the searched part starts from the very
// state the policy reached after the prefix's steps. Goals and `best` hold the prefix, so
// they replay from the spawn; SpawnPlan::prefix_steps says where the search's part begins,
// and record_demonstrations keeps only the steps from there: the states the policy visited,
// labelled with what scores from them. Simplify leaves the prefix as it is. Not with priors.
//
// Simplification (PlanConfig::simplify). A scoring sequence carries the search's noise in
// every entry that does not decide the goal: each bin is drawn from a distribution floored
// at min_probability, and the search stops at the first goal that does not get faster. So
// the goals of neighbouring spawns differ in most entries, and a clone of them reproduces
// few actions (docs/league.md, "Where the strikers fall short"). With simplify, each kept
// goal is reduced greedily. A round makes one candidate per entry (step, axis) that is not
// neutral (the centre bin, or command 0: that axis of the rod held still) by setting that
// entry neutral, plays all candidates of all goals at once, and replaces each goal by its
// candidate that still scores soonest (ties: the earliest entry), cut at that goal. Each
// accepted round makes one more entry neutral, so the rounds end, at the latest when no
// entry is left. What is left are the entries the goal needs. Goals that become equal are
// kept once; `best` stays the search's own.
#pragma once

#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include "engine/env.h"
#include "rl/agents/policy.h"

namespace foos {

struct PlanConfig {
  int population = 4096;           // sequences per iteration (environments of the batch)
  int horizon = 30;                // control steps per sequence (0.5 s at 60 Hz)
  int iterations = 8;              // at most
  double elite_fraction = 0.03;    // of the population, refitted on
  double smoothing = 0.2;          // weight of the previous distribution in the refit
  double min_probability = 0.01;   // floor of every bin's probability (multi_discrete), so
                                   // that the search never stops exploring an action
  double min_std = 0.05;           // floor of the Gaussian's std (continuous)
  int goals_kept = 1;              // distinct scoring sequences kept per spawn (SpawnPlan::goals):
                                   // the fastest of the last iteration, for demonstrations
  bool simplify = false;           // reduce every kept goal to the actions it needs (below)
  double prior_probability = 0.9;  // with priors: the first distribution's weight on them
  double change_cost = 0.05;       // with priors: a goal's score lost per entry changed
  uint64_t seed = 0;               // of the sampling stream (per spawn: seed and spawn index)
  int threads = 0;                 // of the batch (0: all cores)
};

// A sequence of actions of the striker rod, [steps][2]: bins (multi_discrete) or commands in
// [-1, 1] (continuous).
struct ActionSequence {
  ActionSpace space = ActionSpace::multi_discrete;
  std::vector<int32_t> bins;
  std::vector<float> values;
  int steps() const {
    return int(space == ActionSpace::multi_discrete ? bins.size() : values.size()) / 2;
  }
};

// What the search found for one spawn.
struct SpawnPlan {
  BallStart start{};
  int spawn_class = 0;              // spawn_class(): the striker figure and the side
  bool solved = false;              // the best sequence scores a goal
  int steps_to_goal = 0;            // control steps of that goal (0 when unsolved)
  double best_return = 0;           // raw striker return of the best sequence's first episode
  uint8_t best_events = 0;          // events that ended it (0: it ran past the horizon)
  int iterations = 0;               // CEM iterations run
  double random_goal_fraction = 0;  // goals among the first iteration's samples (random play;
                                    // with a prior: samples about the prior)
  ActionSequence best;              // truncated to the steps of the goal when solved
  // With a prior: whether the prior itself scores within the horizon (as the search replays
  // it), and the changes of best: its played steps' entries that differ from the prior's
  // (0 when the prior is kept).
  bool prior_scored = false;
  int changes = 0;
  // With prefixes: the steps of the prefix at the start of best and of every goal.
  int prefix_steps = 0;
  // Up to PlanConfig::goals_kept distinct scoring sequences of the last iteration, fastest
  // first, each truncated to its goal (best is the first when solved).
  std::vector<ActionSequence> goals;
};

// The opponent: the goalkeeper the striker plays against (null: an empty goal). It is
// created per batch by this factory, as policies keep per-batch state.
using OpponentFactory = std::function<std::unique_ptr<Policy>()>;

// The start states of `count` training spawns: the first episode of environments
// [0, count) of a batch with `cfg` and `seed` (the spawns a training run of that seed uses
// first).
std::vector<BallStart> sample_spawns(const EnvConfig& cfg, int count, uint64_t seed);

// The striker figure nearest the ball and the side of it the ball lies on:
// 2 * figure + (z > figure's z), figures numbered from -z to +z. kSpawnClasses names them.
int spawn_class(const TableDesc& t, const BallStart& s);
std::string spawn_class_name(const TableDesc& t, int c);

// Searches every start in turn. `cfg` must have the striker rod's task (Task::striker or
// Task::game). progress(i, plan) is called after each spawn. priors, when given, holds one
// sequence per start (shorter ones are padded with the rod held still) to search from
// (above). prefixes, when given, holds one sequence per start to search after (above; an
// empty one: from the spawn). Throws std::invalid_argument for a bad PlanConfig (naming the
// field), a priors or prefixes list of another size, a prefix of another action space or
// out-of-range bins, or both lists.
std::vector<SpawnPlan> plan_spawns(const EnvConfig& cfg, const std::vector<BallStart>& starts,
                                   const OpponentFactory& opponent, const PlanConfig& pc,
                                   const std::function<void(int, const SpawnPlan&)>& progress = {},
                                   const std::vector<ActionSequence>* priors = nullptr,
                                   const std::vector<ActionSequence>* prefixes = nullptr);

// What `policy` plays in the first episodes of a batch of `count` environments of `cfg` and
// `seed` (the spawns sample_spawns(cfg, count, seed) gives) against the opponent, for at
// most `horizon` steps each: with a deterministic policy and opponent, the sequence that
// replays its play from each spawn, as plan_spawns' priors. `scored`, when given, gets
// whether each first episode ended in a goal within the horizon.
std::vector<ActionSequence> policy_sequences(const EnvConfig& cfg, int count, uint64_t seed,
                                             Policy& policy, const OpponentFactory& opponent,
                                             int horizon, int threads,
                                             std::vector<uint8_t>* scored = nullptr);

// A policy that plays a fixed sequence per environment, one action per act() call (steps
// past a sequence's end hold the rod still: the centre bin, or command 0).
class SequencePolicy : public Policy {
 public:
  SequencePolicy(ActionSpace space, int bins_per_axis) : space_(space), bins_(bins_per_axis) {}
  std::string name() const override { return "plan"; }
  bool needs_observations() const override { return false; }
  ActionKind action_kind() const override {
    return space_ == ActionSpace::multi_discrete ? ActionKind::bins : ActionKind::continuous;
  }
  // Environment e plays sequences[e]; the step counter restarts at 0.
  void set_sequences(const std::vector<ActionSequence>* sequences) {
    seqs_ = sequences;
    t_ = 0;
  }
  void act(const ActRequest& req, int32_t* bins, float* actions) override;

 private:
  ActionSpace space_;
  int bins_;
  const std::vector<ActionSequence>* seqs_ = nullptr;
  int t_ = 0;
};

}  // namespace foos
