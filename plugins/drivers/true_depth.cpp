#include "true_depth.h"

#include <cmath>
#include <limits>
#include <opencv2/imgcodecs.hpp>
#include <string>

#include "strata/error.h"
#include "strata/formats/image_header.h"

namespace strata::drivers {

namespace fs = std::filesystem;

fs::path trueDisparityPath(const fs::path& left_image) {
  std::string stem = left_image.stem().string();  // "000012_left"
  const std::string suffix = "_left";
  if (stem.size() > suffix.size() && stem.compare(stem.size() - suffix.size(), suffix.size(), suffix) == 0) {
    stem.resize(stem.size() - suffix.size());
  }
  return left_image.parent_path() / "disparity" / (stem + ".png");
}

std::shared_ptr<msg::DepthImage> readTrueDepth(const fs::path& png,
                                               const msg::StereoCalibration& calibration,
                                               Time stamp) {
  std::error_code ec;
  if (!fs::is_regular_file(png, ec)) {
    throw InputError("true depth: no disparity map '" + png.string() + "' for this frame");
  }
  // The decoder allocates what the header claims: check it first.
  const auto claimed = formats::imageFileSize(png);
  if (!claimed) throw InputError("true depth: '" + png.string() + "' is not a PNG file");
  formats::checkImageSize(*claimed, "true depth: '" + png.string() + "'");
  const cv::Mat disparity = cv::imread(png.string(), cv::IMREAD_UNCHANGED);
  if (disparity.empty()) throw InputError("true depth: '" + png.string() + "' does not decode");
  if (disparity.type() != CV_16UC1) {
    throw InputError("true depth: '" + png.string() +
                     "' is not a 16-bit one-channel PNG (disparity * 256)");
  }
  const msg::CameraIntrinsics& k = calibration.left;
  if (static_cast<std::uint32_t>(disparity.cols) != k.width ||
      static_cast<std::uint32_t>(disparity.rows) != k.height) {
    throw InputError("true depth: '" + png.string() + "' is " + std::to_string(disparity.cols) +
                     "x" + std::to_string(disparity.rows) + ", the calibration's images are " +
                     std::to_string(k.width) + "x" + std::to_string(k.height));
  }
  auto out = std::make_shared<msg::DepthImage>();
  out->header.stamp = stamp;
  out->header.frame_id = "camera";
  out->width = k.width;
  out->height = k.height;
  out->intrinsics = k;
  out->calibration = calibration;
  out->depth.resize(std::size_t{k.width} * k.height);
  const double fb = k.fx * calibration.baseline * 256.0;  // disparity is stored times 256
  for (int v = 0; v < disparity.rows; ++v) {
    const std::uint16_t* d = disparity.ptr<std::uint16_t>(v);
    float* z = out->depth.data() + std::size_t(v) * k.width;
    for (int u = 0; u < disparity.cols; ++u) {
      z[u] = d[u] > 0 ? static_cast<float>(fb / d[u]) : std::numeric_limits<float>::quiet_NaN();
    }
  }
  return out;
}

}  // namespace strata::drivers
