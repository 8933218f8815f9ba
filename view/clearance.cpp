#include "view/clearance.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>

#include "view/embree_device.h"
#include "view/render.h"

namespace foos {

using Eigen::Vector3f;

namespace {

// Closest point on triangle abc to p (Ericson, Real-Time Collision Detection, 5.1.5).
Vector3f closest_on_triangle(const Vector3f& p, const Vector3f& a, const Vector3f& b,
                             const Vector3f& c) {
  const Vector3f ab = b - a, ac = c - a, ap = p - a;
  const float d1 = ab.dot(ap), d2 = ac.dot(ap);
  if (d1 <= 0 && d2 <= 0) return a;
  const Vector3f bp = p - b;
  const float d3 = ab.dot(bp), d4 = ac.dot(bp);
  if (d3 >= 0 && d4 <= d3) return b;
  const float vc = d1 * d4 - d3 * d2;
  if (vc <= 0 && d1 >= 0 && d3 <= 0) return a + d1 / (d1 - d3) * ab;
  const Vector3f cp = p - c;
  const float d5 = ab.dot(cp), d6 = ac.dot(cp);
  if (d6 >= 0 && d5 <= d6) return c;
  const float vb = d5 * d2 - d1 * d6;
  if (vb <= 0 && d2 >= 0 && d6 <= 0) return a + d2 / (d2 - d6) * ac;
  const float va = d3 * d6 - d5 * d4;
  if (va <= 0 && (d4 - d3) >= 0 && (d5 - d6) >= 0)
    return b + (d4 - d3) / ((d4 - d3) + (d5 - d6)) * (c - b);
  const float denom = 1.0f / (va + vb + vc);
  return a + ab * (vb * denom) + ac * (vc * denom);
}

struct QueryData {
  const Mesh* mesh;
  float best;
};

bool point_query_cb(RTCPointQueryFunctionArguments* args) {
  auto* q = static_cast<QueryData*>(args->userPtr);
  const Eigen::Vector3i& t = q->mesh->triangles[args->primID];
  const Vector3f p(args->query->x, args->query->y, args->query->z);
  const Vector3f c =
      closest_on_triangle(p, q->mesh->vertices[size_t(t[0])], q->mesh->vertices[size_t(t[1])],
                          q->mesh->vertices[size_t(t[2])]);
  const float d = (c - p).norm();
  if (d < q->best) {
    q->best = d;
    args->query->radius = d;  // shrink the search
    return true;
  }
  return false;
}

RTCScene make_scene(RTCDevice dev, const Mesh& m) {
  RTCScene sc = rtcNewScene(dev);
  RTCGeometry g = rtcNewGeometry(dev, RTC_GEOMETRY_TYPE_TRIANGLE);
  auto* v = static_cast<float*>(rtcSetNewGeometryBuffer(
      g, RTC_BUFFER_TYPE_VERTEX, 0, RTC_FORMAT_FLOAT3, 3 * sizeof(float), m.vertices.size()));
  for (size_t i = 0; i < m.vertices.size(); ++i)
    for (int k = 0; k < 3; ++k) v[3 * i + size_t(k)] = m.vertices[i][k];
  auto* idx = static_cast<unsigned*>(rtcSetNewGeometryBuffer(
      g, RTC_BUFFER_TYPE_INDEX, 0, RTC_FORMAT_UINT3, 3 * sizeof(unsigned), m.triangles.size()));
  for (size_t i = 0; i < m.triangles.size(); ++i)
    for (int k = 0; k < 3; ++k) idx[3 * i + size_t(k)] = unsigned(m.triangles[i][k]);
  rtcCommitGeometry(g);
  rtcAttachGeometry(sc, g);
  rtcReleaseGeometry(g);
  rtcCommitScene(sc);
  return sc;
}

float closest_distance(RTCScene sc, const Mesh& m, const Vector3f& p) {
  RTCPointQuery q;
  q.x = p.x(), q.y = p.y(), q.z = p.z();
  q.time = 0;
  q.radius = std::numeric_limits<float>::infinity();
  RTCPointQueryContext ctx;
  rtcInitPointQueryContext(&ctx);
  QueryData data{&m, std::numeric_limits<float>::infinity()};
  rtcPointQuery(sc, &q, &ctx, point_query_cb, &data);
  return data.best;
}

}  // namespace

ClearanceChecker::ClearanceChecker(const EnvConfig& cfg)
    : cfg_(cfg), figure_local_(figure_mesh(cfg.table)) {
  device_ = new_embree_device("");
  table_mesh_ = contact_surfaces(cfg.table);
  table_ = make_scene(device_, table_mesh_);
  embree_check(device_, "building the contact surfaces");
}

ClearanceChecker::~ClearanceChecker() {
  if (table_) rtcReleaseScene(table_);
  if (device_) rtcReleaseDevice(device_);
}

Clearance ClearanceChecker::measure(const EnvSnapshot& s) {
  const Vector3f c(s.ball_pos[0], s.ball_pos[1], s.ball_pos[2]);
  const float r = cfg_.table.ball_radius;
  Clearance out;
  out.table = closest_distance(table_, table_mesh_, c) - r;
  // Figures: their meshes placed in the world for this state, in one small scene.
  Mesh figs;
  for (const FigurePose& p : figure_poses(cfg_, s)) {
    const Eigen::Matrix<float, 3, 4> m = p.transform();
    Mesh w = figure_local_;
    for (auto& v : w.vertices) v = m.leftCols<3>() * v + m.col(3);
    figs.append(w);
  }
  out.figure = std::numeric_limits<float>::infinity();
  if (!figs.triangles.empty()) {
    RTCScene sc = make_scene(device_, figs);
    out.figure = closest_distance(sc, figs, c) - r;
    rtcReleaseScene(sc);
  }
  embree_check(device_, "point queries");
  return out;
}

}  // namespace foos
