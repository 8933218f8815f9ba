// Ray-traced frames of a foosball table with Embree 3 (docs/viewing.md).
//
// The static table (mesh.h) is one Embree scene built once and, the camera being fixed,
// traced once per pixel into a cache. Each figure is an instance of one capsule mesh whose
// transform follows its rod, and the ball is an Embree sphere (RTC_GEOMETRY_TYPE_SPHERE_POINT),
// so a frame costs a rebuild of a scene of a few instances and rays against it only. Rays are
// traced in 4x4 pixel packets (rtcIntersect16 / rtcOccluded16) over 16x16 tiles spread across
// oneTBB threads.
#pragma once

#include <embree3/rtcore.h>

#include <Eigen/Core>
#include <memory>
#include <string>
#include <vector>

#include "engine/env.h"
#include "engine/table.h"
#include "view/mesh.h"

namespace foos {

struct Image {
  int width = 0, height = 0;
  std::vector<uint8_t> rgb;  // row-major, 3 bytes per pixel, top row first
  Image() = default;
  Image(int w, int h) : width(w), height(h), rgb(size_t(w) * size_t(h) * 3, 0) {}
  uint8_t* at(int x, int y) { return &rgb[(size_t(y) * size_t(width) + size_t(x)) * 3]; }
  const uint8_t* at(int x, int y) const {
    return &rgb[(size_t(y) * size_t(width) + size_t(x)) * 3];
  }
};

enum class CameraKind { top, side, player };
CameraKind camera_from_name(const std::string& name);  // throws std::invalid_argument
const char* camera_name(CameraKind k);

// Pinhole camera. Pixel (u, v) (u right, v down, pixel centres at +0.5) looks along
// forward + ((2u / W - 1) tan_x) right - ((2v / H - 1) tan_y) up.
struct Camera {
  Eigen::Vector3f position, forward, right, up;  // orthonormal
  float tan_half_fov_y = 0.5f;
  int width = 640, height = 360;

  float tan_half_fov_x() const { return tan_half_fov_y * float(width) / float(height); }
  Eigen::Vector3f ray_direction(float u, float v) const;  // not normalised
  // Image coordinates of a world point; false when it is behind the camera.
  bool project(const Eigen::Vector3f& p, float* u, float* v) const;
};
Camera make_camera(CameraKind kind, const TableDesc& t, int width, int height);

struct RenderOptions {
  int width = 640, height = 360;
  CameraKind camera = CameraKind::top;
  bool shadows = true;
  bool overlay = true;
  // Embree's kernel set (view/embree_device.h): "" = $FOOS_EMBREE_ISA or auto; "sse4.2",
  // "avx", "avx2" or "avx512" force one. The pictures are the same with every set.
  std::string isa;
};

// Text drawn over a frame: one string per line, upper-cased, 5x7 font at `scale`.
void draw_text(Image& img, int x, int y, const std::string& text, int scale, const uint8_t rgb[3]);
// Width in pixels of `text` at `scale`.
int text_width(const std::string& text, int scale);

class Renderer {
 public:
  Renderer(const EnvConfig& cfg, const RenderOptions& opt);
  ~Renderer();
  Renderer(const Renderer&) = delete;
  Renderer& operator=(const Renderer&) = delete;

  // Ray-traces one frame of the state into `out` (resized to width x height). The overlay
  // lines are drawn when options().overlay is set.
  void render(const EnvSnapshot& s, Image& out, const std::vector<std::string>& overlay = {});
  const Camera& camera() const { return camera_; }
  const RenderOptions& options() const { return opt_; }

 private:
  void update_scene(const EnvSnapshot& s);
  void build_static_cache();
  EnvConfig cfg_;
  RenderOptions opt_;
  Camera camera_;
  RTCDevice device_ = nullptr;
  RTCScene static_scene_ = nullptr;  // the table (mesh.h), built once
  RTCScene scene_ = nullptr;         // the moving parts: figure instances and the ball
  RTCScene figure_scene_ = nullptr;  // one capsule, instanced per figure
  std::vector<unsigned> instance_ids_;
  std::vector<Role> instance_roles_;
  unsigned ball_id_ = 0;
  std::vector<Material> static_material_;  // by geometry id in static_scene_
  std::vector<Material> geom_material_;    // by geometry id in scene_
  // Per pixel, traced once (the camera is fixed): the table's hit distance, its colour lit
  // and in shadow, the shadow ray origin, and whether the sun reaches it past the table.
  bool cache_ready_ = false;
  std::vector<float> cache_t_;
  std::vector<uint8_t> cache_lit_, cache_dark_;  // RGB
  std::vector<Eigen::Vector3f> cache_p_;
  std::vector<uint8_t> cache_receives_;
};

// The overlay text of a frame: time, both rods' commands and the events of `recent_events`
// (drawn as a highlighted banner line).
std::vector<std::string> overlay_lines(const EnvSnapshot& s, uint8_t recent_events,
                                       const std::string& striker, const std::string& goalkeeper,
                                       int track, int num_tracks);

// Embree device errors become exceptions (message names the call).
void embree_check(RTCDevice device, const char* what);

}  // namespace foos
