#include "rl/agents/agent_checkpoint.h"

#include <fmt/format.h>

#include <map>
#include <stdexcept>

#include "rl/config/train_config.h"

namespace foos {

namespace {

Tensor make_tensor(const ParamInfo& p, const float* src) {
  Tensor t;
  t.name = p.name;
  t.shape = p.shape;
  t.data.assign(src + p.offset, src + p.offset + p.size);
  return t;
}

NormalizerStats stats_of(const RunningMeanStd& r, bool enabled) {
  NormalizerStats s;
  s.enabled = enabled;
  if (enabled) {
    s.mean = r.mean();
    s.var = r.var();
    s.count = r.count();
  }
  return s;
}

[[noreturn]] void fail(const std::string& source, const std::string& what) {
  throw std::invalid_argument(fmt::format("{}: {}", source, what));
}

// The training config stored with the checkpoint (the defaults where it has none): the
// settings the weights do not show.
TrainConfig train_config_of(const AgentCheckpoint& c, const std::string& source) {
  TrainConfig tc;
  if (!c.train_config_json.empty()) {
    try {
      tc = parse_train_config(c.train_config_json, source + " (train_config_json)", tc);
    } catch (const TrainConfigError& e) {
      fail(source, e.what());
    }
  }
  return tc;
}

// The head from the action space and its nvec.
void set_head(const AgentCheckpoint& c, NetSpec& net, const std::string& source) {
  if (c.action_space == "multi_discrete") {
    net.head = HeadKind::multi_discrete;
    net.nvec.assign(c.action_nvec.begin(), c.action_nvec.end());
  } else if (c.action_space == "continuous") {
    net.head = HeadKind::continuous;
    if (c.action_nvec.size() != 1) fail(source, "a continuous agent's action_nvec must be {dims}");
    net.action_dim = c.action_nvec[0];
  } else {
    fail(source, "unknown action space '" + c.action_space + "'");
  }
}

// hidden widths from the weight shapes: <net>.<i>.weight is [out][in]; the last is the head
std::vector<int> hidden_widths(const std::map<std::string, const Tensor*>& by_name, const char* net,
                               const std::string& source) {
  std::vector<int> widths;
  for (int i = 0;; ++i) {
    auto it = by_name.find(fmt::format("{}.{}.weight", net, i));
    if (it == by_name.end()) break;
    if (it->second->shape.size() != 2)
      fail(source, fmt::format("{}.{}.weight is not a matrix", net, i));
    widths.push_back(it->second->shape[0]);
  }
  if (widths.empty()) fail(source, fmt::format("no {}.0.weight parameter", net));
  widths.pop_back();
  return widths;
}

// The agent the checkpoint describes: its observations, head and layers, its normalisers
// from the checkpoint and the rest from its training config.
AgentSpec spec_of(const AgentCheckpoint& c, const TrainConfig& tc, const std::string& source) {
  std::map<std::string, const Tensor*> by_name;
  for (const Tensor& t : c.params) by_name[t.name] = &t;
  AgentSpec spec;
  spec.role = c.role;
  spec.channels = c.channels;
  spec.net.obs_dim = c.obs_dim;
  set_head(c, spec.net, source);
  spec.net.actor_layers = hidden_widths(by_name, "actor", source);
  spec.net.critic_layers = hidden_widths(by_name, "critic", source);
  spec.ortho_init = tc.ortho_init;
  spec.obs_norm = c.obs_norm.enabled;
  spec.obs_clip = tc.obs_clip;
  spec.reward_norm = c.ret_norm.enabled;
  spec.reward_clip = tc.reward_clip;
  spec.gamma = tc.gamma;
  spec.num_envs = c.ret_norm.enabled ? int(c.ret_running.size()) : tc.num_envs;
  if (spec.num_envs < 1) fail(source, "return normaliser enabled but ret_running is empty");
  return spec;
}

// Copies the tensors of `src` (params or an Adam moment) into `dst` at the offsets of the
// net's layout, matched by name and checked against its shapes.
void fill(const std::vector<Tensor>& src, const std::vector<ParamInfo>& layout,
          AlignedVector<float>& dst, const char* what, const std::string& source) {
  std::map<std::string, const Tensor*> m;
  for (const Tensor& t : src) m[t.name] = &t;
  for (const ParamInfo& p : layout) {
    auto it = m.find(p.name);
    if (it == m.end()) fail(source, fmt::format("{} has no tensor '{}'", what, p.name));
    if (it->second->shape != p.shape || std::ptrdiff_t(it->second->data.size()) != p.size)
      fail(source, fmt::format("{} tensor '{}' has the wrong shape", what, p.name));
    std::copy(it->second->data.begin(), it->second->data.end(), dst.begin() + p.offset);
  }
}

// The weights and the Adam moments.
void restore_tensors(const AgentCheckpoint& c, Agent& a, const std::string& source) {
  const auto layout = a.net.layout();
  if (layout.size() != c.params.size() || c.adam_m.size() != c.params.size() ||
      c.adam_v.size() != c.params.size())
    fail(source,
         fmt::format(
             "expected {} parameter tensors (and Adam moments) for this architecture, got {}",
             layout.size(), c.params.size()));
  fill(c.params, layout, a.net.params, "params", source);
  fill(c.adam_m, layout, a.adam.m(), "adam_m", source);
  fill(c.adam_v, layout, a.adam.v(), "adam_v", source);
}

// The optimiser's step, the normalisers, the RNG and the counters.
void restore_state(const AgentCheckpoint& c, Agent& a, const std::string& source) {
  a.adam.set_steps(c.adam_step);
  try {
    if (c.obs_norm.enabled) a.obs_norm.set_stats(c.obs_norm.mean, c.obs_norm.var, c.obs_norm.count);
    if (c.ret_norm.enabled) {
      a.ret_norm.set_stats(c.ret_norm.mean, c.ret_norm.var, c.ret_norm.count);
      a.ret_norm.running() = c.ret_running;
    }
    if (!c.rng_state.empty()) a.rng.set_state(c.rng_state);
  } catch (const std::invalid_argument& e) {
    fail(source, e.what());
  }
  a.samples = c.samples;
  a.rollouts = c.rollouts;
  a.updates = c.updates;
  a.wall_s = c.wall_s;
}

}  // namespace

AgentCheckpoint checkpoint_header(const Agent& agent) {
  const AgentSpec& spec = agent.spec();
  AgentCheckpoint c;
  c.role = spec.role;
  c.channels = spec.channels;
  c.obs_dim = spec.net.obs_dim;
  c.action_space = agent.action_space_name();
  if (spec.net.head == HeadKind::multi_discrete)
    c.action_nvec.assign(spec.net.nvec.begin(), spec.net.nvec.end());
  else
    c.action_nvec = {spec.net.action_dim};
  return c;
}

AgentCheckpoint to_checkpoint(const Agent& agent, const std::string& train_config_json,
                              const std::string& table_config_json) {
  AgentCheckpoint c = checkpoint_header(agent);
  for (const ParamInfo& p : agent.net.layout()) {
    c.params.push_back(make_tensor(p, agent.net.params.data()));
    c.adam_m.push_back(make_tensor(p, agent.adam.m().data()));
    c.adam_v.push_back(make_tensor(p, agent.adam.v().data()));
  }
  c.adam_step = agent.adam.steps();
  c.obs_norm = stats_of(agent.obs_norm.stats(), agent.obs_norm.enabled());
  c.ret_norm = stats_of(agent.ret_norm.stats(), agent.ret_norm.enabled());
  if (agent.ret_norm.enabled()) c.ret_running = agent.ret_norm.running();
  c.rng_state = agent.rng.state();
  c.samples = agent.samples;
  c.rollouts = agent.rollouts;
  c.updates = agent.updates;
  c.wall_s = agent.wall_s;
  c.train_config_json = train_config_json;
  c.table_config_json = table_config_json;
  return c;
}

Agent from_checkpoint(const AgentCheckpoint& c, const std::string& source) {
  const TrainConfig tc = train_config_of(c, source);
  const AgentSpec spec = spec_of(c, tc, source);
  Agent a;
  try {
    a = Agent(spec, 0);
  } catch (const std::invalid_argument& e) {
    fail(source, e.what());
  }
  restore_tensors(c, a, source);
  restore_state(c, a, source);
  return a;
}

}  // namespace foos
