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

PretrainReport pretrain_agent(Agent& agent, const Demonstrations& d, const TrainConfig& pc) {
  const auto t0 = std::chrono::steady_clock::now();
  const int D = agent.net.spec().obs_dim;
  const bool md = agent.net.spec().head == HeadKind::multi_discrete;
  const int64_t N = d.total_steps();
  PretrainReport rep;
  rep.episodes = int(d.episodes.size());
  rep.steps = N;
  if (N == 0) return rep;

  // The flat dataset: observations (normalised below), actions and discounted returns.
  AlignedVector<float> obs(size_t(N) * D), values(md ? 0 : size_t(N) * 2),
      ret(static_cast<size_t>(N));
  std::vector<int32_t> bins(md ? size_t(N) * 2 : 0);
  int64_t row = 0;
  for (const DemoEpisode& e : d.episodes) {
    const int n = e.steps();
    std::memcpy(&obs[size_t(row) * D], e.obs.data(), sizeof(float) * size_t(n) * D);
    if (md)
      std::memcpy(&bins[size_t(row) * 2], e.bins.data(), sizeof(int32_t) * size_t(n) * 2);
    else
      std::memcpy(&values[size_t(row) * 2], e.actions.data(), sizeof(float) * size_t(n) * 2);
    // every demonstration ends in a terminal step (the goal): no bootstrap
    double g = 0;
    for (int t = n - 1; t >= 0; --t) {
      g = double(e.rewards[size_t(t)]) + pc.gamma * g;
      ret[size_t(row + t)] = float(g);
    }
    row += n;
  }
  if (agent.obs_norm.enabled()) {
    for (int64_t r = 0; r < N; r += 4096)
      agent.obs_norm.update(&obs[size_t(r) * D], int(std::min<int64_t>(4096, N - r)));
    agent.obs_norm.normalize(obs.data(), int(N));
  }

  ActorCritic<float>& net = agent.net;
  Adam adam(net.num_params());
  Rng rng(pc.seed, kRngStreamPretrain);
  const int mbs = int(std::min<int64_t>(pc.pretrain_minibatch_size, N));
  net.reserve(mbs);
  std::vector<uint32_t> perm(static_cast<size_t>(N));
  Minibatch minibatch;
  minibatch.resize(mbs, D, 2, md);
  StepRows rows;
  rows.D = D, rows.K = 2;
  rows.obs = obs.data(), rows.bins = bins.data(), rows.values = values.data();
  rows.returns = ret.data();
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
    if (epoch == 0) rep.first_nll = nll / double(seen);
    rep.final_nll = nll / double(seen);
    rep.final_value_loss = vl / double(seen);
    rep.epochs = epoch + 1;
  }

  // How well the clone reproduces the demonstrations (its mode on every demonstrated state).
  double acc = 0;
  std::vector<int32_t> out_bins(md ? size_t(mbs) * 2 : 0);
  AlignedVector<float> out_values(md ? 0 : size_t(mbs) * 2);
  Rng unused(0);
  for (int64_t start = 0; start < N; start += mbs) {
    const int M = int(std::min<int64_t>(mbs, N - start));
    net.act(&obs[size_t(start) * D], M, unused, true, md ? out_bins.data() : nullptr,
            md ? nullptr : out_values.data(), nullptr, nullptr);
    for (int j = 0; j < M; ++j) {
      const size_t i = size_t(start + j);
      if (md)
        acc += out_bins[size_t(j) * 2] == bins[i * 2] &&
               out_bins[size_t(j) * 2 + 1] == bins[i * 2 + 1];
      else
        acc += 1.0 -
               0.25 * (std::abs(std::clamp(out_values[size_t(j) * 2], -1.f, 1.f) - values[i * 2]) +
                       std::abs(std::clamp(out_values[size_t(j) * 2 + 1], -1.f, 1.f) -
                                values[i * 2 + 1]));
    }
  }
  rep.accuracy = acc / double(N);
  rep.wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return rep;
}

}  // namespace foos
