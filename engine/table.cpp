#include "engine/table.h"

#include <fmt/format.h>

#include <cmath>
#include <cstdlib>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>
#include <set>
#include <sstream>

namespace foos {

namespace {

const char* kRoleNames[] = {"goalkeeper", "striker"};
const char* kTaskNames[] = {"striker", "game"};
const char* kActionSpaceNames[] = {"multi_discrete", "continuous"};
const char* kChannelNames[] = {"own_rod", "player_positions", "ball",
                               "contact", "in_range",         "opponent"};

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

// One documented scalar key of the table description. The visitor below is the single
// list of keys: parsing, dumping and docs/config.md all come from it.
struct Key {
  const char* section;
  const char* name;
  const char* unit;
  const char* doc;
  double min, max;  // accepted range (inclusive)
};

template <class F>
void visit_scalars(TableDesc& t, F&& f) {
  constexpr double inf = 1e30;
  // geometry
  f(Key{"geometry", "field_length", "m", "goal line to goal line", 0.3, 5}, t.field_length);
  f(Key{"geometry", "field_width", "m", "side wall to side wall", 0.1, 3}, t.field_width);
  f(Key{"geometry", "goal_width", "m", "goal mouth width", 0.01, 3}, t.goal_width);
  f(Key{"geometry", "goal_height", "m", "crossbar height above the field", 0.01, 1}, t.goal_height);
  f(Key{"geometry", "rod_height", "m", "rod axis above the field", 0.01, 1}, t.rod_height);
  f(Key{"geometry", "figure_reach", "m", "rod axis to the tip of a figure's foot", 0.01, 1},
    t.figure_reach);
  f(Key{"geometry", "figure_radius", "m", "capsule radius of a figure", 0.001, 0.1},
    t.figure_radius);
  f(Key{"geometry", "ramp_height", "m", "corner ramp height at the corner (0: no ramps)", 0, 0.1},
    t.ramp_height);
  f(Key{"geometry", "ramp_length", "m", "corner ramp extent along the corner diagonal", 0.001, 0.5},
    t.ramp_length);
  f(Key{"geometry", "wall_height", "m", "wall height; the table volume's ceiling", 0.05, 1},
    t.wall_height);
  // ball
  f(Key{"ball", "radius", "m", "ball radius", 0.001, 0.2}, t.ball_radius);
  f(Key{"ball", "mass", "kg", "ball mass (solid sphere)", 1e-4, 10}, t.ball_mass);
  f(Key{"ball", "gravity", "m/s^2", "gravitational acceleration", 0, 100}, t.gravity);
  // materials
  f(Key{"materials", "field_friction", "-", "ball-field sliding friction coefficient", 0, 5},
    t.field_friction);
  f(Key{"materials", "field_static_friction", "-", "ball-field static friction coefficient", 0, 5},
    t.field_static_friction);
  f(Key{"materials", "rolling_deceleration", "m/s^2", "rolling resistance of a free ball", 0, 50},
    t.rolling_deceleration);
  f(Key{"materials", "spin_damping", "1/s",
        "decay rate of spin about the vertical while on the field", 0, 1000},
    t.spin_damping);
  f(Key{"materials", "linear_damping", "1/s", "air drag on the ball's velocity", 0, 100},
    t.linear_damping);
  f(Key{"materials", "wall_restitution", "-", "ball-wall coefficient of restitution", 0, 1},
    t.wall_restitution);
  f(Key{"materials", "wall_friction", "-", "ball-wall friction coefficient", 0, 5},
    t.wall_friction);
  f(Key{"materials", "figure_restitution", "-", "ball-figure coefficient of restitution", 0, 1},
    t.figure_restitution);
  f(Key{"materials", "figure_friction", "-", "ball-figure friction coefficient", 0, 5},
    t.figure_friction);
  f(Key{"materials", "restitution_threshold", "m/s", "slower impacts do not bounce", 0, 10},
    t.restitution_threshold);
  // motors
  f(Key{"motors", "lateral_speed", "m/s", "lateral speed limit (command 1)", 0.01, 100},
    t.lateral_speed);
  f(Key{"motors", "lateral_accel", "m/s^2", "lateral acceleration limit", 0.01, 1e5},
    t.lateral_accel);
  f(Key{"motors", "angular_speed", "rad/s", "angular speed limit (command 1)", 0.01, 1e4},
    t.angular_speed);
  f(Key{"motors", "angular_accel", "rad/s^2", "angular acceleration limit", 0.01, 1e7},
    t.angular_accel);
  // simulation
  f(Key{"simulation", "control_hz", "1/s", "agent steps per second", 1, 10000}, t.control_hz);
  f(Key{"simulation", "contact_slop", "m", "penetration allowed before position correction", 0,
        0.01},
    t.contact_slop);
  f(Key{"simulation", "contact_baumgarte", "-", "fraction of penetration removed per sub-step", 0,
        1},
    t.contact_baumgarte);
  // episode
  f(Key{"episode", "time_limit", "s", "episode truncation time (bootstrapped)", 0.02, 3600},
    t.time_limit);
  f(Key{"episode", "rest_speed", "m/s", "ball speed below which it counts as at rest", 0, 10},
    t.rest_speed);
  f(Key{"episode", "rest_time", "s", "time at rest out of reach that ends the episode", 0, 3600},
    t.rest_time);
  f(Key{"episode", "behind_margin", "m",
        "ball centre this far past the striker rod is behind the striker", 0, 1},
    t.behind_margin);
  f(Key{"episode", "striker_spawn_distance", "m", "spawn line distance in front of the striker rod",
        0, 1},
    t.striker_spawn_distance);
  f(Key{"episode", "striker_spawn_half_length", "m",
        "half length of the spawn line at each striker figure", 0, 1},
    t.striker_spawn_half_length);
  f(Key{"episode", "goalkeeper_spawn_distance", "m",
        "spawn line distance in front of the goalkeeper rod", 0, 1},
    t.goalkeeper_spawn_distance);
  f(Key{"episode", "goalkeeper_spawn_half_width", "m", "half length of the goalkeeper's spawn line",
        0, 1},
    t.goalkeeper_spawn_half_width);
  // observation
  f(Key{"observation", "ball_velocity_clip", "m/s", "ball velocity clip before scaling to [-1, 1]",
        0.01, 1000},
    t.ball_velocity_clip);
  // reward
  f(Key{"reward", "goal", "-", "striker's reward for a goal (paper eq. 5)", -inf, inf},
    t.goal_reward);
  f(Key{"reward", "behind_striker", "-", "striker's reward when the ball gets behind it", -inf,
        inf},
    t.behind_striker_reward);
  f(Key{"reward", "shaping_gamma", "-",
        "gamma of the shaping F = gamma psi(s') - psi(s); set it to the PPO gamma", 0, 1},
    t.shaping_gamma);
  f(Key{"reward", "psi_z_slope", "-", "slope of psi_z = min(-k |Z| + k, 1) (paper eq. 3: 1.36)", 0,
        100},
    t.psi_z_slope);
}

template <class F>
void visit_ints(TableDesc& t, F&& f) {
  f(Key{"simulation", "substeps", "-", "physics sub-steps per agent step", 1, 256}, t.substeps);
  f(Key{"simulation", "solver_iterations", "-", "sequential-impulse iterations per sub-step", 1,
        64},
    t.solver_iterations);
}

using json = nlohmann::json;

[[noreturn]] void fail(const std::string& source, const std::string& key, const std::string& what,
                       const std::string& fix) {
  throw ConfigError(fmt::format("{}: {}: {}; {}", source, key, what, fix));
}

double get_number(const json& v, const std::string& source, const std::string& key) {
  if (!v.is_number())
    fail(source, key, fmt::format("expected a number, got {} ({})", v.type_name(), v.dump()),
         "write a plain number");
  double d = v.get<double>();
  if (!std::isfinite(d)) fail(source, key, "not finite", "write a finite number");
  return d;
}

void check_range(double d, const Key& k, const std::string& source, const std::string& key) {
  if (d < k.min || d > k.max)
    fail(source, key, fmt::format("value {} is out of range", d),
         fmt::format("use a value in [{}, {}] ({})", k.min, k.max, k.unit));
}

std::vector<float> get_float_list(const json& v, const std::string& source,
                                  const std::string& key) {
  if (!v.is_array())
    fail(source, key, "expected an array of numbers", "write e.g. [-0.183, 0, 0.183]");
  std::vector<float> r;
  for (size_t i = 0; i < v.size(); ++i)
    r.push_back(float(get_number(v[i], source, fmt::format("{}[{}]", key, i))));
  return r;
}

void parse_rod(const json& j, RodDesc& rod, const std::string& source, const std::string& prefix) {
  if (!j.is_object())
    fail(source, prefix, "expected an object",
         "write {\"x\": ..., \"travel\": ..., \"figures\": [...]}");
  for (auto& [k, v] : j.items()) {
    std::string key = prefix + "." + k;
    if (k == "x")
      rod.x = float(get_number(v, source, key));
    else if (k == "travel")
      rod.travel = float(get_number(v, source, key));
    else if (k == "figures")
      rod.figure_offsets = get_float_list(v, source, key);
    else
      fail(source, key, "unknown key", "known keys: x, travel, figures");
  }
}

// The shortest decimal that reads back as the same float (0.024, not 0.024000000208616257).
double shortest(float v) {
  return std::strtod(fmt::format("{}", v).c_str(), nullptr);
}

json rod_to_json(const RodDesc& r) {
  json figures = json::array();
  for (float f : r.figure_offsets) figures.push_back(shortest(f));
  return json{{"x", shortest(r.x)}, {"travel", shortest(r.travel)}, {"figures", figures}};
}

}  // namespace

const char* role_name(Role r) {
  return kRoleNames[int(r)];
}
Role role_from_name(const std::string& name) {
  int i = index_of(kRoleNames, name);
  if (i < 0)
    throw ConfigError(fmt::format("unknown role '{}'; use one of {}", name, joined(kRoleNames)));
  return Role(i);
}
const char* task_name(Task t) {
  return kTaskNames[int(t)];
}
Task task_from_name(const std::string& name) {
  int i = index_of(kTaskNames, name);
  if (i < 0)
    throw ConfigError(fmt::format("unknown task '{}'; use one of {}", name, joined(kTaskNames)));
  return Task(i);
}
const char* action_space_name(ActionSpace a) {
  return kActionSpaceNames[int(a)];
}
ActionSpace action_space_from_name(const std::string& name) {
  int i = index_of(kActionSpaceNames, name);
  if (i < 0)
    throw ConfigError(
        fmt::format("unknown action space '{}'; use one of {}", name, joined(kActionSpaceNames)));
  return ActionSpace(i);
}
const char* channel_name(Channel c) {
  return kChannelNames[int(c)];
}
Channel channel_from_name(const std::string& name) {
  int i = index_of(kChannelNames, name);
  if (i < 0)
    throw ConfigError(fmt::format("unknown observation channel '{}'; use any of {}", name,
                                  joined(kChannelNames)));
  return Channel(i);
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

EnvConfig parse_config(const std::string& text, const std::string& source) {
  json j;
  try {
    j = json::parse(text);
  } catch (const json::parse_error& e) {
    throw ConfigError(fmt::format("{}: not valid JSON: {}", source, e.what()));
  }
  if (!j.is_object())
    throw ConfigError(fmt::format("{}: the config must be a JSON object", source));
  EnvConfig cfg;
  TableDesc& t = cfg.table;
  // Known keys per section, from the visitors plus the structured ones.
  std::map<std::string, std::set<std::string>> known;
  visit_scalars(t, [&](const Key& k, float&) { known[k.section].insert(k.name); });
  visit_ints(t, [&](const Key& k, int&) { known[k.section].insert(k.name); });
  known["rods"] = {"goalkeeper", "striker"};
  known["task"] = {"mode", "action_space", "action_bins", "goalkeeper_present"};
  known["observation"].insert("channels");

  for (auto& [section, body] : j.items()) {
    if (!known.count(section)) {
      std::string names;
      for (auto& [s, _] : known) names += (names.empty() ? "" : ", ") + s;
      fail(source, section, "unknown section", "known sections: " + names);
    }
    if (!body.is_object())
      fail(source, section, "expected an object", "write {\"key\": value, ...}");
    for (auto& [k, v] : body.items()) {
      if (!known[section].count(k)) {
        std::string names;
        for (auto& n : known[section]) names += (names.empty() ? "" : ", ") + n;
        fail(source, section + "." + k, "unknown key", "known keys in '" + section + "': " + names);
      }
    }
  }
  auto find = [&](const char* section, const char* name) -> const json* {
    auto s = j.find(section);
    if (s == j.end()) return nullptr;
    auto v = s->find(name);
    return v == s->end() ? nullptr : &*v;
  };
  visit_scalars(t, [&](const Key& k, float& field) {
    if (const json* v = find(k.section, k.name)) {
      std::string key = fmt::format("{}.{}", k.section, k.name);
      double d = get_number(*v, source, key);
      check_range(d, k, source, key);
      field = float(d);
    }
  });
  visit_ints(t, [&](const Key& k, int& field) {
    if (const json* v = find(k.section, k.name)) {
      std::string key = fmt::format("{}.{}", k.section, k.name);
      if (!v->is_number_integer())
        fail(source, key, "expected an integer, got " + v->dump(), "write a whole number");
      double d = v->get<double>();
      check_range(d, k, source, key);
      field = int(d);
    }
  });
  if (const json* v = find("rods", "goalkeeper"))
    parse_rod(*v, t.goalkeeper, source, "rods.goalkeeper");
  if (const json* v = find("rods", "striker")) parse_rod(*v, t.striker, source, "rods.striker");
  if (const json* v = find("task", "mode")) {
    if (!v->is_string())
      fail(source, "task.mode", "expected a string", "use \"striker\" or \"game\"");
    int i = index_of(kTaskNames, v->get<std::string>());
    if (i < 0)
      fail(source, "task.mode", "unknown task " + v->dump(), "use one of " + joined(kTaskNames));
    cfg.task = Task(i);
  }
  if (const json* v = find("task", "action_space")) {
    int i = v->is_string() ? index_of(kActionSpaceNames, v->get<std::string>()) : -1;
    if (i < 0)
      fail(source, "task.action_space", "unknown action space " + v->dump(),
           "use one of " + joined(kActionSpaceNames));
    cfg.action_space = ActionSpace(i);
  }
  if (const json* v = find("task", "action_bins")) {
    if (!v->is_number_integer())
      fail(source, "task.action_bins", "expected an integer", "use an odd number such as 11");
    cfg.action_bins = v->get<int>();
  }
  if (const json* v = find("task", "goalkeeper_present")) {
    if (!v->is_boolean())
      fail(source, "task.goalkeeper_present", "expected true or false", "write true or false");
    cfg.goalkeeper_present = v->get<bool>();
  }
  if (const json* v = find("observation", "channels")) {
    if (!v->is_array())
      fail(source, "observation.channels", "expected an array of names",
           "use any of " + joined(kChannelNames));
    for (size_t i = 0; i < v->size(); ++i) {
      const json& c = (*v)[i];
      int ci = c.is_string() ? index_of(kChannelNames, c.get<std::string>()) : -1;
      if (ci < 0)
        fail(source, fmt::format("observation.channels[{}]", i), "unknown channel " + c.dump(),
             "use any of " + joined(kChannelNames));
      cfg.channels.push_back(Channel(ci));
    }
  }
  validate(cfg, source);
  return cfg;
}

EnvConfig load_config(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw ConfigError(fmt::format("{}: cannot open the config file; check the path", path));
  std::stringstream ss;
  ss << in.rdbuf();
  return parse_config(ss.str(), path);
}

void validate(const EnvConfig& cfg, const std::string& source) {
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
  need(t.goalkeeper_spawn_half_width + t.ball_radius <= 0.5f * t.field_width,
       "episode.goalkeeper_spawn_half_width", "the goalkeeper's spawn line leaves the field",
       "make it at most field_width / 2 - ball radius");
  for (size_t c = 0; c < cfg.channels.size(); ++c)
    for (size_t d = 0; d < c; ++d)
      need(cfg.channels[c] != cfg.channels[d], "observation.channels", "channel listed twice",
           "list each channel once");
}

std::string config_to_json(const EnvConfig& cfg) {
  EnvConfig c = cfg;
  json j;
  visit_scalars(c.table, [&](const Key& k, float& v) { j[k.section][k.name] = shortest(v); });
  visit_ints(c.table, [&](const Key& k, int& v) { j[k.section][k.name] = v; });
  j["rods"]["goalkeeper"] = rod_to_json(c.table.goalkeeper);
  j["rods"]["striker"] = rod_to_json(c.table.striker);
  j["task"]["mode"] = task_name(c.task);
  j["task"]["action_space"] = action_space_name(c.action_space);
  j["task"]["action_bins"] = c.action_bins;
  j["task"]["goalkeeper_present"] = c.goalkeeper_present;
  json ch = json::array();
  for (Channel x : c.channels) ch.push_back(channel_name(x));
  j["observation"]["channels"] = ch;
  return j.dump(2);
}

std::string config_reference_markdown() {
  TableDesc t;
  std::ostringstream o;
  o << "| key | default | unit | range | meaning |\n|---|---|---|---|---|\n";
  auto range = [](const Key& k) {
    return k.min < -1e29 ? std::string("any") : fmt::format("[{}, {}]", k.min, k.max);
  };
  visit_scalars(t, [&](const Key& k, float& v) {
    o << fmt::format("| `{}.{}` | {} | {} | {} | {} |\n", k.section, k.name, v, k.unit, range(k),
                     k.doc);
  });
  visit_ints(t, [&](const Key& k, int& v) {
    o << fmt::format("| `{}.{}` | {} | {} | {} | {} |\n", k.section, k.name, v, k.unit, range(k),
                     k.doc);
  });
  return o.str();
}

}  // namespace foos
