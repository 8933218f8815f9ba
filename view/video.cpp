#include "view/video.h"

#include <fmt/core.h>

#include <chrono>
#include <cmath>
#include <filesystem>
#include <memory>
#include <stdexcept>
#include <vector>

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

// The timeline: (track, entry) pairs, one per engine step; a terminal entry shares the
// step of the reset state after it, so it is shown on the frame before that one.
struct Entry {
  int track;
  size_t k;
};

std::vector<Entry> replay_timeline(const Replay& replay, int track) {
  std::vector<Entry> timeline;
  for (int t = 0; t < int(replay.tracks.size()); ++t) {
    if (track >= 0 && t != track) continue;
    for (size_t k = 0; k < replay.tracks[size_t(t)].steps.size(); ++k) timeline.push_back({t, k});
  }
  if (timeline.empty()) throw std::invalid_argument("the replay has no recorded steps to render");
  return timeline;
}

// Where the frames go: a GIF, an MP4, or numbered PNG files in a folder.
class FrameSink {
 public:
  FrameSink(OutKind kind, const VideoOptions& opt) {
    if (kind == OutKind::gif) {
      gif_ = std::make_unique<GifWriter>(opt.out, opt.render.width, opt.render.height, opt.fps);
    } else if (kind == OutKind::mp4) {
      mp4_ = std::make_unique<Mp4Writer>(opt.out, opt.render.width, opt.render.height, opt.fps);
    } else {
      dir_ = opt.out;
      std::filesystem::create_directories(dir_);
    }
  }
  void add(const Image& img, long f) {
    if (gif_) gif_->add_frame(img);
    if (mp4_) mp4_->add_frame(img);
    if (!dir_.empty())
      write_png((std::filesystem::path(dir_) / fmt::format("frame_{:05d}.png", f)).string(), img);
  }
  void close() {
    if (gif_) gif_->close();
    if (mp4_) mp4_->close();
  }

 private:
  std::unique_ptr<GifWriter> gif_;
  std::unique_ptr<Mp4Writer> mp4_;
  std::string dir_;
};

// Which timeline entry each output frame shows, and the events drawn on it: those of the
// entries since the previous frame, and a terminal event for half a second after it.
class FramePicker {
 public:
  FramePicker(const Replay& replay, const std::vector<Entry>& timeline, const EnvConfig& cfg,
              double fps)
      : replay_(replay),
        timeline_(timeline),
        steps_per_frame_(double(cfg.table.control_hz) / fps),
        banner_length_(int(std::ceil(0.5 * fps))) {}

  // The entry of frame f and its events; false past the end of the timeline.
  bool pick(long f, size_t* entry, uint8_t* events) {
    size_t idx = size_t(std::floor(double(f) * steps_per_frame_));
    if (idx >= timeline_.size()) return false;
    // Show a terminal state if one lies between the previous frame and this one.
    uint8_t recent = 0;
    for (size_t j = (f == 0 ? 0 : last_ + 1); j <= idx; ++j) {
      const ReplayTrack& tr = replay_.tracks[size_t(timeline_[j].track)];
      recent |= tr.steps[timeline_[j].k].events;
      if (tr.is_final(timeline_[j].k)) idx = j;  // the moment the episode ended
    }
    last_ = idx;
    if (recent & kTerminal) {
      banner_ = recent;
      banner_frames_ = banner_length_;
    } else if (banner_frames_ > 0) {
      --banner_frames_;
      recent |= banner_;
    }
    *entry = idx;
    *events = recent;
    return true;
  }

 private:
  static constexpr uint8_t kTerminal =
      kEventGoal | kEventBehindStriker | kEventStopped | kEventTimeout;
  const Replay& replay_;
  const std::vector<Entry>& timeline_;
  const double steps_per_frame_;
  const int banner_length_;
  size_t last_ = 0;
  int banner_frames_ = 0;
  uint8_t banner_ = 0;
};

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
  const std::vector<Entry> timeline = replay_timeline(replay, opt.track);

  VideoStats st;
  FrameSink sink(kind, opt);
  Renderer renderer(cfg, opt.render);
  Image img;
  FramePicker picker(replay, timeline, cfg, opt.fps);
  size_t idx = 0;
  uint8_t events = 0;
  for (long f = 0;; ++f) {
    if (opt.max_frames > 0 && f >= opt.max_frames) break;
    if (!picker.pick(f, &idx, &events)) break;
    const Entry& e = timeline[idx];
    const EnvSnapshot& s = replay.tracks[size_t(e.track)].steps[e.k];
    const auto lines = overlay_lines(s, events, replay.striker_policy, replay.goalkeeper_policy,
                                     e.track, int(replay.tracks.size()));
    const auto r0 = clock::now();
    renderer.render(s, img, lines);
    st.render_s += std::chrono::duration<double>(clock::now() - r0).count();
    sink.add(img, f);
    ++st.frames;
  }
  sink.close();
  st.written = opt.out;
  st.total_s = std::chrono::duration<double>(clock::now() - t0).count();
  return st;
}

}  // namespace foos
