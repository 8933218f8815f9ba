// The dropout permutation test (rl/experiments/importance.h).
#include "rl/experiments/importance.h"

#include <fmt/format.h>

#include <algorithm>
#include <stdexcept>

#include "rl/agents/agent_policy.h"
#include "rl/agents/episode_runner.h"
#include "rl/nets/seeds.h"

namespace foos {

namespace {}  // namespace

std::vector<ChannelSpan> channel_spans(const EnvConfig& cfg, Role role) {
  std::vector<ChannelSpan> spans;
  int at = 0;
  for (Channel c : cfg.effective_channels()) {
    EnvConfig one = cfg;
    one.channels = {c};
    const int width = observation_dim(one, role);
    spans.push_back({channel_name(c), at, width});
    at += width;
  }
  if (at != observation_dim(cfg, role))
    throw std::logic_error("channel_spans: the channels' widths do not add up to obs_dim");
  return spans;
}

PerturbedPolicy::PerturbedPolicy(Policy& inner, const ObsHistograms& hist, std::vector<int> dims,
                                 uint64_t seed)
    : inner_(inner), hist_(hist), dims_(std::move(dims)), sampler_(hist, seed) {
  for (int d : dims_)
    if (d < 0 || d >= hist.dims)
      throw std::invalid_argument(fmt::format(
          "perturbed policy: dimension {} outside the histograms' {} dimensions", d, hist.dims));
}

void PerturbedPolicy::act(const ActRequest& req, int32_t* bins, float* actions) {
  const int D = req.env.obs_dim(req.role);
  if (D != hist_.dims)
    throw std::invalid_argument(fmt::format("{}: the {} rod observes {} values, the histograms {}",
                                            name(), role_name(req.role), D, hist_.dims));
  obs_.assign(req.obs, req.obs + size_t(req.rows) * size_t(D));
  for (int r = 0; r < req.rows; ++r)
    for (int d : dims_) obs_[size_t(r) * size_t(D) + size_t(d)] = sampler_.draw(d);
  ActRequest mine{req.env, req.role, req.slices, req.rows, obs_.data()};
  inner_.act(mine, bins, actions);
}

double mean_policy_return(const EnvConfig& cfg, Role role, Policy& player, int episodes,
                          uint64_t seed, int threads) {
  if (episodes < 1) throw std::invalid_argument("mean_policy_return: episodes must be >= 1");
  const int E = std::min(episodes, 256);
  BatchEnv env(cfg, E, seed, threads);
  Match m(0, E);
  m.set(role, &player);
  RunnerOptions opt;
  opt.episodes_per_env = (episodes + E - 1) / E;
  EpisodeRunner runner(env, {m}, opt);
  runner.reset();
  while (!runner.quota_met()) runner.play_step();
  return runner.tally(0).mean_return(role);
}

AgentImportance permutation_importance(const EnvConfig& cfg, Role role, const Agent& agent,
                                       const ObsHistograms& hist, const ImportanceOptions& opt) {
  const std::vector<ChannelSpan> spans = channel_spans(cfg, role);
  if (agent.spec().net.obs_dim != hist.dims)
    throw std::invalid_argument(fmt::format(
        "permutation test: the agent observes {} values, the histograms hold {} dimensions",
        agent.spec().net.obs_dim, hist.dims));
  const uint64_t env_seed = opt.seed;
  // a fresh frozen agent per evaluation, so that no evaluation depends on another's
  auto eval = [&](const std::vector<int>* dims, uint64_t draw_seed) {
    AgentPolicy frozen(agent, role_name(role), opt.seed, true);
    if (!dims) return mean_policy_return(cfg, role, frozen, opt.episodes, env_seed, opt.threads);
    PerturbedPolicy p(frozen, hist, *dims, draw_seed);
    return mean_policy_return(cfg, role, p, opt.episodes, env_seed, opt.threads);
  };
  AgentImportance r;
  r.baseline = eval(nullptr, 0);
  for (size_t c = 0; c < spans.size(); ++c) {
    PerturbationScore s;
    s.name = spans[c].name;
    for (int d = 0; d < spans[c].width; ++d) s.dims.push_back(spans[c].begin + d);
    s.perturbed = eval(&s.dims, derive_seed(opt.seed, SeedUse::importance_channel, c));
    s.score = s.perturbed - r.baseline;
    r.channels.push_back(s);
  }
  if (opt.per_dimension)
    for (const ChannelSpan& sp : spans)
      for (int d = 0; d < sp.width; ++d) {
        PerturbationScore s;
        s.name = fmt::format("{}[{}]", sp.name, d);
        s.dims = {sp.begin + d};
        s.perturbed = eval(
            &s.dims, derive_seed(opt.seed, SeedUse::importance_dimension, uint64_t(sp.begin + d)));
        s.score = s.perturbed - r.baseline;
        r.dimensions.push_back(s);
      }
  return r;
}

}  // namespace foos
