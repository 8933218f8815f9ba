// End to end: headless Chromium renders report.html and the screenshot is not blank.
// Needs Debian's chromium (scripts/test --browser installs it); skipped where it is absent.
#include <fmt/core.h>
#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <set>

#include "view/gif.h"
#include "view/report.h"

namespace foos {
namespace {

namespace fs = std::filesystem;

TEST(Browser, ReportRendersInHeadlessChromium) {
  const char* chromium = "/usr/bin/chromium";
  if (!fs::exists(chromium))
    GTEST_SKIP() << chromium << " is not installed (scripts/test --browser installs it)";
  const fs::path dir = fs::temp_directory_path() / fmt::format("foos_browser_{}", ::getpid());
  fs::remove_all(dir);
  fs::create_directories(dir / "run");
  {
    std::ofstream f(dir / "run" / "progress.csv");
    f << "samples,wall_s,mean_return,goal_rate,behind_striker_rate,mean_episode_steps,train/"
         "value_loss\n";
    for (int i = 1; i <= 30; ++i)
      f << i * 2048 << "," << 0.2 * i << "," << std::tanh(i / 10.0) << "," << 0.02 * i << ",0.2,"
        << 60 - i << "," << 1.0 / i << "\n";
  }
  const std::string html = write_run_report((dir / "run").string());
  const fs::path shot = dir / "shot.png";
  const std::string cmd = fmt::format(
      "{} --headless --no-sandbox --disable-gpu --disable-quic --no-first-run "
      "--disable-background-networking --disable-component-update --disable-sync "
      "--user-data-dir={} --screenshot={} --window-size=1280,900 file://{} >{} 2>&1",
      chromium, (dir / "profile").string(), shot.string(), html, (dir / "chromium.log").string());
  ASSERT_EQ(std::system(cmd.c_str()), 0) << cmd;
  ASSERT_TRUE(fs::exists(shot)) << "no screenshot; see " << (dir / "chromium.log");
  const Image img = read_png(shot.string());
  EXPECT_EQ(img.width, 1280);
  EXPECT_EQ(img.height, 900);
  // Not blank: charts, text and lines give many colours and a fair share of non-background.
  std::set<uint32_t> colours;
  long non_background = 0;
  const uint8_t* bg = img.at(img.width - 1, img.height - 1);
  for (int y = 0; y < img.height; ++y)
    for (int x = 0; x < img.width; ++x) {
      const uint8_t* p = img.at(x, y);
      colours.insert(uint32_t(p[0]) << 16 | uint32_t(p[1]) << 8 | p[2]);
      non_background +=
          std::abs(int(p[0]) - bg[0]) + std::abs(int(p[1]) - bg[1]) + std::abs(int(p[2]) - bg[2]) >
          30;
    }
  EXPECT_GT(colours.size(), 20u);
  EXPECT_GT(double(non_background) / (double(img.width) * img.height), 0.01);
  fs::remove_all(dir);
}

}  // namespace
}  // namespace foos
