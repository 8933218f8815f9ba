#include "view/render.h"

#include <fmt/core.h>
#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <cstring>
#include <stdexcept>

#include "view/embree_device.h"

namespace foos {

using Eigen::Vector3f;

namespace {
#include "view/font.inc"

const uint8_t* glyph_rows(char c) {
  if (c >= 'a' && c <= 'z') c = char(c - 'a' + 'A');
  for (const Glyph& g : kFont)
    if (g.c == c) return g.rows;
  return nullptr;
}

// Albedo per material (linear-ish RGB in [0, 1]).
const Vector3f kAlbedo[kNumMaterials] = {
    {0.10f, 0.42f, 0.16f},  // field
    {0.50f, 0.34f, 0.20f},  // wall (wood)
    {0.06f, 0.06f, 0.07f},  // goal
    {0.14f, 0.50f, 0.22f},  // ramp
    {0.72f, 0.72f, 0.75f},  // rod
    {0.12f, 0.28f, 0.85f},  // goalkeeper
    {0.85f, 0.14f, 0.12f},  // striker
    {0.96f, 0.94f, 0.86f},  // ball
};
const Vector3f kBackground(0.13f, 0.14f, 0.16f);  // no hit
const float kAmbient = 0.35f;

Vector3f look_at_forward(const Vector3f& pos, const Vector3f& target) {
  return (target - pos).normalized();
}

}  // namespace

void embree_check(RTCDevice device, const char* what) {
  RTCError e = rtcGetDeviceError(device);
  if (e != RTC_ERROR_NONE)
    throw std::runtime_error(fmt::format("Embree error {} in {}", int(e), what));
}

CameraKind camera_from_name(const std::string& name) {
  if (name == "top") return CameraKind::top;
  if (name == "side") return CameraKind::side;
  if (name == "player") return CameraKind::player;
  throw std::invalid_argument(fmt::format("unknown camera \"{}\" (use top, side or player)", name));
}

const char* camera_name(CameraKind k) {
  switch (k) {
    case CameraKind::top:
      return "top";
    case CameraKind::side:
      return "side";
    case CameraKind::player:
      return "player";
  }
  return "?";
}

Vector3f Camera::ray_direction(float u, float v) const {
  const float sx = (2.0f * u / float(width) - 1.0f) * tan_half_fov_x();
  const float sy = (2.0f * v / float(height) - 1.0f) * tan_half_fov_y;
  return forward + sx * right - sy * up;
}

bool Camera::project(const Vector3f& p, float* u, float* v) const {
  const Vector3f d = p - position;
  const float z = d.dot(forward);
  if (z <= 0) return false;
  const float sx = d.dot(right) / z, sy = d.dot(up) / z;
  *u = 0.5f * float(width) * (sx / tan_half_fov_x() + 1.0f);
  *v = 0.5f * float(height) * (1.0f - sy / tan_half_fov_y);
  return true;
}

Camera make_camera(CameraKind kind, const TableDesc& t, int width, int height) {
  if (width < 16 || height < 16 || width > 8192 || height > 8192) {
    throw std::invalid_argument(
        fmt::format("image size {}x{} is outside 16x16 to 8192x8192", width, height));
  }
  Camera c;
  c.width = width;
  c.height = height;
  const float L = modelled_length(t), hw = t.half_width();
  const float aspect = float(width) / float(height);
  Vector3f target, world_up(0, 1, 0);
  switch (kind) {
    case CameraKind::top: {
      // Straight down, the goal on the left (image right = +x, image up = -z); the field
      // plus the goal box and the walls fit in the frame.
      const float x0 = -kGoalDepth - kWallThickness - 0.01f, x1 = L + kWallThickness + 0.01f;
      const float d = 1.6f;
      c.position = Vector3f(0.5f * (x0 + x1), d, 0);
      target = Vector3f(c.position.x(), 0, 0);
      world_up = Vector3f(0, 0, -1);
      // Fit at the height of the wall tops (closest to the camera).
      const float dist = d - t.wall_height;
      c.tan_half_fov_y =
          std::max((hw + kWallThickness + 0.01f) / dist, 0.5f * (x1 - x0) / dist / aspect);
      break;
    }
    case CameraKind::side:
      // From the +z side, raised, looking across the table (goal on the left).
      c.position = Vector3f(0.5f * L, 0.62f, hw + 0.62f);
      target = Vector3f(0.5f * L - 0.0f, 0.0f, -0.02f);
      c.tan_half_fov_y = std::tan(0.5f * 45.0f * float(M_PI) / 180.0f);
      break;
    case CameraKind::player:
      // Behind and above the goalkeeper's goal, looking down the table.
      c.position = Vector3f(-0.30f, 0.48f, 0.0f);
      target = Vector3f(0.42f, 0.0f, 0.0f);
      c.tan_half_fov_y = std::tan(0.5f * 50.0f * float(M_PI) / 180.0f);
      break;
  }
  c.forward = look_at_forward(c.position, target);
  c.right = c.forward.cross(world_up).normalized();
  c.up = c.right.cross(c.forward);
  return c;
}

int text_width(const std::string& text, int scale) {
  return int(text.size()) * 6 * scale;
}

void draw_text(Image& img, int x, int y, const std::string& text, int scale, const uint8_t rgb[3]) {
  for (size_t i = 0; i < text.size(); ++i) {
    const uint8_t* rows = glyph_rows(text[i]);
    if (!rows) continue;
    const int gx = x + int(i) * 6 * scale;
    for (int r = 0; r < 7; ++r) {
      for (int col = 0; col < 5; ++col) {
        if (!(rows[r] & (0x10 >> col))) continue;
        for (int sy = 0; sy < scale; ++sy) {
          for (int sx = 0; sx < scale; ++sx) {
            const int px = gx + col * scale + sx, py = y + r * scale + sy;
            if (px < 0 || py < 0 || px >= img.width || py >= img.height) continue;
            std::memcpy(img.at(px, py), rgb, 3);
          }
        }
      }
    }
  }
}

namespace {

RTCGeometry make_triangle_geometry(RTCDevice device, const Mesh& m) {
  RTCGeometry g = rtcNewGeometry(device, RTC_GEOMETRY_TYPE_TRIANGLE);
  auto* v = static_cast<float*>(rtcSetNewGeometryBuffer(
      g, RTC_BUFFER_TYPE_VERTEX, 0, RTC_FORMAT_FLOAT3, 3 * sizeof(float), m.vertices.size()));
  for (size_t i = 0; i < m.vertices.size(); ++i)
    for (int k = 0; k < 3; ++k) v[3 * i + k] = m.vertices[i][k];
  auto* idx = static_cast<unsigned*>(rtcSetNewGeometryBuffer(
      g, RTC_BUFFER_TYPE_INDEX, 0, RTC_FORMAT_UINT3, 3 * sizeof(unsigned), m.triangles.size()));
  for (size_t i = 0; i < m.triangles.size(); ++i)
    for (int k = 0; k < 3; ++k) idx[3 * i + k] = unsigned(m.triangles[i][k]);
  rtcCommitGeometry(g);
  return g;
}

}  // namespace

Renderer::Renderer(const EnvConfig& cfg, const RenderOptions& opt)
    : cfg_(cfg), opt_(opt), camera_(make_camera(opt.camera, cfg.table, opt.width, opt.height)) {
  device_ = new_embree_device(opt.isa);
  static_scene_ = rtcNewScene(device_);
  rtcSetSceneFlags(static_scene_, RTC_SCENE_FLAG_ROBUST);
  const TableMeshes tm = build_table_meshes(cfg.table);
  for (const Mesh* m : {&tm.field, &tm.walls, &tm.goal, &tm.ramps, &tm.rods}) {
    if (m->triangles.empty()) continue;
    RTCGeometry g = make_triangle_geometry(device_, *m);
    const unsigned id = rtcAttachGeometry(static_scene_, g);
    rtcReleaseGeometry(g);
    if (static_material_.size() <= id) static_material_.resize(id + 1, Material::wall);
    static_material_[id] = m->material;
  }
  rtcCommitScene(static_scene_);

  figure_scene_ = rtcNewScene(device_);
  {
    RTCGeometry g = make_triangle_geometry(device_, figure_mesh(cfg.table));
    rtcAttachGeometry(figure_scene_, g);
    rtcReleaseGeometry(g);
    rtcCommitScene(figure_scene_);
  }
  scene_ = rtcNewScene(device_);  // the moving parts: figure instances and the ball
  rtcSetSceneFlags(scene_, RTC_SCENE_FLAG_DYNAMIC);
  rtcSetSceneBuildQuality(scene_, RTC_BUILD_QUALITY_LOW);
  EnvSnapshot zero{};
  for (const FigurePose& p : figure_poses(cfg_, zero)) {
    RTCGeometry inst = rtcNewGeometry(device_, RTC_GEOMETRY_TYPE_INSTANCE);
    rtcSetGeometryInstancedScene(inst, figure_scene_);
    rtcSetGeometryTimeStepCount(inst, 1);
    const unsigned id = rtcAttachGeometry(scene_, inst);
    rtcReleaseGeometry(inst);
    instance_ids_.push_back(id);
    instance_roles_.push_back(p.role);
    if (geom_material_.size() <= id) geom_material_.resize(id + 1, Material::wall);
    geom_material_[id] = p.role == Role::striker ? Material::striker : Material::goalkeeper;
  }
  {
    RTCGeometry ball = rtcNewGeometry(device_, RTC_GEOMETRY_TYPE_SPHERE_POINT);
    auto* v = static_cast<float*>(rtcSetNewGeometryBuffer(ball, RTC_BUFFER_TYPE_VERTEX, 0,
                                                          RTC_FORMAT_FLOAT4, 4 * sizeof(float), 1));
    v[0] = 0.3f, v[1] = cfg.table.ball_radius, v[2] = 0, v[3] = cfg.table.ball_radius;
    rtcCommitGeometry(ball);
    ball_id_ = rtcAttachGeometry(scene_, ball);
    rtcReleaseGeometry(ball);
    if (geom_material_.size() <= ball_id_) geom_material_.resize(ball_id_ + 1, Material::wall);
    geom_material_[ball_id_] = Material::ball;
  }
  embree_check(device_, "building the table scene");
}

Renderer::~Renderer() {
  if (scene_) rtcReleaseScene(scene_);
  if (static_scene_) rtcReleaseScene(static_scene_);
  if (figure_scene_) rtcReleaseScene(figure_scene_);
  if (device_) rtcReleaseDevice(device_);
}

void Renderer::update_scene(const EnvSnapshot& s) {
  const auto poses = figure_poses(cfg_, s);
  for (size_t i = 0; i < poses.size(); ++i) {
    RTCGeometry inst = rtcGetGeometry(scene_, instance_ids_[i]);
    const Eigen::Matrix<float, 3, 4> m = poses[i].transform();
    float rm[12];
    for (int r = 0; r < 3; ++r)
      for (int c = 0; c < 4; ++c) rm[4 * r + c] = m(r, c);
    rtcSetGeometryTransform(inst, 0, RTC_FORMAT_FLOAT3X4_ROW_MAJOR, rm);
    rtcCommitGeometry(inst);
  }
  RTCGeometry ball = rtcGetGeometry(scene_, ball_id_);
  auto* v = static_cast<float*>(rtcGetGeometryBufferData(ball, RTC_BUFFER_TYPE_VERTEX, 0));
  v[0] = s.ball_pos[0], v[1] = s.ball_pos[1], v[2] = s.ball_pos[2], v[3] = cfg_.table.ball_radius;
  rtcUpdateGeometryBuffer(ball, RTC_BUFFER_TYPE_VERTEX, 0);
  rtcCommitGeometry(ball);
  rtcCommitScene(scene_);
  embree_check(device_, "updating the scene");
}

namespace {

const Vector3f kLight = Vector3f(0.35f, 1.0f, 0.45f).normalized();  // towards the sun

void init_ray16(RTCRay16& r, int k, const Vector3f& o, const Vector3f& d, float tfar) {
  r.org_x[k] = o.x(), r.org_y[k] = o.y(), r.org_z[k] = o.z();
  r.dir_x[k] = d.x(), r.dir_y[k] = d.y(), r.dir_z[k] = d.z();
  r.tnear[k] = 0.0f;
  r.tfar[k] = tfar;
  r.time[k] = 0.0f;
  r.mask[k] = 0xFFFFFFFFu;
  r.id[k] = unsigned(k);
  r.flags[k] = 0;
}

// A lane that a packet call must leave alone. The valid mask alone is not enough: where
// Embree has no native 16-wide kernels (every set below AVX-512), rtcIntersect16 and
// rtcOccluded16 run as a ray stream, which ignores the mask, treats a ray with
// tfar < tnear as inactive, and checks every other lane for finite values and tnear >= 0.
// So an inactive lane is a well-formed ray with an empty segment, and it hits nothing.
void clear_ray16(RTCRay16& r, int k) {
  init_ray16(r, k, Vector3f::Zero(), Vector3f::UnitY(), -std::numeric_limits<float>::infinity());
  r.mask[k] = 0;
}

// Gamma 2 (sqrt) instead of sRGB's 2.2: close, and far cheaper per pixel.
void store(uint8_t* o, const Vector3f& c) {
  for (int ch = 0; ch < 3; ++ch)
    o[ch] = uint8_t(std::lround(255.0f * std::sqrt(std::clamp(c[ch], 0.0f, 1.0f))));
}

}  // namespace

// The camera never moves during a video, so the table's part of every pixel (distance,
// colour lit and in shadow, shadow ray origin) is traced once; each frame then traces only
// the moving parts (figures, ball) with tfar clipped to the table's hit, plus shadow rays
// towards the light against the moving parts. The picture is the same as tracing the
// whole scene per frame.
void Renderer::build_static_cache() {
  const int W = opt_.width, H = opt_.height;
  const size_t n = size_t(W) * size_t(H);
  cache_t_.assign(n, std::numeric_limits<float>::infinity());
  cache_lit_.assign(3 * n, 0);
  cache_dark_.assign(3 * n, 0);
  for (size_t i = 0; i < n; ++i)
    store(&cache_lit_[3 * i], kBackground), store(&cache_dark_[3 * i], kBackground);
  cache_p_.assign(n, Vector3f::Zero());
  cache_receives_.assign(n, 0);
  const TableDesc& t = cfg_.table;
  tbb::parallel_for(tbb::blocked_range<int>(0, H), [&](const tbb::blocked_range<int>& rows) {
    RTCIntersectContext ctx;
    for (int v = rows.begin(); v != rows.end(); ++v) {
      for (int u = 0; u < W; ++u) {
        const size_t i = size_t(v) * size_t(W) + size_t(u);
        RTCRayHit rh;
        const Vector3f d = camera_.ray_direction(float(u) + 0.5f, float(v) + 0.5f);
        rh.ray.org_x = camera_.position.x(), rh.ray.org_y = camera_.position.y(),
        rh.ray.org_z = camera_.position.z();
        rh.ray.dir_x = d.x(), rh.ray.dir_y = d.y(), rh.ray.dir_z = d.z();
        rh.ray.tnear = 0, rh.ray.tfar = std::numeric_limits<float>::infinity();
        rh.ray.time = 0, rh.ray.mask = 0xFFFFFFFFu, rh.ray.id = 0, rh.ray.flags = 0;
        rh.hit.geomID = RTC_INVALID_GEOMETRY_ID;
        rh.hit.instID[0] = RTC_INVALID_GEOMETRY_ID;
        rtcInitIntersectContext(&ctx);
        rtcIntersect1(static_scene_, &ctx, &rh);
        if (rh.hit.geomID == RTC_INVALID_GEOMETRY_ID) continue;
        const Vector3f P = camera_.position + rh.ray.tfar * d;
        Vector3f N = Vector3f(rh.hit.Ng_x, rh.hit.Ng_y, rh.hit.Ng_z).normalized();
        if (N.dot(d) > 0) N = -N;
        const Material mat = static_material_[rh.hit.geomID];
        Vector3f A = kAlbedo[int(mat)];
        if (mat == Material::field && field_marking(t, P.x(), P.z()) > 0)
          A = Vector3f(0.85f, 0.88f, 0.85f);
        const float diffuse = std::max(0.0f, N.dot(kLight));
        bool lit = diffuse > 0;
        const Vector3f o = P + 1e-4f * N;
        if (lit && opt_.shadows) {
          RTCRay sr;
          sr.org_x = o.x(), sr.org_y = o.y(), sr.org_z = o.z();
          sr.dir_x = kLight.x(), sr.dir_y = kLight.y(), sr.dir_z = kLight.z();
          sr.tnear = 0, sr.tfar = std::numeric_limits<float>::infinity();
          sr.time = 0, sr.mask = 0xFFFFFFFFu, sr.id = 0, sr.flags = 0;
          rtcInitIntersectContext(&ctx);
          rtcOccluded1(static_scene_, &ctx, &sr);
          lit = sr.tfar >= 0;
        }
        cache_t_[i] = rh.ray.tfar;
        cache_p_[i] = o;
        cache_receives_[i] = lit ? 1 : 0;
        store(&cache_dark_[3 * i], A * kAmbient);
        store(&cache_lit_[3 * i], lit ? Vector3f(A * (kAmbient + (1.0f - kAmbient) * diffuse))
                                      : Vector3f(A * kAmbient));
      }
    }
  });
  embree_check(device_, "tracing the table");
  cache_ready_ = true;
}

void Renderer::render(const EnvSnapshot& s, Image& out, const std::vector<std::string>& overlay) {
  if (!cache_ready_) build_static_cache();
  update_scene(s);
  const int W = opt_.width, H = opt_.height;
  if (out.width != W || out.height != H) out = Image(W, H);
  const TableDesc& t = cfg_.table;
  const Vector3f ball_c(s.ball_pos[0], s.ball_pos[1], s.ball_pos[2]);
  const auto poses = figure_poses(cfg_, s);
  std::vector<int> pose_of(geom_material_.size(), -1);  // instance geometry id -> pose
  for (size_t i = 0; i < instance_ids_.size(); ++i) pose_of[instance_ids_[i]] = int(i);

  // Screen rectangles that a moving part or its shadow can touch: the part's box and its
  // shadow volume, the box swept along -light down to the field (y = 0), projected. Every
  // surface below a part lies between it and the field, so a pixel outside all rectangles
  // shows the cached table unchanged.
  struct Rect {
    float u0, v0, u1, v1;
  };
  std::vector<Rect> rects;
  bool all_dynamic = false;
  auto add_box = [&](const Vector3f& lo, const Vector3f& hi) {
    Rect r{1e30f, 1e30f, -1e30f, -1e30f};
    for (int c = 0; c < 8; ++c) {
      const Vector3f p((c & 1) ? hi.x() : lo.x(), (c & 2) ? hi.y() : lo.y(),
                       (c & 4) ? hi.z() : lo.z());
      for (const Vector3f& q : {p, Vector3f(p - std::max(p.y(), 0.0f) / kLight.y() * kLight)}) {
        float u, v;
        if (!camera_.project(q, &u, &v)) {
          all_dynamic = true;
          return;
        }
        r.u0 = std::min(r.u0, u), r.v0 = std::min(r.v0, v), r.u1 = std::max(r.u1, u),
        r.v1 = std::max(r.v1, v);
      }
    }
    rects.push_back({r.u0 - 2, r.v0 - 2, r.u1 + 2, r.v1 + 2});
  };
  for (const FigurePose& fp : poses) {
    const Vector3f a = fp.axis_point, b = fp.foot(t.figure_reach),
                   rr = Vector3f::Constant(t.figure_radius);
    add_box(a.cwiseMin(b) - rr, a.cwiseMax(b) + rr);
  }
  add_box(ball_c - Vector3f::Constant(t.ball_radius), ball_c + Vector3f::Constant(t.ball_radius));

  constexpr int kTile = 16;  // pixels; each tile is 16 packets of 4x4 rays
  const int tiles_x = (W + kTile - 1) / kTile, tiles_y = (H + kTile - 1) / kTile;
  tbb::parallel_for(
      tbb::blocked_range<int>(0, tiles_x * tiles_y), [&](const tbb::blocked_range<int>& rg) {
        RTCIntersectContext ctx;
        for (int tile = rg.begin(); tile != rg.end(); ++tile) {
          const int tx = (tile % tiles_x) * kTile, ty = (tile / tiles_x) * kTile;
          const int tx1 = std::min(tx + kTile, W), ty1 = std::min(ty + kTile, H);
          bool active = all_dynamic;
          for (const Rect& r : rects)
            active |=
                r.u1 >= float(tx) && r.u0 <= float(tx1) && r.v1 >= float(ty) && r.v0 <= float(ty1);
          if (!active) {
            for (int v = ty; v < ty1; ++v)
              std::memcpy(out.at(tx, v), &cache_lit_[3 * (size_t(v) * size_t(W) + size_t(tx))],
                          size_t(tx1 - tx) * 3);
            continue;
          }
          for (int py = ty; py < std::min(ty + kTile, H); py += 4) {
            for (int px = tx; px < std::min(tx + kTile, W); px += 4) {
              alignas(64) RTCRayHit16 rh;
              alignas(64) int valid[16];
              size_t pix[16];
              for (int k = 0; k < 16; ++k) {
                const int u = px + (k & 3), v = py + (k >> 2);
                valid[k] = (u < W && v < H) ? -1 : 0;
                pix[k] = valid[k] ? size_t(v) * size_t(W) + size_t(u) : 0;
                if (valid[k])
                  init_ray16(rh.ray, k, camera_.position,
                             camera_.ray_direction(float(u) + 0.5f, float(v) + 0.5f),
                             cache_t_[pix[k]]);
                else
                  clear_ray16(rh.ray, k);
                rh.hit.geomID[k] = RTC_INVALID_GEOMETRY_ID;
                rh.hit.instID[0][k] = RTC_INVALID_GEOMETRY_ID;
              }
              rtcInitIntersectContext(&ctx);
              ctx.flags = RTC_INTERSECT_CONTEXT_FLAG_COHERENT;
              rtcIntersect16(valid, scene_, &ctx, &rh);

              // Moving parts hit: normal and albedo here; everything else comes from the cache.
              Vector3f N[16], A[16];
              bool dyn[16];
              alignas(64) RTCRay16 sh;
              alignas(64) int svalid[16], svalid_static[16];
              for (int k = 0; k < 16; ++k) {
                dyn[k] = valid[k] && rh.hit.geomID[k] != RTC_INVALID_GEOMETRY_ID;
                svalid[k] = svalid_static[k] = 0;
                clear_ray16(sh, k);
                if (!valid[k]) continue;
                if (!dyn[k]) {
                  // A table pixel lit by the sun may fall into a figure's or the ball's shadow.
                  if (opt_.shadows && cache_receives_[pix[k]]) {
                    svalid[k] = -1;
                    init_ray16(sh, k, cache_p_[pix[k]], kLight,
                               std::numeric_limits<float>::infinity());
                  }
                  continue;
                }
                const Vector3f d(rh.ray.dir_x[k], rh.ray.dir_y[k], rh.ray.dir_z[k]);
                const Vector3f P = camera_.position + rh.ray.tfar[k] * d;
                const unsigned inst = rh.hit.instID[0][k];
                Material mat;
                if (inst != RTC_INVALID_GEOMETRY_ID) {
                  // Figures: the capsule's smooth normal, from the closest point on its segment.
                  const FigurePose& fp = poses[size_t(pose_of[inst])];
                  mat = geom_material_[inst];
                  const Vector3f a = fp.axis_point, ab = fp.foot(t.figure_reach) - a;
                  const float h = std::clamp((P - a).dot(ab) / ab.squaredNorm(), 0.0f, 1.0f);
                  N[k] = (P - (a + h * ab)).normalized();
                } else {
                  mat = Material::ball;
                  N[k] = (P - ball_c).normalized();
                }
                A[k] = kAlbedo[int(mat)];
                if (opt_.shadows && N[k].dot(kLight) > 0) {
                  svalid[k] = svalid_static[k] = -1;
                  init_ray16(sh, k, P + 1e-4f * N[k], kLight,
                             std::numeric_limits<float>::infinity());
                }
              }
              if (opt_.shadows) {
                rtcInitIntersectContext(&ctx);
                rtcOccluded16(svalid, scene_, &ctx, &sh);
                // The moving parts' own shadow rays also meet the table; the table pixels'
                // rays keep their first answer (clear_ray16: a masked-off lane can still be
                // traced), so the second call gets a packet of its own.
                alignas(64) RTCRay16 sh_static = sh;
                for (int k = 0; k < 16; ++k) {
                  if (svalid_static[k] && sh.tfar[k] < 0) svalid_static[k] = 0;  // already dark
                  if (!svalid_static[k]) clear_ray16(sh_static, k);
                }
                rtcInitIntersectContext(&ctx);
                rtcOccluded16(svalid_static, static_scene_, &ctx, &sh_static);
                for (int k = 0; k < 16; ++k)
                  if (svalid_static[k]) sh.tfar[k] = sh_static.tfar[k];
              }
              for (int k = 0; k < 16; ++k) {
                if (!valid[k]) continue;
                const int u = px + (k & 3), v = py + (k >> 2);
                const bool shadowed = opt_.shadows && svalid[k] && sh.tfar[k] < 0;
                if (dyn[k]) {
                  const float diffuse = shadowed ? 0.0f : std::max(0.0f, N[k].dot(kLight));
                  store(out.at(u, v), A[k] * (kAmbient + (1.0f - kAmbient) * diffuse));
                } else {
                  std::memcpy(out.at(u, v), &(shadowed ? cache_dark_ : cache_lit_)[3 * pix[k]], 3);
                }
              }
            }
          }
        }
      });

  if (opt_.overlay && !overlay.empty()) {
    const int scale = W >= 480 ? 2 : 1;
    const int line_h = 9 * scale;
    const int band = int(overlay.size()) * line_h + 2 * scale;
    for (int y = 0; y < std::min(band, H); ++y)
      for (int x = 0; x < W; ++x)
        for (int ch = 0; ch < 3; ++ch) out.at(x, y)[ch] = uint8_t(out.at(x, y)[ch] / 3);
    const uint8_t white[3] = {240, 240, 240}, yellow[3] = {255, 220, 60};
    for (size_t i = 0; i < overlay.size(); ++i) {
      const bool banner = !overlay[i].empty() && overlay[i][0] == '!';
      const std::string text = banner ? overlay[i].substr(1) : overlay[i];
      draw_text(out, 2 * scale, scale + int(i) * line_h, text, scale, banner ? yellow : white);
    }
  }
}

std::vector<std::string> overlay_lines(const EnvSnapshot& s, uint8_t recent_events,
                                       const std::string& striker, const std::string& goalkeeper,
                                       int track, int num_tracks) {
  // At 640 px and scale 2 a line holds 53 characters: keep lines short, names clipped.
  auto clip = [](const std::string& n) {
    return n.size() > 12 ? "..." + n.substr(n.size() - 9) : n;
  };
  std::vector<std::string> lines;
  lines.push_back(fmt::format("T {:5.2f}S  EP {}  STEP {}  ENV {}/{}", s.time, s.episode,
                              s.episode_step, track + 1, num_tracks));
  for (Role r : {Role::striker, Role::goalkeeper}) {
    lines.push_back(fmt::format("{:<7} {:<12} LAT {:+.2f} ROT {:+.2f}",
                                r == Role::striker ? "STRIKER" : "KEEPER",
                                clip(r == Role::striker ? striker : goalkeeper),
                                s.command[int(r)][0], s.command[int(r)][1]));
  }
  std::string ev;
  if (recent_events & kEventGoal) ev += " GOAL!";
  if (recent_events & kEventBehindStriker) ev += " BEHIND STRIKER";
  if (recent_events & kEventStopped) ev += " STOPPED";
  if (recent_events & kEventTimeout) ev += " TIME LIMIT";
  if (recent_events & kEventContactStriker) ev += " TOUCH STRIKER";
  if (recent_events & kEventContactGoalkeeper) ev += " TOUCH KEEPER";
  if (!ev.empty()) lines.push_back("!" + ev.substr(1));
  return lines;
}

}  // namespace foos
