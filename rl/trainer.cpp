#include "rl/trainer.h"

#include <fmt/format.h>
#include <tbb/task_arena.h>

#include <algorithm>
#include <chrono>
#include <cstring>
#include <limits>
#include <nlohmann/json.hpp>
#include <stdexcept>

#include "rl/agent_checkpoint.h"

namespace foos {

using Clock = std::chrono::steady_clock;
using json = nlohmann::json;

class ArenaHolder {
 public:
  explicit ArenaHolder(int threads) : arena(threads) {}
  tbb::task_arena arena;
};

namespace {
double seconds(Clock::time_point a, Clock::time_point b) {
  return std::chrono::duration<double>(b - a).count();
}
constexpr uint64_t kOpponentStream = 0x6f70706f6e656e74ull;  // "opponent"
constexpr size_t kWindow = 100;                              // SB3's ep_info_buffer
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

RolloutData RolloutBuffer::data() const {
  RolloutData d;
  d.N = T * E;
  d.obs = obs.data();
  d.act_bins = discrete ? bins.data() : nullptr;
  d.act_values = discrete ? nullptr : actions.data();
  d.logp = logp.data();
  d.values = values.data();
  d.advantages = advantages.data();
  d.returns = returns.data();
  return d;
}

OpponentSpec resolve_opponent(const TrainConfig& cfg) {
  OpponentSpec o;
  std::string name = cfg.opponent;
  if (name == "default") name = cfg.task == "striker" ? "none" : "tracker";
  if (name == "none") {
    if (cfg.task == "goalkeeper")
      throw TrainConfigError(
          "opponent 'none': the goalkeeper task needs a striker to defend against");
    o.kind = OpponentSpec::kNone;
  } else if (is_scripted_policy_name(name)) {
    o.kind = OpponentSpec::kScripted;
    o.scripted = scripted_kind_from_name(name);
  } else {
    o.kind = OpponentSpec::kAgent;
    o.path = name;
  }
  return o;
}

EnvConfig make_env_config(const TrainConfig& cfg) {
  EnvConfig e = cfg.table.empty() ? EnvConfig{} : load_config(cfg.table);
  const OpponentSpec opp = resolve_opponent(cfg);
  if (cfg.env_task == "auto")
    e.task = cfg.task == "striker" && opp.kind != OpponentSpec::kAgent ? Task::striker : Task::game;
  else
    e.task = cfg.env_task == "striker" ? Task::striker : Task::game;
  e.action_space =
      cfg.action_space == "continuous" ? ActionSpace::continuous : ActionSpace::multi_discrete;
  e.action_bins = cfg.action_bins;
  e.goalkeeper_present = opp.kind != OpponentSpec::kNone;
  // F = gamma psi(s') - psi(s) must use the learner's gamma to keep the optimal policy
  e.table.shaping_gamma = float(cfg.gamma);
  validate(e, cfg.table.empty() ? "default table" : cfg.table);
  return e;
}

Trainer::Trainer(const TrainConfig& cfg, const std::optional<AgentCheckpoint>& opponent_ckpt)
    : cfg_(cfg) {
  init(opponent_ckpt);
  first_observation();
}

Trainer::Trainer(const TrainConfig& cfg, const std::optional<AgentCheckpoint>& opponent_ckpt,
                 const AgentCheckpoint& resume)
    : cfg_(cfg) {
  if (resume.trainer_state_json.empty())
    throw std::invalid_argument(
        "resume checkpoint: it has no trainer state (an exported agent?); resume from a checkpoint "
        "written by foos train");
  init(opponent_ckpt);
  Agent a = from_checkpoint(resume, "resume checkpoint");
  if (a.net.num_params() != agent_.net.num_params() ||
      a.spec().net.obs_dim != agent_.spec().net.obs_dim)
    throw std::invalid_argument("resume checkpoint: its networks do not match the training config");
  agent_ = std::move(a);
  restore_state(resume.trainer_state_json);
}

Trainer::~Trainer() = default;

void Trainer::init(const std::optional<AgentCheckpoint>& opponent_ckpt) {
  validate(cfg_, "training config");
  env_cfg_ = make_env_config(cfg_);
  opp_ = resolve_opponent(cfg_);
  role_ = cfg_.task == "striker" ? Role::striker : Role::goalkeeper;
  const int E = cfg_.num_envs;
  env_ = std::make_unique<BatchEnv>(env_cfg_, E, cfg_.seed, cfg_.threads);
  arena_ = std::make_unique<ArenaHolder>(cfg_.threads);

  AgentSpec spec;
  spec.role = role_name(role_);
  for (Channel c : env_cfg_.effective_channels()) spec.channels.push_back(channel_name(c));
  spec.net.obs_dim = env_->obs_dim(role_);
  spec.net.head =
      cfg_.action_space == "continuous" ? HeadKind::continuous : HeadKind::multi_discrete;
  spec.net.nvec = {cfg_.action_bins, cfg_.action_bins};
  spec.net.action_dim = 2;
  spec.net.actor_layers = cfg_.actor_layers;
  spec.net.critic_layers = cfg_.critic_layers;
  spec.net.log_std_init = cfg_.log_std_init;
  spec.ortho_init = cfg_.ortho_init;
  spec.obs_norm = cfg_.obs_norm;
  spec.obs_clip = cfg_.obs_clip;
  spec.reward_norm = cfg_.reward_norm;
  spec.reward_clip = cfg_.reward_clip;
  spec.gamma = cfg_.gamma;
  spec.num_envs = E;
  agent_ = Agent(spec, cfg_.seed);

  ppo_.loss.clip_range = cfg_.clip_range;
  ppo_.loss.clip_range_vf = cfg_.clip_range_vf;
  ppo_.loss.ent_coef = cfg_.ent_coef;
  ppo_.loss.vf_coef = cfg_.vf_coef;
  ppo_.loss.normalize_advantage = cfg_.normalize_advantage;
  ppo_.n_epochs = cfg_.n_epochs;
  ppo_.minibatch_size = cfg_.minibatch_size;
  ppo_.learning_rate = cfg_.learning_rate;
  ppo_.max_grad_norm = cfg_.max_grad_norm;
  ppo_.target_kl = cfg_.target_kl;
  ppo_.parallel = cfg_.threads > 1;

  const int D = spec.net.obs_dim, K = spec.net.action_components();
  buf_.allocate(cfg_.n_steps_per_env, E, D, K, spec.net.head == HeadKind::multi_discrete);
  agent_.net.reserve(std::max(E, cfg_.minibatch_size));
  final_obs_.assign(size_t(E) * D, 0.0f);
  boot_obs_.assign(size_t(E) * D, 0.0f);
  boot_val_.assign(E, 0.0f);
  boot_idx_.assign(E, 0);
  cmd_.assign(size_t(E) * 2, 0.0f);
  ep_return_.assign(E, 0.0);
  ep_steps_.assign(E, 0);

  opp_seed_ = cfg_.seed ^ kOpponentStream;
  if (opp_.kind == OpponentSpec::kAgent) {
    if (!opponent_ckpt)
      throw std::invalid_argument("opponent '" + opp_.path + "': its checkpoint was not loaded");
    Agent o = from_checkpoint(*opponent_ckpt, opp_.path);
    const Role orole = other(role_);
    if (o.spec().role != role_name(orole))
      throw std::invalid_argument(fmt::format("opponent {}: a {} checkpoint cannot play the {} rod",
                                              opp_.path, o.spec().role, role_name(orole)));
    if (o.spec().net.obs_dim != env_->obs_dim(orole))
      throw std::invalid_argument(
          fmt::format("opponent {}: trained on {} observation values, this task gives the {} {}",
                      opp_.path, o.spec().net.obs_dim, role_name(orole), env_->obs_dim(orole)));
    if (o.spec().channels != agent_.spec().channels)
      throw std::invalid_argument(fmt::format(
          "opponent {}: trained with other observation channels than this task's", opp_.path));
    if ((o.spec().net.head == HeadKind::continuous) !=
        (env_cfg_.action_space == ActionSpace::continuous))
      throw std::invalid_argument(
          fmt::format("opponent {}: its action space ({}) differs from the task's", opp_.path,
                      o.action_space_name()));
    opp_policy_ =
        std::make_unique<FrozenPolicy>(std::move(o), opp_seed_, cfg_.opponent_deterministic);
    opp_obs_.assign(size_t(E) * env_->obs_dim(orole), 0.0f);
    opp_bins_.assign(size_t(E) * 2, 0);
  }
  if (opp_.kind != OpponentSpec::kNone) opp_cmd_.assign(size_t(E) * 2, 0.0f);
}

void Trainer::first_observation() {
  float* obs[kNumRoles] = {nullptr, nullptr};
  obs[int(role_)] = buf_.obs.data();
  if (opp_policy_) obs[int(other(role_))] = opp_obs_.data();
  env_->reset(obs[0], obs[1]);
  // VecNormalize.reset(): update with the first observations, then normalise them
  agent_.obs_norm.update(buf_.obs.data(), buf_.E);
  agent_.obs_norm.normalize(buf_.obs.data(), buf_.E);
}

void Trainer::collect(EpisodeStats& ep, double& sim_s, double& inference_s) {
  const int T = buf_.T, E = buf_.E, D = buf_.D, K = buf_.K;
  const Role orole = other(role_);
  Agent& a = agent_;
  for (int t = 0; t < T; ++t) {
    const size_t o = size_t(t) * E;
    float* obs_t = &buf_.obs[o * D];
    const auto t0 = Clock::now();
    // 1. one batched forward pass for all environments
    if (buf_.discrete) {
      a.net.act(obs_t, E, a.rng, false, &buf_.bins[o * K], nullptr, &buf_.logp[o], &buf_.values[o]);
    } else {
      a.net.act(obs_t, E, a.rng, false, nullptr, &buf_.actions[o * K], &buf_.logp[o],
                &buf_.values[o]);
      // the unclipped sample stays in the rollout; the env gets it clipped
      for (int i = 0; i < E * K; ++i) cmd_[i] = std::clamp(buf_.actions[o * K + i], -1.0f, 1.0f);
    }
    if (opp_policy_) {
      if (env_cfg_.action_space == ActionSpace::multi_discrete)
        opp_policy_->act(opp_obs_.data(), E, opp_bins_.data(), nullptr);
      else
        opp_policy_->act(opp_obs_.data(), E, nullptr, opp_cmd_.data());
    }
    const auto t1 = Clock::now();
    // 2. actions of both rods, 3. the step, written into the rollout
    if (buf_.discrete)
      env_->set_actions_discrete(role_, 0, E, &buf_.bins[o * K]);
    else
      env_->set_actions_continuous(role_, 0, E, cmd_.data());
    if (opp_.kind == OpponentSpec::kScripted) {
      scripted_commands(opp_.scripted, orole, *env_, 0, E, opp_seed_, opp_cmd_.data());
      env_->set_commands(orole, 0, E, opp_cmd_.data());
    } else if (opp_policy_) {
      if (env_cfg_.action_space == ActionSpace::multi_discrete)
        env_->set_actions_discrete(orole, 0, E, opp_bins_.data());
      else
        env_->set_actions_continuous(orole, 0, E, opp_cmd_.data());
    }
    StepOutputs out;
    out.obs[int(role_)] = obs_t + size_t(E) * D;
    out.reward[int(role_)] = &buf_.rewards[o];
    out.terminated = &buf_.terminated[o];
    out.truncated = &buf_.truncated[o];
    out.events = &buf_.events[o];
    out.final_obs[int(role_)] = final_obs_.data();
    if (opp_policy_) out.obs[int(orole)] = opp_obs_.data();
    env_->step(out);
    const auto t2 = Clock::now();
    // 4. raw statistics, normalisation, bootstrap
    float* rew = &buf_.rewards[o];
    uint8_t* done = &buf_.done[o];
    int nboot = 0;
    for (int e = 0; e < E; ++e) {
      done[e] = buf_.terminated[o + e] | buf_.truncated[o + e];
      ep_return_[e] += rew[e];
      ep_steps_[e] += 1;
      if (done[e]) {
        const uint8_t ev = buf_.events[o + e];
        ep.episodes += 1;
        ep.goals += (ev & kEventGoal) ? 1 : 0;
        ep.behind_striker += (ev & kEventBehindStriker) ? 1 : 0;
        ep.return_sum += ep_return_[e];
        ep.steps_sum += ep_steps_[e];
        window_.emplace_back(ep_return_[e], double(ep_steps_[e]));
        if (window_.size() > kWindow) window_.pop_front();
        ep_return_[e] = 0;
        ep_steps_[e] = 0;
        if (buf_.truncated[o + e] && !buf_.terminated[o + e]) {
          std::memcpy(&boot_obs_[size_t(nboot) * D], &final_obs_[size_t(e) * D], sizeof(float) * D);
          boot_idx_[nboot++] = e;
        }
      }
    }
    a.obs_norm.update(out.obs[int(role_)], E);
    a.obs_norm.normalize(out.obs[int(role_)], E);
    a.ret_norm.step(rew, done);
    if (nboot > 0) {
      // final observations normalised with the statistics that include this step (VecNormalize)
      a.obs_norm.normalize(boot_obs_.data(), nboot);
      a.net.value(boot_obs_.data(), nboot, boot_val_.data());
      for (int b = 0; b < nboot; ++b) rew[boot_idx_[b]] += float(cfg_.gamma) * boot_val_[b];
    }
    const auto t3 = Clock::now();
    inference_s += seconds(t0, t1) + seconds(t2, t3);
    sim_s += seconds(t1, t2);
  }
  const auto t0 = Clock::now();
  a.net.value(&buf_.obs[size_t(T) * E * D], E, buf_.last_values.data());
  compute_gae(T, E, buf_.rewards.data(), buf_.values.data(), buf_.done.data(),
              buf_.last_values.data(), cfg_.gamma, cfg_.gae_lambda, buf_.advantages.data(),
              buf_.returns.data());
  inference_s += seconds(t0, Clock::now());
  a.samples += int64_t(T) * E;
}

PpoMetrics Trainer::update() {
  PpoMetrics m;
  arena_->arena.execute([&] {
    m = ppo_update(agent_.net, agent_.adam, agent_.rng, buf_.data(), ppo_, scratch_,
                   agent_.updates);
  });
  // the observation after the rollout starts the next one
  std::memcpy(buf_.obs.data(), &buf_.obs[size_t(buf_.T) * buf_.E * buf_.D],
              sizeof(float) * size_t(buf_.E) * buf_.D);
  agent_.rollouts += 1;
  return m;
}

RolloutReport Trainer::train_rollout() {
  RolloutReport r;
  const auto t0 = Clock::now();
  collect(r.episodes, r.sim_s, r.inference_s);
  const auto t1 = Clock::now();
  r.ppo = update();
  const auto t2 = Clock::now();
  r.update_s = seconds(t1, t2);
  agent_.wall_s += seconds(t0, t2);
  r.samples = agent_.samples;
  r.rollouts = agent_.rollouts;
  r.rollout_samples = int64_t(buf_.T) * buf_.E;
  r.wall_s = agent_.wall_s;
  double sr = 0, sl = 0;
  for (const auto& [ret, len] : window_) sr += ret, sl += len;
  const double nan = std::numeric_limits<double>::quiet_NaN();
  r.ep_rew_mean = window_.empty() ? nan : sr / window_.size();
  r.ep_len_mean = window_.empty() ? nan : sl / window_.size();
  return r;
}

AgentCheckpoint Trainer::checkpoint() const {
  AgentCheckpoint c = to_checkpoint(agent_, train_config_to_json(cfg_), config_to_json(env_cfg_));
  c.trainer_state_json = save_state();
  return c;
}

// --- trainer state (JSON) ---------------------------------------------------------------

namespace {
// The lanes of the batch's real environments. The padding lanes past num_envs are left out:
// they never influence a real lane, and their count depends on the chunk width of the
// machine (kernels/lanes.h), which must not tie a checkpoint to one CPU.
template <class A>
json lanes(const A& a, int n) {
  return json(std::vector<typename A::Scalar>(a.data(), a.data() + n));
}
template <class A>
void unlanes(const json& j, const char* name, A& a, int n) {
  auto v = j.at(name).get<std::vector<typename A::Scalar>>();
  // n lanes, or more: states written before padding was left out hold the padding too
  if (int(v.size()) < n)
    throw std::invalid_argument(
        fmt::format("trainer state: '{}' has {} lanes, expected {}", name, v.size(), n));
  std::copy(v.begin(), v.begin() + n, a.data());
}
template <class S, class F>
void visit_state(S& s, F&& f) {
  f("px", s.px), f("py", s.py), f("pz", s.pz), f("vx", s.vx), f("vy", s.vy), f("vz", s.vz);
  f("wx", s.wx), f("wy", s.wy), f("wz", s.wz), f("rest_time", s.rest_time),
      f("potential", s.potential);
  f("episode_step", s.episode_step), f("episode", s.episode), f("events", s.events);
  for (int r = 0; r < kNumRoles; ++r) {
    auto& d = s.rod[r];
    const std::string p = std::string("rod.") + role_name(Role(r)) + ".";
    auto g = [&](const char* n, auto& a) { f((p + n).c_str(), a); };
    g("lateral", d.lateral), g("lateral_vel", d.lateral_vel), g("angle", d.angle);
    g("angular_vel", d.angular_vel), g("cmd_lateral", d.cmd_lateral),
        g("cmd_angular", d.cmd_angular);
    g("contact", d.contact);
  }
}
}  // namespace

std::string Trainer::save_state() const {
  json j;
  j["format"] = "foos-trainer-state-1";
  j["num_envs"] = buf_.E;
  j["seed"] = cfg_.seed;
  json env;
  visit_state(env_->state(), [&](const char* n, auto& a) { env[n] = lanes(a, buf_.E); });
  j["env"] = env;
  j["ep_return"] = ep_return_;
  j["ep_steps"] = ep_steps_;
  json w = json::array();
  for (const auto& [r, l] : window_) w.push_back({r, l});
  j["window"] = w;
  if (opp_policy_) j["opponent_rng"] = opp_policy_->rng_state();
  return j.dump();
}

void Trainer::restore_state(const std::string& text) {
  json j;
  try {
    j = json::parse(text);
  } catch (const json::exception& e) {
    throw std::invalid_argument(std::string("trainer state: not a foos trainer state file: ") +
                                e.what());
  }
  try {
    if (j.at("format") != "foos-trainer-state-1")
      throw std::invalid_argument("trainer state: unknown format (expected foos-trainer-state-1)");
    if (j.at("num_envs").get<int>() != buf_.E || j.at("seed").get<uint64_t>() != cfg_.seed)
      throw std::invalid_argument(
          "trainer state: saved for a different num_envs or seed than the config");
    visit_state(env_->mutable_state(),
                [&](const char* n, auto& a) { unlanes(j.at("env"), n, a, buf_.E); });
    ep_return_ = j.at("ep_return").get<std::vector<double>>();
    ep_steps_ = j.at("ep_steps").get<std::vector<int32_t>>();
    if (int(ep_return_.size()) != buf_.E || int(ep_steps_.size()) != buf_.E)
      throw std::invalid_argument("trainer state: episode accumulators do not match num_envs");
    window_.clear();
    for (const auto& p : j.at("window"))
      window_.emplace_back(p.at(0).get<double>(), p.at(1).get<double>());
    if (opp_policy_) opp_policy_->set_rng_state(j.at("opponent_rng").get<std::vector<uint64_t>>());
  } catch (const json::exception& e) {
    throw std::invalid_argument(std::string("trainer state: ") + e.what());
  }
  // The current observations are a function of the restored state and the (restored)
  // normaliser statistics: rewrite them exactly as the last step did.
  env_->write_observations(role_, buf_.obs.data());
  agent_.obs_norm.normalize(buf_.obs.data(), buf_.E);
  if (opp_policy_) env_->write_observations(other(role_), opp_obs_.data());
}

}  // namespace foos
