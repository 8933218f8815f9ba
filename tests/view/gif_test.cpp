// GIF and PNG round trips: what is decoded is what was written.
#include <gtest/gtest.h>

#include "tests/view/tmp_path.h"

#include <cmath>
#include <filesystem>

#include "view/gif.h"
#include "view/render.h"

namespace foos {
namespace {

using test::tmp_path;

std::vector<Image> rendered_frames(int n) {
  EnvConfig cfg;
  RenderOptions ro;
  ro.width = 160, ro.height = 90;
  Renderer r(cfg, ro);
  std::vector<Image> frames;
  for (int f = 0; f < n; ++f) {
    EnvSnapshot s{};
    s.time = float(f) / 30.0f;
    s.ball_pos[0] = 0.1f + 0.03f * float(f), s.ball_pos[1] = cfg.table.ball_radius;
    s.rod_angle[1] = 0.2f * float(f);
    Image img;
    r.render(s, img, overlay_lines(s, f == n - 1 ? kEventGoal : 0, "tracker", "idle", 0, 1));
    frames.push_back(img);
  }
  return frames;
}

TEST(Gif, RoundTripDecodesToTheQuantisedFrames) {
  const auto frames = rendered_frames(30);
  const std::string path = tmp_path("rt.gif");
  std::vector<std::vector<uint8_t>> expected;
  {
    GifWriter w(path, 160, 90, 30);
    for (const auto& f : frames) w.add_frame(f);
    const GifPalette* pal = w.palette();
    ASSERT_NE(pal, nullptr);
    for (const auto& f : frames) {
      std::vector<uint8_t> rgb;
      for (uint8_t i : pal->quantize(f))
        for (int c = 0; c < 3; ++c) rgb.push_back(pal->colors()[3 * size_t(i) + size_t(c)]);
      expected.push_back(rgb);
    }
    w.close();
  }
  int delay = 0;
  const auto decoded = read_gif(path, &delay);
  ASSERT_EQ(decoded.size(), frames.size());
  EXPECT_EQ(delay, 100);  // 30 frames at 30 fps: 1 s = 100 cs, delays of 3 and 4 cs
  double err = 0;
  for (size_t f = 0; f < frames.size(); ++f) {
    ASSERT_EQ(decoded[f].width, 160);
    ASSERT_EQ(decoded[f].height, 90);
    EXPECT_EQ(decoded[f].rgb, expected[f]) << "frame " << f;
    for (size_t i = 0; i < frames[f].rgb.size(); ++i)
      err += std::abs(int(frames[f].rgb[i]) - int(decoded[f].rgb[i]));
  }
  // The palette is fitted to the scene: the mean colour error stays small.
  EXPECT_LT(err / double(frames.size() * frames[0].rgb.size()), 6.0);
  // Consecutive frames differ (the ball moves), so this is not one frame repeated.
  EXPECT_NE(decoded[0].rgb, decoded[10].rgb);
  std::filesystem::remove(path);
}

TEST(Gif, RejectsBadRatesAndSizes) {
  EXPECT_THROW(GifWriter(tmp_path("x.gif"), 64, 64, 60), std::invalid_argument);
  GifWriter w(tmp_path("y.gif"), 64, 64, 20);
  EXPECT_THROW(w.add_frame(Image(32, 32)), std::invalid_argument);
  w.close();
  std::filesystem::remove(tmp_path("x.gif"));
  std::filesystem::remove(tmp_path("y.gif"));
}

TEST(Png, RoundTripIsExact) {
  const auto frames = rendered_frames(1);
  const std::string path = tmp_path("f.png");
  write_png(path, frames[0]);
  const Image back = read_png(path);
  EXPECT_EQ(back.width, frames[0].width);
  EXPECT_EQ(back.rgb, frames[0].rgb);
  std::filesystem::remove(path);
  EXPECT_THROW(read_png(path), std::runtime_error);
}

}  // namespace
}  // namespace foos
