// Trajectory metrics behind `strata eval traj`: the relations metric of Kümmerle et al., "On
// measuring the accuracy of SLAM algorithms", Autonomous Robots 27(4), 2009, and the absolute
// trajectory error (ATE) of Sturm et al., "A benchmark for the evaluation of RGB-D SLAM
// systems", IROS 2012, after a closed-form rigid alignment.
//
// Relations metric, per relation (t1, t2, delta*) of a .relations file, delta* being the true
// pose at t2 in the robot's frame at t1:
//   1. find the estimated poses P1, P2 whose stamps match t1 and t2 within a tolerance (1 ms;
//      every relation stamp is a scan stamp, so a pose per scan matches exactly); a relation
//      with either stamp unmatched is counted and left out;
//   2. estimated relation delta = P1^-1 * P2;
//   3. error e = delta*^-1 * delta; translational error |t(e)| (m), rotational error the angle
//      of R(e) (rad, in [0, pi]).
// Reported: mean and standard deviation (population: divided by N) of both over the N matched
// relations, and their maxima. Only relative motion enters, so no alignment is needed and the
// estimate may live in any fixed frame.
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
#include <filesystem>
#include <istream>
#include <string>
#include <utility>
#include <vector>

#include "strata/message.h"

namespace strata::eval {

struct StampedPose {
  Time stamp = 0;
  Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();
};

// A trajectory from a TUM file (see plugins/io/tum_format.h), sorted by stamp (stable).
std::vector<StampedPose> loadTrajectory(const std::filesystem::path& path);

struct Relation {
  Time t1 = 0;
  Time t2 = 0;
  Eigen::Isometry3d delta = Eigen::Isometry3d::Identity();  // true pose at t2 in the frame at t1
  std::size_t line = 0;
};

// Rotation of roll, pitch, yaw as the relations files write it: R = Rz(yaw) Ry(pitch) Rx(roll).
Eigen::Isometry3d poseFromXyzRpy(double x, double y, double z, double roll, double pitch,
                                 double yaw);

// Parses "t1 t2 x y z roll pitch yaw" lines (blank lines and '#' comments skipped); a bad line is
// an InputError "NAME:LINE: reason". loadRelations() reads a file.
std::vector<Relation> readRelations(std::istream& in, const std::string& name);
std::vector<Relation> loadRelations(const std::filesystem::path& path);

struct RelationsResult {
  std::size_t relations = 0;                            // in the file
  std::size_t matched = 0;                              // N: both stamps matched a pose
  std::size_t unmatched = 0;                            // relations - matched
  double trans_mean = 0, trans_std = 0, trans_max = 0;  // metres
  double rot_mean = 0, rot_std = 0, rot_max = 0;        // radians
  std::vector<double> trans_errors, rot_errors;         // per matched relation, file order
};

// `estimate` sorted by stamp. tolerance in ns (>= 0).
RelationsResult evaluateRelations(const std::vector<StampedPose>& estimate,
                                  const std::vector<Relation>& relations, Time tolerance);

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
