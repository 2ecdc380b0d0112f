// driver.stereo_sequence: a Source that plays a stereo sequence folder (docs/formats.md) as
// StereoFrame messages.
//
// Contract
// - configure() indexes params.path (StereoSequence: times.txt, image names, PNG headers) and
//   loads the calibration (formats::loadCalibration) from param `calibration`, or when that is
//   empty from PATH/calibration.yaml, else PATH/../calibration.yaml. Every problem found there
//   is an InputError naming the file, before any message flows: see StereoSequence and
//   strata/formats/calibration_yaml.h for the list; images whose size is not the calibration's
//   width x height are one too. Unknown calibration keys are logged as warnings.
// - Frames played: start, start + stride, ..., at most max_frames (-1: all). start past the
//   last frame is an InputError.
// - `stereo` (StereoFrame): one per played frame, frame id "camera", stamp from times.txt
//   (exact decimal seconds to ns), left/right "mono8" (colour converted to grey) or, with
//   `color`, "bgr8"; calibration from calibration.yaml. Images are decoded one frame per
//   produce(), never ahead; a frame that does not decode ends the run with an InputError
//   naming the file. With the port unwired nothing is decoded.
// - progress(): frames played / frames selected. summary(): frames, size, time span, rate,
//   baseline, fx, calibration file.
#pragma once

#include <memory>
#include <optional>
#include <vector>

#include "stereo_sequence.h"
#include "strata/formats/calibration_yaml.h"
#include "strata/messages.h"
#include "strata/stage.h"

namespace strata::drivers {

class StereoSequenceDriver : public Source {
 public:
  static constexpr Port<msg::StereoFrame> kStereo{"stereo"};

  static StageSpec spec();

  void configure(StageContext& ctx) override;
  bool produce() override;
  double progress() const override;
  nlohmann::json summary() const override;
  void finish() override;

 private:
  StageContext* ctx_ = nullptr;
  std::unique_ptr<StereoSequence> sequence_;
  formats::Calibration calibration_;
  OutputPort<msg::StereoFrame> out_;
  std::vector<std::size_t> frames_;  // indices to play
  std::size_t next_ = 0;             // into frames_
  bool color_ = false;
  Counter* frames_counter_ = nullptr;
};

// summary() of a sequence played over `frames`, shared with driver.dataset.
nlohmann::json stereoSummary(const StereoSequence& sequence, const std::vector<std::size_t>& frames,
                             const formats::Calibration& calibration);

}  // namespace strata::drivers
