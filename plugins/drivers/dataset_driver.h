// driver.dataset: a Source that plays a whole dataset folder (docs/formats.md): laser scans and
// odometry, stereo frames and true poses, merged in stamp order.
//
// Contract
// - configure() opens params.path, which must be a folder. Laser and odometry come from
//   scan.clf (a CARMEN log, read by CarmenLaserOdom: laser "auto" = ROBOTLASER1 if the log has
//   any, else FLASER; `strict` as in driver.carmen) or scan.bag (a ROS1 bag read by
//   RosbagLaserOdom: /scan and /odom). With both present scan.clf is used and a warning
//   logged; with neither, an InputError names the folder and the files expected.
// - stereo/ (optional) is a stereo sequence folder played with StereoSequence; its calibration
//   is stereo/calibration.yaml, else the dataset's calibration.yaml (formats::loadCalibration),
//   and every frame stereo_stride-th frame from 0 is played. Without stereo/, or with
//   `stereo: false`, the stereo port stays silent (logged once at configure). Problems in
//   stereo/ or the calibration are InputErrors as for driver.stereo_sequence.
// - trajectory.txt (optional, TUM: strata/formats/tum.h, stamps in time order) gives `truth`
//   (Pose2D, frame "map", child "base_link").
// - stereo/disparity/ (optional: `strata sim` writes it) gives `true_depth`, the true depth of
//   each played stereo frame (DepthImage at the frame's stamp, true_depth.h), for ablations
//   that put perfect depth in a stereo matcher's place. Read only when the port is wired;
//   without the folder the port stays silent (logged once). A frame with no map is an
//   InputError naming the file.
// - Ports: scan (LaserScan), odom (Odometry), stereo (StereoFrame), truth (Pose2D),
//   true_depth (DepthImage). One message leaves per produce(): the one with the earliest stamp
//   among the next message of each port; equal stamps leave in the order odom, scan, stereo,
//   truth, true_depth. Each port's
//   messages keep their file order (a log whose stamps jitter backwards is counted in
//   "stamps_backwards" and warned about, not reordered), and every message is delivered once.
//   Ports nobody wired cost nothing beyond reading past them; images are decoded only when
//   their frame leaves.
// - Reading ahead is bounded by the laser file's interleaving: to know a port's next stamp the
//   driver may read past other-port messages, which wait in a queue; totals counted when the
//   file is opened stop it from reading ahead for a port that has nothing more.
// - progress(): the least advanced of the laser file and the stereo frames. summary(): what
//   the folder holds (laser file, streams and counts, stereo frames, calibration, truth).
#pragma once

#include <array>
#include <deque>
#include <memory>
#include <optional>
#include <vector>

#include "laser_odom_source.h"
#include "stereo_sequence.h"
#include "strata/formats/calibration_yaml.h"
#include "strata/formats/tum.h"
#include "strata/messages.h"
#include "strata/stage.h"

namespace strata::drivers {

class DatasetDriver : public Source {
 public:
  static constexpr Port<msg::LaserScan> kScan{"scan"};
  static constexpr Port<msg::Odometry> kOdom{"odom"};
  static constexpr Port<msg::StereoFrame> kStereo{"stereo"};
  static constexpr Port<msg::Pose2D> kTruth{"truth"};
  static constexpr Port<msg::DepthImage> kTrueDepth{"true_depth"};

  static StageSpec spec();

  void configure(StageContext& ctx) override;
  bool produce() override;
  double progress() const override;
  nlohmann::json summary() const override;
  void finish() override;

 private:
  // Output ports, in the order that breaks ties between equal stamps.
  enum Stream {
    kOdomStream = 0,
    kScanStream = 1,
    kStereoStream = 2,
    kTruthStream = 3,
    kTrueDepthStream = 4,
    kStreams = 5
  };

  // Stamp of the next message of `stream`, if it has one (reads the laser file ahead as
  // needed).
  std::optional<Time> head(Stream stream);
  void emit(Stream stream);
  // Reads the laser file until `stream`'s queue holds a message or nothing more is coming.
  void fillLaser(Stream stream);
  void checkOrder(Stream stream, Time stamp, std::size_t line);

  StageContext* ctx_ = nullptr;
  std::filesystem::path folder_;

  std::unique_ptr<LaserOdomSource> laser_;
  std::array<std::deque<LaserOdomSource::Item>, 2> laser_queue_;  // kOdomStream, kScanStream
  std::array<std::size_t, 2> laser_read_{};                       // items read, by stream
  bool laser_done_ = false;

  std::unique_ptr<StereoSequence> stereo_;
  formats::Calibration calibration_;
  std::vector<std::size_t> stereo_frames_;
  std::size_t stereo_next_ = 0;
  bool has_true_depth_ = false;  // stereo/disparity/ exists
  std::size_t true_depth_next_ = 0;

  std::vector<formats::TumPose> truth_;
  std::size_t truth_next_ = 0;
  bool has_truth_ = false;

  OutputPort<msg::Odometry> odom_out_;
  OutputPort<msg::LaserScan> scan_out_;
  OutputPort<msg::StereoFrame> stereo_out_;
  OutputPort<msg::Pose2D> truth_out_;
  OutputPort<msg::DepthImage> true_depth_out_;
  std::array<bool, kStreams> connected_{};
  std::array<std::size_t, kStreams> emitted_{};
  std::array<std::optional<Time>, kStreams> last_stamp_{};
  std::array<Time, kStreams> first_stamp_{};
  std::array<Counter*, kStreams> counters_{};
  Counter* backwards_counter_ = nullptr;
  Counter* malformed_counter_ = nullptr;
  std::size_t backwards_ = 0, warnings_logged_ = 0;
};

}  // namespace strata::drivers
