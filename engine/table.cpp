#include "engine/table.h"

#include <fmt/format.h>

#include <cmath>
#include <cstdlib>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>
#include <set>
#include <sstream>

#include "engine/config_schema.h"
#include "engine/randomize.h"

namespace foos {

namespace {

const char* kRoleNames[] = {"goalkeeper", "striker"};
const char* kTaskNames[] = {"striker", "game"};
const char* kActionSpaceNames[] = {"multi_discrete", "continuous"};
const char* kTerminalShapingNames[] = {"paper", "invariant"};
const char* kGameSpawnNames[] = {"alternate", "striker", "goalkeeper"};
const char* kChannelNames[] = {"own_rod",  "player_positions", "ball",  "contact",
                               "in_range", "opponent",         "motors"};

template <size_t N>
int index_of(const char* (&names)[N], const std::string& s) {
  for (size_t i = 0; i < N; ++i)
    if (s == names[i]) return int(i);
  return -1;
}

template <size_t N>
std::string joined(const char* (&names)[N]) {
  std::string r;
  for (size_t i = 0; i < N; ++i) r += (i ? ", " : "") + std::string(names[i]);
  return r;
}

template <size_t N>
std::vector<std::string> name_list(const char* (&names)[N]) {
  return std::vector<std::string>(names, names + N);
}

using Schema = ConfigSchema<EnvConfig>;
using json = nlohmann::json;

constexpr double kAny = 1e30;

// A rod: its axis, travel and figures (rods.goalkeeper.*, rods.striker.*).
ConfigSchema<RodDesc> rod_schema(const std::string& which) {
  ConfigSchema<RodDesc> r;
  r.number("x", &RodDesc::x, Range::any(), "m",
           "rod axis along the table, between the goal line and the centre line");
  r.number("travel", &RodDesc::travel, Range::any(), "m",
           "largest lateral offset from the centred position");
  r.list("figures", &RodDesc::figure_offsets, -kAny, kAny, "m",
         which + ": z of each figure when the rod is centred; 1 to 5 figures");
  return r;
}

using T = TableDesc;

// The table's shape, its rods and its ball.
void add_geometry_keys(ConfigSchema<T>& s) {
  s.number("geometry.field_length", &T::field_length, 0.3, 5, "m", "goal line to goal line")
      .number("geometry.field_width", &T::field_width, 0.1, 3, "m", "side wall to side wall")
      .number("geometry.goal_width", &T::goal_width, 0.01, 3, "m", "goal mouth width")
      .number("geometry.goal_height", &T::goal_height, 0.01, 1, "m",
              "crossbar height above the field")
      .number("geometry.rod_height", &T::rod_height, 0.01, 1, "m", "rod axis above the field")
      .number("geometry.figure_reach", &T::figure_reach, 0.01, 1, "m",
              "rod axis to the tip of a figure's foot")
      .number("geometry.figure_radius", &T::figure_radius, 0.001, 0.1, "m",
              "capsule radius of a figure")
      .number("geometry.ramp_height", &T::ramp_height, 0, 0.1, "m",
              "corner ramp height at the corner (0: no ramps)")
      .number("geometry.ramp_length", &T::ramp_length, 0.001, 0.5, "m",
              "corner ramp extent along the corner diagonal")
      .number("geometry.wall_height", &T::wall_height, 0.05, 1, "m",
              "wall height; the table volume's ceiling");
  s.nest("rods.goalkeeper.", rod_schema("the goalkeeper"),
         [](T& t) -> RodDesc& { return t.goalkeeper; });
  s.nest("rods.striker.", rod_schema("the striker"), [](T& t) -> RodDesc& { return t.striker; });
  s.number("ball.radius", &T::ball_radius, 0.001, 0.2, "m", "ball radius")
      .number("ball.mass", &T::ball_mass, 1e-4, 10, "kg", "ball mass (solid sphere)")
      .number("ball.gravity", &T::gravity, 0, 100, "m/s^2", "gravitational acceleration");
}

// What the ball's contacts and motion lose, and how the rods are driven.
void add_material_and_motor_keys(ConfigSchema<T>& s) {
  s.number("materials.field_friction", &T::field_friction, 0, 5, "-",
           "ball-field sliding friction coefficient")
      .number("materials.field_static_friction", &T::field_static_friction, 0, 5, "-",
              "ball-field static friction coefficient")
      .number("materials.rolling_deceleration", &T::rolling_deceleration, 0, 50, "m/s^2",
              "rolling resistance of a free ball")
      .number("materials.spin_damping", &T::spin_damping, 0, 1000, "1/s",
              "decay rate of spin about the vertical while on the field")
      .number("materials.linear_damping", &T::linear_damping, 0, 100, "1/s",
              "air drag on the ball's velocity")
      .number("materials.wall_restitution", &T::wall_restitution, 0, 1, "-",
              "ball-wall coefficient of restitution")
      .number("materials.wall_friction", &T::wall_friction, 0, 5, "-",
              "ball-wall friction coefficient")
      .number("materials.figure_restitution", &T::figure_restitution, 0, 1, "-",
              "ball-figure coefficient of restitution")
      .number("materials.figure_friction", &T::figure_friction, 0, 5, "-",
              "ball-figure friction coefficient")
      .number("materials.restitution_threshold", &T::restitution_threshold, 0, 10, "m/s",
              "slower impacts do not bounce");
  s.number("motors.lateral_speed", &T::lateral_speed, 0.01, 100, "m/s",
           "lateral speed limit (command 1)")
      .number("motors.lateral_accel", &T::lateral_accel, 0.01, 1e5, "m/s^2",
              "lateral acceleration limit")
      .number("motors.angular_speed", &T::angular_speed, 0.01, 1e4, "rad/s",
              "angular speed limit (command 1)")
      .number("motors.angular_accel", &T::angular_accel, 0.01, 1e7, "rad/s^2",
              "angular acceleration limit");
}

// The step, the episode rules and the observation encoding.
void add_simulation_and_episode_keys(ConfigSchema<T>& s) {
  s.number("simulation.control_hz", &T::control_hz, 1, 10000, "1/s", "agent steps per second")
      .integer("simulation.substeps", &T::substeps, 1, 256, "physics sub-steps per agent step", "-")
      .integer("simulation.solver_iterations", &T::solver_iterations, 1, 64,
               "sequential-impulse iterations per sub-step", "-")
      .number("simulation.contact_slop", &T::contact_slop, 0, 0.01, "m",
              "penetration allowed before position correction")
      .number("simulation.contact_baumgarte", &T::contact_baumgarte, 0, 1, "-",
              "fraction of penetration removed per sub-step");
  s.number("episode.time_limit", &T::time_limit, 0.02, 3600, "s",
           "episode truncation time (bootstrapped)")
      .number("episode.rest_speed", &T::rest_speed, 0, 10, "m/s",
              "ball speed below which it counts as at rest")
      .number("episode.rest_time", &T::rest_time, 0, 3600, "s",
              "time at rest out of reach that ends the episode");
  // the lines of the episode rules, each a length in [0, 1] m
  struct Line {
    const char* key;
    float T::*member;
    const char* doc;
  };
  for (const Line& l : {Line{"episode.behind_margin", &T::behind_margin,
                             "ball centre this far past the striker rod is behind the striker"},
                        Line{"episode.striker_spawn_distance", &T::striker_spawn_distance,
                             "spawn line distance in front of the striker rod"},
                        Line{"episode.striker_spawn_half_length", &T::striker_spawn_half_length,
                             "half length of the spawn line at each striker figure"},
                        Line{"episode.goalkeeper_spawn_distance", &T::goalkeeper_spawn_distance,
                             "spawn line distance in front of the goalkeeper rod"}})
    s.number(l.key, l.member, 0, 1, "m", l.doc);
  s.boolean("episode.goalkeeper_spawn_reach", &T::goalkeeper_spawn_reach,
            "`true`: the goalkeeper's spawn line spans the keeper's reach (travel + the "
            "outermost figure's offset: 0.128 m), so the keeper can play every ball spawned "
            "there; `false`: `goalkeeper_spawn_half_width`")
      .number("episode.goalkeeper_spawn_half_width", &T::goalkeeper_spawn_half_width, 0, 1, "m",
              "half length of the goalkeeper's spawn line when `goalkeeper_spawn_reach` is "
              "`false`")
      .enumeration("episode.game_spawns", &T::game_spawns, name_list(kGameSpawnNames),
                   "where the game's episodes start: `alternate` (Fig. 9: even episodes in front "
                   "of the striker, odd ones in front of the goalkeeper), `striker` or "
                   "`goalkeeper` (every episode on that side: an evaluation per spawn class)")
      .number("episode.possession_limit", &T::possession_limit, 0, 3600, "s",
              "a rod that keeps the ball within its reach this long fouls and the episode ends "
              "(ITSF: 15 s; 0: no rule, the paper)");
  s.number("observation.ball_velocity_clip", &T::ball_velocity_clip, 0.01, 1000, "m/s",
           "ball velocity clip before scaling to [-1, 1]");
}

// The physical table: geometry, ball, materials, motors, simulation, episode rules and the
// observation encoding.
ConfigSchema<TableDesc> table_schema() {
  return schema_of_groups<T>(add_geometry_keys, add_material_and_motor_keys,
                             add_simulation_and_episode_keys);
}

// The game's rewards (reward.*).
ConfigSchema<RewardDesc> reward_schema() {
  using R = RewardDesc;
  ConfigSchema<R> s;
  s.number("goal", &R::goal, Range::any(), "-", "striker's reward for a goal (paper eq. 5)")
      .number("behind_striker", &R::behind_striker, Range::any(), "-",
              "striker's reward when the ball gets behind it")
      .number("shaping_gamma", &R::shaping_gamma, 0, 1, "-",
              "gamma of the shaping F = gamma psi(s') - psi(s); foos train sets it to the PPO "
              "gamma")
      .number("psi_z_slope", &R::psi_z_slope, 0, 100, "-",
              "slope of psi_z = min(-k |Z| + k, 1) (paper eq. 3: 1.36)")
      .number("striker_foul", &R::striker_foul, Range::any(), "-",
              "striker's reward when the striker rod breaks the possession rule")
      .number("goalkeeper_foul", &R::goalkeeper_foul, Range::any(), "-",
              "striker's reward when the goalkeeper rod breaks the possession rule")
      .enumeration("terminal_shaping", &R::terminal_shaping, name_list(kTerminalShapingNames),
                   "the last step's reward: `paper` (eq. 5: a goal, a ball behind the striker "
                   "or a foul pays its reward in place of F, a stop pays F) or `invariant` "
                   "(psi of a terminal state is 0: the event's reward - psi(s), so the "
                   "discounted return is the events' minus psi(s_0); docs/engine.md)");
  return s;
}

// The observation channels by name (observation.channels).
ConfigKey<EnvConfig> channels_key() {
  return {"observation.channels",
          "an array of names",
          joined(kChannelNames),
          "",
          "channel groups in order: `own_rod` (4), `player_positions` (one per figure), `ball` "
          "(4), `contact` (1), `in_range` (1), `opponent` (4), `motors` (4: the episode's servo "
          "limits, lateral and angular speed and acceleration, each over the table's minus 1; "
          "docs/sim-to-real.md); empty: the paper's final space, `own_rod, player_positions, "
          "ball`, plus `opponent` in the game",
          [](const json& v, EnvConfig& c) -> std::string {
            if (!v.is_array()) return "must be an array of channel names, got " + v.dump();
            std::vector<Channel> out;
            for (size_t i = 0; i < v.size(); ++i) {
              const int ci =
                  v[i].is_string() ? index_of(kChannelNames, v[i].get<std::string>()) : -1;
              if (ci < 0)
                return fmt::format("[{}] must be one of {}, got {}", i, joined(kChannelNames),
                                   v[i].dump());
              out.push_back(Channel(ci));
            }
            c.channels = std::move(out);
            return "";
          },
          [](const EnvConfig& c) -> json {
            json a = json::array();
            for (Channel x : c.channels) a.push_back(kChannelNames[int(x)]);
            return a;
          },
          nullptr};
}

// A parameter drawn per episode: a number (that value) or [lo, hi]. A `randomize` key
// (`on` given) also takes [], the table's own value; that is its default.
ConfigKey<EnvConfig> interval_key(std::string name, std::function<DrawRange&(EnvConfig&)> field,
                                  std::function<bool&(EnvConfig&)> on, Range range, bool integers,
                                  std::string unit, std::string doc) {
  const std::string what = integers ? "an integer" : "a number";
  auto ok = [range, integers](const json& v) {
    return v.is_number() && range.has(v.get<double>()) &&
           (!integers || v.get<double>() == std::floor(v.get<double>()));
  };
  auto read = [=](const json& v, EnvConfig& c) -> std::string {
    const std::string form = fmt::format("must be {} in {}, or [lo, hi] with lo <= hi{}", what,
                                         range.text(), on ? ", or []" : "");
    DrawRange x;
    if (v.is_array() && v.empty() && on) {
      on(c) = false;
      field(c) = {};
      return "";
    }
    if (ok(v)) {
      x = {v.get<float>(), v.get<float>()};
    } else if (v.is_array() && v.size() == 2 && ok(v[0]) && ok(v[1]) &&
               v[0].get<double>() <= v[1].get<double>()) {
      x = {v[0].get<float>(), v[1].get<float>()};
    } else {
      return form + ", got " + v.dump();
    }
    field(c) = x;
    if (on) on(c) = true;
    return "";
  };
  auto write = [=](const EnvConfig& c) -> json {
    EnvConfig& m = const_cast<EnvConfig&>(c);
    if (on && !on(m)) return json::array();
    const DrawRange& x = field(m);
    auto value = [integers](float v) -> json {
      if (integers) return int(v);
      return shortest_decimal(v);
    };
    if (x.fixed()) return value(x.lo);
    return json::array({value(x.lo), value(x.hi)});
  };
  auto check = [=](const EnvConfig& c) -> std::string {
    EnvConfig& m = const_cast<EnvConfig&>(c);
    if (on && !on(m)) return "";
    const DrawRange& x = field(m);
    for (float v : {x.lo, x.hi}) {
      // a limit itself, as the float the config holds (0.1 reads as 0.1f > 0.1)
      const bool at_limit = v == float(range.lo) || v == float(range.hi);
      if (std::string why = range.why_not(v, fmt::format("{}", v)); !why.empty() && !at_limit)
        return why;
      if (integers && v != std::floor(v)) return fmt::format("must be whole numbers, got {}", v);
    }
    if (!(x.lo <= x.hi)) return fmt::format("must have lo <= hi, got [{}, {}]", x.lo, x.hi);
    return "";
  };
  return {std::move(name),
          on ? "[lo, hi], a number or []" : "a number or [lo, hi]",
          (integers ? "integers in " : "") + range.text(),
          std::move(unit),
          std::move(doc),
          read,
          write,
          check};
}

// The key ranges of the randomised parameters: those of their table keys (materials.*,
// motors.*), so a drawn table is always one the config could name.
Range random_param_range(RandomParam p) {
  const auto [lo, hi] = random_param_limits(p);
  return Range::in(lo, hi);
}

void add_randomize_and_sensor_keys(Schema& s) {
  s.handled("randomize.preset", "a string", "none, real_table",
            "`real_table`: every parameter below over its default range (docs/sim-to-real.md); "
            "keys given next to it replace single ranges");
  for (int k = 0; k < kNumRandomParams; ++k) {
    const RandomParam p = RandomParam(k);
    const std::string name = random_param_name(p);
    s.add(interval_key(
        "randomize." + name, [k](EnvConfig& c) -> DrawRange& { return c.randomize.range[k]; },
        [k](EnvConfig& c) -> bool& { return c.randomize.on[k]; }, random_param_range(p), false,
        random_param_unit(p),
        fmt::format("per environment and episode, `{}` drawn uniformly from [lo, hi]; []: the "
                    "table's value",
                    name)));
  }
  s.enumeration<CommandScale>(
      "randomize.command_scale",
      [](EnvConfig& c) -> CommandScale& { return c.randomize.command_scale; }, {"nominal", "limit"},
      "what a rod command of 1 asks for: `nominal` (the table's motors.lateral_speed and "
      "angular_speed, clipped at the episode's drawn limits, as a servo saturates) or `limit` "
      "(the drawn limits themselves: every command scales with them, as before 2026-12-24)");
  s.handled("sensors.preset", "a string", "none, camera",
            "`camera`: the sensors of a camera-tracked table (docs/sim-to-real.md); keys given "
            "next to it replace single values");
  using SD = SensorDesc;
  struct Row {
    const char* key;
    DrawRange SD::*member;
    Range range;
    bool integers;
    const char* unit;
    const char* doc;
  };
  for (const Row& r :
       {Row{"observation_latency", &SD::observation_latency, Range::in(0, kMaxLatency), true,
            "steps",
            "control steps between a camera frame and the observation that shows it (the ball "
            "and in_range channels)"},
        Row{"action_latency", &SD::action_latency, Range::in(0, kMaxLatency), true, "steps",
            "control steps between an action and the step it drives the rod in (0 until then)"},
        Row{"position_noise", &SD::position_noise, Range::in(0, 0.1), false, "m",
            "standard deviation of the Gaussian noise on each ball coordinate the camera sees"},
        Row{"velocity_noise", &SD::velocity_noise, Range::in(0, 10), false, "m/s",
            "standard deviation of the Gaussian noise on each exact velocity component (with "
            "`velocity` `exact`)"},
        Row{"frame_drop", &SD::frame_drop, Range::in(0, 0.9), false, "-",
            "probability that a camera frame is lost; the observation then holds the last "
            "frame"}}) {
    auto member = r.member;
    s.add(interval_key(
        std::string("sensors.") + r.key,
        [member](EnvConfig& c) -> DrawRange& { return c.sensors.*member; }, nullptr, r.range,
        r.integers, r.unit, r.doc));
  }
  s.enumeration<VelocityEstimate>(
      "sensors.velocity", [](EnvConfig& c) -> VelocityEstimate& { return c.sensors.velocity; },
      {"exact", "difference"},
      "the ball velocity observed: `exact` (the simulator's, the paper) or "
      "`difference` (of the last two camera positions over the time between them)");
}

const Schema& env_config_schema() {
  static const Schema schema = [] {
    Schema s;
    s.nest("", table_schema(), [](EnvConfig& c) -> TableDesc& { return c.table; });
    s.add(channels_key());
    s.nest("reward.", reward_schema(), [](EnvConfig& c) -> RewardDesc& { return c.reward; });
    add_randomize_and_sensor_keys(s);
    s.enumeration("task.mode", &EnvConfig::task, name_list(kTaskNames),
                  "`striker` (paper section 4: striker spawns, eqs. 1 to 5) or `game` (section "
                  "5: alternating spawns, the zero-sum eqs. 6 to 8); the CLI's `--task` "
                  "overrides it")
        .enumeration("task.action_space", &EnvConfig::action_space, name_list(kActionSpaceNames),
                     "`multi_discrete` (bins per axis, bin k -> command (k - c) / c with c = "
                     "(bins - 1) / 2) or `continuous` (box [-1, 1]^2, clipped)")
        .integer("task.action_bins", &EnvConfig::action_bins, 3, 101,
                 "bins per axis of `multi_discrete`; odd")
        .boolean("task.goalkeeper_present", &EnvConfig::goalkeeper_present,
                 "`false` removes the goalkeeper rod (empty goal); the CLI's `--goalkeeper "
                 "none` sets it");
    return s;
  }();
  return schema;
}

[[noreturn]] void fail(const std::string& source, const std::string& key, const std::string& what,
                       const std::string& fix) {
  throw ConfigError(fmt::format("{}: {}: {}; {}", source, key, what, fix));
}

}  // namespace

namespace {

// The value of an enum written by name (names[i] is E(i)); `what` names it in the error.
template <class E, size_t N>
E from_name(const char* (&names)[N], const std::string& name, const char* what,
            const char* use = "one") {
  const int i = index_of(names, name);
  if (i < 0)
    throw ConfigError(fmt::format("unknown {} '{}'; use {} of {}", what, name, use, joined(names)));
  return E(i);
}

}  // namespace

const char* role_name(Role r) {
  return kRoleNames[int(r)];
}
Role role_from_name(const std::string& name) {
  return from_name<Role>(kRoleNames, name, "role");
}
const char* task_name(Task t) {
  return kTaskNames[int(t)];
}
Task task_from_name(const std::string& name) {
  return from_name<Task>(kTaskNames, name, "task");
}
const char* action_space_name(ActionSpace a) {
  return kActionSpaceNames[int(a)];
}
ActionSpace action_space_from_name(const std::string& name) {
  return from_name<ActionSpace>(kActionSpaceNames, name, "action space");
}
const char* channel_name(Channel c) {
  return kChannelNames[int(c)];
}
Channel channel_from_name(const std::string& name) {
  return from_name<Channel>(kChannelNames, name, "observation channel", "any");
}

float TableDesc::goalkeeper_spawn_line() const {
  if (!goalkeeper_spawn_reach) return goalkeeper_spawn_half_width;
  float outer = 0.0f;
  for (float z : goalkeeper.figure_offsets) outer = std::max(outer, std::abs(z));
  return goalkeeper.travel + outer;
}

namespace {
struct RandomParamInfo {
  const char* name;
  float TableDesc::*member;
  const char* unit;
};
const RandomParamInfo kRandomParams[kNumRandomParams] = {
    {"field_friction", &TableDesc::field_friction, "-"},
    {"field_static_friction", &TableDesc::field_static_friction, "-"},
    {"rolling_deceleration", &TableDesc::rolling_deceleration, "m/s^2"},
    {"wall_restitution", &TableDesc::wall_restitution, "-"},
    {"wall_friction", &TableDesc::wall_friction, "-"},
    {"figure_restitution", &TableDesc::figure_restitution, "-"},
    {"figure_friction", &TableDesc::figure_friction, "-"},
    {"lateral_speed", &TableDesc::lateral_speed, "m/s"},
    {"lateral_accel", &TableDesc::lateral_accel, "m/s^2"},
    {"angular_speed", &TableDesc::angular_speed, "rad/s"},
    {"angular_accel", &TableDesc::angular_accel, "rad/s^2"},
};
}  // namespace

const char* random_param_name(RandomParam p) {
  return kRandomParams[int(p)].name;
}
float TableDesc::*random_param_member(RandomParam p) {
  return kRandomParams[int(p)].member;
}
const char* random_param_unit(RandomParam p) {
  return kRandomParams[int(p)].unit;
}
RandomParam random_param_from_name(const std::string& name) {
  std::string all;
  for (int k = 0; k < kNumRandomParams; ++k) {
    if (name == kRandomParams[k].name) return RandomParam(k);
    all += std::string(k ? ", " : "") + kRandomParams[k].name;
  }
  throw ConfigError(fmt::format("unknown randomised parameter '{}'; use one of {}", name, all));
}

bool RandomizeDesc::any() const {
  for (bool b : on)
    if (b) return true;
  return false;
}

// The default randomised table. Each range spans what tables and balls in play plausibly
// differ by around the nominal values (docs/sim-to-real.md gives the reasons).
RandomizeDesc RandomizeDesc::real_table() {
  RandomizeDesc d;
  auto set = [&](RandomParam p, float lo, float hi) {
    d.on[int(p)] = true;
    d.range[int(p)] = {lo, hi};
  };
  set(RandomParam::field_friction, 0.06f, 0.15f);
  set(RandomParam::field_static_friction, 0.15f, 0.3f);
  set(RandomParam::rolling_deceleration, 0.15f, 0.5f);
  set(RandomParam::wall_restitution, 0.55f, 0.85f);
  set(RandomParam::wall_friction, 0.05f, 0.2f);
  set(RandomParam::figure_restitution, 0.35f, 0.65f);
  set(RandomParam::figure_friction, 0.1f, 0.3f);
  set(RandomParam::lateral_speed, 3.0f, 4.0f);
  set(RandomParam::lateral_accel, 60.0f, 120.0f);
  set(RandomParam::angular_speed, 120.0f, 170.0f);
  set(RandomParam::angular_accel, 6000.0f, 11000.0f);
  return d;
}

bool SensorDesc::any() const {
  const DrawRange zero{};
  return !(observation_latency == zero && action_latency == zero && position_noise == zero &&
           velocity_noise == zero && frame_drop == zero && velocity == VelocityEstimate::exact);
}

// A camera-tracked table (Moos et al. 2024; KIcker): frames up to 2 control steps old, about
// 1 mm of position noise, the velocity from successive frames, a few lost frames and up to
// one step before a command acts.
SensorDesc SensorDesc::camera() {
  SensorDesc d;
  d.observation_latency = {0, 2};
  d.action_latency = {0, 1};
  d.position_noise = {0.0f, 0.001f};
  d.frame_drop = {0.0f, 0.05f};
  d.velocity = VelocityEstimate::difference;
  return d;
}

const char* terminal_shaping_name(TerminalShaping t) {
  return kTerminalShapingNames[int(t)];
}

int TableDesc::max_episode_steps() const {
  return std::max(1, int(std::lround(time_limit * control_hz)));
}

std::vector<Channel> EnvConfig::effective_channels() const {
  if (!channels.empty()) return channels;
  std::vector<Channel> c{Channel::own_rod, Channel::player_positions, Channel::ball};
  if (task == Task::game) c.push_back(Channel::opponent);
  return c;
}

EnvConfig parse_config(const std::string& text, const std::string& source, const EnvConfig& base) {
  const json j = parse_config_object<ConfigError>(text, source, "config");
  EnvConfig cfg = base;
  // the sections' presets first: the keys beside them replace single values
  for (const char* section : {"randomize", "sensors"}) {
    if (!j.contains(section) || !j[section].is_object() || !j[section].contains("preset")) continue;
    const json& v = j[section]["preset"];
    const std::string key = std::string(section) + ".preset";
    const std::string name = v.is_string() ? v.get<std::string>() : "";
    if (section == std::string("randomize") && (name == "none" || name == "real_table"))
      cfg.randomize = name == "none" ? RandomizeDesc{} : RandomizeDesc::real_table();
    else if (section == std::string("sensors") && (name == "none" || name == "camera"))
      cfg.sensors = name == "none" ? SensorDesc{} : SensorDesc::camera();
    else
      fail(source, key, "unknown preset " + v.dump(),
           section == std::string("randomize") ? "use \"none\" or \"real_table\""
                                               : "use \"none\" or \"camera\"");
  }
  env_config_schema().read<ConfigError>(j, cfg, source);
  validate(cfg, source);
  return cfg;
}

EnvConfig parse_config(const std::string& text, const std::string& source) {
  return parse_config(text, source, EnvConfig{});
}

EnvConfig load_config(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw ConfigError(fmt::format("{}: cannot open the config file; check the path", path));
  std::stringstream ss;
  ss << in.rdbuf();
  return parse_config(ss.str(), path);
}

void validate(const EnvConfig& cfg, const std::string& source) {
  env_config_schema().check<ConfigError>(cfg, source);  // each key's own range
  const TableDesc& t = cfg.table;
  auto need = [&](bool ok, const std::string& key, const std::string& what,
                  const std::string& fix) {
    if (!ok) fail(source, key, what, fix);
  };
  need(t.goal_width < t.field_width - 2 * t.ball_radius, "geometry.goal_width",
       "goal wider than the field", "make it smaller than geometry.field_width");
  need(t.goal_height > 2 * t.ball_radius, "geometry.goal_height",
       "the ball does not fit under the crossbar", "make it larger than the ball's diameter");
  need(t.figure_reach < t.rod_height - t.figure_radius, "geometry.figure_reach",
       "an upright figure would cut into the field",
       "keep figure_reach + figure_radius below rod_height");
  need(t.rod_height - t.figure_reach - t.figure_radius < 2 * t.ball_radius, "geometry.figure_reach",
       "the ball would pass under an upright figure", "lengthen the figures or lower the rods");
  need(t.wall_height > t.rod_height, "geometry.wall_height", "walls lower than the rods",
       "raise wall_height");
  need(std::sqrt(2.0f) * t.ramp_length < 0.5f * (t.field_width - t.goal_width),
       "geometry.ramp_length", "corner ramps reach into the goal mouth", "shorten the ramps");
  need(cfg.action_bins >= 3 && cfg.action_bins % 2 == 1 && cfg.action_bins <= 101,
       "task.action_bins", fmt::format("{} bins", cfg.action_bins),
       "use an odd number of bins in [3, 101] (paper: 11)");
  for (Role r : {Role::goalkeeper, Role::striker}) {
    const RodDesc& rod = t.rod(r);
    std::string key = std::string("rods.") + role_name(r);
    need(rod.x > 0 && rod.x < 0.5f * t.field_length, key + ".x",
         fmt::format("rod at x = {} m", rod.x),
         "place the rod between the goal line (0) and the centre line (field_length / 2)");
    need(rod.travel >= 0, key + ".travel", "negative travel", "use travel >= 0");
    need(!rod.figure_offsets.empty() && rod.figure_offsets.size() <= size_t(kMaxFigures),
         key + ".figures", fmt::format("{} figures", rod.figure_offsets.size()),
         fmt::format("use 1 to {} figures", kMaxFigures));
    for (size_t i = 0; i < rod.figure_offsets.size(); ++i) {
      float reach = std::abs(rod.figure_offsets[i]) + rod.travel + t.figure_radius;
      need(reach <= 0.5f * t.field_width, fmt::format("{}.figures[{}]", key, i),
           fmt::format("figure at {} m with travel {} m leaves the field", rod.figure_offsets[i],
                       rod.travel),
           "reduce the offset or the rod's travel so |offset| + travel + figure_radius <= "
           "field_width / 2");
    }
  }
  need(t.goalkeeper.x + t.figure_reach + t.figure_radius + t.ball_radius <
           t.striker.x - t.figure_reach - t.figure_radius - t.ball_radius,
       "rods.striker.x", "the rods' reaches overlap",
       "move the striker rod further from the goalkeeper rod");
  need(t.striker.x - t.striker_spawn_distance > t.goalkeeper.x + t.figure_radius + t.ball_radius,
       "episode.striker_spawn_distance", "the striker spawn line is behind the goalkeeper",
       "shorten it");
  need(t.goalkeeper_spawn_reach ||
           t.goalkeeper_spawn_half_width + t.ball_radius <= 0.5f * t.field_width,
       "episode.goalkeeper_spawn_half_width", "the goalkeeper's spawn line leaves the field",
       "make it at most field_width / 2 - ball radius");
  for (size_t c = 0; c < cfg.channels.size(); ++c)
    for (size_t d = 0; d < c; ++d)
      need(cfg.channels[c] != cfg.channels[d], "observation.channels", "channel listed twice",
           "list each channel once");
}

std::string config_to_json(const EnvConfig& cfg) {
  return env_config_schema().write(cfg).dump(2);
}

std::string config_reference_markdown() {
  return env_config_schema().reference({{"default", EnvConfig{}}});
}

}  // namespace foos
