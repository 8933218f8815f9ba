#include "rl/train/pretrain.h"

#include <fmt/format.h>

#include <chrono>
#include <cmath>
#include <cstring>

#include "rl/nets/adam.h"
#include "rl/nets/minibatch.h"
#include "rl/nets/rng.h"
#include "rl/nets/seeds.h"

namespace foos {

void check_demonstrations(const Demonstrations& d, const Agent& agent, const std::string& source) {
  const AgentSpec& s = agent.spec();
  auto fail = [&](const std::string& what) {
    throw FileError(
        fmt::format("{}: {}; record demonstrations for this run's config with "
                    "foos plan --config (the same table, channels and action space)",
                    source, what));
  };
  if (d.role != s.role)
    fail(fmt::format("role: {} demonstrations, but the run trains the {}", d.role, s.role));
  if (d.channels != s.channels)
    fail(fmt::format("channels [{}] differ from the run's [{}]", fmt::join(d.channels, ", "),
                     fmt::join(s.channels, ", ")));
  if (d.obs_dim != s.net.obs_dim)
    fail(fmt::format("obs_dim {} differs from the run's {}", d.obs_dim, s.net.obs_dim));
  const bool md = s.net.head == HeadKind::multi_discrete;
  if (md != (d.action_space == ActionSpace::multi_discrete))
    fail(fmt::format("action_space {} differs from the run's {}", action_space_name(d.action_space),
                     agent.action_space_name()));
  if (md)
    for (int n : s.net.nvec)
      if (n != d.action_bins)
        fail(fmt::format("action_bins {} differ from the run's {}", d.action_bins, n));
  if (d.episodes.empty()) fail("no episodes (foos plan solved no spawn)");
}

namespace {

// The demonstrations as one flat dataset: observations (normalised with the agent's
// statistics, which they update), actions and discounted returns.
struct DemoSet {
  int64_t N = 0;
  int D = 0;
  bool md = true;
  AlignedVector<float> obs, values, ret;
  std::vector<int32_t> bins;
};

DemoSet flatten(Agent& agent, const Demonstrations& d, double gamma) {
  DemoSet s;
  s.D = agent.net.spec().obs_dim;
  s.md = agent.net.spec().head == HeadKind::multi_discrete;
  s.N = d.total_steps();
  const int D = s.D;
  const size_t N = size_t(s.N);
  s.obs.resize(N * D);
  s.values.resize(s.md ? 0 : N * 2);
  s.ret.resize(N);
  s.bins.resize(s.md ? N * 2 : 0);
  int64_t row = 0;
  for (const DemoEpisode& e : d.episodes) {
    const int n = e.steps();
    std::memcpy(&s.obs[size_t(row) * D], e.obs.data(), sizeof(float) * size_t(n) * D);
    if (s.md)
      std::memcpy(&s.bins[size_t(row) * 2], e.bins.data(), sizeof(int32_t) * size_t(n) * 2);
    else
      std::memcpy(&s.values[size_t(row) * 2], e.actions.data(), sizeof(float) * size_t(n) * 2);
    // every demonstration ends in a terminal step (the goal): no bootstrap
    double g = 0;
    for (int t = n - 1; t >= 0; --t) {
      g = double(e.rewards[size_t(t)]) + gamma * g;
      s.ret[size_t(row + t)] = float(g);
    }
    row += n;
  }
  if (agent.obs_norm.enabled()) {
    for (int64_t r = 0; r < s.N; r += 4096)
      agent.obs_norm.update(&s.obs[size_t(r) * D], int(std::min<int64_t>(4096, s.N - r)));
    agent.obs_norm.normalize(s.obs.data(), int(s.N));
  }
  return s;
}

// The cloning epochs: minibatch Adam on the negative log-likelihood and the critic's
// regression, in an order drawn from the pretraining stream.
void clone(Agent& agent, const DemoSet& s, const TrainConfig& pc, int mbs, PretrainReport* rep) {
  ActorCritic<float>& net = agent.net;
  Adam adam(net.num_params());
  Rng rng(pc.seed, kRngStreamPretrain);
  const int64_t N = s.N;
  std::vector<uint32_t> perm(static_cast<size_t>(N));
  Minibatch minibatch;
  minibatch.resize(mbs, s.D, 2, s.md);
  StepRows rows;
  rows.D = s.D, rows.K = 2;
  rows.obs = s.obs.data(), rows.bins = s.bins.data(), rows.values = s.values.data();
  rows.returns = s.ret.data();
  for (int epoch = 0; epoch < pc.pretrain_epochs; ++epoch) {
    for (int64_t i = 0; i < N; ++i) perm[size_t(i)] = uint32_t(i);
    for (int64_t i = N - 1; i > 0; --i)
      std::swap(perm[size_t(i)], perm[rng.below(uint64_t(i) + 1)]);
    double nll = 0, vl = 0;
    int64_t seen = 0;
    for (int64_t start = 0; start < N; start += mbs) {
      const int M = int(std::min<int64_t>(mbs, N - start));
      minibatch.gather(rows, &perm[size_t(start)], M);
      const auto t = net.bc_loss(minibatch.view(M), pc.vf_coef, true, false);
      nll += t.nll * M;
      vl += t.value_loss * M;
      seen += M;
      const double norm = std::sqrt(t.grad_sq_sum);
      const double scale = std::min(1.0, pc.max_grad_norm / (norm + 1e-6));
      adam.advance();
      adam.step_range(net.params.data(), net.grads.data(), pc.pretrain_learning_rate, scale, 0,
                      net.grads.size());
    }
    if (epoch == 0) rep->first_nll = nll / double(seen);
    rep->final_nll = nll / double(seen);
    rep->final_value_loss = vl / double(seen);
    rep->epochs = epoch + 1;
  }
}

// How well the clone reproduces the demonstrations (its mode on every demonstrated state).
double accuracy(Agent& agent, const DemoSet& s, int mbs) {
  const int64_t N = s.N;
  const bool md = s.md;
  double acc = 0;
  std::vector<int32_t> out_bins(md ? size_t(mbs) * 2 : 0);
  AlignedVector<float> out_values(md ? 0 : size_t(mbs) * 2);
  Rng unused(0);
  for (int64_t start = 0; start < N; start += mbs) {
    const int M = int(std::min<int64_t>(mbs, N - start));
    agent.net.act(&s.obs[size_t(start) * s.D], M, unused, true, md ? out_bins.data() : nullptr,
                  md ? nullptr : out_values.data(), nullptr, nullptr);
    for (int j = 0; j < M; ++j) {
      const size_t i = size_t(start + j);
      if (md)
        acc += out_bins[size_t(j) * 2] == s.bins[i * 2] &&
               out_bins[size_t(j) * 2 + 1] == s.bins[i * 2 + 1];
      else
        acc +=
            1.0 -
            0.25 * (std::abs(std::clamp(out_values[size_t(j) * 2], -1.f, 1.f) - s.values[i * 2]) +
                    std::abs(std::clamp(out_values[size_t(j) * 2 + 1], -1.f, 1.f) -
                             s.values[i * 2 + 1]));
    }
  }
  return acc / double(N);
}

}  // namespace

PretrainReport pretrain_agent(Agent& agent, const Demonstrations& d, const TrainConfig& pc) {
  const auto t0 = std::chrono::steady_clock::now();
  PretrainReport rep;
  rep.episodes = int(d.episodes.size());
  rep.steps = d.total_steps();
  if (rep.steps == 0) return rep;
  const DemoSet s = flatten(agent, d, pc.gamma);
  const int mbs = int(std::min<int64_t>(pc.pretrain_minibatch_size, s.N));
  agent.net.reserve(mbs);
  clone(agent, s, pc, mbs, &rep);
  rep.accuracy = accuracy(agent, s, mbs);
  rep.wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return rep;
}
}  // namespace foos
