#include "rl/sim2real/calibrate.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <map>
#include <numeric>
#include <random>
#include <sstream>
#include <stdexcept>

#include "engine/env.h"
#include "engine/randomize.h"
#include "rl/files/file_io.h"

namespace foos {

using json = nlohmann::json;

// ---- tracks as CSV -------------------------------------------------------------------------

std::vector<Track> read_tracks_csv(const std::string& path, float control_hz) {
  std::ifstream in(path);
  if (!in)
    throw std::runtime_error(fmt::format("{}: cannot open the tracks file; check the path", path));
  std::string line;
  auto fail = [&](int n, const std::string& what) {
    throw std::runtime_error(fmt::format("{}:{}: {}", path, n, what));
  };
  if (!std::getline(in, line)) fail(1, "empty file; the first line must be the header track,t,x,z");
  if (!line.empty() && line.back() == '\r') line.pop_back();
  if (line != "track,t,x,z")
    fail(1, fmt::format("header '{}'; it must be track,t,x,z (t in s, x and z in m, the "
                        "table's frame: docs/engine.md)",
                        line));
  std::vector<Track> tracks;
  std::map<std::string, size_t> index;
  std::vector<double> t0;
  std::string last;
  const double dt = 1.0 / control_hz;
  for (int n = 2; std::getline(in, line); ++n) {
    if (!line.empty() && line.back() == '\r') line.pop_back();
    if (line.empty()) continue;
    std::stringstream ss(line);
    std::string id, ts, xs, zs;
    if (!std::getline(ss, id, ',') || !std::getline(ss, ts, ',') || !std::getline(ss, xs, ',') ||
        !std::getline(ss, zs, ','))
      fail(n, "needs 4 columns track,t,x,z");
    if (ss.peek() != std::char_traits<char>::eof())
      fail(n, fmt::format("'{}' has more than the 4 columns track,t,x,z", line));
    double t, x, z;
    try {
      size_t a, b, c;
      t = std::stod(ts, &a), x = std::stod(xs, &b), z = std::stod(zs, &c);
      if (a != ts.size() || b != xs.size() || c != zs.size()) throw std::invalid_argument("");
    } catch (const std::exception&) {
      fail(n, fmt::format("'{}' is not three numbers t,x,z after the track", line));
    }
    if (!std::isfinite(t) || !std::isfinite(x) || !std::isfinite(z))
      fail(n, "t, x and z must be finite");
    auto it = index.find(id);
    if (it == index.end()) {
      it = index.emplace(id, tracks.size()).first;
      tracks.emplace_back();
      t0.push_back(t);
    } else if (id != last) {
      fail(n, fmt::format("track '{}' continues after track '{}'; keep each track's rows "
                          "together",
                          id, last));
    }
    last = id;
    Track& tr = tracks[it->second];
    const double expect = t0[it->second] + dt * double(tr.x.size());
    if (std::fabs(t - expect) > 0.25 * dt)
      fail(n, fmt::format("t = {} s; frames must follow every 1/{} s (the table's "
                          "simulation.control_hz) without gaps, expected {:.6f}",
                          t, control_hz, expect));
    tr.x.push_back(float(x));
    tr.z.push_back(float(z));
  }
  if (tracks.empty()) fail(2, "no frames; give one row per frame of each track");
  return tracks;
}

void write_tracks_csv(const std::string& path, const std::vector<Track>& tracks, float control_hz) {
  std::string s = "track,t,x,z\n";
  for (size_t k = 0; k < tracks.size(); ++k)
    for (size_t f = 0; f < tracks[k].x.size(); ++f)
      s += fmt::format("{},{:.6f},{},{}\n", k, double(f) / control_hz, tracks[k].x[f],
                       tracks[k].z[f]);
  write_text_atomic(path, s);
}

// ---- playing tracks ------------------------------------------------------------------------

namespace {

struct Start {
  float x, z, vx, vz;
};

// The table the tracks are played on: no rest rule and no time limit (a track ends where
// its frames do), the table's fixed parameters, exact sensors.
EnvConfig track_table(const EnvConfig& cfg) {
  EnvConfig c = cfg;
  c.task = Task::striker;
  c.table.rest_time = 3600.0f;
  c.table.time_limit = 3600.0f;
  c.table.possession_limit = 0.0f;
  c.randomize = RandomizeDesc{};
  c.sensors = SensorDesc{};
  return c;
}

// Positions [lane][frame] of a ball placed at starts[lane % starts.size()], rolling, with
// lane's parameters physics[lane / starts.size()], for `frames` frames (frame 0 the start).
// A lane whose episode ends (a goal, behind the striker) keeps its last position. touched:
// whether a figure met the ball in each lane.
void play_tracks(const EnvConfig& table, const std::vector<Start>& starts,
                 const std::vector<PhysicsValues>& physics, int frames, int threads,
                 std::vector<std::vector<float>>& xs, std::vector<std::vector<float>>& zs,
                 std::vector<uint8_t>* touched = nullptr) {
  const int K = int(starts.size()), lanes = K * int(physics.size());
  BatchEnv env(table, lanes, 1, threads);
  BatchState& s = env.mutable_state();
  const float r = table.table.ball_radius;
  for (int i = 0; i < lanes; ++i) {
    env.set_physics(i, physics[size_t(i / K)]);
    const Start& st = starts[size_t(i % K)];
    s.px[i] = st.x, s.py[i] = r, s.pz[i] = st.z;
    s.vx[i] = st.vx, s.vy[i] = 0.0f, s.vz[i] = st.vz;
    // rolling: v + w x (-r y) = 0
    s.wx[i] = st.vz / r, s.wy[i] = 0.0f, s.wz[i] = -st.vx / r;
  }
  xs.assign(size_t(lanes), std::vector<float>(size_t(frames)));
  zs.assign(size_t(lanes), std::vector<float>(size_t(frames)));
  std::vector<uint8_t> ended(static_cast<size_t>(lanes), 0);
  std::vector<EnvSnapshot> finals(static_cast<size_t>(lanes));
  StepOutputs out;
  out.final_snapshots = finals.data();
  std::vector<uint8_t> events(static_cast<size_t>(lanes));
  out.events = events.data();
  for (int i = 0; i < lanes; ++i) xs[i][0] = s.px[i], zs[i][0] = s.pz[i];
  if (touched) touched->assign(static_cast<size_t>(lanes), 0);
  for (int f = 1; f < frames; ++f) {
    env.step(out);
    for (int i = 0; i < lanes; ++i) {
      if (touched && !ended[i] && (events[i] & (kEventContactStriker | kEventContactGoalkeeper)))
        (*touched)[i] = 1;
      if (!ended[i] && (events[i] & kEndEvents)) {
        ended[i] = 1;
        xs[i][f] = finals[i].ball_pos[0], zs[i][f] = finals[i].ball_pos[2];
      } else if (ended[i]) {
        xs[i][f] = xs[i][f - 1], zs[i][f] = zs[i][f - 1];
      } else {
        xs[i][f] = s.px[i], zs[i][f] = s.pz[i];
      }
    }
  }
}

// The start state of a track: a parabola fitted by least squares to each coordinate of
// its first n frames (a free roll, slowing at a constant rate: the track must start so),
// centred on the window's middle frame m = (n - 1) / 2 (n odd), gives the position and the
// velocity there: with tau = t - t_m symmetric, the constant and the slope of
// x = x_m + v tau + c tau^2 come out of the normal equations without bias. The track is
// compared from frame m on.
Start fit_start(const Track& t, int n, float control_hz, int* first) {
  n = std::clamp<int>(n, 1, int(t.x.size()) - 1);
  const int m = (n - 1) / 2;
  *first = m;
  Start s{t.x[m], t.z[m], 0.0f, 0.0f};
  if (n < 3) return s;
  // symmetric tau: odd moments vanish; S0 = n, S2 = sum tau^2, S4 = sum tau^4
  double s2 = 0, s4 = 0;
  for (int k = 0; k < 2 * m + 1; ++k) {
    const double tau = (k - m) / double(control_hz);
    s2 += tau * tau, s4 += tau * tau * tau * tau;
  }
  const int w = 2 * m + 1;  // the symmetric window
  auto fit = [&](const std::vector<float>& x, float& value, float& slope) {
    double y0 = 0, y1 = 0, y2 = 0;
    for (int k = 0; k < w; ++k) {
      const double tau = (k - m) / double(control_hz);
      y0 += x[k], y1 += tau * x[k], y2 += tau * tau * x[k];
    }
    // [w s2; s2 s4] (x_m, c) = (y0, y2);  s2 v = y1
    const double det = w * s4 - s2 * s2;
    value = float((y0 * s4 - s2 * y2) / det);
    slope = float(y1 / s2);
  };
  fit(t.x, s.x, s.vx);
  fit(t.z, s.z, s.vz);
  return s;
}

struct Axis {
  int param;
  float lo, hi;
};

}  // namespace

std::vector<Track> make_tracks(const EnvConfig& hidden, const TrackOptions& opt) {
  if (opt.tracks < 1) throw std::invalid_argument("--tracks must be at least 1");
  const EnvConfig table = track_table(hidden);
  const TableDesc& t = table.table;
  std::mt19937_64 rng(opt.seed);
  std::uniform_real_distribution<float> u(0.0f, 1.0f);
  const int frames = std::max(2, int(std::lround(opt.seconds * t.control_hz)) + 1);
  // A track starts with a free roll of kFree frames (what calibrate fits its start from),
  // and no figure meets its ball: a still foot's round capsule turns a millimetre's error of
  // the fitted start into a different deflection, and the tracks would measure that, not
  // the table. Starts are drawn until enough qualify.
  const int kFree = std::min(frames, 16);
  std::vector<Start> starts;
  std::vector<std::vector<float>> xs, zs;
  std::vector<uint8_t> touched;
  for (int tries = 0; int(starts.size()) < opt.tracks; ++tries) {
    if (tries > 1000 * opt.tracks)
      throw std::runtime_error("foos tracks: found no start that rolls freely; widen the table");
    // between the rods' reaches, clear of the side walls
    const float x = t.goalkeeper.x + 0.1f + u(rng) * (t.striker.x - t.goalkeeper.x - 0.2f);
    const float z = (2 * u(rng) - 1) * (t.half_width() - 0.08f);
    const float speed = 1.0f + 2.0f * u(rng), angle = 6.2831853f * u(rng);
    const Start s{x, z, speed * std::cos(angle), speed * std::sin(angle)};
    play_tracks(table, {s}, {physics_values(t)}, kFree, 1, xs, zs);
    bool straight = true;
    for (int f = 1; f + 1 < kFree && straight; ++f) {
      const double ax = xs[0][f] - xs[0][f - 1], az = zs[0][f] - zs[0][f - 1];
      const double bx = xs[0][f + 1] - xs[0][f], bz = zs[0][f + 1] - zs[0][f];
      straight = ax * bx + az * bz > 0.9999 * std::hypot(ax, az) * std::hypot(bx, bz);
    }
    if (!straight) continue;
    play_tracks(table, {s}, {physics_values(t)}, frames, 1, xs, zs, &touched);
    if (!touched[0]) starts.push_back(s);
  }
  play_tracks(table, starts, {physics_values(t)}, frames, 0, xs, zs);
  std::normal_distribution<float> noise(0.0f, 1.0f);
  std::vector<Track> tracks(starts.size());
  for (size_t k = 0; k < starts.size(); ++k) {
    // a track ends with its ball's episode (a goal, behind the striker)
    int n = frames;
    while (n > 2 && xs[k][size_t(n - 1)] == xs[k][size_t(n - 2)] &&
           zs[k][size_t(n - 1)] == zs[k][size_t(n - 2)])
      --n;
    for (int f = 0; f < n; ++f) {
      tracks[k].x.push_back(xs[k][f] + opt.position_noise * noise(rng));
      tracks[k].z.push_back(zs[k][f] + opt.position_noise * noise(rng));
    }
  }
  return tracks;
}

// ---- the fit -----------------------------------------------------------------------------

json calibrate(const EnvConfig& cfg, const std::vector<Track>& tracks, const CalibrateOptions& o,
               const CalibrateProgress& progress) {
  if (tracks.empty()) throw std::invalid_argument("calibrate: no tracks");
  if (o.population < 4) throw std::invalid_argument("--population must be at least 4");
  if (o.iterations < 1) throw std::invalid_argument("--iterations must be at least 1");
  const EnvConfig table = track_table(cfg);
  const float hz = cfg.table.control_hz;
  std::vector<Axis> axes;
  const RandomizeDesc defaults = RandomizeDesc::real_table();
  auto add = [&](int k) {
    const DrawRange r = cfg.randomize.on[k] ? cfg.randomize.range[k] : defaults.range[k];
    axes.push_back({k, r.lo, r.hi});
  };
  if (o.params.empty())
    for (int k = 0; k < kNumRandomParams; ++k) add(k);
  for (const std::string& name : o.params) {
    for (const Axis& a : axes)
      if (random_param_name(RandomParam(a.param)) == name)
        throw std::invalid_argument(
            fmt::format("--params: '{}' is named twice; name it once", name));
    try {
      add(int(random_param_from_name(name)));
    } catch (const ConfigError& e) {
      throw std::invalid_argument(fmt::format("--params: {}", e.what()));
    }
  }
  std::vector<Start> starts;
  std::vector<Track> compared;  // each track from the frame its start state is fitted at
  int frames = 0;
  size_t samples = 0;
  for (const Track& t : tracks) {
    if (int(t.x.size()) < o.start_frames + 2)
      throw std::invalid_argument(fmt::format(
          "calibrate: a track of {} frames; every track needs more than {} (its first {} fit "
          "its start state)",
          t.x.size(), o.start_frames + 1, o.start_frames));
    int first = 0;
    starts.push_back(fit_start(t, o.start_frames, hz, &first));
    Track c;
    c.x.assign(t.x.begin() + first, t.x.end());
    c.z.assign(t.z.begin() + first, t.z.end());
    frames = std::max(frames, int(c.x.size()));
    samples += c.x.size();
    compared.push_back(std::move(c));
  }
  const PhysicsValues nominal = physics_values(cfg.table);
  auto to_physics = [&](const std::vector<double>& u) {
    PhysicsValues v = nominal;
    for (size_t d = 0; d < axes.size(); ++d)
      v[axes[d].param] = axes[d].lo + float(std::clamp(u[d], 0.0, 1.0)) * (axes[d].hi - axes[d].lo);
    return v;
  };
  // The score of each candidate: the mean over tracks of each track's RMS distance (m)
  // between its positions and the candidate's. A mean of RMS errors, not one RMS over all
  // frames: a track that grazes a post or a corner ramp and diverges (a round edge turns a
  // fraction of a millimetre into a different bounce) weighs as one track, not as the
  // square of its error.
  // and, with per_track, the first candidate's RMS distance per track
  auto errors = [&](const std::vector<PhysicsValues>& cands,
                    std::vector<double>* per_track = nullptr) {
    std::vector<std::vector<float>> xs, zs;
    play_tracks(table, starts, cands, frames, o.threads, xs, zs);
    const size_t K = starts.size();
    std::vector<double> e(cands.size(), 0.0);
    if (per_track) per_track->assign(K, 0.0);
    for (size_t m = 0; m < cands.size(); ++m) {
      double sum = 0;
      for (size_t k = 0; k < K; ++k) {
        const Track& t = compared[k];
        double track_sum = 0;
        for (size_t f = 0; f < t.x.size(); ++f) {
          const double dx = xs[m * K + k][f] - t.x[f], dz = zs[m * K + k][f] - t.z[f];
          track_sum += dx * dx + dz * dz;
        }
        const double rms = std::sqrt(track_sum / double(t.x.size()));
        sum += rms;
        if (per_track && m == 0) (*per_track)[k] = rms;
      }
      e[m] = sum / double(K);
    }
    return e;
  };

  const size_t D = axes.size();
  std::vector<double> mean(D, 0.5), sd(D, 0.3), best_u(D, 0.5);
  double best = HUGE_VAL;
  std::mt19937_64 rng(o.seed);
  std::normal_distribution<double> normal(0.0, 1.0);
  const int n_elite = std::max(2, int(std::lround(o.elite_fraction * o.population)));
  json history = json::array();
  for (int it = 0; it < o.iterations; ++it) {
    std::vector<std::vector<double>> pop(size_t(o.population), std::vector<double>(D));
    for (int m = 0; m < o.population; ++m)
      for (size_t d = 0; d < D; ++d)
        pop[m][d] = m == 0 ? best_u[d] : std::clamp(mean[d] + sd[d] * normal(rng), 0.0, 1.0);
    std::vector<PhysicsValues> cands;
    for (const auto& u : pop) cands.push_back(to_physics(u));
    const std::vector<double> e = errors(cands);
    std::vector<int> order(size_t(o.population));
    std::iota(order.begin(), order.end(), 0);
    std::stable_sort(order.begin(), order.end(), [&](int a, int b) { return e[a] < e[b]; });
    if (e[order[0]] < best) best = e[order[0]], best_u = pop[order[0]];
    history.push_back(best);
    // refit: the elites' mean and spread, smoothed with the last distribution
    for (size_t d = 0; d < D; ++d) {
      double m = 0, v = 0;
      for (int j = 0; j < n_elite; ++j) m += pop[order[j]][d] / n_elite;
      for (int j = 0; j < n_elite; ++j)
        v += (pop[order[j]][d] - m) * (pop[order[j]][d] - m) / n_elite;
      mean[d] = o.smoothing * mean[d] + (1 - o.smoothing) * m;
      sd[d] = std::max(0.005, o.smoothing * sd[d] + (1 - o.smoothing) * std::sqrt(v));
    }
    if (progress) progress(it + 1, o.iterations, best);
  }

  // identifiability: the error a tenth of each range away from the fit, on both sides
  std::vector<PhysicsValues> probes{to_physics(best_u)};
  for (size_t d = 0; d < D; ++d)
    for (double step : {-0.1, 0.1}) {
      std::vector<double> u = best_u;
      u[d] = u[d] + step < 0 || u[d] + step > 1 ? u[d] - step : u[d] + step;  // stay inside
      probes.push_back(to_physics(u));
    }
  std::vector<double> track_rmse;
  const std::vector<double> pe = errors(probes, &track_rmse);
  const PhysicsValues fit = probes[0];
  json params = json::array(), materials = json::object(), motors = json::object();
  for (size_t d = 0; d < D; ++d) {
    const int k = axes[d].param;
    const double rise = 0.5 * (pe[1 + 2 * d] + pe[2 + 2 * d]) / std::max(pe[0], 1e-30) - 1.0;
    const bool identified = rise >= o.identified_rise;
    const std::string name = random_param_name(RandomParam(k));
    params.push_back({{"param", name},
                      {"value", fit[k]},
                      {"range", {axes[d].lo, axes[d].hi}},
                      {"unit", random_param_unit(RandomParam(k))},
                      {"rise", rise},
                      {"identified", identified}});
    if (!identified) continue;
    const bool motor = k >= int(RandomParam::lateral_speed);
    (motor ? motors : materials)[name] = fit[k];
  }
  json fitted = json::object();
  if (!materials.empty()) fitted["materials"] = materials;
  if (!motors.empty()) fitted["motors"] = motors;
  return {{"tracks", tracks.size()},    {"frames", samples},
          {"mean_track_rmse_m", pe[0]}, {"population", o.population},
          {"iterations", o.iterations}, {"mean_track_rmse_by_iteration", history},
          {"track_rmse_m", track_rmse}, {"identified_rise", o.identified_rise},
          {"params", params},           {"table", fitted}};
}

}  // namespace foos
