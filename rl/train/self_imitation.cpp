#include "rl/train/self_imitation.h"

#include <algorithm>
#include <cmath>
#include <cstring>

#include "rl/files/file_io.h"

namespace foos {

SelfImitation::SelfImitation(const TrainConfig& cfg, int E, int D, int K, bool discrete)
    : cfg_(cfg), E_(E), D_(D), K_(K), discrete_(discrete), gamma_(cfg.gamma), open_(size_t(E)) {}

void SelfImitation::record(const float* raw_obs, const int32_t* bins, const float* values,
                           const float* rewards, const float* raw_rewards,
                           const uint8_t* terminated, const uint8_t* truncated) {
  if (!enabled()) return;
  for (int e = 0; e < E_; ++e) {
    Open& ep = open_[size_t(e)];
    ep.obs.insert(ep.obs.end(), raw_obs + size_t(e) * D_, raw_obs + size_t(e + 1) * D_);
    for (int k = 0; k < K_; ++k)
      ep.act.push_back(discrete_ ? float(bins[size_t(e) * K_ + k]) : values[size_t(e) * K_ + k]);
    ep.rew.push_back(rewards[e]);
    ep.raw_return += double(raw_rewards[e]);
    if (terminated[e]) {
      close(ep);
    } else if (truncated[e]) {
      ep.clear();
    }
  }
}

// A terminated episode: kept (its steps with their discounted returns) when it paid off.
void SelfImitation::close(Open& ep) {
  if (ep.raw_return > cfg_.sil_min_return) {
    const size_t n = ep.rew.size();
    std::vector<float> R(n);
    double r = 0;
    for (size_t t = n; t-- > 0;) R[t] = float(r = double(ep.rew[t]) + gamma_ * r);
    obs_.insert(obs_.end(), ep.obs.begin(), ep.obs.end());
    act_.insert(act_.end(), ep.act.begin(), ep.act.end());
    ret_.insert(ret_.end(), R.begin(), R.end());
    ++added_;
    while (int64_t(ret_.size()) > cfg_.sil_buffer_steps) {
      obs_.erase(obs_.begin(), obs_.begin() + D_);
      act_.erase(act_.begin(), act_.begin() + K_);
      ret_.pop_front();
    }
  }
  ep.clear();
}

SilMetrics SelfImitation::update(ActorCritic<float>& net, Adam& adam, Rng& rng,
                                 const ObsNormalizer& norm) {
  SilMetrics m;
  m.buffer_steps = size();
  m.episodes_added = added_;
  if (!enabled() || ret_.empty()) return m;
  const int M = int(std::min<int64_t>(cfg_.minibatch_size, size()));
  net.reserve(M);
  mb_.resize(M, D_, K_, discrete_);
  for (int u = 0; u < cfg_.sil_updates; ++u) {
    // the store is a deque (the oldest steps leave at its front): rows are copied one by one
    for (int j = 0; j < M; ++j) {
      const size_t i = size_t(rng.below(uint64_t(size())));
      std::copy(obs_.begin() + long(i * D_), obs_.begin() + long((i + 1) * D_), mb_.obs(j));
      for (int k = 0; k < K_; ++k) {
        const float a = act_[i * K_ + size_t(k)];
        if (discrete_)
          mb_.bins(j)[k] = int32_t(a);
        else
          mb_.action(j)[k] = a;
      }
      mb_.ret(j) = ret_[i];
    }
    norm.normalize(mb_.obs(0), M);
    const auto t = net.sil_loss(mb_.view(M), cfg_.sil_value_coef, true);
    m.policy_loss += t.policy_loss / cfg_.sil_updates;
    m.value_loss += t.value_loss / cfg_.sil_updates;
    m.positive_fraction += t.positive_fraction / cfg_.sil_updates;
    const double scale = std::min(1.0, cfg_.max_grad_norm / (std::sqrt(t.grad_sq_sum) + 1e-6));
    adam.advance();
    adam.step_range(net.params.data(), net.grads.data(), cfg_.learning_rate, scale, 0,
                    net.grads.size());
  }
  return m;
}

namespace {
std::string floats_hex(const std::vector<float>& v) {
  return hex_string(reinterpret_cast<const uint8_t*>(v.data()), v.size() * sizeof(float));
}
std::vector<float> hex_floats(const std::string& h) {
  std::vector<float> v(h.size() / 2 / sizeof(float));
  auto nib = [](char c) { return c <= '9' ? c - '0' : (c | 32) - 'a' + 10; };
  auto* b = reinterpret_cast<uint8_t*>(v.data());
  for (size_t i = 0; i < v.size() * sizeof(float); ++i)
    b[i] = uint8_t(nib(h[2 * i]) << 4 | nib(h[2 * i + 1]));
  return v;
}
}  // namespace

nlohmann::json SelfImitation::state() const {
  nlohmann::json j;
  j["obs"] = floats_hex(std::vector<float>(obs_.begin(), obs_.end()));
  j["act"] = floats_hex(std::vector<float>(act_.begin(), act_.end()));
  j["ret"] = floats_hex(std::vector<float>(ret_.begin(), ret_.end()));
  j["added"] = added_;
  nlohmann::json open = nlohmann::json::array();
  for (const Open& ep : open_)
    open.push_back({{"obs", floats_hex(ep.obs)},
                    {"act", floats_hex(ep.act)},
                    {"rew", floats_hex(ep.rew)},
                    {"raw_return", ep.raw_return}});
  j["open"] = open;
  return j;
}

void SelfImitation::restore(const nlohmann::json& j) {
  auto to_deque = [](const std::vector<float>& v) { return std::deque<float>(v.begin(), v.end()); };
  obs_ = to_deque(hex_floats(j.at("obs").get<std::string>()));
  act_ = to_deque(hex_floats(j.at("act").get<std::string>()));
  ret_ = to_deque(hex_floats(j.at("ret").get<std::string>()));
  added_ = j.at("added").get<int64_t>();
  const auto& open = j.at("open");
  if (open.size() != open_.size())
    throw std::invalid_argument("self-imitation state: the number of environments differs");
  for (size_t e = 0; e < open_.size(); ++e) {
    open_[e].obs = hex_floats(open[e].at("obs").get<std::string>());
    open_[e].act = hex_floats(open[e].at("act").get<std::string>());
    open_[e].rew = hex_floats(open[e].at("rew").get<std::string>());
    open_[e].raw_return = open[e].at("raw_return").get<double>();
  }
}

}  // namespace foos
