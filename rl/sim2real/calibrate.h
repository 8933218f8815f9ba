// Calibration from recorded play (foos calibrate): the randomisable parameters of the table
// fitted to ball trajectories, such as a camera's positions over time, and the tracks foos
// makes itself to test the fit (foos tracks). docs/sim-to-real.md.
//
// A track is a free ball on the table with both rods held still, upright and centred: its
// positions (x, z) at the control rate from its first frame, which begins a free roll of at
// least `start_frames` frames. Its start state is fitted from them (position and velocity
// by least squares at the window's middle; the ball rolls, w = v / r).
// Every candidate parameter set plays every track, one candidate per environment of one
// batch (BatchEnv::set_physics), and scores the mean over tracks of the RMS distance
// between its positions and the track's. The cross-entropy method (as foos plan's) moves a Gaussian
// over the parameters, each scaled to its range, towards the best candidates. A parameter is
// identified when moving it by a tenth of its range from the fit raises the error by at
// least `identified_rise` (10 %); the tracks cannot tell the others apart.
// rise: how much the score grows a tenth of the range away
#pragma once

#include <cstdint>
#include <functional>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "engine/table.h"

namespace foos {

struct Track {
  std::vector<float> x, z;  // m, one frame per control step from the first
};

// CSV with the header `track,t,x,z` (t in s, a frame every 1 / control_hz); rows of a track
// together and in time order. Throws std::runtime_error naming the file, the line and the fix.
std::vector<Track> read_tracks_csv(const std::string& path, float control_hz);
void write_tracks_csv(const std::string& path, const std::vector<Track>& tracks, float control_hz);

struct TrackOptions {
  int tracks = 24;
  double seconds = 1.0;           // frames per track: seconds * control_hz + 1
  float position_noise = 0.001f;  // m, Gaussian on each coordinate, as a camera's
  uint64_t seed = 1;
};
// Tracks of balls rolled from random places between the rods at 1 to 3 m/s in random
// directions on the table `hidden` (its own fixed parameters), with camera noise.
std::vector<Track> make_tracks(const EnvConfig& hidden, const TrackOptions& opt);

struct CalibrateOptions {
  // the parameters fitted (RandomParam names), each over cfg's randomize range or else its
  // default one (RandomizeDesc::real_table); empty: all
  std::vector<std::string> params;
  int population = 256;
  int iterations = 15;
  double elite_fraction = 0.1;
  double smoothing = 0.2;
  double identified_rise = 0.1;
  int start_frames = 13;  // frames of free roll the start state is fitted from (odd: centred)
  uint64_t seed = 1;
  int threads = 0;
};

using CalibrateProgress = std::function<void(int iteration, int iterations, double rmse)>;
// The fit as JSON: per parameter its value, range, rise and whether it is identified; the
// fit's RMS error (m); the table config of the fitted values ("table").
nlohmann::json calibrate(const EnvConfig& cfg, const std::vector<Track>& tracks,
                         const CalibrateOptions& opt, const CalibrateProgress& progress = {});

}  // namespace foos
