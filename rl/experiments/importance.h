// The dropout permutation test of the paper's section 4.3 (Fig. 4; its reference [15]):
// each observation channel of a trained agent is in turn replaced by draws from the
// histograms of the values seen in training (rl/train/obs_histogram.h), "false but realistic"
// data, and the agent's mean return with it is compared with its unperturbed return.
//
// Importance score of a channel c for one agent:
//   score(c) = R_perturbed(c) - R_baseline
// (mean raw return over the same evaluation episodes: the same environment seed, so the
// same initial states; deterministic actions; frozen normaliser). Negative: the agent
// does worse without the channel's true values, so it uses them (the paper's sign: "a
// negative importance score"). The "worst" channel, the candidate for removal (Fig. 5), is
// the one with the highest mean score over agents: the one whose loss costs least. A
// difference rather than a ratio, because a ratio to the baseline flips sign and grows
// without bound when the baseline return is near zero or negative (early in training it
// is both), while a difference stays in units of return and averages over agents.
#pragma once

#include <cstdint>
#include <memory>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "engine/env.h"
#include "rl/agents/agent.h"
#include "rl/agents/policy.h"
#include "rl/nets/aligned.h"
#include "rl/train/obs_histogram.h"

namespace foos {

// Where a channel group lies in a rod's observation row.
struct ChannelSpan {
  std::string name;
  int begin = 0, width = 0;
};
// The channel groups of `cfg` (effective_channels) for rod `role`, in order, with their
// widths (asked of the engine).
std::vector<ChannelSpan> channel_spans(const EnvConfig& cfg, Role role);

// A policy that hands `inner` its observations with dimensions `dims` replaced by draws from
// `hist` (one independent draw per row, dimension and step, from its own seeded stream, in
// row order). `inner` and `hist` must outlive it.
class PerturbedPolicy : public Policy {
 public:
  PerturbedPolicy(Policy& inner, const ObsHistograms& hist, std::vector<int> dims, uint64_t seed);
  std::string name() const override { return inner_.name() + " (perturbed)"; }
  bool needs_observations() const override { return true; }
  ActionKind action_kind() const override { return inner_.action_kind(); }
  // Throws std::invalid_argument when the rod's observation size is not the histograms'.
  void act(const ActRequest& req, int32_t* bins, float* actions) override;

 private:
  Policy& inner_;
  const ObsHistograms& hist_;
  std::vector<int> dims_;
  HistogramSampler sampler_;
  AlignedVector<float> obs_;
};

// Mean raw return of rod `role` over `episodes` episodes (the first episodes/E of each of
// E = min(episodes, 256) environments, as evaluate()) with `player` on that rod and the
// other rod as cfg says (absent: an empty goal).
double mean_policy_return(const EnvConfig& cfg, Role role, Policy& player, int episodes,
                          uint64_t seed, int threads);

struct PerturbationScore {
  std::string name;  // channel, or "channel[i]" for one dimension
  std::vector<int> dims;
  double perturbed = 0;  // mean return with these dimensions perturbed
  double score = 0;      // perturbed - baseline
};

struct AgentImportance {
  double baseline = 0;  // mean return unperturbed
  std::vector<PerturbationScore> channels, dimensions;
};

struct ImportanceOptions {
  int episodes = 100;
  uint64_t seed = 1;  // environments (the same for every perturbation) and the draws
  int threads = 1;
  bool per_dimension = true;  // also every dimension alone
};

// The test for one agent on rod `role` of `cfg` (deterministic actions; its normaliser
// frozen). Channel c's draws come from the stream seeded with
// splitmix64(seed * 1000 + index of c + 1) (dimension d: seed * 1000 + 500 + d + 1).
AgentImportance permutation_importance(const EnvConfig& cfg, Role role, const Agent& agent,
                                       const ObsHistograms& hist, const ImportanceOptions& opt);

}  // namespace foos
