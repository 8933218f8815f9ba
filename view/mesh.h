// Triangle meshes of the table, built from the same TableDesc the physics uses, so the
// picture (and the Embree check of the physics) shows the geometry the engine simulates.
//
// Frame (engine/table.h): x along the table from the goalkeeper's goal line (x = 0), y up
// (field at y = 0), z across (z = 0 on the centre line). As in the engine
// (kernels/physics.h), the table is closed by a far end wall at x = field_length and only
// the goalkeeper's goal is open.
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <vector>

#include "engine/env.h"
#include "engine/table.h"

namespace foos {

// What a surface is made of; the renderer shades by material.
enum class Material : uint8_t { field, wall, goal, ramp, rod, goalkeeper, striker, ball };
inline constexpr int kNumMaterials = 8;

struct Mesh {
  std::vector<Eigen::Vector3f> vertices;
  std::vector<Eigen::Vector3i> triangles;  // counter-clockwise seen from outside
  Material material = Material::wall;

  void add_quad(const Eigen::Vector3f& a, const Eigen::Vector3f& b, const Eigen::Vector3f& c,
                const Eigen::Vector3f& d);  // a-b-c-d counter-clockwise
  void add_triangle(const Eigen::Vector3f& a, const Eigen::Vector3f& b, const Eigen::Vector3f& c);
  void append(const Mesh& m);
};

// The static parts of the table, one mesh per material.
struct TableMeshes {
  Mesh field;  // the playing surface (markings are shaded, see field_marking)
  Mesh walls;  // side walls, the end wall with the goal mouth cut out, the far wall
  Mesh goal;   // the goal box behind the mouth (back, sides, roof)
  Mesh ramps;  // the sloped corner ramps at the goal end
  Mesh rods;   // rods across the table (visual: the ball cannot reach them)
};
TableMeshes build_table_meshes(const TableDesc& t);

// The static surfaces the engine's contacts model (kernels/physics.h build_contacts), as
// zero-thickness faces: the field, the slopes of the corner ramps, the inner faces of the
// side walls, of the end wall around the goal mouth (its edges are the posts and the
// crossbar) and of the far wall. The Embree check of the physics measures the ball's
// clearance to these.
Mesh contact_surfaces(const TableDesc& t);

// A capsule of radius r around the segment from the origin to (0, -length, 0): one figure
// in its rod's frame at angle 0 (feet down). Vertices lie on the true capsule surface, so
// the mesh is inscribed: distances to it are never shorter than to the true capsule.
Mesh capsule_mesh(float length, float radius, int segments = 16, int rings = 6);
Mesh figure_mesh(const TableDesc& t);  // capsule of figure_reach, figure_radius

// Where one figure is: the rod axis point and the rotation about the rod (z axis).
struct FigurePose {
  Role role;
  int index;                   // figure on its rod
  Eigen::Vector3f axis_point;  // (rod.x, rod_height, figure_offset + lateral)
  float angle;                 // rad; 0 = feet down, positive = feet towards +x
  // 3x4 row-major affine map from the figure frame (figure_mesh) to the world.
  Eigen::Matrix<float, 3, 4> transform() const;
  // Foot end of the capsule's segment: axis_point + reach (sin a, -cos a, 0).
  Eigen::Vector3f foot(float reach) const;
};
// Every figure of both rods (the goalkeeper's only when present).
std::vector<FigurePose> figure_poses(const EnvConfig& cfg, const EnvSnapshot& s);

// Brightness of the field markings at (x, z): 1 on a white line, 0 elsewhere.
float field_marking(const TableDesc& t, float x, float z);

// Modelled extent along x: the far end wall sits at field_length (kernels/physics.h).
inline float modelled_length(const TableDesc& t) {
  return t.field_length;
}
// Depth of the goal box behind the goal line (visual only).
inline constexpr float kGoalDepth = 0.06f;  // m
// Thickness of the wall slabs outside the field (visual only: the physics uses their inner faces).
inline constexpr float kWallThickness = 0.02f;  // m
inline constexpr float kRodRadius = 0.008f;     // m (visual)

}  // namespace foos
