#include "stereo_sequence_driver.h"

#include <spdlog/spdlog.h>

#include "strata_drivers_schemas.h"

namespace strata::drivers {

nlohmann::json stereoSummary(const StereoSequence& seq, const std::vector<std::size_t>& frames,
                             const formats::Calibration& calibration) {
  nlohmann::json j = {{"format", "stereo sequence folder"},
                      {"path", seq.folder().string()},
                      {"frames", frames.size()},
                      {"frames_in_folder", seq.size()},
                      {"calibration", calibration.path.string()},
                      {"baseline_m", calibration.stereo.baseline},
                      {"fx_px", calibration.stereo.left.fx}};
  if (seq.size() > 0) {
    j["size"] = std::to_string(seq.width()) + "x" + std::to_string(seq.height());
  }
  if (!frames.empty()) {
    const Time first = seq.stamp(frames.front()), last = seq.stamp(frames.back());
    j["start"] = toSeconds(first);
    j["end"] = toSeconds(last);
    j["duration"] = toSeconds(last - first);
    j["rate_hz"] = frames.size() > 1 && last > first
                       ? double(frames.size() - 1) / toSeconds(last - first)
                       : 0.0;
  }
  return j;
}

StageSpec StereoSequenceDriver::spec() {
  StageSpec s;
  s.type = "driver.stereo_sequence";
  s.summary = "Plays a stereo sequence folder (times.txt, NNNNNN_left/right.png, calibration.yaml)";
  s.outputs = {
      portSpec(kStereo, "rectified pairs (mono8, or bgr8 with color) with their calibration"),
  };
  s.params_schema = strata_schemas::driver_stereo_sequence;
  s.probe.param = "path";
  s.probe.folder_entries = {"times.txt"};
  return s;
}

void StereoSequenceDriver::configure(StageContext& ctx) {
  ctx_ = &ctx;
  const Params& p = ctx.params();
  const std::filesystem::path folder = ctx.inputPath(p.get<std::string>("path"));
  const std::string given = p.get<std::string>("calibration");
  color_ = p.get<bool>("color");

  sequence_ = std::make_unique<StereoSequence>(folder);
  calibration_ = formats::loadCalibration(
      findCalibration(folder, given.empty() ? std::filesystem::path() : ctx.inputPath(given)));
  for (const std::string& w : calibration_.unknown_keys) ctx.log().warn("{}", w);
  sequence_->checkSize(calibration_);
  frames_ = selectFrames(sequence_->size(), p.get<std::int64_t>("start"),
                         p.get<std::int64_t>("stride"), p.get<std::int64_t>("max_frames"));

  out_ = ctx.output(kStereo);
  frames_counter_ = &ctx.counter("frames");
  if (frames_.empty()) ctx.log().warn("{}: no frames to play", folder.string());
}

bool StereoSequenceDriver::produce() {
  if (next_ >= frames_.size()) return false;
  const std::size_t frame = frames_[next_++];
  if (out_.connected()) {
    out_.emit(makeStereoFrame(*sequence_, frame, color_, calibration_.stereo));
  }
  frames_counter_->add();
  return next_ < frames_.size();
}

double StereoSequenceDriver::progress() const {
  if (frames_.empty()) return sequence_ ? 1.0 : -1.0;
  return static_cast<double>(next_) / static_cast<double>(frames_.size());
}

nlohmann::json StereoSequenceDriver::summary() const {
  if (!sequence_) return nullptr;
  return stereoSummary(*sequence_, frames_, calibration_);
}

void StereoSequenceDriver::finish() {
  if (!sequence_) return;
  ctx_->log().info("{}: {} of {} frames played", sequence_->folder().string(), next_,
                   frames_.size());
}

}  // namespace strata::drivers
