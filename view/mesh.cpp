#include "view/mesh.h"

#include <Eigen/Geometry>
#include <cmath>

namespace foos {

using Eigen::Vector3f;
using Eigen::Vector3i;

void Mesh::add_triangle(const Vector3f& a, const Vector3f& b, const Vector3f& c) {
  const int n = int(vertices.size());
  vertices.push_back(a);
  vertices.push_back(b);
  vertices.push_back(c);
  triangles.emplace_back(n, n + 1, n + 2);
}

void Mesh::add_quad(const Vector3f& a, const Vector3f& b, const Vector3f& c, const Vector3f& d) {
  const int n = int(vertices.size());
  vertices.push_back(a);
  vertices.push_back(b);
  vertices.push_back(c);
  vertices.push_back(d);
  triangles.emplace_back(n, n + 1, n + 2);
  triangles.emplace_back(n, n + 2, n + 3);
}

void Mesh::append(const Mesh& m) {
  const int n = int(vertices.size());
  vertices.insert(vertices.end(), m.vertices.begin(), m.vertices.end());
  for (const auto& t : m.triangles) triangles.push_back(t + Vector3i::Constant(n));
}

namespace {

// Flips triangles whose normal points towards `inside(centroid)`, so every triangle of a
// convex piece faces outwards.
template <class F>
void orient_outward(Mesh& m, size_t first_triangle, F inside) {
  for (size_t i = first_triangle; i < m.triangles.size(); ++i) {
    Vector3i& t = m.triangles[i];
    const Vector3f a = m.vertices[t[0]], b = m.vertices[t[1]], c = m.vertices[t[2]];
    const Vector3f centroid = (a + b + c) / 3.0f;
    if ((b - a).cross(c - a).dot(centroid - inside(centroid)) < 0) std::swap(t[1], t[2]);
  }
}

// Axis-aligned box [lo, hi] with outward faces.
void add_box(Mesh& m, const Vector3f& lo, const Vector3f& hi) {
  const size_t first = m.triangles.size();
  auto v = [&](int i, int j, int k) {
    return Vector3f(i ? hi.x() : lo.x(), j ? hi.y() : lo.y(), k ? hi.z() : lo.z());
  };
  m.add_quad(v(0, 0, 0), v(1, 0, 0), v(1, 1, 0), v(0, 1, 0));  // z = lo
  m.add_quad(v(0, 0, 1), v(1, 0, 1), v(1, 1, 1), v(0, 1, 1));  // z = hi
  m.add_quad(v(0, 0, 0), v(0, 1, 0), v(0, 1, 1), v(0, 0, 1));  // x = lo
  m.add_quad(v(1, 0, 0), v(1, 1, 0), v(1, 1, 1), v(1, 0, 1));  // x = hi
  m.add_quad(v(0, 0, 0), v(1, 0, 0), v(1, 0, 1), v(0, 0, 1));  // y = lo
  m.add_quad(v(0, 1, 0), v(1, 1, 0), v(1, 1, 1), v(0, 1, 1));  // y = hi
  const Vector3f centre = 0.5f * (lo + hi);
  orient_outward(m, first, [&](const Vector3f&) { return centre; });
}

// Cylinder along z around (x, y), z in [z0, z1].
void add_cylinder_z(Mesh& m, float x, float y, float r, float z0, float z1, int segments) {
  const size_t first = m.triangles.size();
  for (int i = 0; i < segments; ++i) {
    const float a0 = 2 * float(M_PI) * float(i) / float(segments);
    const float a1 = 2 * float(M_PI) * float(i + 1) / float(segments);
    const Vector3f p0(x + r * std::cos(a0), y + r * std::sin(a0), 0);
    const Vector3f p1(x + r * std::cos(a1), y + r * std::sin(a1), 0);
    m.add_quad(p0 + Vector3f(0, 0, z0), p1 + Vector3f(0, 0, z0), p1 + Vector3f(0, 0, z1),
               p0 + Vector3f(0, 0, z1));
  }
  orient_outward(m, first, [&](const Vector3f& c) { return Vector3f(x, y, c.z()); });
}

}  // namespace

Mesh capsule_mesh(float length, float radius, int segments, int rings) {
  // Rows of vertices from the top pole (y = +r) over the top hemisphere around the origin,
  // then the bottom hemisphere around (0, -length, 0), to the bottom pole. Every vertex is
  // on the capsule surface; consecutive rows are joined by quads.
  Mesh m;
  std::vector<std::vector<int>> rows;
  auto ring = [&](float theta, float y_centre) {
    std::vector<int> row;
    for (int i = 0; i < segments; ++i) {
      const float phi = 2 * float(M_PI) * float(i) / float(segments);
      const float s = std::sin(theta);
      m.vertices.emplace_back(radius * s * std::cos(phi), y_centre + radius * std::cos(theta),
                              radius * s * std::sin(phi));
      row.push_back(int(m.vertices.size()) - 1);
    }
    rows.push_back(row);
  };
  m.vertices.emplace_back(0, radius, 0);
  const int top = 0;
  for (int k = 1; k <= rings; ++k) ring(0.5f * float(M_PI) * float(k) / float(rings), 0.0f);
  for (int k = 0; k < rings; ++k)
    ring(0.5f * float(M_PI) + 0.5f * float(M_PI) * float(k) / float(rings), -length);
  m.vertices.emplace_back(0, -length - radius, 0);
  const int bottom = int(m.vertices.size()) - 1;
  for (int i = 0; i < segments; ++i) {
    const int j = (i + 1) % segments;
    m.triangles.emplace_back(top, rows.front()[i], rows.front()[j]);
    m.triangles.emplace_back(bottom, rows.back()[j], rows.back()[i]);
  }
  for (size_t r = 0; r + 1 < rows.size(); ++r) {
    for (int i = 0; i < segments; ++i) {
      const int j = (i + 1) % segments;
      m.triangles.emplace_back(rows[r][i], rows[r + 1][i], rows[r + 1][j]);
      m.triangles.emplace_back(rows[r][i], rows[r + 1][j], rows[r][j]);
    }
  }
  orient_outward(
      m, 0, [&](const Vector3f& c) { return Vector3f(0, std::clamp(c.y(), -length, 0.0f), 0); });
  return m;
}

Mesh figure_mesh(const TableDesc& t) {
  Mesh m = capsule_mesh(t.figure_reach, t.figure_radius);
  return m;
}

TableMeshes build_table_meshes(const TableDesc& t) {
  TableMeshes out;
  const float L = modelled_length(t), hw = t.half_width(), H = t.wall_height;
  const float gw = 0.5f * t.goal_width, gh = t.goal_height, th = kWallThickness;

  out.field.material = Material::field;
  out.field.add_quad(Vector3f(0, 0, -hw), Vector3f(0, 0, hw), Vector3f(L, 0, hw),
                     Vector3f(L, 0, -hw));  // normal +y

  Mesh& w = out.walls;
  w.material = Material::wall;
  add_box(w, Vector3f(-th, 0, hw), Vector3f(L + th, H, hw + th));    // side wall z = +hw
  add_box(w, Vector3f(-th, 0, -hw - th), Vector3f(L + th, H, -hw));  // side wall z = -hw
  add_box(w, Vector3f(-th, 0, gw), Vector3f(0, H, hw));              // end wall beside the mouth
  add_box(w, Vector3f(-th, 0, -hw), Vector3f(0, H, -gw));
  add_box(w, Vector3f(-th, gh, -gw), Vector3f(0, H, gw));    // above the crossbar
  add_box(w, Vector3f(L, 0, -hw), Vector3f(L + th, H, hw));  // far wall (centre line)

  Mesh& g = out.goal;
  g.material = Material::goal;
  add_box(g, Vector3f(-kGoalDepth - th, 0, -gw - th), Vector3f(-kGoalDepth, gh, gw + th));  // back
  add_box(g, Vector3f(-kGoalDepth, 0, gw), Vector3f(-th, gh, gw + th));                     // sides
  add_box(g, Vector3f(-kGoalDepth, 0, -gw - th), Vector3f(-th, gh, -gw));
  add_box(g, Vector3f(-kGoalDepth - th, gh, -gw - th), Vector3f(0, gh + th, gw + th));  // roof
  g.add_quad(Vector3f(-kGoalDepth, 0, -gw), Vector3f(-kGoalDepth, 0, gw), Vector3f(0, 0, gw),
             Vector3f(0, 0, -gw));  // goal floor, normal +y

  // Corner ramps (the paper's raised corners): in each goal-end corner a plane rising from
  // the field to ramp_height at the corner; its foot line is perpendicular to the corner's
  // diagonal, ramp_length from the corner, so it meets each wall sqrt(2) ramp_length away.
  Mesh& r = out.ramps;
  r.material = Material::ramp;
  if (t.ramp_height > 0) {
    const float a = std::sqrt(2.0f) * t.ramp_length;
    for (float s : {-1.0f, 1.0f}) {
      const Vector3f A(a, 0, s * hw), B(0, 0, s * (hw - a)), C(0, 0, s * hw),
          Ct(0, t.ramp_height, s * hw);
      const size_t first = r.triangles.size();
      r.add_triangle(A, B, Ct);  // the slope
      r.add_triangle(A, C, Ct);  // against the side wall
      r.add_triangle(B, C, Ct);  // against the end wall
      const Vector3f inside = (A + B + C + Ct) / 4.0f;
      orient_outward(r, first, [&](const Vector3f&) { return inside; });
    }
  }

  Mesh& rods = out.rods;
  rods.material = Material::rod;
  for (Role role : {Role::goalkeeper, Role::striker}) {
    add_cylinder_z(rods, t.rod(role).x, t.rod_height, kRodRadius, -hw - 0.15f, hw + 0.15f, 12);
  }
  return out;
}

Mesh contact_surfaces(const TableDesc& t) {
  Mesh m;
  const float L = modelled_length(t), hw = t.half_width(), H = t.wall_height;
  const float gw = 0.5f * t.goal_width, gh = t.goal_height;
  m.add_quad(Vector3f(0, 0, -hw), Vector3f(0, 0, hw), Vector3f(L, 0, hw), Vector3f(L, 0, -hw));
  m.add_quad(Vector3f(0, 0, hw), Vector3f(L, 0, hw), Vector3f(L, H, hw), Vector3f(0, H, hw));
  m.add_quad(Vector3f(0, 0, -hw), Vector3f(0, H, -hw), Vector3f(L, H, -hw), Vector3f(L, 0, -hw));
  m.add_quad(Vector3f(0, 0, gw), Vector3f(0, H, gw), Vector3f(0, H, hw), Vector3f(0, 0, hw));
  m.add_quad(Vector3f(0, 0, -hw), Vector3f(0, H, -hw), Vector3f(0, H, -gw), Vector3f(0, 0, -gw));
  m.add_quad(Vector3f(0, gh, -gw), Vector3f(0, H, -gw), Vector3f(0, H, gw), Vector3f(0, gh, gw));
  m.add_quad(Vector3f(L, 0, -hw), Vector3f(L, 0, hw), Vector3f(L, H, hw), Vector3f(L, H, -hw));
  if (t.ramp_height > 0) {
    const float a = std::sqrt(2.0f) * t.ramp_length;
    for (float s : {-1.0f, 1.0f})
      m.add_triangle(Vector3f(a, 0, s * hw), Vector3f(0, 0, s * (hw - a)),
                     Vector3f(0, t.ramp_height, s * hw));
  }
  return m;
}

Eigen::Matrix<float, 3, 4> FigurePose::transform() const {
  // Rotation about +z by `angle` maps the figure frame's foot direction (0, -1, 0) to
  // (sin a, -cos a, 0): angle 0 feet down, positive feet towards +x (engine/batch_state.h).
  Eigen::Matrix<float, 3, 4> m;
  const float c = std::cos(angle), s = std::sin(angle);
  m << c, -s, 0, axis_point.x(), s, c, 0, axis_point.y(), 0, 0, 1, axis_point.z();
  return m;
}

Vector3f FigurePose::foot(float reach) const {
  return axis_point + reach * Vector3f(std::sin(angle), -std::cos(angle), 0);
}

std::vector<FigurePose> figure_poses(const EnvConfig& cfg, const EnvSnapshot& s) {
  std::vector<FigurePose> out;
  const TableDesc& t = cfg.table;
  for (Role role : {Role::goalkeeper, Role::striker}) {
    if (role == Role::goalkeeper && !cfg.goalkeeper_present) continue;
    const RodDesc& rod = t.rod(role);
    for (size_t i = 0; i < rod.figure_offsets.size(); ++i) {
      out.push_back(
          {role, int(i),
           Vector3f(rod.x, t.rod_height, rod.figure_offsets[i] + s.rod_lateral[int(role)]),
           s.rod_angle[int(role)]});
    }
  }
  return out;
}

float field_marking(const TableDesc& t, float x, float z) {
  // Lines 4 mm wide: the border, the centre line at field_length / 2, a goal area and a
  // penalty area in front of the goal, and the centre circle.
  const float hw = t.half_width(), L = modelled_length(t), lw = 0.002f, xc = 0.5f * t.field_length;
  const float az = std::abs(z);
  auto on = [&](float d) { return std::abs(d) < lw; };
  if (on(x - 0.012f) && az < hw - 0.012f) return 1;              // goal-end border
  if (on(az - (hw - 0.012f)) && x > 0.012f) return 1;            // side borders
  if (on(x - xc)) return 1;                                      // centre line
  if (on(x - (L - 0.012f)) && az < hw - 0.012f) return 1;        // far-end border
  const float ga_w = 0.5f * t.goal_width + 0.04f, ga_d = 0.07f;  // goal area
  if ((on(x - ga_d) && az < ga_w) || (on(az - ga_w) && x > 0.012f && x < ga_d)) return 1;
  const float pa_w = 0.5f * t.goal_width + 0.12f, pa_d = 0.19f;  // penalty area
  if ((on(x - pa_d) && az < pa_w) || (on(az - pa_w) && x > 0.012f && x < pa_d)) return 1;
  const float r = std::hypot(x - xc, z);  // centre circle
  if (on(r - 0.1f)) return 1;
  if (r < 0.006f) return 1;  // centre spot
  return 0;
}

}  // namespace foos
