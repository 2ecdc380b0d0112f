// Trajectory metrics behind `strata eval traj`: the absolute trajectory error (ATE) of Sturm et
// al., "A benchmark for the evaluation of RGB-D SLAM systems", IROS 2012, after a closed-form
// rigid alignment. The other trajectory metric, the relations metric of Kümmerle et al. 2009,
// is strata/formats/relations_metric.h, beside the relations files it scores against, so that
// the SLAM tests (plugins/slam/tests) run the same code as `strata eval traj EST GT.relations`;
// both take trajectories as formats::loadSortedTrajectory() reads them.
//
// ATE: every estimated pose is paired with a ground-truth pose whose stamp is within max_dt
// (greedily by |dt|, each pose used once, as TUM's associate.py); the estimate's positions are
// aligned to the ground truth's by the rigid transform that minimises the squared distances:
// Horn, "Closed-form solution of absolute orientation using unit quaternions", JOSA A 4(4), 1987;
// Umeyama, "Least-squares estimation of transformation parameters between two point patterns",
// IEEE PAMI 13(4), 1991 (SVD with the reflection guard, no scale). When every position of both
// trajectories has z = 0 the alignment is restricted to SE(2) (a rotation about z, closed form
// atan2 of the summed cross and dot products of the centred points), which cannot tilt a
// planar trajectory out of its plane. Reported: RMSE, mean, median, max of the position errors
// after alignment, in metres, and the number of pairs.
#pragma once

#include <Eigen/Geometry>
#include <cstddef>
#include <utility>
#include <vector>

#include "strata/formats/tum.h"
#include "strata/message.h"

namespace strata::eval {

using formats::StampedPose;

// A rigid alignment T with gt ~ T * est, and whether it was restricted to SE(2).
struct Alignment {
  Eigen::Isometry3d transform = Eigen::Isometry3d::Identity();
  bool planar = false;
};
// Closed-form least-squares rigid alignment of paired points (Horn 1987 / Umeyama 1991; see
// above). Needs at least one pair; throws std::invalid_argument otherwise or on size mismatch.
Alignment alignRigid(const std::vector<Eigen::Vector3d>& est,
                     const std::vector<Eigen::Vector3d>& gt);

// Pairs (estimate index, ground-truth index) with |dt| <= max_dt, each index used once, greedy by
// |dt| (ties by estimate order). Both inputs sorted by stamp. Result sorted by estimate index.
std::vector<std::pair<std::size_t, std::size_t>> associate(const std::vector<StampedPose>& est,
                                                           const std::vector<StampedPose>& gt,
                                                           Time max_dt);

struct AteResult {
  std::size_t pairs = 0;
  std::size_t estimate_poses = 0;
  std::size_t ground_truth_poses = 0;
  double rmse = 0, mean = 0, median = 0, max = 0;  // metres
  Alignment alignment;
};

// Throws InputError when fewer than 2 poses pair up (nothing to align).
AteResult evaluateAte(const std::vector<StampedPose>& estimate,
                      const std::vector<StampedPose>& ground_truth, Time max_dt);

}  // namespace strata::eval
