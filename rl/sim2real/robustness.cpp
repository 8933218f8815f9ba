#include "rl/sim2real/robustness.h"

#include <fmt/format.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <map>
#include <memory>
#include <set>
#include <stdexcept>

#include "engine/randomize.h"
#include "rl/agents/episode_runner.h"
#include "rl/agents/play.h"
#include "rl/agents/policy_spec.h"
#include "rl/agents/stats.h"

namespace foos {

using json = nlohmann::json;

namespace {

// The sensors an axis can sweep, with their key limits (engine/table.cpp's keys).
struct SensorAxis {
  const char* name;
  DrawRange SensorDesc::*member;
  bool integers;
  double hi;
};
const SensorAxis kSensorAxes[] = {
    {"observation_latency", &SensorDesc::observation_latency, true, kMaxLatency},
    {"action_latency", &SensorDesc::action_latency, true, kMaxLatency},
    {"position_noise", &SensorDesc::position_noise, false, 0.1},
    {"frame_drop", &SensorDesc::frame_drop, false, 0.9},
    {"velocity_noise", &SensorDesc::velocity_noise, false, 10},
};

}  // namespace

const std::vector<std::string>& sensor_axis_names() {
  static const std::vector<std::string> names = [] {
    std::vector<std::string> n;
    for (const SensorAxis& s : kSensorAxes) n.push_back(s.name);
    return n;
  }();
  return names;
}

std::vector<double> RobustnessAxis::values(int n) const {
  double span = double(range.hi) - double(range.lo);
  if (span <= 0) span = integers ? 2.0 : std::max(0.2 * std::fabs(nominal), 1e-3);
  const double a = std::max(lo, double(range.lo) - 0.5 * span);
  const double b = std::min(hi, double(range.hi) + 0.5 * span);
  std::vector<double> v;
  for (int i = 0; i < n; ++i) {
    double x = n == 1 ? 0.5 * (a + b) : a + (b - a) * i / (n - 1);
    if (integers) x = std::round(x);
    if (v.empty() || x != v.back()) v.push_back(x);
  }
  return v;
}

std::vector<RobustnessAxis> robustness_axes(const EnvConfig& cfg,
                                            const std::vector<std::string>& names) {
  std::vector<RobustnessAxis> all;
  const RandomizeDesc defaults = RandomizeDesc::real_table();
  for (int k = 0; k < kNumRandomParams; ++k) {
    RobustnessAxis a;
    a.name = random_param_name(RandomParam(k));
    a.index = k;
    a.nominal = cfg.table.*random_param_member(RandomParam(k));
    a.randomized = cfg.randomize.on[k];
    a.range = a.randomized ? cfg.randomize.range[k] : defaults.range[k];
    std::tie(a.lo, a.hi) = random_param_limits(RandomParam(k));  // no setting leaves them
    all.push_back(a);
  }
  const SensorDesc camera = SensorDesc::camera();
  for (size_t k = 0; k < std::size(kSensorAxes); ++k) {
    const SensorAxis& s = kSensorAxes[k];
    RobustnessAxis a;
    a.name = s.name;
    a.sensor = true;
    a.index = int(k);
    a.integers = s.integers;
    a.hi = s.hi;
    const DrawRange& mine = cfg.sensors.*s.member;
    a.randomized = !(mine == DrawRange{});
    a.range = a.randomized ? mine : camera.*s.member;
    if (std::string(s.name) == "velocity_noise" && !a.randomized) continue;  // not by default
    all.push_back(a);
  }
  if (names.empty()) return all;
  std::vector<RobustnessAxis> chosen;
  for (const std::string& n : names) {
    for (const RobustnessAxis& c : chosen)
      if (c.name == n)
        throw std::invalid_argument(fmt::format("--params: '{}' is named twice; name it once", n));
    auto it = std::find_if(all.begin(), all.end(), [&](const auto& a) { return a.name == n; });
    if (it == all.end()) {
      std::string known;
      for (const auto& a : all) known += (known.empty() ? "" : ", ") + a.name;
      if (n == "velocity_noise") known += ", velocity_noise";
      if (n != "velocity_noise")
        throw std::invalid_argument(
            fmt::format("--params: unknown parameter '{}'; use some of {}", n, known));
      RobustnessAxis a;  // asked for by name
      a.name = n, a.sensor = true, a.index = int(std::size(kSensorAxes)) - 1, a.hi = 10;
      a.range = {0.0f, 0.1f};
      chosen.push_back(a);
      continue;
    }
    chosen.push_back(*it);
  }
  return chosen;
}

void set_axis(EnvConfig& cfg, const RobustnessAxis& a, double v) {
  const DrawRange fixed{float(v), float(v)};
  if (a.sensor) {
    cfg.sensors.*kSensorAxes[a.index].member = fixed;
  } else {
    cfg.randomize.on[a.index] = true;
    cfg.randomize.range[a.index] = fixed;
  }
}

namespace {

struct Rate {
  long episodes = 0, goals = 0;
  double rate = 0, lo = 0, hi = 0;
  // per environment: 1 if its counted episode ended in a goal. Environment i plays the same
  // spawn with the same seeds at every setting, so these pair across settings.
  std::vector<uint8_t> scored;
  json to_json() const {
    return {{"rate", rate}, {"ci95", {lo, hi}}, {"episodes", episodes}, {"goals", goals}};
  }
};

// What the agent keeps of its nominal rate at a setting, from the paired episodes: a striker
// keeps rate / nominal, a keeper nominal / rate (its conceded rate kept down), with the
// paired interval of stats.h; the verdict against the target: `meets` (the whole interval at
// or above it), `misses` (the whole interval below it) or `undecided` (more episodes decide).
json kept_share(const Rate& base, const Rate& r, bool higher_is_better, double target) {
  long both = 0, base_only = 0, setting_only = 0;
  for (size_t i = 0; i < r.scored.size(); ++i) {
    both += base.scored[i] && r.scored[i];
    base_only += base.scored[i] && !r.scored[i];
    setting_only += !base.scored[i] && r.scored[i];
  }
  const PairedRatio k = higher_is_better ? paired_ratio_interval(both, setting_only, base_only)
                                         : paired_ratio_interval(both, base_only, setting_only);
  const char* verdict = k.lo >= target ? "meets" : k.hi < target ? "misses" : "undecided";
  return {{"kept", k.ratio},
          {"kept_ci95", {k.lo, k.hi}},
          {"paired", {{"both", both}, {"nominal_only", base_only}, {"setting_only", setting_only}}},
          {"verdict", verdict}};
}

// Plays one setting: opt.episodes environments, one counted episode each.
class Evaluator {
 public:
  Evaluator(const RobustnessOptions& opt, Role role, PolicySpec agent, PolicySpec opponent)
      : opt_(opt), role_(role), agent_(std::move(agent)), opponent_(std::move(opponent)) {}

  Rate play(const EnvConfig& cfg) const {
    std::unique_ptr<Policy> mine = make_policy(agent_, role_, cfg, opt_.seed);
    std::unique_ptr<Policy> theirs = make_policy(opponent_, other(role_), cfg, opt_.seed);
    const int envs = int(opt_.episodes);
    BatchEnv env(cfg, envs, opt_.seed, opt_.threads);
    RunnerOptions ro;
    ro.episodes_per_env = 1;
    EpisodeRunner runner(
        env, {Match(0, envs).set(role_, mine.get()).set(other(role_), theirs.get())}, ro);
    runner.write_observations();
    Rate r;
    r.scored.assign(size_t(envs), 0);
    while (!runner.quota_met()) {
      runner.play_step();
      for (const EndedEpisode& e : runner.ended())
        r.scored[size_t(e.env)] = (e.events & kEventGoal) != 0;
    }
    const EpisodeTally& t = runner.tally(0);
    r.episodes = long(t.episodes);
    r.goals = long(t.goals);
    r.rate = t.goal_rate();
    wilson_interval(r.goals, r.episodes, &r.lo, &r.hi);
    return r;
  }

 private:
  const RobustnessOptions& opt_;
  Role role_;
  PolicySpec agent_, opponent_;
};

std::vector<std::string> split(const std::string& s, char sep) {
  std::vector<std::string> out;
  size_t start = 0;
  while (start <= s.size()) {
    const size_t end = std::min(s.find(sep, start), s.size());
    if (end > start) out.push_back(s.substr(start, end - start));
    start = end + 1;
  }
  return out;
}

}  // namespace

json run_robustness(const RobustnessOptions& o, const RobustnessProgress& progress) {
  if (o.episodes < 1) throw std::invalid_argument("--episodes must be at least 1");
  if (o.points < 2 || o.grid < 2)
    throw std::invalid_argument("--points and --grid must be at least 2");
  if (!(o.target > 0 && o.target <= 10))
    throw std::invalid_argument(
        fmt::format("--target {}: give the share of the nominal rate to keep, in (0, 10], e.g. "
                    "0.9",
                    o.target));
  const auto t0 = std::chrono::steady_clock::now();
  PolicySpec agent = parse_policy_spec(o.agent);
  if (agent.kind == PolicySpec::Kind::none)
    throw std::invalid_argument(
        "AGENT 'none' plays no rod; give the agent.ckpt of foos train, a league agent, or a "
        "scripted policy (tracker, idle, random, a mixture) with --role");
  if (!o.role.empty() && o.role != "striker" && o.role != "goalkeeper")
    throw std::invalid_argument(fmt::format("--role '{}': give striker or goalkeeper", o.role));
  Role role = Role::striker;
  if (agent.is_agent()) {
    agent.load_checkpoint("AGENT");
    role = role_from_name(agent.loaded->role);
    if (!o.role.empty() && o.role != agent.loaded->role)
      throw std::invalid_argument(
          fmt::format("--role {}: AGENT {} is a {}; a checkpoint plays its own rod, drop --role",
                      o.role, o.agent, agent.loaded->role));
  } else {
    if (o.role.empty())
      throw std::invalid_argument(fmt::format(
          "AGENT '{}' is a scripted policy: give --role striker or --role goalkeeper, the rod "
          "it plays",
          o.agent));
    role = role_from_name(o.role);
  }
  PolicySpec opponent = parse_policy_spec(o.opponent);
  if (opponent.kind == PolicySpec::Kind::none)
    throw std::invalid_argument(
        "--opponent none: the map needs an opponent rod "
        "(idle, random, tracker, a mixture or a checkpoint)");
  opponent.load_checkpoint("--opponent");

  // the agent's table (or --config) with its channels and action space
  PlayOptions po;
  po.config = o.config;
  if (!agent.is_agent()) po.task = "game";  // scripted against the other rod: the game
  (role == Role::striker ? po.striker : po.goalkeeper) = o.agent;
  (role == Role::striker ? po.goalkeeper : po.striker) = o.opponent;
  const EnvConfig trained = play_env_config(po);
  const std::vector<RobustnessAxis> axes = robustness_axes(trained, o.params);
  for (const RobustnessAxis& a : axes)
    if (a.name == "velocity_noise" && trained.sensors.velocity == VelocityEstimate::difference)
      throw std::invalid_argument(
          "--params velocity_noise: the agent sees the velocity from camera frames "
          "(sensors.velocity difference), which velocity_noise does not touch; sweep "
          "position_noise instead");
  // each setting: the nominal table, perfect sensors (the velocity as the agent saw it),
  // the striker's spawns in the game (the shots a keeper must stop)
  EnvConfig nominal = trained;
  nominal.randomize = RandomizeDesc{};
  nominal.sensors = SensorDesc{};
  nominal.sensors.velocity = trained.sensors.velocity;
  if (nominal.task == Task::game) nominal.table.game_spawns = GameSpawns::striker;

  std::vector<std::pair<int, int>> pairs;
  bool auto_pairs = false;
  if (o.pairs == "all") {
    for (size_t a = 0; a < axes.size(); ++a)
      for (size_t b = a + 1; b < axes.size(); ++b) pairs.push_back({int(a), int(b)});
  } else if (o.pairs == "auto") {
    auto_pairs = true;
  } else if (o.pairs != "none") {
    for (const std::string& p : split(o.pairs, ',')) {
      const std::vector<std::string> ab = split(p, ':');
      auto find = [&](const std::string& n) {
        for (size_t i = 0; i < axes.size(); ++i)
          if (axes[i].name == n) return int(i);
        throw std::invalid_argument(
            fmt::format("--pairs: '{}' names '{}', which is not among the parameters swept; give "
                        "auto, all, none or NAME:NAME,... of the swept parameters",
                        p, n));
      };
      if (ab.size() != 2 || ab[0] == ab[1])
        throw std::invalid_argument(
            fmt::format("--pairs: '{}' is not a pair; give auto, all, none or NAME:NAME,...", p));
      pairs.push_back({find(ab[0]), find(ab[1])});
    }
  }

  const int kAutoPairs = 4;  // the most sensitive parameters: 6 pairs
  long total = 1;
  for (const auto& a : axes) total += long(a.values(o.points).size());
  auto pair_settings = [&](const std::pair<int, int>& p) {
    return long(axes[p.first].values(o.grid).size() * axes[p.second].values(o.grid).size());
  };
  for (const auto& p : pairs) total += pair_settings(p);
  if (auto_pairs) total += 6L * o.grid * o.grid;  // an estimate until the singles are in
  long done = 0;
  auto tick = [&] {
    ++done;
    if (progress) progress(done, std::max(total, done));
  };

  const Evaluator eval(o, role, agent, opponent);
  const bool higher_is_better = role == Role::striker;
  const Rate base = eval.play(nominal);
  tick();
  json singles = json::array();
  std::vector<double> sensitivity;
  json meets = json::array(), misses = json::array(), undecided = json::array();
  for (const RobustnessAxis& a : axes) {
    json points = json::array();
    double worst = 0;
    for (double v : a.values(o.points)) {
      EnvConfig cfg = nominal;
      set_axis(cfg, a, v);
      const Rate r = eval.play(cfg);
      json p = r.to_json();
      p["value"] = v;
      p["inside_range"] = a.inside(v);
      p.update(kept_share(base, r, higher_is_better, o.target));
      if (a.inside(v)) {
        const std::string setting = fmt::format("{}={:.4g}", a.name, v);
        const std::string verdict = p["verdict"];
        (verdict == "meets" ? meets : verdict == "misses" ? misses : undecided).push_back(setting);
      }
      points.push_back(p);
      worst = std::max(worst, std::fabs(r.rate - base.rate));
      tick();
    }
    sensitivity.push_back(worst);
    singles.push_back({{"param", a.name},
                       {"key", (a.sensor ? "sensors." : "randomize.") + a.name},
                       {"unit", a.sensor ? (a.integers                   ? "steps"
                                            : a.name == "position_noise" ? "m"
                                            : a.name == "frame_drop"     ? "-"
                                                                         : "m/s")
                                         : random_param_unit(RandomParam(a.index))},
                       {"nominal", a.nominal},
                       {"range", {a.range.lo, a.range.hi}},
                       {"randomized_in_config", a.randomized},
                       {"points", points}});
  }
  if (auto_pairs) {
    std::vector<int> order(axes.size());
    for (size_t i = 0; i < order.size(); ++i) order[i] = int(i);
    std::stable_sort(order.begin(), order.end(),
                     [&](int a, int b) { return sensitivity[a] > sensitivity[b]; });
    order.resize(std::min<size_t>(order.size(), kAutoPairs));
    std::sort(order.begin(), order.end());
    for (size_t a = 0; a < order.size(); ++a)
      for (size_t b = a + 1; b < order.size(); ++b) pairs.push_back({order[a], order[b]});
    total = done;
    for (const auto& p : pairs) total += pair_settings(p);
  }
  json pair_maps = json::array();
  for (const auto& [ia, ib] : pairs) {
    const RobustnessAxis &a = axes[ia], &b = axes[ib];
    const std::vector<double> xs = a.values(o.grid), ys = b.values(o.grid);
    json rate = json::array(), lo = json::array(), hi = json::array();
    for (double y : ys) {
      json rr = json::array(), rl = json::array(), rh = json::array();
      for (double x : xs) {
        EnvConfig cfg = nominal;
        set_axis(cfg, a, x);
        set_axis(cfg, b, y);
        const Rate r = eval.play(cfg);
        rr.push_back(r.rate), rl.push_back(r.lo), rh.push_back(r.hi);
        tick();
      }
      rate.push_back(rr), lo.push_back(rl), hi.push_back(rh);
    }
    pair_maps.push_back({{"params", {a.name, b.name}},
                         {"x", xs},
                         {"y", ys},
                         {"x_range", {a.range.lo, a.range.hi}},
                         {"y_range", {b.range.lo, b.range.hi}},
                         {"rate", rate},
                         {"ci95_lo", lo},
                         {"ci95_hi", hi}});
  }
  // the worst setting inside the ranges, one parameter at a time: the least it keeps of its
  // nominal rate (kept_share, the same ratio as the verdicts')
  json worst;
  double worst_kept = HUGE_VAL;
  for (const json& s : singles)
    for (const json& p : s["points"]) {
      if (!p["inside_range"].get<bool>()) continue;
      const double kept = p["kept"].get<double>();
      if (kept < worst_kept)
        worst_kept = kept, worst = {{"param", s["param"]},
                                    {"value", p["value"]},
                                    {"rate", p["rate"]},
                                    {"ratio", kept},
                                    {"kept_ci95", p["kept_ci95"]}};
    }
  const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return {{"agent", o.agent},
          {"role", role_name(role)},
          {"opponent", o.opponent},
          {"metric", role == Role::striker ? "goal_rate" : "conceded_rate"},
          {"task", task_name(nominal.task)},
          {"episodes_per_setting", o.episodes},
          {"seed", o.seed},
          {"settings", done},
          {"nominal", base.to_json()},
          {"singles", singles},
          {"pairs", pair_maps},
          {"worst_inside_ranges", worst},
          {"target", o.target},
          {"against_target", {{"meets", meets}, {"misses", misses}, {"undecided", undecided}}},
          {"wall_s", wall}};
}

}  // namespace foos
