// eval.trajectory under strata::testing::StageRunner: the ATE of a trajectory moved by a known
// rigid transform with known lateral errors, the relations metric of a known error, the newest
// trajectory winning, the JSON file, the wiring and ground-truth errors, the schema's defaults.
#include "trajectory_stage.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "strata/testing.h"

namespace strata::evalstage {
namespace {

namespace fs = std::filesystem;
using strata::testing::StageRunner;

constexpr double kDeg = 180.0 / M_PI;
constexpr double kD = 0.1;  // m, the lateral error of the ATE fixture

// The ATE fixture: the true path is 9 poses 1 m apart along x, 0.5 s apart from t = 100 s. The
// estimate sees the pose i displaced sideways (along the true path's y) by e_i, with e = +d at
// both ends and -2d in the middle, and lives in a frame turned by 30 deg and shifted by (5, -2):
// e sums to 0 and is uncorrelated with the centred path (sum of (x_i - 4) e_i = 0), so the best
// alignment is exactly that frame change and the errors after it are exactly |e_i|:
// 0 six times, d, d, 2d. RMSE d sqrt(6 / 9), mean 4d / 9, median 0, max 2d.
const std::vector<double> kLateral = {kD, 0, 0, 0, -2 * kD, 0, 0, 0, kD};
const Pose2d kFrame{5.0, -2.0, 30.0 / kDeg};  // the estimate's frame in the ground truth's

Time stampOf(std::size_t i) { return fromSeconds(100.0 + 0.5 * static_cast<double>(i)); }
Pose2d truePose(std::size_t i) { return {static_cast<double>(i), 0.0, 0.0}; }

class TrajectoryEvalTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() /
           ("strata_traj_eval_" + std::to_string(::getpid()) + "_" +
            ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::remove_all(dir_);
    fs::create_directories(dir_);
    std::ofstream gt(dir_ / "trajectory.txt");
    gt << "# t x y z qx qy qz qw\n";
    for (std::size_t i = 0; i < kLateral.size(); ++i) {
      gt << formats::formatTumLine(stampOf(i), truePose(i)) << "\n";
    }
  }
  void TearDown() override {
    std::error_code ec;
    fs::remove_all(dir_, ec);
  }
  // A runner with input `wired` connected ("pose", "trajectory", "both" or "none").
  StageRunner runner(nlohmann::json params, const std::string& wired = "pose",
                     bool partial = false) {
    StageRunner::Options options;
    options.id = "eval_slam";
    if (wired != "pose" && wired != "both") options.unconnected.insert(TrajectoryEval::kPose.name);
    if (wired != "trajectory" && wired != "both") {
      options.unconnected.insert(TrajectoryEval::kTrajectory.name);
    }
    options.out_dir = dir_;
    options.partial = partial;
    return StageRunner::of<TrajectoryEval>(std::move(params), options);
  }
  std::string gt() const { return (dir_ / "trajectory.txt").string(); }
  // The estimate of pose i: the true pose with its lateral error, in kFrame, `dt_ms` late.
  static std::shared_ptr<msg::Pose2D> estimatedPose(std::size_t i, double lateral,
                                                    double dt_ms = 0) {
    auto m = std::make_shared<msg::Pose2D>();
    m->header.stamp = stampOf(i) + fromSeconds(dt_ms / 1000.0);
    m->header.frame_id = "map";
    const Pose2d displaced{truePose(i).x, truePose(i).y + lateral, 0.7};  // theta plays no part
    m->pose = kFrame.inverse() * displaced;
    return m;
  }
  static std::shared_ptr<msg::Trajectory2D> trajectory(std::uint64_t revision,
                                                       const std::vector<double>& lateral) {
    auto t = std::make_shared<msg::Trajectory2D>();
    t->revision = revision;
    for (std::size_t i = 0; i < lateral.size(); ++i) {
      t->nodes.push_back({stampOf(i), estimatedPose(i, lateral[i])->pose});
    }
    t->header.stamp = t->nodes.back().stamp;
    return t;
  }
  static nlohmann::json readJson(const fs::path& p) {
    std::ifstream in(p);
    return nlohmann::json::parse(in);
  }
  fs::path dir_;
};

TEST_F(TrajectoryEvalTest, AteOfKnownLateralErrorsAfterARigidFrameChangeIsExact) {
  auto r = runner({{"ground_truth", gt()}, {"path", "eval/slam.json"}, {"label", "slam"}});
  EXPECT_EQ(r.as<TrajectoryEval>().metric(), TrajectoryEval::Metric::kAte);
  // Each estimate 3 ms late: within the default max_dt (20 ms), as a scan stamp next to a
  // simulator's pose stamp.
  for (std::size_t i = 0; i < kLateral.size(); ++i) {
    r.push(TrajectoryEval::kPose, estimatedPose(i, kLateral[i], 3.0));
  }
  r.finish();
  ASSERT_TRUE(r.metric("ate_rmse").has_value()) << r.log();
  EXPECT_NEAR(*r.metric("ate_rmse"), kD * std::sqrt(6.0 / 9.0), 1e-9);
  EXPECT_NEAR(*r.metric("ate_mean"), 4.0 * kD / 9.0, 1e-9);
  EXPECT_NEAR(*r.metric("ate_median"), 0.0, 1e-9);
  EXPECT_NEAR(*r.metric("ate_max"), 2.0 * kD, 1e-9);
  EXPECT_EQ(r.metric("pairs"), 9.0);
  EXPECT_EQ(r.counter("trajectories_evaluated"), 1);
  EXPECT_TRUE(r.warnings().empty()) << r.log();
  EXPECT_NE(r.log().find("slam: ATE rmse 0.0816 m, mean 0.0444 m, median 0.0000 m, max 0.2000 m "
                         "over 9 pairs"),
            std::string::npos)
      << r.log();
  // The alignment found is the frame change: t = (5, -2), yaw 30 deg.
  EXPECT_NE(r.log().find("SE(2) alignment t = (5.0000, -2.0000) m, yaw 30.0000 deg"),
            std::string::npos)
      << r.log();

  // The JSON: `strata eval traj --json`'s keys, with the label and partial.
  const nlohmann::json j = readJson(dir_ / "eval/slam.json");
  EXPECT_EQ(j["metric"], "ate");
  EXPECT_EQ(j["label"], "slam");
  EXPECT_EQ(j["partial"], false);
  EXPECT_EQ(j["estimate"], "pose");
  EXPECT_EQ(j["ground_truth"], gt());
  EXPECT_EQ(j["estimate_poses"], 9);
  EXPECT_EQ(j["ground_truth_poses"], 9);
  EXPECT_EQ(j["pairs"], 9);
  EXPECT_DOUBLE_EQ(j["max_dt_s"].get<double>(), 0.02);
  EXPECT_EQ(j["alignment"], "SE(2)");
  EXPECT_NEAR(j["rmse_m"].get<double>(), kD * std::sqrt(6.0 / 9.0), 1e-9);
  EXPECT_NEAR(j["mean_m"].get<double>(), 4.0 * kD / 9.0, 1e-9);
  EXPECT_NEAR(j["median_m"].get<double>(), 0.0, 1e-9);
  EXPECT_NEAR(j["max_m"].get<double>(), 2.0 * kD, 1e-9);
  // Atomic: no temporary left beside it.
  std::size_t files = 0;
  for (const auto& e : fs::directory_iterator(dir_ / "eval")) files += e.is_regular_file() ? 1 : 0;
  EXPECT_EQ(files, 1u);
}

TEST_F(TrajectoryEvalTest, PosesOutsideMaxDtAreNotPairedAndTooFewPairsOnlyWarn) {
  // 30 ms late: no pair within the default 20 ms, so nothing is scored, and the run goes on.
  auto r = runner({{"ground_truth", gt()}, {"path", "slam.json"}});
  for (std::size_t i = 0; i < kLateral.size(); ++i) {
    r.push(TrajectoryEval::kPose, estimatedPose(i, kLateral[i], 30.0));
  }
  EXPECT_NO_THROW(r.finish());
  EXPECT_FALSE(r.metric("ate_rmse").has_value());
  EXPECT_FALSE(r.metric("pairs").has_value());
  EXPECT_EQ(r.counter("trajectories_evaluated"), 0);
  EXPECT_FALSE(fs::exists(dir_ / "slam.json"));
  ASSERT_EQ(r.warnings().size(), 1u) << r.log();
  EXPECT_NE(r.warnings()[0].find("0 of 9 estimated poses have a ground-truth pose"),
            std::string::npos)
      << r.warnings()[0];
  EXPECT_NE(r.warnings()[0].find("max_dt 0.02 s"), std::string::npos) << r.warnings()[0];

  // With max_dt 50 ms the same poses pair up and score as exactly as on time.
  auto wide = runner({{"ground_truth", gt()}, {"max_dt", 0.05}});
  for (std::size_t i = 0; i < kLateral.size(); ++i) {
    wide.push(TrajectoryEval::kPose, estimatedPose(i, kLateral[i], 30.0));
  }
  wide.finish();
  EXPECT_EQ(wide.metric("pairs"), 9.0);
  ASSERT_TRUE(wide.metric("ate_rmse").has_value()) << wide.log();
  EXPECT_NEAR(*wide.metric("ate_rmse"), kD * std::sqrt(6.0 / 9.0), 1e-9);
}

TEST_F(TrajectoryEvalTest, TheNewestTrajectoryIsScored) {
  auto r = runner({{"ground_truth", gt()}, {"path", "graph.json"}}, "trajectory");
  r.push(TrajectoryEval::kTrajectory, trajectory(1, kLateral));
  // The back end's final revision: exact, so the error is 0.
  r.push(TrajectoryEval::kTrajectory, trajectory(2, std::vector<double>(kLateral.size(), 0.0)));
  r.finish();
  ASSERT_TRUE(r.metric("ate_rmse").has_value()) << r.log();
  EXPECT_NEAR(*r.metric("ate_rmse"), 0.0, 1e-9);
  EXPECT_NEAR(*r.metric("ate_max"), 0.0, 1e-9);
  EXPECT_EQ(r.metric("pairs"), 9.0);
  const nlohmann::json j = readJson(dir_ / "graph.json");
  EXPECT_EQ(j["estimate"], "trajectory");
  EXPECT_NEAR(j["rmse_m"].get<double>(), 0.0, 1e-9);

  // And the other way round: the noisy one last.
  auto noisy = runner({{"ground_truth", gt()}}, "trajectory");
  noisy.push(TrajectoryEval::kTrajectory, trajectory(1, std::vector<double>(9, 0.0)));
  noisy.push(TrajectoryEval::kTrajectory, trajectory(2, kLateral));
  noisy.finish();
  ASSERT_TRUE(noisy.metric("ate_rmse").has_value()) << noisy.log();
  EXPECT_NEAR(*noisy.metric("ate_rmse"), kD * std::sqrt(6.0 / 9.0), 1e-9);
}

TEST_F(TrajectoryEvalTest, RelationsMetricOfAKnownError) {
  // The estimate: poses at t = 1..4 s, 1 m apart along x, heading 0 (in an arbitrary frame: only
  // relative motion counts). Relations: one exact, one 10 cm longer than the estimate (a 0.1 m
  // translational error), one turned by 0.1 rad more (a 0.1 rad rotational error and no
  // translational one), one to a stamp without a pose (unmatched).
  std::ofstream(dir_ / "log.relations") << "# t1 t2 x y z roll pitch yaw\n"
                                           "1 2 1 0 0 0 0 0\n"
                                           "2 3 1.1 0 0 0 0 0\n"
                                           "3 4 1 0 0 0 0 0.1\n"
                                           "4 9 5 0 0 0 0 0\n";
  auto r = runner({{"ground_truth", (dir_ / "log.relations").string()}, {"path", "rel.json"}},
                  "pose", /*partial=*/true);
  EXPECT_EQ(r.as<TrajectoryEval>().metric(), TrajectoryEval::Metric::kRelations);
  const Pose2d frame{-3.0, 7.0, 2.0};
  for (int i = 1; i <= 4; ++i) {
    auto m = std::make_shared<msg::Pose2D>();
    m->header.stamp = fromSeconds(i);
    m->pose = frame * Pose2d{static_cast<double>(i), 0.0, 0.0};
    r.push(TrajectoryEval::kPose, m);
  }
  r.finish();
  // Translational errors 0, 0.1, 0; rotational 0, 0, 0.1 rad; population standard deviations.
  const double mean = 0.1 / 3.0, stddev = 0.1 * std::sqrt(2.0) / 3.0;
  ASSERT_TRUE(r.metric("trans_mean").has_value()) << r.log();
  EXPECT_NEAR(*r.metric("trans_mean"), mean, 1e-9);
  EXPECT_NEAR(*r.metric("trans_std"), stddev, 1e-9);
  EXPECT_NEAR(*r.metric("trans_max"), 0.1, 1e-9);
  EXPECT_NEAR(*r.metric("rot_mean_deg"), mean * kDeg, 1e-7);
  EXPECT_NEAR(*r.metric("rot_std_deg"), stddev * kDeg, 1e-7);
  EXPECT_NEAR(*r.metric("rot_max_deg"), 0.1 * kDeg, 1e-7);
  EXPECT_EQ(r.metric("relations"), 3.0);
  EXPECT_EQ(r.metric("unmatched"), 1.0);
  EXPECT_FALSE(r.metric("ate_rmse").has_value());
  EXPECT_EQ(r.counter("trajectories_evaluated"), 1);
  EXPECT_NE(r.log().find("eval_slam: relations metric over 3 of 4 relations (1 unmatched): "
                         "translational 0.0333 +/- 0.0471 m (max 0.1000 m), rotational 1.9099 "
                         "+/- 2.7009 deg (max 5.7296 deg)"),
            std::string::npos)
      << r.log();
  const nlohmann::json j = readJson(dir_ / "rel.json");
  EXPECT_EQ(j["metric"], "relations");
  EXPECT_EQ(j["label"], "eval_slam");  // the stage id
  EXPECT_EQ(j["partial"], true);       // the run ended early
  EXPECT_EQ(j["poses"], 4);
  EXPECT_EQ(j["relations"], 4);
  EXPECT_EQ(j["n"], 3);
  EXPECT_EQ(j["unmatched"], 1);
  EXPECT_DOUBLE_EQ(j["stamp_tolerance_s"].get<double>(), 0.001);
  EXPECT_NEAR(j["trans_mean_m"].get<double>(), mean, 1e-9);
  EXPECT_NEAR(j["trans_std_m"].get<double>(), stddev, 1e-9);
  EXPECT_NEAR(j["trans_max_m"].get<double>(), 0.1, 1e-9);
  EXPECT_NEAR(j["rot_mean_deg"].get<double>(), mean * kDeg, 1e-7);
  EXPECT_NEAR(j["rot_std_deg"].get<double>(), stddev * kDeg, 1e-7);
  EXPECT_NEAR(j["rot_max_deg"].get<double>(), 0.1 * kDeg, 1e-7);
}

TEST_F(TrajectoryEvalTest, RelationsWhoseStampsMatchNoPoseOnlyWarn) {
  std::ofstream(dir_ / "gt.relations") << "1 2 1 0 0 0 0 0\n";
  auto r = runner({{"ground_truth", (dir_ / "gt.relations").string()}, {"path", "rel.json"}});
  for (int i = 1; i <= 2; ++i) {
    auto m = std::make_shared<msg::Pose2D>();
    m->header.stamp = fromSeconds(i) + fromSeconds(0.002);  // 2 ms off: beyond 1 ms
    r.push(TrajectoryEval::kPose, m);
  }
  EXPECT_NO_THROW(r.finish());
  EXPECT_FALSE(r.metric("trans_mean").has_value());
  EXPECT_FALSE(fs::exists(dir_ / "rel.json"));
  ASSERT_EQ(r.warnings().size(), 1u) << r.log();
  EXPECT_NE(r.warnings()[0].find("no relation of"), std::string::npos) << r.warnings()[0];
  EXPECT_NE(r.warnings()[0].find("stamp_tolerance 0.001 s"), std::string::npos) << r.warnings()[0];
}

TEST_F(TrajectoryEvalTest, TheMetricFollowsTheParamOrTheFileName) {
  // A relations file of another name, scored as relations when asked.
  std::ofstream(dir_ / "relations.txt") << "1 2 1 0 0 0 0 0\n";
  auto r = runner({{"ground_truth", (dir_ / "relations.txt").string()}, {"metric", "relations"}});
  EXPECT_EQ(r.as<TrajectoryEval>().metric(), TrajectoryEval::Metric::kRelations);
  for (int i = 1; i <= 2; ++i) {
    auto m = std::make_shared<msg::Pose2D>();
    m->header.stamp = fromSeconds(i);
    m->pose = {0.5 * i, 0.0, 0.0};  // 0.5 m per step against the relation's 1 m
    r.push(TrajectoryEval::kPose, m);
  }
  r.finish();
  ASSERT_TRUE(r.metric("trans_mean").has_value()) << r.log();
  EXPECT_NEAR(*r.metric("trans_mean"), 0.5, 1e-12);
  EXPECT_EQ(r.metric("relations"), 1.0);
  // Upper case extension: still a relations file.
  std::ofstream(dir_ / "GT.RELATIONS") << "1 2 1 0 0 0 0 0\n";
  EXPECT_EQ(
      runner({{"ground_truth", (dir_ / "GT.RELATIONS").string()}}).as<TrajectoryEval>().metric(),
      TrajectoryEval::Metric::kRelations);
  // "ate" against a .relations file is refused at load, naming the param.
  try {
    runner({{"ground_truth", (dir_ / "GT.RELATIONS").string()}, {"metric", "ate"}});
    ADD_FAILURE() << "metric 'ate' with a relations file was accepted";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("metric"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("relations file"), std::string::npos) << e.what();
  }
  EXPECT_THROW(runner({{"ground_truth", gt()}, {"metric", "rpe"}}), InputError);
  EXPECT_THROW(runner({{"ground_truth", gt()}, {"max_dt", 0}}), InputError);
}

TEST_F(TrajectoryEvalTest, ExactlyOneInputMustBeWired) {
  for (const std::string wired : {"both", "none"}) {
    try {
      runner({{"ground_truth", gt()}}, wired);
      ADD_FAILURE() << wired << " wired was accepted";
    } catch (const InputError& e) {
      const std::string what = e.what();
      EXPECT_NE(what.find("eval.trajectory 'eval_slam' needs exactly one of its inputs 'pose' "
                          "and 'trajectory' wired"),
                std::string::npos)
          << what;
      EXPECT_NE(what.find(wired == "both" ? "both are" : "none is"), std::string::npos) << what;
    }
  }
}

TEST_F(TrajectoryEvalTest, AMissingOrMalformedGroundTruthIsAnInputErrorNamingIt) {
  const std::string missing = (dir_ / "none.txt").string();
  try {
    runner({{"ground_truth", missing}});
    ADD_FAILURE() << "a missing ground truth was accepted";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("param 'ground_truth'"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find(missing), std::string::npos) << e.what();
  }
  const std::string missing_relations = (dir_ / "none.relations").string();
  EXPECT_THROW(runner({{"ground_truth", missing_relations}}), InputError);
  // A directory is no ground truth either.
  EXPECT_THROW(runner({{"ground_truth", dir_.string()}}), InputError);
  // A malformed line: the file and the line are named.
  std::ofstream(dir_ / "bad.txt") << "100.0 0 0 0 0 0 0 1\n100.5 1 0 zero 0 0 0 1\n";
  try {
    runner({{"ground_truth", (dir_ / "bad.txt").string()}});
    ADD_FAILURE() << "a malformed ground truth was accepted";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("bad.txt:2"), std::string::npos) << e.what();
  }
  std::ofstream(dir_ / "bad.relations") << "1 2 1 0 0\n";
  try {
    runner({{"ground_truth", (dir_ / "bad.relations").string()}});
    ADD_FAILURE() << "a malformed relations file was accepted";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("bad.relations:1"), std::string::npos) << e.what();
  }
  // Files with nothing in them.
  std::ofstream(dir_ / "empty.txt") << "# no poses\n";
  std::ofstream(dir_ / "empty.relations") << "# no relations\n";
  try {
    runner({{"ground_truth", (dir_ / "empty.txt").string()}});
    ADD_FAILURE() << "an empty ground truth was accepted";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("holds no poses"), std::string::npos) << e.what();
  }
  EXPECT_THROW(runner({{"ground_truth", (dir_ / "empty.relations").string()}}), InputError);
}

TEST_F(TrajectoryEvalTest, NothingReceivedOnlyWarns) {
  auto r = runner({{"ground_truth", gt()}, {"path", "x.json"}});
  EXPECT_NO_THROW(r.finish());
  EXPECT_FALSE(fs::exists(dir_ / "x.json"));
  EXPECT_FALSE(r.metric("ate_rmse").has_value());
  EXPECT_EQ(r.counter("trajectories_evaluated"), 0);
  ASSERT_EQ(r.warnings().size(), 1u) << r.log();
  EXPECT_NE(r.warnings()[0].find("nothing received on input 'pose'"), std::string::npos)
      << r.warnings()[0];
  // A trajectory without nodes is nothing to score either.
  auto t = runner({{"ground_truth", gt()}}, "trajectory");
  t.push(TrajectoryEval::kTrajectory, std::make_shared<msg::Trajectory2D>());
  EXPECT_NO_THROW(t.finish());
  EXPECT_FALSE(t.metric("ate_rmse").has_value());
  ASSERT_EQ(t.warnings().size(), 1u) << t.log();
  EXPECT_NE(t.warnings()[0].find("holds no poses"), std::string::npos) << t.warnings()[0];
}

// eval.trajectory configures from its one required param (ground_truth); its schema declares a
// default for every other property, and those are what the stage reads: the metric from the
// file name, `strata eval traj`'s tolerances (--max-dt 0.02 s, --stamp-tolerance 0.001 s), no
// file, the stage id as the label.
TEST_F(TrajectoryEvalTest, EverySchemaDefaultIsWhatTheStageReadsFromEmptyParams) {
  const StageSpec spec = TrajectoryEval::spec();
  const nlohmann::json schema = nlohmann::json::parse(spec.params_schema);
  EXPECT_EQ(schema["required"], nlohmann::json::array({"ground_truth"}));
  nlohmann::json defaults = nlohmann::json::object();
  for (const auto& [key, prop] : schema["properties"].items()) {
    if (key == "ground_truth") continue;
    EXPECT_TRUE(prop.contains("default")) << key;
    defaults[key] = prop.value("default", nlohmann::json());
  }
  const nlohmann::json required = {{"ground_truth", gt()}};
  nlohmann::json filled = defaults;
  filled.update(required);
  EXPECT_EQ(strata::testing::filledParams(spec, required), filled);
  auto r = runner(required);
  EXPECT_EQ(r.params(), filled);
  EXPECT_EQ(defaults["metric"], "auto");
  EXPECT_DOUBLE_EQ(defaults["max_dt"].get<double>(), 0.02);
  EXPECT_DOUBLE_EQ(defaults["stamp_tolerance"].get<double>(), 0.001);
  const TrajectoryEval& s = r.as<TrajectoryEval>();
  EXPECT_EQ(s.metric(), TrajectoryEval::Metric::kAte);
  EXPECT_EQ(defaults["path"], "");
  EXPECT_TRUE(s.outPath().empty());
  EXPECT_EQ(defaults["label"], "");
  EXPECT_EQ(s.label(), "eval_slam");  // the stage id
}

}  // namespace
}  // namespace strata::evalstage
