// Tests of the io.trajectory_writer stage through a fake StageContext.
#include "trajectory_writer.h"

#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <nlohmann/json.hpp>

#include "fake_stage_context.h"
#include "test_dir.h"

namespace strata::io {
namespace {

namespace fs = std::filesystem;
using strata::testing::FakeStageContext;
using testing::slurp;
using testing::TestDir;

std::unique_ptr<FakeStageContext> makeContext(const std::string& path, bool pose, bool odom) {
  auto ctx = std::make_unique<FakeStageContext>(nlohmann::json{{"path", path}});
  ctx->declareInput("pose", msg::Pose2D::kTypeName, pose);
  ctx->declareInput("odom", msg::Odometry::kTypeName, odom);
  return ctx;
}

Input poseInput(const FakeStageContext& ctx, Time stamp, Pose2d pose) {
  auto m = std::make_shared<msg::Pose2D>();
  m->header.stamp = stamp;
  m->header.frame_id = "map";
  m->pose = pose;
  return Input(ctx.inputIndex("pose"), std::move(m));
}

Input odomInput(const FakeStageContext& ctx, Time stamp, Pose2d pose) {
  auto m = std::make_shared<msg::Odometry>();
  m->header.stamp = stamp;
  m->header.frame_id = "odom";
  m->pose = pose;
  return Input(ctx.inputIndex("odom"), std::move(m));
}

TEST(TrajectoryWriterSchema, RequiresPathAndNothingElse) {
  std::ifstream in(STRATA_IO_SCHEMA);
  const nlohmann::json schema = nlohmann::json::parse(in);
  EXPECT_EQ(schema["$schema"], "http://json-schema.org/draft-07/schema#");
  EXPECT_EQ(schema["additionalProperties"], false);
  EXPECT_EQ(schema["required"], nlohmann::json::array({"path"}));
}

TEST(TrajectoryWriter, ExactlyOneInputMustBeWired) {
  for (const bool both : {false, true}) {
    auto ctx = makeContext("traj.txt", both, both);
    TrajectoryWriter w;
    try {
      w.configure(*ctx);
      FAIL() << "expected InputError";
    } catch (const InputError& e) {
      EXPECT_NE(std::string(e.what()).find(both ? "both are" : "neither is"), std::string::npos)
          << e.what();
    }
  }
}

TEST(TrajectoryWriter, WritesPosesAsTumUnderTheOutputDir) {
  TestDir dir;
  auto ctx = makeContext("run1/traj.tum", true, false);
  ctx->out_dir = dir.path();
  TrajectoryWriter w;
  w.configure(*ctx);
  EXPECT_TRUE(fs::is_directory(dir.path() / "run1"));  // made in configure
  w.process(poseInput(*ctx, 1121707553943463000, {1.0, 2.0, M_PI / 2}));
  w.process(poseInput(*ctx, 1121707554000000000, {1.5, 2.0, 0.0}));
  w.finish();
  EXPECT_EQ(slurp(dir.path() / "run1" / "traj.tum"),
            "1121707553.943463000 1.000000 2.000000 0.000000 0.000000000 0.000000000 "
            "0.707106781 0.707106781\n"
            "1121707554.000000000 1.500000 2.000000 0.000000 0.000000000 0.000000000 "
            "0.000000000 1.000000000\n");
  EXPECT_EQ(ctx->counterValue("poses"), 2);
  EXPECT_EQ(TestDir::entries(dir.path() / "run1"), 1u);  // no temporary left behind
}

TEST(TrajectoryWriter, OdometryInputAndPartialMarker) {
  TestDir dir;
  const fs::path target = dir.path() / "odom.tum";
  auto ctx = makeContext(target.string(), false, true);
  TrajectoryWriter w;
  w.configure(*ctx);
  w.process(odomInput(*ctx, 5000000000, {-1.0, 0.5, -M_PI / 2}));
  ctx->partial_flag = true;
  w.finish();
  EXPECT_EQ(slurp(target),
            "# partial: run ended early\n"
            "5.000000000 -1.000000 0.500000 0.000000 0.000000000 0.000000000 "
            "-0.707106781 0.707106781\n");
}

TEST(TrajectoryWriter, NoPosesGivesAnEmptyFile) {
  TestDir dir;
  const fs::path target = dir.path() / "empty.tum";
  auto ctx = makeContext(target.string(), true, false);
  TrajectoryWriter w;
  w.configure(*ctx);
  w.finish();
  ASSERT_TRUE(fs::exists(target));
  EXPECT_EQ(fs::file_size(target), 0u);
}

TEST(TrajectoryWriter, UnusableOutputPathFailsInConfigure) {
  TestDir dir;
  std::ofstream(dir.path() / "file") << "x";
  auto ctx = makeContext((dir.path() / "file" / "traj.tum").string(), true, false);
  TrajectoryWriter w;
  EXPECT_THROW(w.configure(*ctx), InputError);
  auto ctx2 = makeContext(dir.path().string(), true, false);
  TrajectoryWriter w2;
  EXPECT_THROW(w2.configure(*ctx2), InputError);
}

}  // namespace
}  // namespace strata::io
