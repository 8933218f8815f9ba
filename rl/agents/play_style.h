// The agents' play as numbers (the paper's section 6.2 and Fig. 11 describe it in words):
// what a striker and a goalkeeper do in the game, counted per spawn class over the episodes
// an episode runner plays. Read from the state after every control step (BatchEnv::state,
// the step's events), never from the policies, so scripted rods and agents are measured
// alike.
//
// Definitions (control steps; x runs from the goal line, 0, to the striker rod):
//   shot          a step in which a rod's figure touched the ball (the step's contact
//                 event) and after which the ball moves away from that rod faster than
//                 kShotSpeed along x: towards the goal (vx < -kShotSpeed) for the striker,
//                 towards the striker (vx > +kShotSpeed) for the goalkeeper. The shot is
//                 in flight until the next figure of either rod touches the ball or the
//                 episode ends.
//   first shot    the control steps from the spawn to the striker's first shot
//   blocked       a striker shot in flight that a goalkeeper figure touches next
//   scored        a striker shot in flight when the goal is scored
//   on the line   a step with the ball in front of the keeper's figures (x above the keeper
//                 rod by more than figure_radius + ball_radius) in which a keeper figure
//                 covers the straight line from the ball to the centre of the goal where
//                 it crosses the rod: |z_figure - z_ball x_keeper / x_ball| <=
//                 figure_radius + ball_radius (Fig. 11 (1): "in between" ball and goal)
//   past striker  a goalkeeper shot in flight when the ball gets behind the striker rod: it
//                 went between the striker's figures untouched (Fig. 11 (2))
//   goal          an episode that ends in a goal
// The striker's spawns are also counted per figure: the one whose z (rod centred, as at
// every spawn) is nearest the ball's. Fig. 11 (4): a striker shoots at once from an outer
// figure and waits in front of the middle one, which faces the keeper's figure.
// A rebound off a figure counts as that rod's shot whether the rod moved or not (a scripted
// idle keeper "clears" a ball it stands in front of). A terminal step's contact is seen
// through its events only (the state after it is the next episode's spawn), so a touch in
// the last step blocks or ends a shot but starts none, and the last step counts for no
// position (on the line).
#pragma once

#include <cstdint>
#include <nlohmann/json.hpp>
#include <vector>

#include "rl/agents/episode_runner.h"

namespace foos {

// m/s along x: a touch that sends the ball faster than this away from the rod is a shot
// (a ball dribbled or stopped by the figure is not). The rods' feet reach 3.5 m/s laterally
// and about 10 m/s at the toe, so a kick passes it and a stopping touch does not.
inline constexpr float kShotSpeed = 1.0f;

// One spawn class of one match: sums over its counted episodes.
struct PlayStyle {
  int64_t episodes = 0, steps = 0;
  int64_t striker_shots = 0;
  int64_t episodes_with_shot = 0;  // episodes in which the striker shot at least once
  int64_t first_shot_steps = 0;    // summed over episodes_with_shot
  int64_t shots_blocked = 0, shots_scored = 0;
  int64_t keeper_front_steps = 0;    // steps with the ball in front of the keeper's figures
  int64_t keeper_on_line_steps = 0;  // of those, steps with a keeper figure on the line
  int64_t keeper_shots = 0, keeper_shots_past_striker = 0;
  int64_t goals = 0;  // episodes that end in a goal

  void add(const PlayStyle& o);
  // Rates (null where nothing was counted): shots per episode, the share of episodes with a
  // shot, the first shot's mean time in seconds, blocked and scored per striker shot, the
  // on-the-line share, keeper shots per episode and past the striker per keeper shot, the
  // goals per episode.
  nlohmann::json to_json(double control_hz) const;
};

// [0]: spawns in front of the striker, [1]: in front of the goalkeeper; the striker's
// spawns again per striker figure (figure_z: their z with the rod centred).
struct PlayStyleByClass {
  PlayStyle spawn[2];
  std::vector<PlayStyle> striker_figure;
  std::vector<float> figure_z;
  void add(const PlayStyleByClass& o);
  // {"striker_spawns": ..., "goalkeeper_spawns": ..., "striker_spawns_by_figure": [{"figure_z":
  // z, ...}, ...]}
  nlohmann::json to_json(double control_hz) const;
};

// Counts a runner's game episodes per match. Call start() after runner.reset() and
// after_step() after every runner.step(); it counts exactly the episodes the runner's
// tallies count (its episodes_per_env quota included).
class PlayStyleCounter {
 public:
  PlayStyleCounter(const EpisodeRunner& runner, int episodes_per_env);
  void start(const EpisodeRunner& runner);
  void after_step(const EpisodeRunner& runner);
  const std::vector<PlayStyleByClass>& per_match() const { return matches_; }

 private:
  enum Flight : uint8_t { kNone = 0, kStrikerShot = 1, kKeeperShot = 2 };
  // the episode in progress of environment e begins: its class from the ball's spawn
  void begin(const BatchState& s, int e);

  int quota_;
  float keeper_x_, striker_x_, cover_, front_x_;
  std::vector<float> keeper_figures_, striker_figures_;
  std::vector<int> match_of_;
  std::vector<PlayStyleByClass> matches_;
  // per environment
  std::vector<uint8_t> cls_, flight_, figure_;
  std::vector<int32_t> steps_, first_shot_, done_;
  std::vector<PlayStyle> current_;  // the episode in progress
};

}  // namespace foos
