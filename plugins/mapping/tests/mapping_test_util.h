// Helpers shared by the mapping stage tests.
#pragma once

#include <memory>

#include "fake_stage_context.h"
#include "strata/geometry.h"
#include "strata/messages.h"
#include "strata/stage.h"

namespace strata::mapping::testing {

// A map-frame pose at `stamp` on the input port "pose" of `ctx`.
inline Input poseInput(const strata::testing::FakeStageContext& ctx, Time stamp, Pose2d pose) {
  auto p = std::make_shared<msg::Pose2D>();
  p->header.stamp = stamp;
  p->header.frame_id = "map";
  p->pose = pose;
  return Input(ctx.inputIndex("pose"), std::move(p));
}

}  // namespace strata::mapping::testing
