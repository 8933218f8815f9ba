// The table description: the constant model of one foosball table and its episode rules.
//
// Like MuJoCo's mjModel, it never changes during a run; the batch state (batch_state.h)
// holds everything that does. Every number the simulator uses lives here, with its unit,
// and is read from a JSON config (see docs/config.md for every key and its default).
//
// Frame (docs/engine.md): x along the table from the goalkeeper's goal line (x = 0) towards
// the striker rod, y up with the field at y = 0, z across the table with z = 0 on the
// centre line. SI units: m, s, rad, kg.
#pragma once

#include <array>
#include <cstdint>
#include <string>
#include <vector>

namespace foos {

// Which rod an agent drives. The index is used for per-rod arrays everywhere.
enum class Role : int { goalkeeper = 0, striker = 1 };
inline constexpr int kNumRoles = 2;
inline constexpr int kMaxFigures = 5;  // per rod; the default table has 1 and 3
const char* role_name(Role r);
Role role_from_name(const std::string& name);  // throws ConfigError
inline Role other(Role r) {
  return r == Role::striker ? Role::goalkeeper : Role::striker;
}

// Striker: the striker trains alone (or against a scripted / frozen goalkeeper) with the
// single-agent reward of the paper's section 4.1 and the striker spawn lines (Fig. 2).
// Game: the zero-sum two-rod game of section 5, alternating spawns (Fig. 9).
enum class Task : int { striker = 0, game = 1 };
const char* task_name(Task t);
Task task_from_name(const std::string& name);

enum class ActionSpace : int { multi_discrete = 0, continuous = 1 };
const char* action_space_name(ActionSpace a);
ActionSpace action_space_from_name(const std::string& name);  // throws ConfigError

// Observation channel groups (domain.md, "Observations").
enum class Channel : int {
  own_rod = 0,
  player_positions,
  ball,
  contact,
  in_range,
  opponent,
  motors
};
inline constexpr int kNumChannels = 7;
const char* channel_name(Channel c);
Channel channel_from_name(const std::string& name);

struct RodDesc {
  float x;                            // m, rod axis position along the table
  float travel;                       // m, largest lateral offset from the centred position
  std::vector<float> figure_offsets;  // m, z of each figure when the rod is centred
};

// Where the game's episodes start (Fig. 9): alternating with the episode number (even in
// front of the striker, odd in front of the goalkeeper), or always on one side (an
// evaluation per spawn class).
enum class GameSpawns : int { alternate = 0, striker = 1, goalkeeper = 2 };

struct TableDesc {
  // --- geometry ---
  float field_length =
      1.217f;  // m, goal line to goal line (only the half up to the far wall is modelled)
  float field_width = 0.680f;    // m, side wall to side wall
  float goal_width = 0.176f;     // m, goal mouth width (paper: |Z| <= 0.26)
  float goal_height = 0.080f;    // m, crossbar height
  float rod_height = 0.084f;     // m, rod axis above the field
  float figure_reach = 0.072f;   // m, rod axis to the tip of the foot
  float figure_radius = 0.011f;  // m, capsule radius of a figure (foot 22 mm thick)
  float ramp_height = 0.010f;    // m, corner ramp height at the corner
  float ramp_length = 0.050f;    // m, corner ramp extent along the corner's diagonal
  float wall_height = 0.12f;     // m, side and end wall height (table volume ceiling)
  RodDesc goalkeeper{0.0865f, 0.128f, {0.0f}};
  RodDesc striker{0.3845f, 0.117f, {-0.183f, 0.0f, 0.183f}};

  // --- ball ---
  float ball_radius = 0.0175f;  // m
  float ball_mass = 0.024f;     // kg, solid sphere (I = 2/5 m r^2)
  float gravity = 9.81f;        // m/s^2

  // --- materials ---
  float field_friction = 0.1f;         // sliding friction coefficient ball-field
  float field_static_friction = 0.2f;  // static friction coefficient ball-field
  float rolling_deceleration = 0.3f;   // m/s^2, rolling resistance of a free ball
  float spin_damping = 2.0f;           // 1/s, decay of spin about the contact normal (drilling)
  float linear_damping = 0.01f;        // 1/s, air drag on the ball's velocity
  float wall_restitution = 0.7f;
  float wall_friction = 0.1f;
  float figure_restitution = 0.5f;
  float figure_friction = 0.2f;
  float restitution_threshold = 0.05f;  // m/s, slower impacts do not bounce (resting contact)

  // --- motors (servo model: velocity command reached through an acceleration limit) ---
  float lateral_speed = 3.5f;     // m/s, lateral speed limit (command 1 = this speed)
  float lateral_accel = 100.0f;   // m/s^2
  float angular_speed = 150.0f;   // rad/s
  float angular_accel = 9400.0f;  // rad/s^2

  // --- simulation ---
  float control_hz = 60.0f;        // agent steps per second (paper 4.1)
  int substeps = 8;                // physics sub-steps per agent step
  int solver_iterations = 1;       // sequential-impulse iterations per sub-step
  float contact_slop = 0.0005f;    // m, penetration allowed before position correction
  float contact_baumgarte = 0.2f;  // fraction of penetration removed per sub-step

  // --- episode ---
  float time_limit = 10.0f;     // s, truncation (bootstrapped) after this long
  float rest_speed = 0.02f;     // m/s, below this the ball counts as at rest
  float rest_time = 0.25f;      // s, at rest this long out of every rod's reach ends the episode
  float behind_margin = 0.03f;  // m, ball centre this far past the striker rod: "behind striker"
  // Spawn lines (paper Fig. 2 and 9): the ball is placed at rest on a line parallel to the rod.
  float striker_spawn_distance = 0.045f;    // m, in front of (goal side of) the striker rod
  float striker_spawn_half_length = 0.03f;  // m, half length of the line in front of each figure
  float goalkeeper_spawn_distance = 0.05f;  // m, in front of (striker side of) the goalkeeper rod
  // m, half length of the keeper's (much wider) line when goalkeeper_spawn_reach is false
  float goalkeeper_spawn_half_width = 0.25f;
  // true: the keeper's line spans its reach, travel + the outermost figure's offset, so that
  // every ball spawned there is one the keeper's figure can meet squarely (0.128 m on the
  // default table). With 0.25 m about 37 % of the keeper's spawns lie at rest where no rod
  // reaches and end `stopped` (docs/league.md, "The goalkeeper's spawn line").
  bool goalkeeper_spawn_reach = true;
  GameSpawns game_spawns = GameSpawns::alternate;
  // s, the possession rule (ITSF: a rod may hold the ball only so long): a rod that keeps
  // the ball within its reach this long without a break fouls, and the episode ends with
  // the foul's event and reward. 0: no rule (the paper).
  float possession_limit = 0.0f;

  // --- observation encoding ---
  float ball_velocity_clip =
      10.0f;  // m/s, ball velocity is clipped to +/- this, then scaled to [-1, 1]

  // --- derived (not config keys) ---
  float dt() const { return 1.0f / control_hz; }
  float substep_dt() const { return dt() / float(substeps); }
  int max_episode_steps() const;
  const RodDesc& rod(Role r) const { return r == Role::striker ? striker : goalkeeper; }
  float half_width() const { return 0.5f * field_width; }
  // m, half length of the goalkeeper's spawn line in use (goalkeeper_spawn_reach)
  float goalkeeper_spawn_line() const;
};

// What the reward of an episode's last step is (docs/engine.md, "Rewards").
//   paper: eq. 5 as the paper writes it: a goal, a ball behind the striker or a foul pays
//     its event reward in place of the shaping term; a stop pays the shaping term.
//   invariant: policy-invariant shaping (Ng, Harada and Russell 1999): the potential of
//     every terminal state is 0, so the last step pays event - psi(s_{T-1}) (a stop's event
//     is 0). The discounted shaped return of an episode that ends is then its event reward
//     gamma^{T-1} r_T minus psi(s_0). A truncation keeps F and the bootstrap in both.
enum class TerminalShaping : int { paper = 0, invariant = 1 };
const char* terminal_shaping_name(TerminalShaping t);

// The game's rewards (paper eqs. 1 to 8; engine/rewards.h), apart from the physical table:
// the striker's reward for a goal, for the ball behind it and for a foul of either rod, and
// the potential shaping F = gamma psi(s') - psi(s) between them. The goalkeeper's reward is
// the negative of the striker's (zero-sum).
struct RewardDesc {
  float goal = 1.0f;
  float behind_striker = -0.1f;
  // the striker's reward when the striker rod / the goalkeeper rod breaks the possession
  // rule (episode.possession_limit): losing the ball costs the holder what a ball behind
  // the striker costs the striker
  float striker_foul = -0.1f;
  float goalkeeper_foul = 0.1f;
  TerminalShaping terminal_shaping = TerminalShaping::paper;
  float shaping_gamma = 0.99f;  // gamma of the shaping; match the PPO gamma
  float psi_z_slope = 1.36f;    // psi_z = min(-slope |Z| + slope, 1)
};

// A value drawn per episode, uniformly from [lo, hi] (lo == hi: that value in every episode).
struct DrawRange {
  float lo = 0.0f, hi = 0.0f;
  bool fixed() const { return lo == hi; }
  bool operator==(const DrawRange&) const = default;
};

// The table's parameters that `randomize` draws per environment and episode (docs/sim-to-real.md).
// The ball's mass is not one of them: with kinematic rods and a rigid table every impulse
// on the ball scales with its mass, so no trajectory depends on it (tests/engine).
enum class RandomParam : int {
  field_friction = 0,
  field_static_friction,
  rolling_deceleration,
  wall_restitution,
  wall_friction,
  figure_restitution,
  figure_friction,
  lateral_speed,
  lateral_accel,
  angular_speed,
  angular_accel,
};
inline constexpr int kNumRandomParams = 11;
const char* random_param_name(RandomParam p);
RandomParam random_param_from_name(const std::string& name);  // throws ConfigError
float TableDesc::*random_param_member(RandomParam p);         // its key in the table description
const char* random_param_unit(RandomParam p);

// What a rod command of 1 asks for when the speed limits are randomised: the table's
// lateral_speed and angular_speed, clipped at the episode's limits (`nominal`, as a servo
// tracks a speed in physical units and saturates at its own limit), or the episode's limits
// themselves (`limit`: every command scales with them, as before 2026-12-24).
enum class CommandScale : int { nominal = 0, limit = 1 };

// Per-environment physics (the `randomize` section): each parameter that is `on` is drawn
// per episode from its range; the others keep the table's value.
struct RandomizeDesc {
  std::array<bool, kNumRandomParams> on{};
  std::array<DrawRange, kNumRandomParams> range{};
  CommandScale command_scale = CommandScale::nominal;
  bool any() const;
  // The default randomised table (`"randomize": {"preset": "real_table"}`): every parameter
  // over the range docs/sim-to-real.md argues for.
  static RandomizeDesc real_table();
};

// How the observed ball velocity is made: the simulator's (`exact`, the paper) or the
// difference of the last two camera positions over the time between them (`difference`, as a
// camera pipeline estimates it).
enum class VelocityEstimate : int { exact = 0, difference = 1 };
inline constexpr int kMaxLatency = 8;  // control steps, observation and action latency

// The sensors and actuators of a real table (the `sensors` section). The camera sees the
// ball: the `ball` and `in_range` channels show its frames; the rods' own encoders (own_rod,
// player_positions, opponent, contact) stay exact. Every value is drawn per episode from
// its interval (integers for the latencies). All zero with `exact`: the paper's perfect,
// instant sensors, and the engine skips this pipeline entirely.
struct SensorDesc {
  DrawRange observation_latency;  // control steps: the ball as the camera saw it this long ago
  DrawRange action_latency;       // control steps: a command acts this long after it is given
  DrawRange position_noise;       // m, standard deviation of each ball coordinate seen
  DrawRange velocity_noise;       // m/s, standard deviation added to the exact velocity
  DrawRange frame_drop;           // probability that a camera frame is lost (the last is held)
  VelocityEstimate velocity = VelocityEstimate::exact;
  bool any() const;
  // A camera-level table (`"sensors": {"preset": "camera"}`): docs/sim-to-real.md.
  static SensorDesc camera();
};

// The whole configuration the engine is built from: the table, the rewards and the task's
// choices.
struct EnvConfig {
  TableDesc table;
  RewardDesc reward;
  RandomizeDesc randomize;
  SensorDesc sensors;
  Task task = Task::striker;
  ActionSpace action_space = ActionSpace::multi_discrete;
  int action_bins =
      11;  // per axis for multi_discrete; bin k -> command (k - c) / c, c = (bins-1)/2
  // Observation channels per role; empty means the task's default (paper's final space:
  // own_rod, player_positions, ball, plus opponent in the game task).
  std::vector<Channel> channels;
  bool goalkeeper_present = true;  // false: empty goal (the striker task of section 4)

  std::vector<Channel> effective_channels() const;
};

class ConfigError : public std::exception {
 public:
  explicit ConfigError(std::string msg) : msg_(std::move(msg)) {}
  const char* what() const noexcept override { return msg_.c_str(); }

 private:
  std::string msg_;
};

// Parses a config JSON text. `source` names the file in error messages. Unknown keys,
// wrong types and impossible values throw ConfigError naming the key and the fix.
EnvConfig parse_config(const std::string& json_text, const std::string& source);
// The keys of a config JSON text over `base` (the keys it does not name keep base's values).
EnvConfig parse_config(const std::string& json_text, const std::string& source,
                       const EnvConfig& base);
EnvConfig load_config(const std::string& path);
// The effective configuration as JSON (every key, defaults filled in).
std::string config_to_json(const EnvConfig& cfg);
// Checks each key's range (for a config built in code too) and the physical consistency of
// the keys together (travel inside the field, rods apart...). Throws ConfigError.
void validate(const EnvConfig& cfg, const std::string& source);
// Markdown table of every key, its unit, default and meaning (docs/config.md is generated from it).
std::string config_reference_markdown();

}  // namespace foos
