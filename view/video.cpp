#include "view/video.h"

#include <fmt/core.h>

#include <chrono>
#include <filesystem>
#include <memory>
#include <stdexcept>

#include "view/gif.h"

namespace foos {

namespace {

enum class OutKind { gif, png_dir, mp4 };

OutKind out_kind(const std::string& out) {
  namespace fs = std::filesystem;
  auto ends = [&](const char* s) {
    const std::string e(s);
    return out.size() >= e.size() && out.compare(out.size() - e.size(), e.size(), e) == 0;
  };
  if (ends(".gif")) return OutKind::gif;
  if (ends(".mp4")) return OutKind::mp4;
  if (ends("/") || fs::is_directory(out)) return OutKind::png_dir;
  throw std::invalid_argument(fmt::format(
      "--out {}: use a .gif or .mp4 file, or a folder ending in / for PNG frames", out));
}

}  // namespace

VideoStats render_replay_video(const Replay& replay, const VideoOptions& opt) {
  using clock = std::chrono::steady_clock;
  const auto t0 = clock::now();
  if (!(opt.fps > 0 && opt.fps <= 1000))
    throw std::invalid_argument(fmt::format("--fps {} must be in (0, 1000]", opt.fps));
  if (opt.track >= int(replay.tracks.size()))
    throw std::invalid_argument(fmt::format("--track {}: the replay has {} tracks (0..{})",
                                            opt.track, replay.tracks.size(),
                                            int(replay.tracks.size()) - 1));
  const EnvConfig cfg = replay.config();
  const OutKind kind = out_kind(opt.out);

  // The timeline: (track, entry) pairs, one per engine step; a terminal entry shares the
  // step of the reset state after it, so it is shown on the frame before that one.
  struct Entry {
    int track;
    size_t k;
  };
  std::vector<Entry> timeline;
  for (int t = 0; t < int(replay.tracks.size()); ++t) {
    if (opt.track >= 0 && t != opt.track) continue;
    for (size_t k = 0; k < replay.tracks[size_t(t)].steps.size(); ++k) timeline.push_back({t, k});
  }
  if (timeline.empty()) throw std::invalid_argument("the replay has no recorded steps to render");

  VideoStats st;
  std::unique_ptr<GifWriter> gif;
  std::unique_ptr<Mp4Writer> mp4;
  std::string dir;
  if (kind == OutKind::gif) {
    gif = std::make_unique<GifWriter>(opt.out, opt.render.width, opt.render.height, opt.fps);
  } else if (kind == OutKind::mp4) {
    mp4 = std::make_unique<Mp4Writer>(opt.out, opt.render.width, opt.render.height, opt.fps);
  } else {
    dir = opt.out;
    std::filesystem::create_directories(dir);
  }
  Renderer renderer(cfg, opt.render);
  Image img;
  const double steps_per_frame = double(cfg.table.control_hz) / opt.fps;
  size_t last = 0;
  int banner_frames = 0;
  uint8_t banner = 0;
  const uint8_t terminal = kEventGoal | kEventBehindStriker | kEventStopped | kEventTimeout;
  for (long f = 0;; ++f) {
    size_t idx = size_t(std::floor(double(f) * steps_per_frame));
    if (idx >= timeline.size()) break;
    if (opt.max_frames > 0 && f >= opt.max_frames) break;
    // Show a terminal state if one lies between the previous frame and this one.
    uint8_t recent = 0;
    for (size_t j = (f == 0 ? 0 : last + 1); j <= idx; ++j) {
      const ReplayTrack& tr = replay.tracks[size_t(timeline[j].track)];
      recent |= tr.steps[timeline[j].k].events;
      if (tr.is_final(timeline[j].k)) idx = j;  // the moment the episode ended
    }
    last = idx;
    if (recent & terminal) {
      banner = recent;
      banner_frames = int(std::ceil(0.5 * opt.fps));
    } else if (banner_frames > 0) {
      --banner_frames;
      recent |= banner;
    }
    const Entry& e = timeline[idx];
    const EnvSnapshot& s = replay.tracks[size_t(e.track)].steps[e.k];
    const auto lines = overlay_lines(s, recent, replay.striker_policy, replay.goalkeeper_policy,
                                     e.track, int(replay.tracks.size()));
    const auto r0 = clock::now();
    renderer.render(s, img, lines);
    st.render_s += std::chrono::duration<double>(clock::now() - r0).count();
    if (gif) gif->add_frame(img);
    if (mp4) mp4->add_frame(img);
    if (!dir.empty())
      write_png((std::filesystem::path(dir) / fmt::format("frame_{:05d}.png", f)).string(), img);
    ++st.frames;
  }
  if (gif) gif->close();
  if (mp4) mp4->close();
  st.written = opt.out;
  st.total_s = std::chrono::duration<double>(clock::now() - t0).count();
  return st;
}

}  // namespace foos
