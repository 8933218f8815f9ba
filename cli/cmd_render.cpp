// foos render REPLAY --out FILE.gif|FILE.mp4|DIR/ [--camera top|side|player] [--size WxH] [--fps F]
#include <fmt/core.h>
#include <tbb/global_control.h>

#include <cstdio>
#include <memory>
#include <stdexcept>

#include "cli/command.h"
#include "view/replay.h"
#include "view/video.h"

namespace foos::cli {

namespace {

struct RenderArgs {
  std::string replay, out, camera = "top", size = "640x360";
  double fps = 30;
  int track = -1;
  int threads = 0;
  bool no_overlay = false, no_shadows = false;
};

void parse_size(const std::string& s, int* w, int* h) {
  if (std::sscanf(s.c_str(), "%dx%d", w, h) != 2 || *w < 16 || *h < 16 || *w > 8192 || *h > 8192)
    throw std::invalid_argument(
        fmt::format("--size {}: use WxH, e.g. 640x360 (16 to 8192 each)", s));
}

Registrar reg("", [](CLI::App& app) {
  auto a = std::make_shared<RenderArgs>();
  CLI::App* c =
      app.add_subcommand("render", "Ray-trace a replay into a GIF, PNG frames or an MP4 (Embree)");
  c->add_option("replay", a->replay, "Replay file (foos play --record)")->required();
  c->add_option("--out", a->out, "FILE.gif, FILE.mp4 (needs ffmpeg) or DIR/ for PNG frames")
      ->required();
  c->add_option("--camera", a->camera, "top, side or player")
      ->check(CLI::IsMember({"top", "side", "player"}))
      ->capture_default_str();
  c->add_option("--size", a->size, "Image size WxH")->capture_default_str();
  c->add_option("--fps", a->fps, "Frames per second of simulated time (GIF: at most 50)")
      ->capture_default_str();
  c->add_option("--track", a->track,
                "Render only this recorded environment (-1: all, one after another)")
      ->capture_default_str();
  c->add_option("--threads", a->threads, "Threads (0 = all cores)")
      ->check(CLI::Range(0, 1024))
      ->capture_default_str();
  c->add_flag("--no-overlay", a->no_overlay, "No text overlay");
  c->add_flag("--no-shadows", a->no_shadows, "No shadow rays");
  c->callback([a] {
    std::unique_ptr<tbb::global_control> gc;
    if (a->threads > 0)
      gc = std::make_unique<tbb::global_control>(tbb::global_control::max_allowed_parallelism,
                                                 a->threads);
    VideoOptions v;
    v.out = a->out;
    v.fps = a->fps;
    v.track = a->track;
    parse_size(a->size, &v.render.width, &v.render.height);
    v.render.camera = camera_from_name(a->camera);
    v.render.overlay = !a->no_overlay;
    v.render.shadows = !a->no_shadows;
    const Replay r = load_replay(a->replay);
    const VideoStats st = render_replay_video(r, v);
    fmt::print("{}: {} frames {}x{} ({} camera) in {:.2f} s, ray tracing {:.1f} frames/s\n",
               st.written, st.frames, v.render.width, v.render.height, a->camera, st.total_s,
               st.render_s > 0 ? double(st.frames) / st.render_s : 0.0);
  });
});

}  // namespace

}  // namespace foos::cli
