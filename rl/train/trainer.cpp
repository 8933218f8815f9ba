#include "rl/train/trainer.h"

#include <fmt/format.h>
#include <tbb/task_arena.h>

#include <algorithm>
#include <chrono>
#include <cstring>
#include <limits>
#include <nlohmann/json.hpp>
#include <stdexcept>
#include <variant>

#include "rl/agents/agent_checkpoint.h"
#include "rl/files/clock.h"
#include "rl/nets/seeds.h"

namespace foos {

using json = nlohmann::json;

class ArenaHolder {
 public:
  explicit ArenaHolder(int threads) : arena(threads) {}
  tbb::task_arena arena;
};

TrainSetup resolve_setup(const TrainConfig& cfg) {
  validate(cfg, "training config");
  TrainSetup t;
  t.role = role_from_name(cfg.role);
  std::string name = cfg.opponent;
  if (name == "default") name = t.role == Role::striker ? "none" : "tracker";
  try {
    t.opponent = parse_policy_spec(name);
  } catch (const std::invalid_argument& e) {
    throw TrainConfigError(std::string("opponent ") + e.what());
  }
  if (t.opponent.kind == PolicySpec::Kind::none && t.role == Role::goalkeeper)
    throw TrainConfigError(
        "opponent 'none': the goalkeeper task needs a striker to defend against");
  t.opponent.set_deterministic(cfg.opponent_deterministic);
  if (cfg.env_task == "auto")
    t.env_task = t.role == Role::striker && !t.opponent.has_agent() ? Task::striker : Task::game;
  else
    t.env_task = task_from_name(cfg.env_task);
  t.action_space = action_space_from_name(cfg.action_space);
  return t;
}

EnvConfig make_env_config(const TrainConfig& cfg) {
  EnvConfig e = cfg.table.empty() ? EnvConfig{} : load_config(cfg.table);
  const TrainSetup t = resolve_setup(cfg);
  e.task = t.env_task;
  e.action_space = t.action_space;
  e.action_bins = cfg.action_bins;
  e.goalkeeper_present = t.opponent.kind != PolicySpec::Kind::none;
  // F = gamma psi(s') - psi(s) must use the learner's gamma to keep the optimal policy
  e.reward.shaping_gamma = float(cfg.gamma);
  validate(e, cfg.table.empty() ? "default table" : cfg.table);
  return e;
}

AgentSpec make_agent_spec(const TrainConfig& cfg, const TrainSetup& setup, int obs_dim,
                          const std::vector<std::string>& channels) {
  AgentSpec spec;
  spec.role = role_name(setup.role);
  spec.channels = channels;
  spec.net.obs_dim = obs_dim;
  spec.net.head = setup.action_space == ActionSpace::continuous ? HeadKind::continuous
                                                                : HeadKind::multi_discrete;
  spec.net.nvec = {cfg.action_bins, cfg.action_bins};
  spec.net.action_dim = 2;
  spec.net.actor_layers = cfg.actor_layers;
  spec.net.critic_layers = cfg.critic_layers;
  spec.net.log_std_init = cfg.log_std_init;
  spec.ortho_init = cfg.ortho_init;
  spec.obs_norm = cfg.obs_norm;
  spec.obs_clip = cfg.obs_clip;
  spec.reward_norm = cfg.reward_norm;
  spec.reward_clip = cfg.reward_clip;
  spec.gamma = cfg.gamma;
  spec.num_envs = cfg.num_envs;
  return spec;
}

Trainer::Trainer(const TrainConfig& cfg, const std::optional<AgentCheckpoint>& opponent_ckpt,
                 const Demonstrations* demos, std::optional<Agent> init_agent,
                 const std::string& init_name)
    : cfg_(cfg) {
  init(opponent_ckpt, std::move(init_agent), init_name, true);
  if (!cfg_.pretrain.empty() && !demos)
    throw std::invalid_argument(fmt::format(
        "pretrain {}: the demonstrations were not loaded (the caller passes them)", cfg_.pretrain));
  if (demos) {
    check_demonstrations(*demos, agent(), cfg_.pretrain.empty() ? "demonstrations" : cfg_.pretrain);
    arena_->arena.execute([&] { pretrain_ = pretrain_agent(agent(), *demos, cfg_); });
  }
  runner_->reset(role() == Role::goalkeeper ? learner_->obs_slot(0) : nullptr,
                 role() == Role::striker ? learner_->obs_slot(0) : nullptr);
  learner_->first_observation(learner_->obs_slot(0));
}

Trainer::Trainer(const TrainConfig& cfg, const std::optional<AgentCheckpoint>& opponent_ckpt,
                 const AgentCheckpoint& resume)
    : cfg_(cfg) {
  if (resume.trainer_state_json.empty())
    throw std::invalid_argument(
        "resume checkpoint: it has no trainer state (an exported agent?); resume from a checkpoint "
        "written by foos train");
  init(opponent_ckpt, from_checkpoint(resume, "resume checkpoint"));
  restore_state(resume.trainer_state_json);
}

Trainer::~Trainer() = default;

void Trainer::init(const std::optional<AgentCheckpoint>& opponent_ckpt, std::optional<Agent> agent,
                   const std::string& source, bool weights_only) {
  setup_ = resolve_setup(cfg_);
  env_cfg_ = make_env_config(cfg_);
  const int E = cfg_.num_envs;
  const Role role = setup_.role, orole = other(role);
  env_ = std::make_unique<BatchEnv>(env_cfg_, E, cfg_.seed, cfg_.threads);
  arena_ = std::make_unique<ArenaHolder>(cfg_.threads);

  std::vector<std::string> channels;
  for (Channel c : env_cfg_.effective_channels()) channels.push_back(channel_name(c));
  const AgentSpec spec = make_agent_spec(cfg_, setup_, env_->obs_dim(role), channels);
  Agent fresh(spec, cfg_.seed);
  if (agent) {
    const AgentSpec& a = agent->spec();
    const char* differs = a.role != spec.role                             ? "role"
                          : a.net.obs_dim != spec.net.obs_dim             ? "observation size"
                          : a.net.head != spec.net.head                   ? "action_space"
                          : a.net.nvec != spec.net.nvec                   ? "action_bins"
                          : a.net.actor_layers != spec.net.actor_layers   ? "actor_layers"
                          : a.net.critic_layers != spec.net.critic_layers ? "critic_layers"
                          : a.obs_norm != spec.obs_norm                   ? "obs_norm"
                                                                          : nullptr;
    if (differs || agent->net.num_params() != fresh.net.num_params())
      throw std::invalid_argument(
          fmt::format("{}: its networks do not match the training config ({} differs)", source,
                      differs ? differs : "the parameter count"));
  }
  if (agent && weights_only) {
    // --init: the agent's networks and its normalisers' statistics in a fresh agent of this
    // config, so that the optimiser, the random stream, the counts and the return
    // normaliser's per-environment accumulators are this run's own
    fresh.net.params = agent->net.params;
    const RunningMeanStd& o = agent->obs_norm.stats();
    fresh.obs_norm.set_stats(o.mean(), o.var(), o.count());
    const RunningMeanStd& r = agent->ret_norm.stats();
    fresh.ret_norm.set_stats(r.mean(), r.var(), r.count());
    agent.reset();
  }
  learner_ =
      std::make_unique<Learner>(agent ? std::move(*agent) : std::move(fresh), role, 0, 0, cfg_);
  if (cfg_.record_obs_histograms) {
    obs_hist_ = std::make_unique<ObsHistograms>(spec.net.obs_dim);
    learner_->set_obs_histograms(obs_hist_.get());
  }
  PolicySpec opponent = setup_.opponent;
  if (opponent_ckpt) opponent.loaded = std::make_shared<const AgentCheckpoint>(*opponent_ckpt);
  opponent_ =
      make_policy(opponent, orole, env_cfg_, derive_seed(cfg_.seed, SeedUse::trainer_opponent));
  Match m(0, E);
  m.set(role, learner_->policy());
  m.set(other(role), opponent_.get());
  runner_ = std::make_unique<EpisodeRunner>(*env_, std::vector<Match>{m});
  collection_ = std::make_unique<Collection>(*runner_, std::vector<Learner*>{learner_.get()});
}

PpoMetrics Trainer::update() {
  PpoMetrics m;
  arena_->arena.execute([&] { m = learner_->update(); });
  return m;
}

RolloutReport Trainer::train_rollout() {
  const auto t0 = Clock::now();
  const CollectTiming ct = collection_->rollout(
      cfg_.n_steps_per_env, [&](const std::function<void(Learner&, int)>& f) { f(*learner_, 0); });
  const auto t1 = Clock::now();
  const PpoMetrics ppo = update();
  const auto t2 = Clock::now();
  agent().wall_s += seconds_between(t0, t2);
  RolloutReport r = rollout_report(*learner_, runner_->tally(0));
  r.ppo = ppo;
  r.sim_s = ct.sim_s, r.inference_s = ct.inference_s, r.update_s = seconds_between(t1, t2);
  r.wall_s = agent().wall_s;
  return r;
}

AgentCheckpoint Trainer::checkpoint() const {
  AgentCheckpoint c = to_checkpoint(agent(), train_config_to_json(cfg_), config_to_json(env_cfg_));
  c.trainer_state_json = save_state();
  return c;
}

// --- trainer state (JSON) ---------------------------------------------------------------

std::string Trainer::save_state() const {
  json j;
  j["format"] = "foos-trainer-state-1";
  j["num_envs"] = cfg_.num_envs;
  j["seed"] = cfg_.seed;
  json env;
  for (const StateField& f : env_->export_state())
    std::visit([&](const auto& lanes) { env[f.name] = lanes; }, f.lanes);
  j["env"] = env;
  j["ep_return"] = runner_->episode_returns(role());
  j["ep_return_opponent"] = runner_->episode_returns(other(role()));
  j["ep_steps"] = runner_->episode_steps();
  json w = json::array();
  for (const auto& [r, l] : learner_->window()) w.push_back({r, l});
  j["window"] = w;
  if (opponent_ && !opponent_->rng_state().empty()) j["opponent_rng"] = opponent_->rng_state();
  if (obs_hist_) j["obs_histograms"] = obs_hist_->to_json();
  if (learner_->self_imitation().enabled())
    j["self_imitation"] = learner_->self_imitation().state();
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
    const int E = cfg_.num_envs;
    if (j.at("num_envs").get<int>() != E || j.at("seed").get<uint64_t>() != cfg_.seed)
      throw std::invalid_argument(
          "trainer state: saved for a different num_envs or seed than the config");
    // the engine's fields, typed as the engine exports them
    std::vector<StateField> fields = env_->export_state();
    const json& env = j.at("env");
    for (StateField& f : fields) {
      if (!env.contains(f.name))
        throw std::invalid_argument(
            fmt::format("trainer state: no batch state field '{}'", f.name));
      std::visit([&](auto& lanes) { env.at(f.name).get_to(lanes); }, f.lanes);
    }
    env_->import_state(fields, "trainer state");
    std::vector<double>& ret = runner_->episode_returns(role());
    std::vector<double>& opp_ret = runner_->episode_returns(other(role()));
    std::vector<int32_t>& steps = runner_->episode_steps();
    ret = j.at("ep_return").get<std::vector<double>>();
    steps = j.at("ep_steps").get<std::vector<int32_t>>();
    // states before the runner kept the opponent's returns (never reported) have none
    opp_ret = j.contains("ep_return_opponent")
                  ? j.at("ep_return_opponent").get<std::vector<double>>()
                  : std::vector<double>(size_t(E), 0.0);
    if (int(ret.size()) != E || int(steps.size()) != E || int(opp_ret.size()) != E)
      throw std::invalid_argument("trainer state: episode accumulators do not match num_envs");
    std::deque<std::pair<double, double>> window;
    for (const auto& p : j.at("window"))
      window.emplace_back(p.at(0).get<double>(), p.at(1).get<double>());
    learner_->set_window(std::move(window));
    if (opponent_ && !opponent_->rng_state().empty())
      opponent_->set_rng_state(j.at("opponent_rng").get<std::vector<uint64_t>>());
    if (obs_hist_) {
      if (!j.contains("obs_histograms"))
        throw std::invalid_argument(
            "trainer state: no obs_histograms (the run was started without "
            "record_obs_histograms); resume it with record_obs_histograms false, or start a new "
            "run");
      *obs_hist_ = ObsHistograms::from_json(j.at("obs_histograms"), "trainer state obs_histograms");
      if (obs_hist_->dims != learner_->buffer().D)
        throw std::invalid_argument(
            "trainer state: obs_histograms do not match the observation size");
    }
    if (learner_->self_imitation().enabled()) {
      if (!j.contains("self_imitation"))
        throw std::invalid_argument(
            "trainer state: no self_imitation store (the run was started with sil_updates 0); "
            "resume it with sil_updates 0, or start a new run");
      learner_->self_imitation().restore(j.at("self_imitation"));
    }
  } catch (const json::exception& e) {
    throw std::invalid_argument(std::string("trainer state: ") + e.what());
  }
  // The current observations are a function of the restored state and the (restored)
  // normaliser statistics: rewrite them exactly as the last step did.
  env_->write_observations(role(), learner_->obs_slot(0));
  learner_->restore_observation(learner_->obs_slot(0));
  runner_->write_observations();
}

}  // namespace foos
