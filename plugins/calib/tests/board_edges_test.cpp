#include "board_edges.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <opencv2/imgproc.hpp>
#include <vector>

#include "calib_test_util.h"

namespace strata::calib {
namespace {

using test::renderTriangle;

struct Case {
  const char* name;
  Eigen::Vector2d a, b, c;  // apex, left base vertex, right base vertex (image)
  ApexDirection apex = ApexDirection::kUp;
  double fg = 255, bg = 0;
};

// The true vertices' distances to the detected lines: A and B to l_AB, A and C to l_AC.
double worstVertexDistance(const BoardEdges& e, const Case& c) {
  return std::max({std::abs(e.ab.distance(c.a)), std::abs(e.ab.distance(c.b)),
                   std::abs(e.ac.distance(c.a)), std::abs(e.ac.distance(c.c))});
}

TEST(BoardEdges, FindsTheSlantedEdgesWithinAThirdOfAPixel) {
  const std::vector<Case> cases = {
      // The board at 2 m facing the camera (0.8 m wide and tall: 222 px).
      {"at 2 m", {320.37, 137.21}, {209.62, 358.84}, {431.15, 358.59}},
      // Turned by 30 deg and off-centre: a lopsided triangle.
      {"turned", {250.81, 120.44}, {168.23, 401.17}, {351.76, 377.52}},
      // At 3 m, small.
      {"at 3 m", {402.55, 172.13}, {328.91, 319.86}, {476.43, 320.27}},
      // Apex down.
      {"apex down", {300.26, 390.73}, {190.48, 150.39}, {420.91, 160.12}, ApexDirection::kDown},
      // A dark board on a bright wall.
      {"dark", {330.12, 130.66}, {200.33, 370.41}, {450.72, 365.28}, ApexDirection::kUp, 40, 210},
  };
  unsigned seed = 1;
  for (const Case& c : cases) {
    for (double blur : {0.8, 1.5}) {
      const cv::Mat img = renderTriangle({c.a, c.b, c.c}, c.fg, c.bg, blur, 3.0, seed++);
      BoardEdgeOptions o;
      o.apex = c.apex;
      std::string why;
      const auto e = detectBoardEdges(img, o, &why);
      ASSERT_TRUE(e) << c.name << ", blur " << blur << ": " << why;
      const double worst = worstVertexDistance(*e, c);
      std::printf(
          "%-9s blur %.1f px: worst vertex distance %.3f px, apex off by %.3f px, "
          "residuals %.3f / %.3f px over %d / %d points\n",
          c.name, blur, worst, (e->apex - c.a).norm(), e->ab.residual, e->ac.residual, e->ab.points,
          e->ac.points);
      EXPECT_LT(worst, 0.3) << c.name << ", blur " << blur;
      // The interior is on the positive side of both lines.
      const Eigen::Vector2d centroid = (c.a + c.b + c.c) / 3.0;
      EXPECT_GT(e->ab.distance(centroid), 10.0) << c.name;
      EXPECT_GT(e->ac.distance(centroid), 10.0) << c.name;
      // ab is the left edge: B lies on it, not C.
      EXPECT_GT(std::abs(e->ab.distance(c.c)), 50.0) << c.name;
      EXPECT_NEAR(e->contrast, c.fg - c.bg, 0.2 * std::abs(c.fg - c.bg)) << c.name;
      EXPECT_NEAR(e->ab.abc.head<2>().norm(), 1.0, 1e-12);
    }
  }
}

TEST(BoardEdges, IgnoresClutterBesideTheBoard) {
  // The board at 2 m, a bright door frame (upright rectangle) on its left and a slanted stick
  // on its right: neither pairs better than the board's own edges.
  const Case c{"clutter", {320.37, 137.21}, {209.62, 358.84}, {431.15, 358.59}};
  cv::Mat img = renderTriangle({c.a, c.b, c.c}, 230, 20, 1.0, 3.0, 77);
  cv::rectangle(img, cv::Rect(40, 60, 90, 300), cv::Scalar(200), cv::FILLED);
  const std::vector<cv::Point> stick = {{480, 300}, {560, 160}, {572, 167}, {492, 307}};
  cv::fillConvexPoly(img, stick, cv::Scalar(210));
  cv::GaussianBlur(img, img, cv::Size(), 0.7);
  std::string why;
  const auto e = detectBoardEdges(img, {}, &why);
  ASSERT_TRUE(e) << why;
  EXPECT_LT(worstVertexDistance(*e, c), 0.3);
  EXPECT_LT((e->apex - c.a).norm(), 1.0);
}

TEST(BoardEdges, FindsNoEdgesWithoutATriangle) {
  std::string why;
  // Noise only.
  cv::Mat noise(480, 640, CV_8UC1);
  cv::setRNGSeed(5);
  cv::randn(noise, 120.0, 3.0);
  EXPECT_FALSE(detectBoardEdges(noise, {}, &why));
  EXPECT_NE(why.find("no pair of slanted edges"), std::string::npos) << why;
  // An upright rectangle: no slanted edges at all.
  cv::Mat rect(480, 640, CV_8UC1, cv::Scalar(0));
  cv::rectangle(rect, cv::Rect(200, 120, 240, 220), cv::Scalar(255), cv::FILLED);
  cv::GaussianBlur(rect, rect, cv::Size(), 1.0);
  EXPECT_FALSE(detectBoardEdges(rect, {}, &why));
  EXPECT_NE(why.find("no pair of slanted edges: 0 candidates rising, 0 falling"), std::string::npos)
      << why;
  // An apex-down triangle, looked for with the apex up: its edges meet below them.
  const cv::Mat down = renderTriangle({{300, 400}, {190, 150}, {420, 160}}, 255, 0, 1.0, 2.0, 9);
  EXPECT_FALSE(detectBoardEdges(down, {}, &why));
  EXPECT_NE(why.find("meets above"), std::string::npos) << why;
}

TEST(BoardEdges, RefusesOtherImageTypes) {
  std::string why;
  EXPECT_FALSE(detectBoardEdges(cv::Mat(), {}, &why));
  EXPECT_EQ(why, "expected a non-empty 8-bit grey image (CV_8UC1)");
  EXPECT_FALSE(detectBoardEdges(cv::Mat(10, 10, CV_8UC3, cv::Scalar(0, 0, 0)), {}, &why));
  EXPECT_EQ(why, "expected a non-empty 8-bit grey image (CV_8UC1)");
  BoardEdgeOptions o;
  o.max_slant_deg = 95;
  EXPECT_FALSE(detectBoardEdges(cv::Mat(10, 10, CV_8UC1, cv::Scalar(0)), o, &why));
  EXPECT_EQ(why, "options: min_slant_deg and max_slant_deg must satisfy 0 < min < max < 90");
}

}  // namespace
}  // namespace strata::calib
