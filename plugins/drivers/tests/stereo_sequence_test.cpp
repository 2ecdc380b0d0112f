// Tests of StereoSequence and the driver.stereo_sequence stage (under StageRunner):
// synthetic sequences written with OpenCV, and real Middlebury pairs copied into a sequence.
#include "stereo_sequence.h"

#include <gtest/gtest.h>

#include <cstring>
#include <fstream>
#include <opencv2/imgproc.hpp>

#include "stereo_fixtures.h"
#include "stereo_sequence_driver.h"
#include "strata/testing.h"

namespace strata::drivers {
namespace {

namespace fs = std::filesystem;
using strata::testing::calibrationLines;
using strata::testing::frameFile;
using strata::testing::readText;
using strata::testing::StageRunner;
using strata::testing::syntheticImage;
using strata::testing::TempDir;
using strata::testing::writeCalibration;
using strata::testing::writeSequence;
using strata::testing::writeText;

const fs::path kMiddlebury = STRATA_MIDDLEBURY_DIR;

StageRunner makeRunner(nlohmann::json params, bool connected = true) {
  StageRunner::Options options;
  if (!connected) options.unconnected.insert(StereoSequenceDriver::kStereo.name);
  return StageRunner::of<StereoSequenceDriver>(std::move(params), std::move(options));
}

std::vector<Ptr<msg::StereoFrame>> play(const nlohmann::json& params) {
  auto runner = makeRunner(params);
  runner.produceAll();
  runner.finish();
  return runner.outputs(StereoSequenceDriver::kStereo);
}

// The InputError text of configuring a driver on `params` ("" if it configures).
std::string configureError(const nlohmann::json& params) {
  try {
    makeRunner(params);
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}

bool sameImage(const msg::Image& img, const cv::Mat& expected) {
  if (img.width != static_cast<std::uint32_t>(expected.cols) ||
      img.height != static_cast<std::uint32_t>(expected.rows)) {
    return false;
  }
  const int ch = expected.channels();
  if (img.step != img.width * static_cast<std::uint32_t>(ch)) return false;
  for (int r = 0; r < expected.rows; ++r) {
    if (std::memcmp(img.data.data() + std::size_t(r) * img.step, expected.ptr(r), img.step) != 0) {
      return false;
    }
  }
  return true;
}

TEST(StereoSequenceSchema, IsDraft7WithDefaultsAndNoExtraKeys) {
  std::ifstream in(fs::path(STRATA_DRIVERS_SCHEMA_DIR) / "driver.stereo_sequence.json");
  const nlohmann::json s = nlohmann::json::parse(in);
  EXPECT_EQ(s["$schema"], "http://json-schema.org/draft-07/schema#");
  EXPECT_EQ(s["additionalProperties"], false);
  EXPECT_EQ(s["required"], nlohmann::json::array({"path"}));
  EXPECT_EQ(s["properties"]["calibration"]["default"], "");
  EXPECT_EQ(s["properties"]["start"]["default"], 0);
  EXPECT_EQ(s["properties"]["stride"]["default"], 1);
  EXPECT_EQ(s["properties"]["stride"]["minimum"], 1);
  EXPECT_EQ(s["properties"]["max_frames"]["default"], -1);
  EXPECT_EQ(s["properties"]["color"]["default"], false);
}

TEST(StereoSequenceDriver, SyntheticFramesStampsSizesPixelsAndCalibration) {
  TempDir dir("seq");
  writeSequence(dir.path(), 5, 64, 48);
  auto runner = makeRunner({{"path", dir.path().string()}});
  const StereoSequenceDriver& driver = runner.as<StereoSequenceDriver>();
  EXPECT_DOUBLE_EQ(driver.progress(), 0.0);
  // One frame per produce(): false comes with the last one.
  for (int i = 0; i < 4; ++i) {
    EXPECT_TRUE(runner.produce());
    EXPECT_EQ(runner.count(StereoSequenceDriver::kStereo.name), std::size_t(i + 1));
  }
  EXPECT_FALSE(runner.produce());
  EXPECT_FALSE(runner.produce());
  runner.finish();
  EXPECT_DOUBLE_EQ(driver.progress(), 1.0);
  EXPECT_EQ(runner.counter("frames"), 5);

  const auto frames = runner.outputs(StereoSequenceDriver::kStereo);
  ASSERT_EQ(frames.size(), 5u);
  for (int i = 0; i < 5; ++i) {
    const msg::StereoFrame& f = *frames[i];
    // "100.1" is exactly 100.1 s: decimal text to ns without a double in between.
    EXPECT_EQ(f.header.stamp, 100'000'000'000 + i * 100'000'000) << i;
    EXPECT_EQ(f.header.frame_id, "camera");
    EXPECT_EQ(f.left.encoding, "mono8");
    EXPECT_EQ(f.right.encoding, "mono8");
    EXPECT_EQ(f.left.width, 64u);
    EXPECT_EQ(f.left.height, 48u);
    EXPECT_EQ(f.left.step, 64u);
    EXPECT_EQ(f.left.data.size(), 64u * 48u);
    EXPECT_TRUE(sameImage(f.left, syntheticImage(64, 48, i, 0))) << i;
    EXPECT_TRUE(sameImage(f.right, syntheticImage(64, 48, i, 1))) << i;
    EXPECT_EQ(f.calibration.left.width, 64u);
    EXPECT_DOUBLE_EQ(f.calibration.left.fx, 554.256);
    EXPECT_DOUBLE_EQ(f.calibration.baseline, 0.12);
    EXPECT_DOUBLE_EQ(f.calibration.laser_to_camera.translation().z(), 0.23);
  }

  const nlohmann::json s = driver.summary();
  EXPECT_EQ(s["frames"], 5);
  EXPECT_EQ(s["size"], "64x48");
  EXPECT_DOUBLE_EQ(s["start"].get<double>(), 100.0);
  EXPECT_NEAR(s["end"].get<double>(), 100.4, 1e-9);
  EXPECT_NEAR(s["duration"].get<double>(), 0.4, 1e-9);
  EXPECT_NEAR(s["rate_hz"].get<double>(), 10.0, 1e-6);
  EXPECT_DOUBLE_EQ(s["baseline_m"].get<double>(), 0.12);
  EXPECT_DOUBLE_EQ(s["fx_px"].get<double>(), 554.256);
  EXPECT_EQ(s["calibration"], (dir / "calibration.yaml").string());
}

TEST(StereoSequenceDriver, MiddleburyPairsGreyAndColour) {
  const fs::path tsukuba = kMiddlebury / "tsukuba";
  if (!fs::exists(tsukuba / "im3.png")) GTEST_SKIP() << "data not found: " << tsukuba;
  TempDir dir("middlebury");
  // Frame 0 is the pair as published, frame 1 the same pair swapped.
  fs::copy_file(tsukuba / "im3.png", dir / frameFile(0, "left"));
  fs::copy_file(tsukuba / "im4.png", dir / frameFile(0, "right"));
  fs::copy_file(tsukuba / "im4.png", dir / frameFile(1, "left"));
  fs::copy_file(tsukuba / "im3.png", dir / frameFile(1, "right"));
  writeText(dir / "times.txt", "1700000000.033333\n1700000000.066667\n");
  writeCalibration(dir / "calibration.yaml", {}, 384, 288);

  const cv::Mat im3 = cv::imread((tsukuba / "im3.png").string(), cv::IMREAD_COLOR);
  const cv::Mat im4 = cv::imread((tsukuba / "im4.png").string(), cv::IMREAD_COLOR);
  ASSERT_EQ(im3.channels(), 3);
  cv::Mat grey3, grey4;
  cv::cvtColor(im3, grey3, cv::COLOR_BGR2GRAY);
  cv::cvtColor(im4, grey4, cv::COLOR_BGR2GRAY);

  const auto grey = play({{"path", dir.path().string()}});
  ASSERT_EQ(grey.size(), 2u);
  EXPECT_EQ(grey[0]->header.stamp, 1'700'000'000'033'333'000);
  EXPECT_EQ(grey[1]->header.stamp, 1'700'000'000'066'667'000);
  EXPECT_EQ(grey[0]->left.width, 384u);
  EXPECT_EQ(grey[0]->left.height, 288u);
  EXPECT_EQ(grey[0]->left.encoding, "mono8");
  EXPECT_TRUE(sameImage(grey[0]->left, grey3));
  EXPECT_TRUE(sameImage(grey[0]->right, grey4));
  EXPECT_TRUE(sameImage(grey[1]->left, grey4));
  EXPECT_TRUE(sameImage(grey[1]->right, grey3));
  EXPECT_FALSE(sameImage(grey[0]->left, grey4));  // the images do differ

  const auto colour = play({{"path", dir.path().string()}, {"color", true}});
  ASSERT_EQ(colour.size(), 2u);
  EXPECT_EQ(colour[0]->left.encoding, "bgr8");
  EXPECT_EQ(colour[0]->left.step, 384u * 3u);
  EXPECT_TRUE(sameImage(colour[0]->left, im3));
  EXPECT_TRUE(sameImage(colour[0]->right, im4));
  EXPECT_TRUE(sameImage(colour[1]->left, im4));
}

TEST(StereoSequenceDriver, StartStrideAndMaxFrames) {
  TempDir dir("seq");
  writeSequence(dir.path(), 10, 16, 12);
  auto stamps = [&](nlohmann::json params) {
    params["path"] = dir.path().string();
    std::vector<Time> out;
    for (const auto& f : play(params)) out.push_back(f->header.stamp);
    return out;
  };
  auto at = [](int i) { return Time(100'000'000'000 + i * 100'000'000); };
  EXPECT_EQ(stamps({{"start", 2}, {"stride", 3}}), (std::vector<Time>{at(2), at(5), at(8)}));
  EXPECT_EQ(stamps({{"start", 2}, {"stride", 3}, {"max_frames", 2}}),
            (std::vector<Time>{at(2), at(5)}));
  EXPECT_EQ(stamps({{"start", 9}}), (std::vector<Time>{at(9)}));
  EXPECT_EQ(stamps({{"max_frames", 0}}), std::vector<Time>{});
  EXPECT_EQ(stamps({{"stride", 4}}).size(), 3u);  // 0, 4, 8
  EXPECT_EQ(configureError({{"path", dir.path().string()}, {"start", 10}}),
            "param 'start' (10) is past the last frame of the sequence (9)");
}

TEST(StereoSequenceDriver, CalibrationFoundInFolderParentOrParam) {
  TempDir dir("seq");
  const fs::path seq = dir / "stereo";
  writeSequence(seq, 2, 16, 12, {}, /*calibration=*/false);
  EXPECT_EQ(configureError({{"path", seq.string()}}),
            "no calibration for stereo sequence '" + seq.string() + "': neither '" +
                (seq / "calibration.yaml").string() + "' nor '" +
                (dir / "calibration.yaml").string() + "' exists");

  // The dataset's calibration.yaml, one folder up.
  writeCalibration(dir / "calibration.yaml", {{4, "  fx: 100"}}, 16, 12);
  auto frames = play({{"path", seq.string()}});
  ASSERT_EQ(frames.size(), 2u);
  EXPECT_DOUBLE_EQ(frames[0]->calibration.left.fx, 100.0);

  // The folder's own wins over the parent's.
  writeCalibration(seq / "calibration.yaml", {{4, "  fx: 200"}}, 16, 12);
  EXPECT_DOUBLE_EQ(play({{"path", seq.string()}})[0]->calibration.left.fx, 200.0);

  // The param wins over both.
  writeCalibration(dir / "other.yaml", {{4, "  fx: 300"}}, 16, 12);
  EXPECT_DOUBLE_EQ(play({{"path", seq.string()}, {"calibration", (dir / "other.yaml").string()}})[0]
                       ->calibration.left.fx,
                   300.0);
  EXPECT_EQ(configureError({{"path", seq.string()}, {"calibration", (dir / "x.yaml").string()}}),
            "calibration file '" + (dir / "x.yaml").string() + "' does not exist");
}

TEST(StereoSequenceDriver, UnwiredPortDecodesNothing) {
  TempDir dir("seq");
  writeSequence(dir.path(), 3, 16, 12);
  // A corrupt image is only found when decoded; unwired, no frame is decoded.
  writeText(dir / frameFile(1, "left"), readText(dir / frameFile(1, "left")).substr(0, 40));
  auto runner = makeRunner({{"path", dir.path().string()}}, /*connected=*/false);
  runner.produceAll();
  EXPECT_EQ(runner.emitted().size(), 0u);
  EXPECT_EQ(runner.counter("frames"), 3);
}

// --- errors: each names the offending file (and line where there is one) ---

TEST(StereoSequenceErrors, LeftRightSizeMismatchNamesTheRightImage) {
  TempDir dir("seq");
  writeSequence(dir.path(), 3, 16, 12);
  cv::imwrite((dir / frameFile(2, "right")).string(), syntheticImage(17, 12, 2, 1));
  EXPECT_EQ(configureError({{"path", dir.path().string()}}),
            "image '" + (dir / frameFile(2, "right")).string() + "' is 17x12 but its left image '" +
                (dir / frameFile(2, "left")).string() + "' is 16x12");
}

TEST(StereoSequenceErrors, SizeDifferentFromFrameZeroOrCalibration) {
  TempDir dir("seq");
  writeSequence(dir.path(), 3, 16, 12);
  cv::imwrite((dir / frameFile(1, "left")).string(), syntheticImage(16, 10, 1, 0));
  cv::imwrite((dir / frameFile(1, "right")).string(), syntheticImage(16, 10, 1, 1));
  EXPECT_EQ(configureError({{"path", dir.path().string()}}),
            "image '" + (dir / frameFile(1, "left")).string() + "' is 16x10 but frame 0 ('" +
                (dir / frameFile(0, "left")).string() + "') is 16x12");

  TempDir dir2("seq");
  writeSequence(dir2.path(), 2, 16, 12);
  writeCalibration(dir2 / "calibration.yaml", {}, 640, 480);
  EXPECT_EQ(configureError({{"path", dir2.path().string()}}),
            "image '" + (dir2 / frameFile(0, "left")).string() + "' is 16x12 but '" +
                (dir2 / "calibration.yaml").string() + "' gives camera width x height 640x480");
}

TEST(StereoSequenceErrors, MissingImageAndImageWithoutStamp) {
  TempDir dir("seq");
  writeSequence(dir.path(), 4, 16, 12);
  fs::remove(dir / frameFile(2, "right"));
  EXPECT_EQ(configureError({{"path", dir.path().string()}}),
            "frame 2 is missing its image '" + (dir / frameFile(2, "right")).string() + "' (" +
                (dir / "times.txt").string() + ":3 has its stamp)");

  TempDir dir2("seq");
  writeSequence(dir2.path(), 4, 16, 12);
  cv::imwrite((dir2 / frameFile(4, "left")).string(), syntheticImage(16, 12, 4, 0));
  EXPECT_EQ(configureError({{"path", dir2.path().string()}}),
            "image '" + (dir2 / frameFile(4, "left")).string() + "' has no stamp: '" +
                (dir2 / "times.txt").string() + "' lists 4 frames (0..3)");

  TempDir dir3("seq");
  writeSequence(dir3.path(), 2, 16, 12);
  cv::imwrite((dir3 / "12_left.png").string(), syntheticImage(16, 12, 0, 0));
  EXPECT_NE(configureError({{"path", dir3.path().string()}})
                .find("'" + (dir3 / "12_left.png").string() + "' is not named NNNNNN_left.png"),
            std::string::npos);

  TempDir dir4("seq");
  EXPECT_EQ(configureError({{"path", dir4.path().string()}}),
            "stereo sequence folder '" + dir4.path().string() +
                "' has no times.txt (one stamp in seconds per frame, line 1 = frame 0)");
  EXPECT_EQ(configureError({{"path", (dir4 / "none").string()}}),
            "stereo sequence folder '" + (dir4 / "none").string() + "' does not exist");
}

TEST(StereoSequenceErrors, CorruptImageAtIndexingAndAtDecoding) {
  // Not a PNG at all: caught from the header, before anything plays.
  TempDir dir("seq");
  writeSequence(dir.path(), 3, 16, 12);
  writeText(dir / frameFile(1, "left"), "this is not a png");
  EXPECT_EQ(configureError({{"path", dir.path().string()}}),
            "image '" + (dir / frameFile(1, "left")).string() +
                "' is not a PNG file (corrupt or wrong format)");

  // A header claiming 100000 x 100000 pixels (what a decoder would allocate, 30 GB in colour):
  // refused from the header, naming the limit.
  TempDir big("seq");
  writeSequence(big.path(), 3, 16, 12);
  const fs::path huge = big / frameFile(1, "left");
  std::string bytes = readText(huge);
  for (int i = 0; i < 2; ++i) {  // IHDR width at 16, height at 20: big-endian 100000
    bytes.replace(16 + 4 * i, 4, std::string("\x00\x01\x86\xa0", 4));
  }
  writeText(huge, bytes);
  EXPECT_EQ(configureError({{"path", big.path().string()}}),
            "image '" + huge.string() +
                "': its PNG header claims 100000x100000 pixels, over the limit (16384 a side, "
                "67108864 pixels)");

  // A valid header with the data cut off: caught when that frame is decoded, lazily, after the
  // frames before it have played.
  TempDir dir2("seq");
  writeSequence(dir2.path(), 4, 16, 12);
  const fs::path cut = dir2 / frameFile(2, "right");
  writeText(cut, readText(cut).substr(0, 40));
  auto runner = makeRunner({{"path", dir2.path().string()}});
  EXPECT_TRUE(runner.produce());
  EXPECT_TRUE(runner.produce());
  try {
    runner.produce();
    FAIL() << "a cut image decoded";
  } catch (const InputError& e) {
    EXPECT_EQ(std::string(e.what()),
              "cannot decode image '" + cut.string() + "' (unreadable or corrupt)");
  }
  EXPECT_EQ(runner.count(StereoSequenceDriver::kStereo.name), 2u);

  // 16-bit images are refused by name.
  TempDir dir3("seq");
  writeSequence(dir3.path(), 1, 16, 12);
  cv::imwrite((dir3 / frameFile(0, "left")).string(), cv::Mat(12, 16, CV_16UC1, cv::Scalar(1000)));
  EXPECT_EQ(configureError({{"path", dir3.path().string()}}),
            "image '" + (dir3 / frameFile(0, "left")).string() +
                "' is 16-bit; stereo sequence images must be 8-bit grey or colour");
}

TEST(StereoSequenceErrors, TimesTxtLinesNameFileAndLine) {
  auto timesError = [](const std::vector<std::string>& lines, int frames) {
    TempDir dir("seq");
    writeSequence(dir.path(), frames, 16, 12, lines);
    const std::string e = configureError({{"path", dir.path().string()}});
    const std::string prefix = (dir / "times.txt").string() + ":";
    return e.rfind(prefix, 0) == 0 ? e.substr(prefix.size()) : "unexpected: " + e;
  };
  EXPECT_EQ(timesError({"0.0", "0.1", "zero point two"}, 3),
            "3: expected one stamp in seconds, got 'zero point two'");
  EXPECT_EQ(timesError({"0.0", "0.1x"}, 2), "2: '0.1x' is not a stamp in seconds");
  EXPECT_EQ(timesError({"0.0", "0.1", "0.2", "0.15"}, 4),
            "4: time goes backwards: 0.150000000 s after 0.200000000 s on the line before");
  EXPECT_EQ(timesError({"0.0", "", "0.2"}, 2),
            "2: blank line before the last stamp (line n must hold frame n-1's stamp)");
}

TEST(StereoSequence, TimesTxtAcceptsExponentsCrlfTrailingBlanksAndEqualStamps) {
  TempDir dir("seq");
  writeSequence(dir.path(), 3, 16, 12, {"0.000000e+00\r", "1.037359e-01 ", "1.037359e-01", "", ""});
  const StereoSequence seq(dir.path());
  ASSERT_EQ(seq.size(), 3u);
  EXPECT_EQ(seq.stamp(0), 0);
  EXPECT_EQ(seq.stamp(1), 103'735'900);
  EXPECT_EQ(seq.stamp(2), 103'735'900);
  EXPECT_EQ(seq.width(), 16u);
  EXPECT_EQ(seq.height(), 12u);
}

TEST(StereoSequenceErrors, BadCalibrationNamesFileAndLine) {
  TempDir dir("seq");
  writeSequence(dir.path(), 2, 16, 12);
  const fs::path calib = dir / "calibration.yaml";
  writeCalibration(calib, {{10, "  rotation: [1, 0, 0, 0, 1, 0, 0, 0, 2]"}}, 16, 12);
  EXPECT_EQ(configureError({{"path", dir.path().string()}})
                .rfind(calib.string() + ":10: key 'laser_to_camera.rotation': not a rotation", 0),
            0u);
  writeCalibration(calib, {{8, "  baseline: -0.1"}}, 16, 12);
  EXPECT_EQ(configureError({{"path", dir.path().string()}})
                .rfind(calib.string() + ":8: key 'camera.baseline':", 0),
            0u);
  writeCalibration(calib, {{5, "  # fy removed"}}, 16, 12);
  EXPECT_EQ(configureError({{"path", dir.path().string()}}),
            calib.string() + ":2: key 'camera.fy': missing from 'camera'");
}

}  // namespace
}  // namespace strata::drivers
