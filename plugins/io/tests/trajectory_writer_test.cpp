// Tests of the io.trajectory_writer stage under StageRunner.
#include "trajectory_writer.h"

#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <nlohmann/json.hpp>

#include "strata/testing.h"
#include "test_dir.h"

namespace strata::io {
namespace {

namespace fs = std::filesystem;
using strata::testing::StageRunner;
using testing::slurp;
using testing::TestDir;

// A writer of `path` with its pose, odom and trajectory inputs wired as asked, output under
// `out_dir`.
StageRunner makeRunner(const std::string& path, bool pose, bool odom, fs::path out_dir = {},
                       bool partial = false, bool trajectory = false) {
  StageRunner::Options options;
  if (!pose) options.unconnected.insert(TrajectoryWriter::kPose.name);
  if (!odom) options.unconnected.insert(TrajectoryWriter::kOdom.name);
  if (!trajectory) options.unconnected.insert(TrajectoryWriter::kTrajectory.name);
  options.out_dir = std::move(out_dir);
  options.partial = partial;
  return StageRunner::of<TrajectoryWriter>({{"path", path}}, std::move(options));
}

std::shared_ptr<msg::Pose2D> pose(Time stamp, Pose2d pose) {
  auto m = std::make_shared<msg::Pose2D>();
  m->header.stamp = stamp;
  m->header.frame_id = "map";
  m->pose = pose;
  return m;
}

std::shared_ptr<msg::Odometry> odom(Time stamp, Pose2d pose) {
  auto m = std::make_shared<msg::Odometry>();
  m->header.stamp = stamp;
  m->header.frame_id = "odom";
  m->pose = pose;
  return m;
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
    try {
      makeRunner("traj.txt", both, both);
      FAIL() << "expected InputError";
    } catch (const InputError& e) {
      EXPECT_NE(std::string(e.what()).find(both ? "2 are" : "none is"), std::string::npos)
          << e.what();
    }
  }
  EXPECT_THROW(makeRunner("traj.txt", true, false, {}, false, true), InputError);
}

TEST(TrajectoryWriter, WritesTheNewestTrajectoryReceived) {
  TestDir dir;
  const fs::path target = dir.path() / "graph.tum";
  auto runner = makeRunner(target.string(), false, false, {}, false, /*trajectory=*/true);
  auto make = [](std::uint64_t revision, double x) {
    auto t = std::make_shared<msg::Trajectory2D>();
    t->revision = revision;
    t->nodes = {{1000000000, {x, 0.0, 0.0}}, {2000000000, {x + 1.0, 0.0, 0.0}}};
    return t;
  };
  runner.push(TrajectoryWriter::kTrajectory, make(1, 0.0));
  runner.push(TrajectoryWriter::kTrajectory, make(2, 5.0));
  runner.finish();
  EXPECT_EQ(slurp(target),
            "1.000000000 5.000000 0.000000 0.000000 0.000000000 0.000000000 0.000000000 "
            "1.000000000\n"
            "2.000000000 6.000000 0.000000 0.000000 0.000000000 0.000000000 0.000000000 "
            "1.000000000\n");
  EXPECT_EQ(runner.counter("poses"), 2);
}

TEST(TrajectoryWriter, WritesPosesAsTumUnderTheOutputDir) {
  TestDir dir;
  auto runner = makeRunner("run1/traj.tum", true, false, dir.path());
  EXPECT_TRUE(fs::is_directory(dir.path() / "run1"));  // made in configure
  runner.push(TrajectoryWriter::kPose, pose(1121707553943463000, {1.0, 2.0, M_PI / 2}));
  runner.push(TrajectoryWriter::kPose, pose(1121707554000000000, {1.5, 2.0, 0.0}));
  runner.finish();
  EXPECT_EQ(slurp(dir.path() / "run1" / "traj.tum"),
            "1121707553.943463000 1.000000 2.000000 0.000000 0.000000000 0.000000000 "
            "0.707106781 0.707106781\n"
            "1121707554.000000000 1.500000 2.000000 0.000000 0.000000000 0.000000000 "
            "0.000000000 1.000000000\n");
  EXPECT_EQ(runner.counter("poses"), 2);
  EXPECT_EQ(TestDir::entries(dir.path() / "run1"), 1u);  // no temporary left behind
}

TEST(TrajectoryWriter, OdometryInputAndPartialMarker) {
  TestDir dir;
  const fs::path target = dir.path() / "odom.tum";
  auto runner = makeRunner(target.string(), false, true, {}, /*partial=*/true);
  runner.push(TrajectoryWriter::kOdom, odom(5000000000, {-1.0, 0.5, -M_PI / 2}));
  runner.finish();
  EXPECT_EQ(slurp(target),
            "# partial: run ended early\n"
            "5.000000000 -1.000000 0.500000 0.000000 0.000000000 0.000000000 "
            "-0.707106781 0.707106781\n");
}

TEST(TrajectoryWriter, NoPosesGivesAnEmptyFile) {
  TestDir dir;
  const fs::path target = dir.path() / "empty.tum";
  auto runner = makeRunner(target.string(), true, false);
  runner.finish();
  ASSERT_TRUE(fs::exists(target));
  EXPECT_EQ(fs::file_size(target), 0u);
}

TEST(TrajectoryWriter, UnusableOutputPathFailsInConfigure) {
  TestDir dir;
  std::ofstream(dir.path() / "file") << "x";
  EXPECT_THROW(makeRunner((dir.path() / "file" / "traj.tum").string(), true, false), InputError);
  EXPECT_THROW(makeRunner(dir.path().string(), true, false), InputError);
}

}  // namespace
}  // namespace strata::io
