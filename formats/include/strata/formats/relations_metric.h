// The relations metric of Kümmerle et al., "On measuring the accuracy of SLAM algorithms",
// Autonomous Robots 27(4), 2009: the one implementation behind `strata eval traj EST
// GT.relations` (tools/eval/eval_command.cpp) and the SLAM tests' figures (plugins/slam/tests).
//
// Per relation (t1, t2, delta*) of a relations file (relations.h), delta* being the true pose
// at t2 in the robot's frame at t1:
//   1. find the estimated poses P1, P2 whose stamps are nearest t1 and t2, within `tolerance`
//      (inclusive; of two equally near, the earlier); a relation with either stamp unmatched
//      is counted in `unmatched` and left out (or, with interpolate_gap, interpolated between
//      the poses around it: below). Every relation stamp of the benchmark files is a
//      scan stamp, so with a pose per scan each matches to the nanosecond (1 ms is the CLI's
//      default);
//   2. estimated relation delta = P1^-1 * P2;
//   3. error e = delta*^-1 * delta; translational error |t(e)| (m), rotational error the angle
//      of R(e) (rad, in [0, pi]).
// Reported: mean and standard deviation (population: divided by N) of both over the N matched
// relations, their maxima, and the errors one by one in file order. Only relative motion
// enters, so no alignment is needed and the estimate may live in any fixed frame.
#pragma once

#include <cstddef>
#include <vector>

#include "strata/formats/relations.h"
#include "strata/formats/tum.h"
#include "strata/message.h"

namespace strata::formats {

struct RelationsResult {
  std::size_t relations = 0;                            // given
  std::size_t matched = 0;                              // N: both stamps matched a pose
  std::size_t unmatched = 0;                            // relations - matched
  double trans_mean = 0, trans_std = 0, trans_max = 0;  // metres
  double rot_mean = 0, rot_std = 0, rot_max = 0;        // radians
  std::vector<double> trans_errors, rot_errors;         // per matched relation, file order
};

// `estimate` sorted by stamp (loadSortedTrajectory() gives it so). tolerance in ns (>= 0).
// interpolate_gap (ns, 0: off): a relation stamp that no pose matches within tolerance takes the
// pose interpolated (translation linearly, rotation by slerp) between the poses just before and
// after it, if those are at most interpolate_gap apart; for a run that left scans out (a scan
// rate perturbation), at the cost of the interpolation's own error on turns.
RelationsResult evaluateRelations(const std::vector<StampedPose>& estimate,
                                  const std::vector<Relation>& relations, Time tolerance,
                                  Time interpolate_gap = 0);

}  // namespace strata::formats
