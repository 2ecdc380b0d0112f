// Helpers shared by the mapping stage tests (strata::testing::StageRunner).
#pragma once

#include <memory>

#include "strata/geometry.h"
#include "strata/messages.h"
#include "strata/stage.h"
#include "strata/testing.h"

namespace strata::mapping::testing {

// A map-frame pose at `stamp`.
inline std::shared_ptr<msg::Pose2D> poseAt(Time stamp, Pose2d pose) {
  auto p = std::make_shared<msg::Pose2D>();
  p->header.stamp = stamp;
  p->header.frame_id = "map";
  p->pose = pose;
  return p;
}

// That pose pushed on input `port` of `runner`.
inline void pushPose(strata::testing::StageRunner& runner, const Port<msg::Pose2D>& port,
                     Time stamp, Pose2d pose) {
  runner.push(port, poseAt(stamp, pose));
}

}  // namespace strata::mapping::testing
