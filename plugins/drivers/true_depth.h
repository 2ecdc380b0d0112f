// Ground-truth depth of a stereo sequence: FOLDER/disparity/NNNNNN.png beside frame NNNNNN's
// images, as `strata sim` writes it (and as KITTI's disp_noc/disp_occ maps are stored): 16-bit
// PNG, disparity in pixels times 256, 0 where there is none. driver.dataset plays it on its
// `true_depth` port, so that a pipeline can put perfect depth where a stereo matcher's was
// (`--set squares.in.depth=log.true_depth`): the ablation that separates the matcher's errors
// from the mapper's.
#pragma once

#include <filesystem>
#include <memory>

#include "strata/message.h"
#include "strata/messages.h"

namespace strata::drivers {

// FOLDER/disparity/<stem>.png for the left image FOLDER/<stem>_left.png.
std::filesystem::path trueDisparityPath(const std::filesystem::path& left_image);

// The depth (fx * baseline / disparity, NaN where the map has none) of one disparity map, with
// `calibration`'s intrinsics, stamped `stamp` in frame "camera" like the stereo frame. Throws
// InputError naming the file if it is missing, not a 16-bit one-channel PNG, or not the
// calibration's size.
std::shared_ptr<msg::DepthImage> readTrueDepth(const std::filesystem::path& png,
                                               const msg::StereoCalibration& calibration,
                                               Time stamp);

}  // namespace strata::drivers
