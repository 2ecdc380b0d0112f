// Relations files (Kümmerle et al. 2009): read by `strata eval traj` and the SLAM tests.
#include "strata/formats/relations.h"

#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <sstream>
#include <string>
#include <utility>

#include "strata/error.h"
#include "test_support.h"

namespace strata::formats {
namespace {

std::string errorOf(const std::string& text) {
  std::stringstream in(text);
  try {
    readRelations(in, "x.relations");
  } catch (const InputError& e) {
    return e.what();
  }
  return "(no error)";
}

TEST(RelationsFile, ParsesLinesLikeTheBenchmarkFiles) {
  std::stringstream in(
      "1134864645.90321 1134864646.32420 0.31293 0.02935 0.00000  0.00000 0.00000 0.24198\n"
      "# comment\n\n"
      "1 2 0 0 0 0 0 -3.0\r\n");
  const auto rel = readRelations(in, "x.relations");
  ASSERT_EQ(rel.size(), 2u);
  EXPECT_EQ(rel[0].t1, 1134864645903210000);
  EXPECT_EQ(rel[0].t2, 1134864646324200000);
  EXPECT_EQ(rel[0].line, 1u);
  EXPECT_DOUBLE_EQ(rel[0].delta.translation().x(), 0.31293);
  EXPECT_DOUBLE_EQ(rel[0].delta.translation().y(), 0.02935);
  EXPECT_NEAR(Eigen::AngleAxisd(rel[0].delta.rotation()).angle(), 0.24198, 1e-12);
  EXPECT_EQ(rel[1].line, 4u);
  EXPECT_NEAR(xyzRpyOf(rel[1].delta)[5], -3.0, 1e-12);
}

TEST(RelationsFile, AnglesAreRzRyRx) {
  const Eigen::Isometry3d t = poseFromXyzRpy(1, 2, 3, 0.1, -0.2, 2.5);
  const Eigen::Matrix3d r = (Eigen::AngleAxisd(2.5, Eigen::Vector3d::UnitZ()) *
                             Eigen::AngleAxisd(-0.2, Eigen::Vector3d::UnitY()) *
                             Eigen::AngleAxisd(0.1, Eigen::Vector3d::UnitX()))
                                .toRotationMatrix();
  EXPECT_TRUE(t.linear().isApprox(r, 1e-15));
  const auto v = xyzRpyOf(t);
  const double expected[6] = {1, 2, 3, 0.1, -0.2, 2.5};
  for (int i = 0; i < 6; ++i) EXPECT_NEAR(v[i], expected[i], 1e-12) << i;
  // A yaw of -1 rad stays one (Eigen's eulerAngles would give (pi - 1, pi, pi)).
  EXPECT_NEAR(xyzRpyOf(poseFromXyzRpy(0, 0, 0, 0, 0, -1.0))[5], -1.0, 1e-12);
}

TEST(RelationsFile, RoundTripThroughAFile) {
  const Relation relations[] = {
      {1134864645903210000, 1134864646324200000,
       poseFromXyzRpy(0.31293, 0.02935, 0, 0, 0, 0.24198)},
      {976052905167303000, 976052911885496000,
       poseFromXyzRpy(-0.05699, -0.12843, 0, 0, 0, -1.68221)},
      {1, 2, poseFromXyzRpy(1.5, -2.25, 0.125, 0.01, -0.02, 3.1)},
      {5, 5, poseFromXyzRpy(-1e-9, 0, 0, 0, 0, -1e-9)},  // no "-0.000000"
  };
  std::string text;
  for (const Relation& r : relations) text += formatRelationLine(r) + "\n";
  EXPECT_EQ(text.substr(0, text.find('\n')),
            "1134864645.903210000 1134864646.324200000 0.312930 0.029350 0.000000 0.000000 "
            "0.000000 0.241980");
  EXPECT_EQ(text.find("-0.000000"), std::string::npos) << text;
  strata::testing::TempDir dir("relations");
  const auto file = dir.write("r.relations", text);

  const auto read = loadRelations(file);
  ASSERT_EQ(read.size(), std::size(relations));
  std::string again;
  for (std::size_t i = 0; i < read.size(); ++i) {
    EXPECT_EQ(read[i].t1, relations[i].t1);
    EXPECT_EQ(read[i].t2, relations[i].t2);
    EXPECT_EQ(read[i].line, i + 1);
    EXPECT_TRUE(read[i].delta.isApprox(relations[i].delta, 1e-6)) << i;
    again += formatRelationLine(read[i]) + "\n";
  }
  EXPECT_EQ(again, text);  // written, read and written again: the same bytes
}

TEST(RelationsFile, BadLinesNameTheFileAndLine) {
  const std::pair<const char*, const char*> cases[] = {
      {"1 2 0 0 0\n", "x.relations:1: expected 8 fields (t1 t2 x y z roll pitch yaw), got 5"},
      {"# c\n1 2 0 0 0 0 0 0\n1 t 0 0 0 0 0 0\n",
       "x.relations:3: field 2 't' is not a stamp in seconds"},
      {"1 2 0 0 0 0 nan 0\n", "x.relations:1: field 7 'nan' is not a finite number"},
  };
  for (const auto& [text, message] : cases) EXPECT_EQ(errorOf(text), message) << text;
  EXPECT_THROW(loadRelations("/nonexistent/x.relations"), InputError);
}

// The published files parse whole with these rules (their stamps are the logs' scan stamps).
TEST(RelationsFile, BenchmarkFilesParse) {
  const std::pair<const char*, std::size_t> files[] = {{STRATA_MIT_CSAIL_RELATIONS, 1172},
                                                       {STRATA_INTEL_RELATIONS, 2984}};
  for (const auto& [path, count] : files) {
    if (!std::filesystem::exists(path)) GTEST_SKIP() << "data not found: " << path;
    EXPECT_EQ(loadRelations(path).size(), count) << path;
  }
}

}  // namespace
}  // namespace strata::formats
