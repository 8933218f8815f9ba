// foos bench render: ray-traced frames per second of a replay-like scene.
#include <fmt/core.h>
#include <tbb/global_control.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <memory>
#include <nlohmann/json.hpp>

#include "cli/command.h"
#include "view/embree_device.h"
#include "view/render.h"

namespace foos::cli {

namespace {

struct BenchRenderArgs {
  int threads = 2, frames = 300;
  std::string size = "640x360", camera = "top";
  bool json = false, no_shadows = false;
};

Registrar reg("bench", [](CLI::App& bench) {
  auto a = std::make_shared<BenchRenderArgs>();
  CLI::App* c =
      bench.add_subcommand("render", "Frames per second of the Embree renderer (foos render)");
  c->add_option("--threads", a->threads, "Threads")
      ->check(CLI::Range(1, 1024))
      ->capture_default_str();
  c->add_option("--frames", a->frames, "Frames to render")
      ->check(CLI::Range(1, 1000000))
      ->capture_default_str();
  c->add_option("--size", a->size, "Image size WxH")->capture_default_str();
  c->add_option("--camera", a->camera, "top, side or player")
      ->check(CLI::IsMember({"top", "side", "player"}))
      ->capture_default_str();
  c->add_flag("--no-shadows", a->no_shadows, "No shadow rays");
  c->add_flag("--json", a->json, "One JSON line");
  c->callback([a] {
    tbb::global_control gc(tbb::global_control::max_allowed_parallelism, size_t(a->threads));
    RenderOptions ro;
    if (std::sscanf(a->size.c_str(), "%dx%d", &ro.width, &ro.height) != 2)
      throw std::invalid_argument(fmt::format("--size {}: use WxH, e.g. 640x360", a->size));
    ro.camera = camera_from_name(a->camera);
    ro.shadows = !a->no_shadows;
    EnvConfig cfg;
    Renderer r(cfg, ro);
    Image img;
    // A moving scene (ball rolling across, rods sliding and swinging) so that every frame
    // rebuilds the top-level BVH, as a real replay does; the overlay is drawn too.
    auto state = [&](int f) {
      EnvSnapshot s{};
      const float t = float(f) / 60.0f;
      s.time = t;
      s.ball_pos[0] = 0.1f + 0.3f * (0.5f + 0.5f * std::sin(t));
      s.ball_pos[1] = cfg.table.ball_radius;
      s.ball_pos[2] = 0.25f * std::sin(1.7f * t);
      for (int k = 0; k < kNumRoles; ++k) {
        s.rod_lateral[k] = 0.1f * std::sin(2.0f * t + float(k));
        s.rod_angle[k] = 0.8f * std::sin(3.0f * t + float(k));
      }
      return s;
    };
    for (int f = 0; f < 10; ++f)
      r.render(state(f), img, overlay_lines(state(f), 0, "tracker", "tracker", 0, 1));
    const auto t0 = std::chrono::steady_clock::now();
    for (int f = 0; f < a->frames; ++f)
      r.render(state(f), img, overlay_lines(state(f), 0, "tracker", "tracker", 0, 1));
    const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    const double fps = double(a->frames) / s;
    if (a->json) {
      nlohmann::json j;
      j["width"] = ro.width;
      j["height"] = ro.height;
      j["threads"] = a->threads;
      j["camera"] = a->camera;
      j["shadows"] = ro.shadows;
      j["frames"] = a->frames;
      j["fps"] = fps;
      j["embree_isa"] = resolved_embree_isa(ro.isa);
      j["ms_per_frame"] = 1e3 / fps;
      fmt::print("{}\n", j.dump());
    } else {
      fmt::print(
          "render {}x{} {} camera{}, {} threads, Embree {}: {:.1f} frames/s ({:.2f} ms/frame)\n",
          ro.width, ro.height, a->camera, ro.shadows ? "" : " (no shadows)", a->threads,
          resolved_embree_isa(ro.isa), fps, 1e3 / fps);
    }
  });
});

}  // namespace

}  // namespace foos::cli
