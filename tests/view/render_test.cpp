// Rendering: the ball's pixels land where the camera model projects the ball centre.
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>

#include "view/embree_device.h"
#include "view/render.h"

namespace foos {
namespace {

// Renders the state twice, with the ball in place and moved far out of every view;
// the pixels that differ are the ball's. Compares them with the pixels whose camera ray
// (Camera::ray_direction) meets the ball's sphere analytically.
struct BallCheck {
  int rendered = 0, analytic = 0, mismatched = 0;
  float cu = 0, cv = 0;  // centroid of the rendered ball pixels
  Camera camera;
};

BallCheck check_ball(CameraKind cam, const Eigen::Vector3f& c) {
  EnvConfig cfg;
  RenderOptions ro;
  ro.camera = cam;
  ro.shadows = false;  // the ball's shadow would differ too
  ro.overlay = false;
  Renderer r(cfg, ro);
  EnvSnapshot s{};
  s.rod_angle[0] = s.rod_angle[1] = 1.5707963f;  // figures horizontal, out of the way
  Image with, without;
  for (int k = 0; k < 3; ++k) s.ball_pos[k] = c[k];
  r.render(s, with);
  s.ball_pos[2] = 50.0f;  // far outside every camera's view
  r.render(s, without);
  BallCheck b;
  b.camera = r.camera();
  const float rad = cfg.table.ball_radius;
  double su = 0, sv = 0;
  for (int v = 0; v < with.height; ++v) {
    for (int u = 0; u < with.width; ++u) {
      const bool ball = std::memcmp(with.at(u, v), without.at(u, v), 3) != 0;
      // |o + t d - c| = r has a solution when the ray passes within r of the centre.
      const Eigen::Vector3f d =
          b.camera.ray_direction(float(u) + 0.5f, float(v) + 0.5f).normalized();
      const Eigen::Vector3f oc = c - b.camera.position;
      const bool hit = (oc - oc.dot(d) * d).norm() < rad;
      b.rendered += ball, b.analytic += hit, b.mismatched += ball != hit;
      if (ball) su += u + 0.5, sv += v + 0.5;
    }
  }
  b.cu = b.rendered ? float(su / b.rendered) : -1;
  b.cv = b.rendered ? float(sv / b.rendered) : -1;
  return b;
}

class BallProjection : public ::testing::TestWithParam<CameraKind> {};

TEST_P(BallProjection, BallPixelsAreWhereTheCameraProjectsTheBall) {
  const TableDesc t;
  // On the field, away from the rods and figures, and (side camera) not behind the near wall.
  for (const Eigen::Vector3f& c : {Eigen::Vector3f(0.25f, t.ball_radius, -0.12f),
                                   Eigen::Vector3f(0.60f, t.ball_radius, -0.09f),
                                   Eigen::Vector3f(0.95f, t.ball_radius, 0.0f)}) {
    const BallCheck b = check_ball(GetParam(), c);
    float u, v;
    ASSERT_TRUE(b.camera.project(c, &u, &v));
    ASSERT_GT(b.rendered, 10) << camera_name(GetParam()) << ": ball not visible at x=" << c.x();
    // Only pixels on the outline may disagree (a pixel centre within float rounding).
    EXPECT_LE(b.mismatched, 2 + b.analytic / 20) << camera_name(GetParam()) << " x=" << c.x();
    // The outline's centroid is the projected centre up to perspective's small shift.
    EXPECT_NEAR(b.cu, u, 1.5f) << camera_name(GetParam()) << " x=" << c.x();
    EXPECT_NEAR(b.cv, v, 1.5f) << camera_name(GetParam()) << " x=" << c.x();
  }
}

INSTANTIATE_TEST_SUITE_P(Cameras, BallProjection,
                         ::testing::Values(CameraKind::top, CameraKind::side, CameraKind::player),
                         [](const ::testing::TestParamInfo<CameraKind>& i) {
                           return std::string(camera_name(i.param));
                         });

TEST(Render, FiguresShowTheirTeamColours) {
  EnvConfig cfg;
  RenderOptions ro;
  ro.overlay = false;
  ro.camera = CameraKind::side;  // figures seen from the side, feet down
  Renderer r(cfg, ro);
  EnvSnapshot s{};
  s.ball_pos[0] = 0.8f, s.ball_pos[1] = cfg.table.ball_radius;
  Image img;
  r.render(s, img);
  float u, v;
  ASSERT_TRUE(r.camera().project(Eigen::Vector3f(cfg.table.goalkeeper.x, 0.03f, 0.0f), &u, &v));
  int blue = 0, red = 0;
  for (int dv = -3; dv <= 3; ++dv)
    for (int du = -3; du <= 3; ++du) {
      const uint8_t* q = img.at(int(u) + du, int(v) + dv);
      blue += q[2] > q[0] + 40;
    }
  ASSERT_TRUE(r.camera().project(Eigen::Vector3f(cfg.table.striker.x, 0.03f, 0.183f), &u, &v));
  for (int dv = -3; dv <= 3; ++dv)
    for (int du = -3; du <= 3; ++du) {
      const uint8_t* q = img.at(int(u) + du, int(v) + dv);
      red += q[0] > q[2] + 40 && q[0] > q[1] + 40;
    }
  EXPECT_GT(blue, 5);
  EXPECT_GT(red, 5);
}

TEST(Render, OverlayDrawsText) {
  Image img(200, 40);
  const uint8_t white[3] = {255, 255, 255};
  draw_text(img, 2, 2, "GOAL 1", 2, white);
  int lit = 0;
  for (uint8_t b : img.rgb) lit += b == 255;
  EXPECT_GT(lit, 3 * 40);
  EXPECT_EQ(text_width("GOAL 1", 2), 72);
}

TEST(Render, BadOptionsFailClearly) {
  EXPECT_THROW(camera_from_name("bird"), std::invalid_argument);
  RenderOptions ro;
  ro.width = 4;
  EXPECT_THROW(Renderer(EnvConfig{}, ro), std::invalid_argument);
}

// Frames that exercise every packet path: figures turning (instances), the ball moving
// across the field and in the air (the sphere), their shadows on the table and on each
// other, tiles partly outside the image (160 x 90 is not a multiple of 16).
std::vector<Image> frames_on(const std::string& isa) {
  EnvConfig cfg;
  RenderOptions ro;
  ro.width = 160, ro.height = 90;
  ro.isa = isa;
  Renderer r(cfg, ro);
  std::vector<Image> frames;
  for (int f = 0; f < 30; ++f) {
    EnvSnapshot s{};
    s.ball_pos[0] = 0.05f + 0.09f * float(f);
    s.ball_pos[1] = cfg.table.ball_radius + 0.01f * float(f % 4);
    s.ball_pos[2] = -0.2f + 0.035f * float(f);
    s.rod_angle[0] = -1.5f + 0.27f * float(f), s.rod_angle[1] = 1.2f - 0.21f * float(f);
    s.rod_lateral[0] = 0.01f * float(f % 5) - 0.02f,
    s.rod_lateral[1] = 0.02f - 0.01f * float(f % 3);
    Image img;
    r.render(s, img, overlay_lines(s, f == 29 ? kEventGoal : 0, "tracker", "idle", 0, 1));
    frames.push_back(img);
  }
  return frames;
}

// Every kernel set Embree has for this CPU draws the same pictures. Below AVX-512 the
// 16-ray packets run as ray streams that read every lane, the unused ones included; the
// renderer once aborted there ("Assertion all(valid, ray.valid())", AVX2 laptops).
class EmbreeKernels : public ::testing::TestWithParam<std::string> {};

TEST_P(EmbreeKernels, DrawTheSamePicturesAsTheNarrowestSet) {
  const std::vector<Image> ref = frames_on(embree_isas_supported().front());
  const std::vector<Image> got = frames_on(GetParam());
  ASSERT_EQ(got.size(), ref.size());
  for (size_t f = 0; f < ref.size(); ++f) {
    const Image &a = ref[f], &b = got[f];
    ASSERT_EQ(b.rgb.size(), a.rgb.size());
    // A ray through an edge of the geometry (a box's rim, the seam where two boxes of the
    // walls meet) may land on either side of it with another kernel's rounding. Such a
    // pixel differs from a neighbour in one of the two pictures; no other pixel may differ.
    auto same = [](const uint8_t* p, const uint8_t* q) { return std::memcmp(p, q, 3) == 0; };
    auto on_edge = [&](const Image& img, int u, int v) {
      bool edge = false;
      for (auto [du, dv] : {std::pair{-1, 0}, {1, 0}, {0, -1}, {0, 1}}) {
        const int nu = u + du, nv = v + dv;
        edge |= nu >= 0 && nv >= 0 && nu < img.width && nv < img.height &&
                !same(img.at(u, v), img.at(nu, nv));
      }
      return edge;
    };
    int on_edges = 0;
    for (int v = 0; v < a.height; ++v) {
      for (int u = 0; u < a.width; ++u) {
        if (same(a.at(u, v), b.at(u, v))) continue;
        const bool edge = on_edge(a, u, v) || on_edge(b, u, v);
        EXPECT_TRUE(edge) << GetParam() << " frame " << f << ": pixel (" << u << ", " << v
                          << ") differs inside a surface";
        on_edges += edge;
      }
    }
    EXPECT_LE(on_edges, a.width / 4) << GetParam() << " frame " << f;  // a few, not an outline
  }
}

INSTANTIATE_TEST_SUITE_P(ThisCpu, EmbreeKernels, ::testing::ValuesIn(embree_isas_supported()),
                         [](const ::testing::TestParamInfo<std::string>& i) {
                           std::string n = i.param;
                           for (char& c : n)
                             if (c == '.') c = '_';
                           return n;
                         });

TEST(EmbreeDevice, AnUnknownOrMissingSetIsNamed) {
  try {
    new_embree_device("avx9");
    FAIL() << "avx9 accepted";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find(
                  "'avx9' is unknown: use auto or one of sse4.2, avx, avx2, avx512"),
              std::string::npos)
        << e.what();
  }
  EXPECT_FALSE(embree_isas_supported().empty());  // x86-64-v2 and up all have SSE4.2
  if (embree_isas_supported().back() != "avx512") {
    try {
      new_embree_device("avx512");
      FAIL() << "avx512 accepted on a CPU without it";
    } catch (const std::invalid_argument& e) {
      EXPECT_NE(std::string(e.what()).find("needs instructions this CPU lacks"), std::string::npos);
    }
  }
}

}  // namespace
}  // namespace foos
