// Rendering: the ball's pixels land where the camera model projects the ball centre.
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>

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

}  // namespace
}  // namespace foos
