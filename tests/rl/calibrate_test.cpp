// foos calibrate and foos tracks: tracks of a table with hidden parameters and camera noise,
// fitted back; the CSV's errors.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>

#include "rl/sim2real/calibrate.h"
#include "tests/file_text.h"
#include "tests/rl/foos_cli.h"

namespace foos::test {
namespace {

namespace fs = std::filesystem;
using ::testing::HasSubstr;

std::string csv_error(const std::string& text) {
  const fs::path p = fs::temp_directory_path() / "foos_tracks_bad.csv";
  std::ofstream(p) << text;
  try {
    read_tracks_csv(p.string(), 60.0f);
  } catch (const std::runtime_error& e) {
    return e.what();
  }
  return "no error";
}

TEST(Calibrate, TracksCsvRoundTripsAndFailsClearly) {
  const fs::path p = fs::temp_directory_path() / "foos_tracks_rt.csv";
  TrackOptions o;
  o.tracks = 3;
  o.seconds = 0.5;
  const std::vector<Track> t = make_tracks(EnvConfig{}, o);
  write_tracks_csv(p.string(), t, 60.0f);
  const std::vector<Track> back = read_tracks_csv(p.string(), 60.0f);
  ASSERT_EQ(back.size(), 3u);
  for (size_t k = 0; k < 3; ++k) EXPECT_EQ(back[k].x, t[k].x);
  EXPECT_THAT(csv_error("id,t,x,y\n"), HasSubstr(":1: header 'id,t,x,y'; it must be track,t,x,z"));
  EXPECT_THAT(csv_error("track,t,x,z\n0,0,0.1,0\n0,0.05,0.1,0\n"),
              HasSubstr(":3: t = 0.05 s; frames must follow every 1/60 s"));
  EXPECT_THAT(csv_error("track,t,x,z\n0,0,0.1,0\n1,0,0.1,0\n0,0.0166667,0.1,0\n"),
              HasSubstr(":4: track '0' continues after track '1'"));
  EXPECT_THAT(csv_error("track,t,x,z\n0,0,abc,0\n"), HasSubstr(":2: '0,0,abc,0' is not three"));
  EXPECT_THAT(csv_error("track,t,x,z\n0,0,0.1,0.2,junk\n"), HasSubstr("more than the 4 columns"));
}

TEST(Calibrate, RecoversHiddenParametersAndSaysWhichTheTracksCannotIdentify) {
  // 64 one-second tracks of a table whose materials differ from the defaults, with 1 mm of
  // camera noise on each coordinate, fitted over the default ranges
  const fs::path dir = fs::temp_directory_path() / "foos_calibrate_test";
  fs::remove_all(dir);
  fs::create_directories(dir);
  std::ofstream(dir / "hidden.json") << R"({"materials": {"field_friction": 0.13,
      "rolling_deceleration": 0.42, "wall_restitution": 0.62, "wall_friction": 0.16,
      "figure_restitution": 0.45}})";
  std::string out;
  ASSERT_EQ(run_foos("tracks " + (dir / "tracks.csv").string() + " --tracks 64 --config " +
                         (dir / "hidden.json").string(),
                     &out, "foos_calibrate"),
            0)
      << out;
  ASSERT_EQ(run_foos("calibrate " + (dir / "tracks.csv").string() + " --quiet --out " +
                         (dir / "fit").string(),
                     &out, "foos_calibrate"),
            0)
      << out;
  const nlohmann::json fit =
      nlohmann::json::parse(read_file_text(dir / "fit" / "calibration.json"));
  std::map<std::string, nlohmann::json> p;
  for (const auto& x : fit["params"]) p[x["param"]] = x;
  // identified, within the tolerances docs/sim-to-real.md states (over 6 track seeds the
  // fits fell within 0.015 and 0.07 m/s^2 of the truth; asserted: 0.03 and 0.08 m/s^2)
  EXPECT_TRUE(p["wall_restitution"]["identified"].get<bool>());
  EXPECT_NEAR(p["wall_restitution"]["value"].get<double>(), 0.62, 0.03);
  EXPECT_TRUE(p["rolling_deceleration"]["identified"].get<bool>());
  EXPECT_NEAR(p["rolling_deceleration"]["value"].get<double>(), 0.42, 0.08);
  // the rods never move in the tracks and no figure meets their balls: their limits and
  // the figures' materials change nothing, and the fit says so
  for (const char* name : {"lateral_speed", "lateral_accel", "angular_speed", "angular_accel",
                           "figure_restitution", "figure_friction"}) {
    EXPECT_FALSE(p[name]["identified"].get<bool>()) << name;
    EXPECT_NEAR(p[name]["rise"].get<double>(), 0.0, 1e-9) << name;
  }
  // table.json holds the identified values as table keys, and loads as a config
  const std::string table = read_file_text(dir / "fit" / "table.json");
  EXPECT_THAT(table, HasSubstr("\"wall_restitution\""));
  EXPECT_NO_THROW(load_config((dir / "fit" / "table.json").string()));
  // errors name the file and the fix
  EXPECT_EQ(run_foos("calibrate " + (dir / "none.csv").string(), &out, "foos_calibrate"), 2);
  EXPECT_THAT(out, HasSubstr("none.csv: cannot open the tracks file"));
  fs::remove_all(dir);
}

}  // namespace
}  // namespace foos::test
