#include "pose_graph_stage.h"

#include <spdlog/logger.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <string>

#include "strata/formats/atomic_file.h"
#include "strata_slam_schemas.h"

namespace strata::slam {

namespace {

bool hasCovariance(const std::array<double, 9>& c) {
  return std::any_of(c.begin(), c.end(), [](double v) { return v != 0.0; });
}

// A covariance over (x, y, theta) of frame `from`, expressed in a frame rotated by `theta`
// against it: R^T C R on the translation block.
std::array<double, 9> rotateCovariance(const std::array<double, 9>& c, double theta) {
  const double co = std::cos(theta), si = std::sin(theta);
  // R^T as a 3x3 (rotation by -theta on x, y; identity on theta).
  const double rt[3][3] = {{co, si, 0.0}, {-si, co, 0.0}, {0.0, 0.0, 1.0}};
  std::array<double, 9> out{};
  for (int i = 0; i < 3; ++i) {
    for (int j = 0; j < 3; ++j) {
      double v = 0.0;
      for (int k = 0; k < 3; ++k) {
        for (int l = 0; l < 3; ++l) v += rt[i][k] * c[k * 3 + l] * rt[j][l];
      }
      out[i * 3 + j] = v;
    }
  }
  return out;
}

}  // namespace

StageSpec PoseGraphStage::spec() {
  StageSpec s;
  s.type = "slam.pose_graph";
  s.summary = "Loop closure behind a scan matcher: submaps, branch-and-bound closures, Ceres";
  s.inputs = {
      portSpec(kScan, true, "the laser scans the front end matched"),
      portSpec(kPoseIn, true, "the front end's pose of each scan, in scan order"),
  };
  s.outputs = {
      portSpec(kPoseOut, "each scan's pose as the graph knows it when the scan arrives"),
      portSpec(kTrajectory, "every scan's pose, after each optimisation and at the end"),
  };
  s.params_schema = strata_schemas::slam_pose_graph;
  return s;
}

PoseGraphOptions poseGraphOptions(const Params& p) {
  PoseGraphOptions o;
  o.scan = scanPointsOptions(p);
  o.voxel_size = p.get<double>("voxel_size");
  o.min_points = p.get<int>("min_points");
  o.node_distance = p.get<double>("node_distance");
  o.node_angle = p.get<double>("node_angle");
  readPair(p, "sequential_sigma_xy", o.sequential_sigma_xy);
  readPair(p, "sequential_sigma_theta", o.sequential_sigma_theta);
  if (o.sequential_sigma_xy[0] <= 0.0 || o.sequential_sigma_theta[0] <= 0.0) {
    throw InputError("params 'sequential_sigma_xy' and 'sequential_sigma_theta': the base must "
                     "be > 0");
  }
  o.unmatched_sigma_factor = p.get<double>("unmatched_sigma_factor");
  o.sequential_match_covariance = p.get<bool>("sequential_match_covariance");
  o.submap_nodes = p.get<int>("submap_nodes");
  o.resolution = p.get<double>("resolution");
  o.likelihood_sigma = p.get<double>("likelihood_sigma");
  o.closure_spacing = p.get<double>("closure_spacing");
  o.max_constraint_distance = p.get<double>("max_constraint_distance");
  o.search.linear_window = p.get<double>("linear_window");
  o.search.angular_window = p.get<double>("angular_window");
  o.search.min_score = p.get<double>("min_score");
  o.branch_and_bound_depth = p.get<int>("branch_and_bound_depth");
  o.gate_sigmas = p.get<double>("gate_sigmas");
  readPair(p, "drift_sigma_xy", o.drift_sigma_xy);
  readPair(p, "drift_sigma_theta", o.drift_sigma_theta);
  if (o.drift_sigma_xy[0] <= 0.0 || o.drift_sigma_theta[0] <= 0.0) {
    throw InputError("params 'drift_sigma_xy' and 'drift_sigma_theta': the base must be > 0");
  }
  o.closure_sigma_xy = p.get<double>("closure_sigma_xy");
  o.closure_sigma_theta = p.get<double>("closure_sigma_theta");
  o.optimize_every = p.get<int>("optimize_every");
  o.max_iterations = p.get<int>("max_iterations");
  o.max_iterations_final = p.get<int>("max_iterations_final");
  o.blend_corrections = p.get<bool>("blend_corrections");
  o.optimizer.huber_scale = p.get<double>("huber_scale");
  o.optimizer.sequential_huber_scale = p.get<double>("sequential_huber_scale");
  o.optimizer.rejection_chi2 = p.get<double>("rejection_chi2");
  return o;
}

void PoseGraphStage::configure(StageContext& ctx) {
  ctx_ = &ctx;
  scan_in_ = ctx.input(kScan);
  pose_in_ = ctx.input(kPoseIn);
  pose_out_ = ctx.output(kPoseOut);
  trajectory_out_ = ctx.output(kTrajectory);
  options_ = poseGraphOptions(ctx.params());
  const std::string path = ctx.params().get<std::string>("constraints", "");
  if (!path.empty()) constraints_path_ = ctx.outputPath(path);
  // The refinement after branch and bound: a window of two cells and two angle steps around
  // its best pose, with a prior too wide to pull (the search already chose the place).
  CorrelativeOptions refine;
  refine.linear_window = 2.0 * options_.resolution;
  refine.angular_window = 0.02;
  refine.window_sigmas = 1e9;
  refine.min_score = options_.search.min_score;
  refine.recovery_linear_window = refine.linear_window;
  refine.recovery_angular_window = refine.angular_window;
  refiner_ = CorrelativeMatcher(refine);
  pairs_ = &ctx.counter("scans");
  mismatched_ = &ctx.counter("pairs_mismatched");
  candidates_ = &ctx.counter("closure_candidates");
  accepted_ = &ctx.counter("closures_accepted");
  rejected_score_ = &ctx.counter("closures_rejected_score");
  rejected_verification_ = &ctx.counter("closures_rejected_verification");
  rejected_optimization_ = &ctx.counter("closures_rejected_optimization");
  optimizations_ = &ctx.counter("optimizations");
  optimization_ms_ = &ctx.counter("optimization_ms");
}

void PoseGraphStage::process(const Input& input) {
  if (Ptr<msg::LaserScan> s = input.get(scan_in_)) {
    newest_scan_ = newest_scan_ ? std::max(*newest_scan_, s->header.stamp) : s->header.stamp;
    scans_waiting_.push_back(std::move(s));
  }
  if (Ptr<msg::Pose2D> p = input.get(pose_in_)) poses_waiting_.push_back(std::move(p));
  pairWaiting(false);
}

void PoseGraphStage::pairWaiting(bool finishing) {
  while (!poses_waiting_.empty()) {
    const Time stamp = poses_waiting_.front()->header.stamp;
    // The pose's scan is the first waiting scan of its stamp: the front one, unless the front
    // end put the scans back in stamp order (see the contract).
    const auto it = std::find_if(scans_waiting_.begin(), scans_waiting_.end(),
                                 [&](const auto& s) { return s->header.stamp == stamp; });
    if (it == scans_waiting_.end()) {
      if (!finishing && !(newest_scan_ && *newest_scan_ > stamp + kPairWindow)) return;
      mismatched_->add();
      if (mismatched_->value() <= 3) {
        ctx_->log().warn(
            "the pose stamped {:.6f} has no scan of its stamp (scans have reached "
            "{:.6f}): is `pose` the front end that matched `scan`? pair skipped",
            toSeconds(stamp), newest_scan_ ? toSeconds(*newest_scan_) : 0.0);
      }
      poses_waiting_.pop_front();
      continue;
    }
    const Ptr<msg::LaserScan> scan = std::move(*it);
    scans_waiting_.erase(it);
    const Ptr<msg::Pose2D> pose = std::move(poses_waiting_.front());
    poses_waiting_.pop_front();
    processPair(*scan, *pose);
    // A scan stamped this far before a paired pose will not get its own.
    while (!scans_waiting_.empty() && scans_waiting_.front()->header.stamp + kPairWindow < stamp) {
      scans_waiting_.pop_front();
      ++scans_unpaired_;
    }
  }
}

void PoseGraphStage::processPair(const msg::LaserScan& scan, const msg::Pose2D& fe) {
  pairs_->add();
  const std::size_t scan_index = scans_.size();
  bool new_node = nodes_.empty();
  if (!new_node) {
    const Node& last = nodes_.back();
    const Pose2d d = last.frontend.inverse() * fe.pose;
    new_node = std::hypot(d.x, d.y) >= options_.node_distance ||
               std::abs(d.theta) >= options_.node_angle;
  }
  if (new_node) {
    Node n;
    n.scan = scan_index;
    n.stamp = scan.header.stamp;
    n.frontend = fe.pose;
    n.points = voxelFilter(scanToPoints(scan, options_.scan), options_.voxel_size);
    int id = 0;
    if (nodes_.empty()) {
      id = graph_.addNode(fe.pose);
    } else {
      const int prev = static_cast<int>(nodes_.size()) - 1;
      const Node& last = nodes_.back();
      const Pose2d rel = last.frontend.inverse() * fe.pose;
      const double dist = std::hypot(rel.x, rel.y);
      n.path = last.path + dist;
      id = graph_.addNode(graph_.node(prev) * rel);
      PoseGraphEdge e;
      e.a = prev;
      e.b = id;
      e.relative = rel;
      e.sigma_xy = options_.sequential_sigma_xy[0] + options_.sequential_sigma_xy[1] * dist;
      e.sigma_theta = options_.sequential_sigma_theta[0] +
                      options_.sequential_sigma_theta[1] * std::abs(rel.theta);
      if (!hasCovariance(fe.covariance)) {
        e.sigma_xy *= options_.unmatched_sigma_factor;
        e.sigma_theta *= options_.unmatched_sigma_factor;
      } else if (options_.sequential_match_covariance) {
        // The match's covariance is of the pose in the map frame; the edge is in the previous
        // node's frame.
        e.covariance = rotateCovariance(fe.covariance, last.frontend.theta);
      }
      graph_.addEdge(e);
    }
    nodes_.push_back(std::move(n));
    const bool enough = static_cast<int>(nodes_.back().points.size()) >= options_.min_points;
    if (enough) addToSubmap(id);
    if (enough &&
        (!last_seek_path_ || nodes_.back().path - *last_seek_path_ >= options_.closure_spacing)) {
      last_seek_path_ = nodes_.back().path;
      tryClosures(id);
    }
    ++nodes_since_optimization_;
    if (closure_since_optimization_ && nodes_since_optimization_ >= options_.optimize_every) {
      optimize(options_.max_iterations);
    }
  }
  const int node = static_cast<int>(nodes_.size()) - 1;
  ScanRef ref;
  ref.stamp = scan.header.stamp;
  ref.node = node;
  ref.offset = nodes_.back().frontend.inverse() * fe.pose;
  scans_.push_back(ref);
  auto out = std::make_shared<msg::Pose2D>();
  out->header.stamp = scan.header.stamp;
  out->header.frame_id = "map";
  out->pose = scanPose(ref);
  out->covariance = fe.covariance;
  pose_out_.emit(std::move(out));
}

void PoseGraphStage::addToSubmap(int id) {
  if (submaps_.empty() || submaps_.back().finished) {
    Submap s;
    s.anchor = id;
    s.field.reset(options_.resolution, options_.likelihood_sigma, 1, 0.5);
    submaps_.push_back(std::move(s));
  }
  Submap& s = submaps_.back();
  Node& n = nodes_[static_cast<std::size_t>(id)];
  const Pose2d in_submap = nodes_[static_cast<std::size_t>(s.anchor)].frontend.inverse() * n.frontend;
  Points2d pts;
  pts.reserve(n.points.size());
  for (const auto& p : n.points) pts.push_back(in_submap * p);
  s.field.insert(pts);
  s.points.insert(s.points.end(), pts.begin(), pts.end());
  s.centre = (s.centre * static_cast<double>(s.nodes.size()) + Eigen::Vector2d(in_submap.x, in_submap.y)) /
             static_cast<double>(s.nodes.size() + 1);
  s.nodes.push_back(id);
  n.submap = static_cast<int>(submaps_.size()) - 1;
  if (static_cast<int>(s.nodes.size()) >= options_.submap_nodes) {
    s.stack = std::make_unique<PrecomputationStack>(s.field, options_.branch_and_bound_depth + 1);
    s.field = LikelihoodField2D();
    s.finished = true;
  }
}

const LikelihoodField2D& PoseGraphStage::refineField(std::size_t si) {
  for (auto& [index, field] : refine_fields_) {
    if (index == si) return field;
  }
  constexpr std::size_t kCached = 4;
  if (refine_fields_.size() >= kCached) refine_fields_.pop_front();
  refine_fields_.emplace_back(si, LikelihoodField2D());
  LikelihoodField2D& field = refine_fields_.back().second;
  field.build(submaps_[si].points, options_.resolution, options_.likelihood_sigma, 1, 0.5);
  return field;
}

namespace {
// How far the refinement after branch and bound may move a pose (configure(): its window of
// two cells and 0.02 rad, then the Gauss-Newton polish of at most two cells and the larger of
// two angle steps and 0.02 rad), with a cell and an angle step to spare. The refiner's angle
// step is at most the search's (it floors the range at two cells, the search at one).
constexpr double kRefineReachCells = 5.0;
double refineReachRadians(double step) { return 0.02 + std::max(2.0 * step, 0.02) + step; }
}  // namespace

void PoseGraphStage::tryClosures(int id) {
  const Node& n = nodes_[static_cast<std::size_t>(id)];
  const Pose2d estimate = graph_.node(id);
  // The search's angle step depends on the node's points only: once for every candidate.
  const double reach_radians =
      refineReachRadians(branchAndBoundAngularStep(n.points, options_.resolution));
  for (std::size_t si = 0; si < submaps_.size(); ++si) {
    Submap& s = submaps_[si];
    if (!s.finished || s.anchor == id) continue;
    const Pose2d& anchor = graph_.node(s.anchor);
    const Eigen::Vector2d centre = anchor * s.centre;
    if ((centre - Eigen::Vector2d(estimate.x, estimate.y)).norm() >
        options_.max_constraint_distance) {
      continue;
    }
    candidates_->add();
    const Pose2d guess = anchor.inverse() * estimate;  // the node in the submap's frame
    const double path = std::abs(n.path - nodes_[static_cast<std::size_t>(s.anchor)].path);
    const double sxy = options_.drift_sigma_xy[0] + options_.drift_sigma_xy[1] * path;
    const double sth = options_.drift_sigma_theta[0] + options_.drift_sigma_theta[1] * path;
    // The search runs first over the poses whose correction the gate below could accept, with
    // the refinement's reach (kRefineReachCells, reach_radians) around them. Where none scores
    // min_score, no closure could pass (most candidates on Intel; the gate's window averages
    // 3.35 m of the full 4 m there, as the drift allowed grows with the path). Where one does, the
    // whole window is searched for a strictly better pose, which would lie beyond the gate, as the
    // one search over the whole window would have found and rejected it: the closures accepted are
    // the same.
    BranchAndBoundOptions near = options_.search;
    near.linear_window = std::min(
        near.linear_window, options_.gate_sigmas * sxy + kRefineReachCells * options_.resolution);
    near.angular_window = std::min(near.angular_window, options_.gate_sigmas * sth + reach_radians);
    const std::optional<BranchAndBoundResult> found =
        branchAndBoundMatch(n.points, guess, *s.stack, near);
    if (!found) {
      rejected_score_->add();
      continue;
    }
    if (near.linear_window < options_.search.linear_window ||
        near.angular_window < options_.search.angular_window) {
      BranchAndBoundOptions wide = options_.search;
      // Half a count above the best sum: only a strictly better pose answers.
      wide.min_score = found->score + 0.5 / (255.0 * static_cast<double>(n.points.size()));
      if (branchAndBoundMatch(n.points, guess, *s.stack, wide)) {
        rejected_verification_->add();
        continue;
      }
    }
    MotionPrior prior;
    prior.prediction = found->pose;
    prior.sigma_xy = 10.0;
    prior.sigma_theta = 10.0;
    const MatchResult refined = refiner_.match(n.points, prior, refineField(si));
    // Verification: the refined pose must still fit, and the correction it implies must be
    // one the front end's drift since the anchor can explain.
    bool ok = refined.ok && refined.score >= options_.search.min_score;
    if (ok) {
      const Pose2d correction = guess.inverse() * refined.pose;
      const double m = (correction.x * correction.x + correction.y * correction.y) / (sxy * sxy) +
                       correction.theta * correction.theta / (sth * sth);
      ok = m <= options_.gate_sigmas * options_.gate_sigmas;
    }
    if (!ok) {
      rejected_verification_->add();
      continue;
    }
    PoseGraphEdge e;
    e.a = s.anchor;
    e.b = id;
    e.relative = refined.pose;
    e.kind = EdgeKind::kLoopClosure;
    e.sigma_xy = options_.closure_sigma_xy;
    e.sigma_theta = options_.closure_sigma_theta;
    // The refined match's covariance is in the submap's frame, which is the anchor's.
    e.covariance = refined.covariance;
    graph_.addEdge(e);
    accepted_->add();
    closure_since_optimization_ = true;
  }
}

void PoseGraphStage::optimize(int max_iterations) {
  PoseGraphOptimizeOptions o = options_.optimizer;
  o.max_iterations = max_iterations;
  const PoseGraphOptimizeResult r = graph_.optimize(o);
  optimizations_->add();
  optimization_ms_->add(static_cast<std::int64_t>(std::lround(r.seconds * 1000.0)));
  rejected_optimization_->add(r.rejected);
  nodes_since_optimization_ = 0;
  closure_since_optimization_ = false;
  emitTrajectory();
}

Pose2d PoseGraphStage::trajectoryPose(const ScanRef& s) const {
  const Pose2d here = scanPose(s);
  const std::size_t next = static_cast<std::size_t>(s.node) + 1;
  if (next >= nodes_.size() || (s.offset.x == 0.0 && s.offset.y == 0.0 && s.offset.theta == 0.0)) {
    return here;
  }
  const Node& a = nodes_[static_cast<std::size_t>(s.node)];
  const Node& b = nodes_[next];
  if (b.stamp <= a.stamp) return here;
  // The same front-end pose, carried by the next node's correction instead.
  const Pose2d from_next = graph_.node(static_cast<int>(next)) * (b.frontend.inverse() * (a.frontend * s.offset));
  const double t = std::clamp(static_cast<double>(s.stamp - a.stamp) /
                                  static_cast<double>(b.stamp - a.stamp),
                              0.0, 1.0);
  return interpolate(here, from_next, t);
}

void PoseGraphStage::emitTrajectory() {
  auto t = std::make_shared<msg::Trajectory2D>();
  t->header.frame_id = "map";
  t->header.stamp = scans_.empty() ? 0 : scans_.back().stamp;
  t->revision = ++revision_;
  t->nodes.reserve(scans_.size());
  for (const ScanRef& s : scans_) {
    t->nodes.push_back({s.stamp, options_.blend_corrections ? trajectoryPose(s) : scanPose(s)});
  }
  trajectory_out_.emit(std::move(t));
}

void PoseGraphStage::writeConstraints() const {
  if (!constraints_path_) return;
  std::string out;
  out += "# slam.pose_graph constraints: edge KIND A B STAMP_A STAMP_B X Y THETA SIGMA_XY "
         "SIGMA_THETA ACTIVE (the pose of B in A's frame); node I STAMP X Y THETA (optimised)\n";
  char line[256];
  for (const PoseGraphEdge& e : graph_.edges()) {
    std::snprintf(line, sizeof line, "edge %s %d %d %.9f %.9f %.6f %.6f %.6f %.6g %.6g %d\n",
                  e.kind == EdgeKind::kLoopClosure ? "loop" : "sequential", e.a, e.b,
                  toSeconds(nodes_[static_cast<std::size_t>(e.a)].stamp),
                  toSeconds(nodes_[static_cast<std::size_t>(e.b)].stamp), e.relative.x,
                  e.relative.y, e.relative.theta, e.sigma_xy, e.sigma_theta, e.active ? 1 : 0);
    out += line;
  }
  for (std::size_t i = 0; i < nodes_.size(); ++i) {
    const Pose2d& p = graph_.node(static_cast<int>(i));
    std::snprintf(line, sizeof line, "node %zu %.9f %.6f %.6f %.6f\n", i,
                  toSeconds(nodes_[i].stamp), p.x, p.y, p.theta);
    out += line;
  }
  formats::AtomicFile f(*constraints_path_);
  f.write(out);
  f.commit();
}

void PoseGraphStage::finish() {
  if (ctx_ == nullptr) return;
  pairWaiting(true);
  scans_unpaired_ += scans_waiting_.size();
  scans_waiting_.clear();
  if (scans_unpaired_ > 0) {
    ctx_->log().warn("{} scans were left without a pose of their stamp", scans_unpaired_);
  }
  optimize(options_.max_iterations_final);
  writeConstraints();
  ctx_->log().info(
      "{} scans, {} nodes, {} submaps; closures: {} candidates, {} accepted, {} rejected by "
      "score, {} by verification, {} by the optimisation; {} optimisations, {} ms",
      pairs_->value(), nodes_.size(), submaps_.size(), candidates_->value(), accepted_->value(),
      rejected_score_->value(), rejected_verification_->value(),
      rejected_optimization_->value(), optimizations_->value(), optimization_ms_->value());
}

}  // namespace strata::slam
