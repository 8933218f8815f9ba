#include "rl/agents/play_style.h"

#include <cmath>

namespace foos {

void PlayStyle::add(const PlayStyle& o) {
  episodes += o.episodes, steps += o.steps;
  striker_shots += o.striker_shots, episodes_with_shot += o.episodes_with_shot;
  first_shot_steps += o.first_shot_steps;
  shots_blocked += o.shots_blocked, shots_scored += o.shots_scored;
  keeper_front_steps += o.keeper_front_steps, keeper_on_line_steps += o.keeper_on_line_steps;
  keeper_shots += o.keeper_shots, keeper_shots_past_striker += o.keeper_shots_past_striker;
  goals += o.goals;
}

void PlayStyleByClass::add(const PlayStyleByClass& o) {
  spawn[0].add(o.spawn[0]);
  spawn[1].add(o.spawn[1]);
  if (striker_figure.empty()) {
    striker_figure.resize(o.striker_figure.size());
    figure_z = o.figure_z;
  }
  for (size_t f = 0; f < o.striker_figure.size() && f < striker_figure.size(); ++f)
    striker_figure[f].add(o.striker_figure[f]);
}

namespace {

nlohmann::json ratio(double x, int64_t n) {
  if (n <= 0) return nullptr;
  return x / double(n);
}

}  // namespace

nlohmann::json PlayStyle::to_json(double control_hz) const {
  return {{"episodes", episodes},
          {"striker_shots_per_episode", ratio(double(striker_shots), episodes)},
          {"episodes_with_striker_shot", ratio(double(episodes_with_shot), episodes)},
          {"first_shot_s", ratio(double(first_shot_steps) / control_hz, episodes_with_shot)},
          {"striker_shots_blocked", ratio(double(shots_blocked), striker_shots)},
          {"striker_shots_scored", ratio(double(shots_scored), striker_shots)},
          {"keeper_on_line", ratio(double(keeper_on_line_steps), keeper_front_steps)},
          {"keeper_shots_per_episode", ratio(double(keeper_shots), episodes)},
          {"keeper_shots_past_striker", ratio(double(keeper_shots_past_striker), keeper_shots)},
          {"goal_rate", ratio(double(goals), episodes)},
          {"counts",
           {{"steps", steps},
            {"striker_shots", striker_shots},
            {"shots_blocked", shots_blocked},
            {"shots_scored", shots_scored},
            {"keeper_front_steps", keeper_front_steps},
            {"keeper_on_line_steps", keeper_on_line_steps},
            {"keeper_shots", keeper_shots},
            {"keeper_shots_past_striker", keeper_shots_past_striker},
            {"goals", goals}}}};
}

nlohmann::json PlayStyleByClass::to_json(double control_hz) const {
  nlohmann::json by_figure = nlohmann::json::array();
  for (size_t f = 0; f < striker_figure.size(); ++f) {
    nlohmann::json j = striker_figure[f].to_json(control_hz);
    j["figure_z"] = f < figure_z.size() ? figure_z[f] : 0.0f;
    by_figure.push_back(j);
  }
  return {{"striker_spawns", spawn[0].to_json(control_hz)},
          {"goalkeeper_spawns", spawn[1].to_json(control_hz)},
          {"striker_spawns_by_figure", by_figure}};
}

PlayStyleCounter::PlayStyleCounter(const EpisodeRunner& runner, int episodes_per_env)
    : quota_(episodes_per_env) {
  const TableDesc& t = runner.env().config().table;
  keeper_x_ = t.goalkeeper.x;
  striker_x_ = t.striker.x;
  cover_ = t.figure_radius + t.ball_radius;
  front_x_ = keeper_x_ + cover_;
  keeper_figures_ = t.goalkeeper.figure_offsets;
  striker_figures_ = t.striker.figure_offsets;
  const int E = runner.env().num_envs();
  match_of_.assign(size_t(E), -1);
  for (size_t m = 0; m < runner.matches().size(); ++m) {
    const Match& mt = runner.matches()[m];
    for (int e = mt.begin; e < mt.begin + mt.count; ++e) match_of_[size_t(e)] = int(m);
  }
  PlayStyleByClass none;
  none.striker_figure.resize(striker_figures_.size());
  none.figure_z = striker_figures_;
  matches_.assign(runner.matches().size(), none);
  cls_.assign(size_t(E), 0);
  figure_.assign(size_t(E), 0);
  flight_.assign(size_t(E), kNone);
  steps_.assign(size_t(E), 0);
  first_shot_.assign(size_t(E), -1);
  done_.assign(size_t(E), 0);
  current_.assign(size_t(E), PlayStyle{});
}

void PlayStyleCounter::begin(const BatchState& s, int e) {
  const size_t i = size_t(e);
  // the spawn lines lie in front of each rod; the midpoint between the rods tells them apart
  cls_[i] = s.px[e] > 0.5f * (keeper_x_ + striker_x_) ? 0 : 1;
  // the striker figure the ball lies in front of (the rods are centred at a spawn)
  uint8_t nearest = 0;
  for (size_t f = 1; f < striker_figures_.size(); ++f)
    if (std::abs(s.pz[e] - striker_figures_[f]) < std::abs(s.pz[e] - striker_figures_[nearest]))
      nearest = uint8_t(f);
  figure_[i] = nearest;
  flight_[i] = kNone;
  steps_[i] = 0;
  first_shot_[i] = -1;
  current_[i] = PlayStyle{};
}

void PlayStyleCounter::start(const EpisodeRunner& runner) {
  const BatchState& s = runner.env().state();
  for (size_t e = 0; e < match_of_.size(); ++e) {
    done_[e] = 0;
    if (match_of_[e] >= 0) begin(s, int(e));
  }
}

void PlayStyleCounter::after_step(const EpisodeRunner& runner) {
  const BatchState& s = runner.env().state();
  const RodState& keeper = s.rod[int(Role::goalkeeper)];
  const uint8_t* events = runner.events();
  const uint8_t* terminated = runner.terminated();
  const uint8_t* truncated = runner.truncated();
  for (size_t i = 0; i < match_of_.size(); ++i) {
    const int m = match_of_[i];
    if (m < 0 || (quota_ > 0 && done_[i] >= quota_)) continue;
    const int e = int(i);
    PlayStyle& p = current_[i];
    const bool ended = terminated[i] || truncated[i];
    const uint8_t ev = events[i];
    p.steps += 1;
    steps_[i] += 1;
    const bool striker_touch = ev & kEventContactStriker;
    const bool keeper_touch = ev & kEventContactGoalkeeper;
    // a touch ends the shot in flight: a keeper's touch blocks a striker's shot
    if (keeper_touch && flight_[i] == kStrikerShot) p.shots_blocked += 1;
    if (striker_touch || keeper_touch) flight_[i] = kNone;
    if (ended) {
      if ((ev & kEventGoal) && flight_[i] == kStrikerShot) p.shots_scored += 1;
      if ((ev & kEventBehindStriker) && flight_[i] == kKeeperShot) p.keeper_shots_past_striker += 1;
      p.episodes = 1;
      p.goals = (ev & kEventGoal) ? 1 : 0;
      if (first_shot_[i] >= 0) p.episodes_with_shot = 1, p.first_shot_steps = first_shot_[i];
      matches_[size_t(m)].spawn[cls_[i]].add(p);
      if (cls_[i] == 0) matches_[size_t(m)].striker_figure[figure_[i]].add(p);
      done_[i] += 1;
      begin(s, e);  // the state holds the next episode's spawn
      continue;
    }
    const float vx = s.vx[e];
    if (striker_touch && !keeper_touch && vx < -kShotSpeed) {
      p.striker_shots += 1;
      flight_[i] = kStrikerShot;
      if (first_shot_[i] < 0) first_shot_[i] = steps_[i];
    } else if (keeper_touch && !striker_touch && vx > kShotSpeed) {
      p.keeper_shots += 1;
      flight_[i] = kKeeperShot;
    }
    const float x = s.px[e];
    if (x > front_x_) {
      p.keeper_front_steps += 1;
      const float z_line = s.pz[e] * keeper_x_ / x;  // the ball-to-goal line at the keeper rod
      for (float offset : keeper_figures_)
        if (std::abs(offset + keeper.lateral[e] - z_line) <= cover_) {
          p.keeper_on_line_steps += 1;
          break;
        }
    }
  }
}

}  // namespace foos
