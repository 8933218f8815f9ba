#include "rl/train/learner.h"

#include <algorithm>
#include <cstring>
#include <limits>

namespace foos {

namespace {
constexpr size_t kWindow = 100;  // SB3's ep_info_buffer

template <class T>
void copy_rows(T* dst, const T* src, size_t n) {
  if (dst != src) std::memcpy(dst, src, sizeof(T) * n);
}
}  // namespace

void RolloutBuffer::allocate(int T_, int E_, int D_, int K_, bool discrete_) {
  T = T_, E = E_, D = D_, K = K_, discrete = discrete_;
  const size_t n = size_t(T) * E;
  obs.assign((n + E) * D, 0.0f);
  if (discrete)
    bins.assign(n * K, 0);
  else
    actions.assign(n * K, 0.0f);
  for (auto* v : {&logp, &values, &rewards, &advantages, &returns}) v->assign(n, 0.0f);
  for (auto* v : {&terminated, &truncated, &done, &events}) v->assign(n, 0);
  last_values.assign(E, 0.0f);
}

StepRows RolloutBuffer::data() const {
  StepRows r;
  r.N = T * E, r.D = D, r.K = K;
  r.obs = obs.data();
  r.bins = discrete ? bins.data() : nullptr;
  r.values = discrete ? nullptr : actions.data();
  r.logp = logp.data(), r.old_values = values.data();
  r.advantages = advantages.data(), r.returns = returns.data();
  return r;
}

Learner::Learner(Agent agent, Role role, int match, int begin, const TrainConfig& cfg)
    : agent_(std::move(agent)),
      policy_(agent_),
      role_(role),
      match_(match),
      begin_(begin),
      cfg_(cfg) {
  const NetSpec& net = agent_.spec().net;
  const int E = cfg.num_envs, D = net.obs_dim, K = net.action_components();
  buf_.allocate(cfg.n_steps_per_env, E, D, K, net.head == HeadKind::multi_discrete);
  agent_.net.reserve(std::max(E, cfg.minibatch_size));
  boot_obs_.assign(size_t(E) * D, 0.0f);
  boot_val_.assign(E, 0.0f);
  final_values_.assign(E, 0.0f);
  boot_idx_.assign(E, 0);
  if (cfg.sil_updates > 0) {
    sil_ = SelfImitation(cfg, E, D, K, buf_.discrete);
    raw_obs_.assign(size_t(E) * D, 0.0f);
    raw_next_.assign(size_t(E) * D, 0.0f);
  }
}

StepOutputs Learner::slot_outputs(int t) {
  const size_t o = size_t(t) * buf_.E;
  StepOutputs out;
  out.obs[int(role_)] = &buf_.obs[(o + buf_.E) * buf_.D];
  out.reward[int(role_)] = &buf_.rewards[o];
  out.terminated = &buf_.terminated[o];
  out.truncated = &buf_.truncated[o];
  out.events = &buf_.events[o];
  return out;
}

void Learner::first_observation(const float* batch_obs) {
  copy_rows(buf_.obs.data(), batch_obs + size_t(begin_) * buf_.D, size_t(buf_.E) * buf_.D);
  if (sil_.enabled())
    std::copy(buf_.obs.begin(), buf_.obs.begin() + long(raw_obs_.size()), raw_obs_.begin());
  if (obs_hist_) obs_hist_->add(buf_.obs.data(), buf_.E);
  // VecNormalize.reset(): update with the first observations, then normalise them
  agent_.obs_norm.update(buf_.obs.data(), buf_.E);
  agent_.obs_norm.normalize(buf_.obs.data(), buf_.E);
}

void Learner::restore_observation(const float* batch_obs) {
  copy_rows(buf_.obs.data(), batch_obs + size_t(begin_) * buf_.D, size_t(buf_.E) * buf_.D);
  if (sil_.enabled())
    std::copy(buf_.obs.begin(), buf_.obs.begin() + long(raw_obs_.size()), raw_obs_.begin());
  agent_.obs_norm.normalize(buf_.obs.data(), buf_.E);
}

void Learner::begin_step(int t) {
  const size_t o = size_t(t) * buf_.E;
  const int K = buf_.K;
  policy_.set_observations(obs_slot(t));
  policy_.set_outputs(buf_.discrete ? &buf_.bins[o * K] : nullptr,
                      buf_.discrete ? nullptr : &buf_.actions[o * K], &buf_.logp[o],
                      &buf_.values[o]);
}

void Learner::end_step(int t, const EpisodeRunner& runner, const float* final_obs) {
  record(t, runner);
  bootstrap(t, runner, final_obs);
}

// Its slice of the step's outputs into slot t, done flags, the episode window, VecNormalize
// of obs[t + 1] and the reward scaling.
void Learner::record(int t, const EpisodeRunner& runner) {
  const int E = buf_.E;
  const size_t o = size_t(t) * E, b = size_t(begin_);
  float* next_obs = obs_slot(t + 1);
  copy_rows(next_obs, runner.obs(role_) + b * buf_.D, size_t(E) * buf_.D);
  copy_rows(&buf_.rewards[o], runner.reward(role_) + b, size_t(E));
  copy_rows(&buf_.terminated[o], runner.terminated() + b, size_t(E));
  copy_rows(&buf_.truncated[o], runner.truncated() + b, size_t(E));
  copy_rows(&buf_.events[o], runner.events() + b, size_t(E));
  for (int e = 0; e < E; ++e) buf_.done[o + e] = buf_.terminated[o + e] | buf_.truncated[o + e];
  for (const EndedEpisode& ep : runner.ended()) {
    if (ep.match != match_) continue;
    window_.emplace_back(ep.returns[int(role_)], double(ep.steps));
    if (window_.size() > kWindow) window_.pop_front();
  }
  if (obs_hist_) obs_hist_->add(next_obs, E);
  if (sil_.enabled()) std::memcpy(raw_next_.data(), next_obs, sizeof(float) * raw_next_.size());
  agent_.obs_norm.update(next_obs, E);
  agent_.obs_norm.normalize(next_obs, E);
  agent_.ret_norm.step(&buf_.rewards[o], &buf_.done[o]);
  if (sil_.enabled()) {
    const size_t a = o * size_t(buf_.K);
    sil_.record(raw_obs_.data(), buf_.discrete ? &buf_.bins[a] : nullptr,
                buf_.discrete ? nullptr : &buf_.actions[a], &buf_.rewards[o],
                runner.reward(role_) + b, &buf_.terminated[o], &buf_.truncated[o]);
    std::swap(raw_obs_, raw_next_);
  }
}

// The truncation bootstrap (add_truncation_bootstrap): the final observations of episodes
// the time limit cut, normalised with the statistics that include this step (VecNormalize),
// valued in one batch.
void Learner::bootstrap(int t, const EpisodeRunner& runner, const float* final_obs) {
  const int E = buf_.E, D = buf_.D;
  const size_t o = size_t(t) * E;
  int nboot = 0;
  for (const EndedEpisode& ep : runner.ended()) {
    if (ep.match != match_) continue;
    const size_t e = size_t(ep.env - begin_);
    if (buf_.truncated[o + e] && !buf_.terminated[o + e]) {
      std::memcpy(&boot_obs_[size_t(nboot) * D], &final_obs[size_t(ep.env) * D], sizeof(float) * D);
      boot_idx_[nboot++] = int(e);
    }
  }
  if (nboot == 0) return;
  agent_.obs_norm.normalize(boot_obs_.data(), nboot);
  agent_.net.value(boot_obs_.data(), nboot, boot_val_.data());
  for (int k = 0; k < nboot; ++k) final_values_[size_t(boot_idx_[k])] = boot_val_[k];
  add_truncation_bootstrap(E, &buf_.rewards[o], &buf_.terminated[o], &buf_.truncated[o],
                           final_values_.data(), cfg_.gamma);
}

void Learner::finish_collection() {
  const int T = buf_.T, E = buf_.E, D = buf_.D;
  agent_.net.value(&buf_.obs[size_t(T) * E * D], E, buf_.last_values.data());
  compute_gae(T, E, buf_.rewards.data(), buf_.values.data(), buf_.done.data(),
              buf_.last_values.data(), cfg_.gamma, cfg_.gae_lambda, buf_.advantages.data(),
              buf_.returns.data());
  agent_.samples += int64_t(T) * E;
}

PpoMetrics Learner::update() {
  const PpoMetrics m =
      ppo_update(agent_.net, agent_.adam, agent_.rng, buf_.data(), cfg_, scratch_, agent_.updates);
  if (sil_.enabled()) sil_.update(agent_.net, agent_.adam, agent_.rng, agent_.obs_norm);
  // the observation after the rollout starts the next one
  std::memcpy(buf_.obs.data(), obs_slot(buf_.T), sizeof(float) * size_t(buf_.E) * buf_.D);
  agent_.rollouts += 1;
  return m;
}

double Learner::ep_rew_mean() const {
  if (window_.empty()) return std::numeric_limits<double>::quiet_NaN();
  double s = 0;
  for (const auto& w : window_) s += w.first;
  return s / double(window_.size());
}

double Learner::ep_len_mean() const {
  if (window_.empty()) return std::numeric_limits<double>::quiet_NaN();
  double s = 0;
  for (const auto& w : window_) s += w.second;
  return s / double(window_.size());
}

}  // namespace foos
