#include "board_edges.h"
#include "calib_text.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <opencv2/imgproc.hpp>
#include <vector>

namespace strata::calib {
namespace {

constexpr double kDeg = detail::kRadToDeg;
using detail::format;

Eigen::Vector2d perp(const Eigen::Vector2d& v) { return {-v.y(), v.x()}; }

// A candidate edge: nearly collinear Hough segments merged. The line passes through `origin`
// along `dir` (unit, pointing down the image: dir.y >= 0); the segments span [t0, t1] along it.
struct Candidate {
  Eigen::Vector2d origin, dir;
  double t0 = 0, t1 = 0;
  double length = 0;  // sum of the segments' lengths
  bool rising = false;
};

// Intersection of two lines given as point + direction; false when (nearly) parallel.
bool intersect(const Eigen::Vector2d& p, const Eigen::Vector2d& u, const Eigen::Vector2d& q,
               const Eigen::Vector2d& v, Eigen::Vector2d* x) {
  const double den = u.x() * v.y() - u.y() * v.x();
  if (std::abs(den) < 1e-9) return false;
  const Eigen::Vector2d d = q - p;
  const double s = (d.x() * v.y() - d.y() * v.x()) / den;
  *x = p + s * u;
  return true;
}

class Sampler {
 public:
  explicit Sampler(const cv::Mat& grey) { grey.convertTo(f_, CV_32F); }
  bool inside(const Eigen::Vector2d& p) const {
    return p.x() >= 0 && p.y() >= 0 && p.x() < f_.cols - 1 && p.y() < f_.rows - 1;
  }
  // Bilinear; the caller checks inside().
  double at(const Eigen::Vector2d& p) const {
    const int x0 = static_cast<int>(p.x()), y0 = static_cast<int>(p.y());
    const double fx = p.x() - x0, fy = p.y() - y0;
    const float* r0 = f_.ptr<float>(y0);
    const float* r1 = f_.ptr<float>(y0 + 1);
    return (1 - fy) * ((1 - fx) * r0[x0] + fx * r0[x0 + 1]) +
           fy * ((1 - fx) * r1[x0] + fx * r1[x0 + 1]);
  }

 private:
  cv::Mat f_;
};

// An edge seen from the apex: the line through `apex` along `dir` (unit, away from the apex),
// `normal` (unit) pointing into the board, and the stretch [t0, t1] along dir to refine.
struct EdgeFrame {
  Eigen::Vector2d apex, dir, normal;
  double t0 = 0, t1 = 0;
};

// Mean grey level inside minus outside the edge, over a few places along it.
double contrastAlong(const Sampler& s, const EdgeFrame& e, double offset) {
  double sum = 0;
  int n = 0;
  for (int k = 1; k <= 9; ++k) {
    const double t = e.t0 + (e.t1 - e.t0) * k / 10.0;
    const Eigen::Vector2d p = e.apex + t * e.dir;
    const Eigen::Vector2d in = p + offset * e.normal, out = p - offset * e.normal;
    if (!s.inside(in) || !s.inside(out)) continue;
    sum += s.at(in) - s.at(out);
    ++n;
  }
  return n ? sum / n : 0.0;
}

struct Refined {
  ImageLine line;
  std::vector<Eigen::Vector2d> points;
};

// Edge points along `e` (the equal-area step of each cross profile), then a Huber line fit.
Refined refineEdge(const Sampler& s, const EdgeFrame& e, double contrast,
                   const BoardEdgeOptions& o) {
  const double w = o.profile_half_width, h = 0.25, level_span = 1.5;
  const int k_max = static_cast<int>(std::lround(2 * w / h));
  Refined r;
  std::vector<double> prof(k_max + 1);
  for (double t = e.t0; t <= e.t1; t += 1.0) {
    const Eigen::Vector2d p = e.apex + t * e.dir;
    const Eigen::Vector2d lo = p - w * e.normal, hi = p + w * e.normal;
    if (!s.inside(lo) || !s.inside(hi)) continue;
    for (int k = 0; k <= k_max; ++k) prof[k] = s.at(lo + (k * h) * e.normal);
    double out = 0, in = 0;
    int n_level = 0;
    for (int k = 0; k * h <= level_span + 1e-9; ++k, ++n_level) {
      out += prof[k];
      in += prof[k_max - k];
    }
    out /= n_level;
    in /= n_level;
    // The profile must step the board's way, by at least half the board's contrast.
    if ((in - out) * contrast <= 0 || std::abs(in - out) < 0.5 * std::abs(contrast)) continue;
    double area = 0;  // trapezoid rule over [-w, w]
    for (int k = 0; k < k_max; ++k) area += 0.5 * h * (prof[k] + prof[k + 1]);
    // A step from `out` to `in` at position x (from the centre, towards the inside) has area
    // w (out + in) + x (out - in).
    const double x = (area - w * (out + in)) / (out - in);
    if (std::abs(x) > w - level_span) continue;
    r.points.push_back(p + x * e.normal);
  }
  if (r.points.size() < 2) return r;
  std::vector<cv::Point2f> cvp;
  cvp.reserve(r.points.size());
  for (const auto& q : r.points)
    cvp.emplace_back(static_cast<float>(q.x()), static_cast<float>(q.y()));
  cv::Vec4f fit;
  cv::fitLine(cvp, fit, cv::DIST_HUBER, 0, 0.01, 0.01);
  Eigen::Vector2d n = perp(Eigen::Vector2d(fit[0], fit[1])).normalized();
  if (n.dot(e.normal) < 0) n = -n;
  double c = -n.dot(Eigen::Vector2d(fit[2], fit[3]));
  // One pass of trimming: points far from the line are not this edge.
  double ss = 0;
  for (const auto& q : r.points) ss += std::pow(n.dot(q) + c, 2);
  const double rms0 = std::sqrt(ss / r.points.size());
  std::vector<Eigen::Vector2d> kept;
  for (const auto& q : r.points)
    if (std::abs(n.dot(q) + c) <= std::max(3.0 * rms0, 0.05)) kept.push_back(q);
  r.points.swap(kept);
  if (r.points.size() < 2) return r;
  // Total least squares on the kept points: centroid and principal direction.
  Eigen::Vector2d centroid = Eigen::Vector2d::Zero();
  for (const auto& q : r.points) centroid += q;
  centroid /= r.points.size();
  Eigen::Matrix2d cov = Eigen::Matrix2d::Zero();
  for (const auto& q : r.points) cov += (q - centroid) * (q - centroid).transpose();
  const double tr = cov.trace(), det = cov(0, 0) * cov(1, 1) - cov(0, 1) * cov(1, 0);
  const double lmin = 0.5 * tr - std::sqrt(std::max(0.0, 0.25 * tr * tr - det));
  Eigen::Vector2d nn(cov(0, 1), lmin - cov(0, 0));  // eigenvector of the smaller eigenvalue
  if (nn.norm() < 1e-12) nn = n;
  nn.normalize();
  if (nn.dot(e.normal) < 0) nn = -nn;
  n = nn;
  c = -n.dot(centroid);
  ss = 0;
  for (const auto& q : r.points) ss += std::pow(n.dot(q) + c, 2);
  r.line.abc = Eigen::Vector3d(n.x(), n.y(), c);
  r.line.points = static_cast<int>(r.points.size());
  r.line.residual = std::sqrt(ss / r.points.size());
  const Eigen::Vector2d along = perp(n);
  double tmin = 1e300, tmax = -1e300;
  for (const auto& q : r.points) {
    tmin = std::min(tmin, along.dot(q - centroid));
    tmax = std::max(tmax, along.dot(q - centroid));
  }
  r.line.from = centroid + tmin * along;
  r.line.to = centroid + tmax * along;
  return r;
}

}  // namespace

std::string checkOptions(const BoardEdgeOptions& o) {
  if (!(o.blur_sigma >= 0)) return "blur_sigma must not be negative";
  if (!(o.canny_low > 0 && o.canny_low <= o.canny_high))
    return "canny_low and canny_high must satisfy 0 < canny_low <= canny_high";
  if (o.hough_threshold < 1) return "hough_threshold must be at least 1";
  if (!(o.hough_min_length > 0) || !(o.hough_max_gap >= 0))
    return "hough_min_length must be positive and hough_max_gap not negative";
  if (!(o.min_slant_deg > 0 && o.min_slant_deg < o.max_slant_deg && o.max_slant_deg < 90))
    return "min_slant_deg and max_slant_deg must satisfy 0 < min < max < 90";
  if (!(o.min_edge_length > 0)) return "min_edge_length must be positive";
  if (!(o.min_contrast > 0)) return "min_contrast must be positive";
  if (!(o.profile_half_width >= 2)) return "profile_half_width must be at least 2 px";
  if (!(o.end_margin >= 0)) return "end_margin must not be negative";
  if (!(o.max_residual > 0)) return "max_residual must be positive";
  return "";
}

std::optional<BoardEdges> detectBoardEdges(const cv::Mat& grey, const BoardEdgeOptions& o,
                                           std::string* reason) {
  auto fail = [&](std::string why) -> std::optional<BoardEdges> {
    if (reason) *reason = std::move(why);
    return std::nullopt;
  };
  if (const std::string bad = checkOptions(o); !bad.empty()) return fail("options: " + bad);
  if (grey.empty() || grey.type() != CV_8UC1)
    return fail("expected a non-empty 8-bit grey image (CV_8UC1)");

  // 1. Hough candidates.
  cv::Mat blurred, edges;
  if (o.blur_sigma > 0)
    cv::GaussianBlur(grey, blurred, cv::Size(), o.blur_sigma);
  else
    blurred = grey;
  cv::Canny(blurred, edges, o.canny_low, o.canny_high, 3, true);
  std::vector<cv::Vec4i> segments;
  cv::HoughLinesP(edges, segments, 1.0, M_PI / 360, o.hough_threshold, o.hough_min_length,
                  o.hough_max_gap);

  struct Seg {
    Eigen::Vector2d p, q;
    double length;
    bool rising;
  };
  std::vector<Seg> slanted;
  for (const cv::Vec4i& s : segments) {
    Eigen::Vector2d p(s[0], s[1]), q(s[2], s[3]);
    if (q.y() < p.y()) std::swap(p, q);  // p above q
    const Eigen::Vector2d d = q - p;
    const double len = d.norm();
    if (len <= 0) continue;
    const double slant = std::atan2(std::abs(d.y()), std::abs(d.x())) * kDeg;
    if (slant < o.min_slant_deg || slant > o.max_slant_deg) continue;
    // Going down the image, a rising edge (up from left to right) goes left.
    slanted.push_back({p, q, len, d.x() < 0});
  }
  std::sort(slanted.begin(), slanted.end(),
            [](const Seg& a, const Seg& b) { return a.length > b.length; });
  std::vector<Candidate> cands;
  for (const Seg& s : slanted) {
    const Eigen::Vector2d u = (s.q - s.p) / s.length;
    bool merged = false;
    for (Candidate& c : cands) {
      if (c.rising != s.rising) continue;
      if (std::abs(u.dot(c.dir)) < std::cos(2.0 / kDeg)) continue;
      const Eigen::Vector2d n = perp(c.dir);
      if (std::abs(n.dot(s.p - c.origin)) > 2.0 || std::abs(n.dot(s.q - c.origin)) > 2.0) continue;
      c.t0 = std::min({c.t0, c.dir.dot(s.p - c.origin), c.dir.dot(s.q - c.origin)});
      c.t1 = std::max({c.t1, c.dir.dot(s.p - c.origin), c.dir.dot(s.q - c.origin)});
      c.length += s.length;
      merged = true;
      break;
    }
    if (!merged) cands.push_back({s.p, u, 0.0, s.length, s.length, s.rising});
  }
  int n_rising = 0, n_falling = 0;
  for (const Candidate& c : cands) {
    if (c.t1 - c.t0 < o.min_edge_length) continue;
    (c.rising ? n_rising : n_falling)++;
  }
  if (n_rising == 0 || n_falling == 0)
    return fail(format(
        "no pair of slanted edges: %d candidates rising, %d falling (of %d Hough "
        "segments, %d slanted)",
        n_rising, n_falling, static_cast<int>(segments.size()), static_cast<int>(slanted.size())));

  // 2. The pair: apex beyond both edges, the interior between them, one contrast sign.
  const bool up = o.apex == ApexDirection::kUp;
  const Sampler sampler(grey);
  struct Pair {
    EdgeFrame left, right;
    double score = -1, contrast = 0;
  } best;
  int apex_ok = 0;
  for (const Candidate& l : cands) {
    if (l.t1 - l.t0 < o.min_edge_length || l.rising != up) continue;
    for (const Candidate& r : cands) {
      if (r.t1 - r.t0 < o.min_edge_length || r.rising == up) continue;
      Eigen::Vector2d x;
      if (!intersect(l.origin, l.dir, r.origin, r.dir, &x)) continue;
      // Frames from the apex: dir away from it (down for apex up, up for apex down).
      EdgeFrame fl{x, up ? l.dir : -l.dir, {}, 0, 0}, fr{x, up ? r.dir : -r.dir, {}, 0, 0};
      auto extent = [&](const Candidate& c, EdgeFrame& f) {
        const double a = f.dir.dot(c.origin + c.t0 * c.dir - x);
        const double b = f.dir.dot(c.origin + c.t1 * c.dir - x);
        f.t0 = std::min(a, b);
        f.t1 = std::max(a, b);
      };
      extent(l, fl);
      extent(r, fr);
      // The apex lies beyond both edges (a few pixels of slack), not far from their near ends.
      const double slack = 5.0;
      if (fl.t0 < -slack || fr.t0 < -slack) continue;
      if (fl.t0 > 0.5 * (fl.t1 - fl.t0) + 10 || fr.t0 > 0.5 * (fr.t1 - fr.t0) + 10) continue;
      ++apex_ok;
      const Eigen::Vector2d bis = (fl.dir + fr.dir).normalized();
      fl.normal = perp(fl.dir);
      if (fl.normal.dot(bis) < 0) fl.normal = -fl.normal;
      fr.normal = perp(fr.dir);
      if (fr.normal.dot(bis) < 0) fr.normal = -fr.normal;
      const double offset = 2.0 + 2.0 * o.blur_sigma;
      const double cl = contrastAlong(sampler, fl, offset), cr = contrastAlong(sampler, fr, offset);
      if (cl * cr <= 0 || std::min(std::abs(cl), std::abs(cr)) < o.min_contrast) continue;
      const double score = l.length + r.length;
      if (score > best.score) best = {fl, fr, score, 0.5 * (cl + cr)};
    }
  }
  if (best.score < 0)
    return fail(apex_ok == 0
                    ? format("no pair of slanted edges meets %s them (%d rising, %d falling)",
                             up ? "above" : "below", n_rising, n_falling)
                    : format("no pair of slanted edges encloses a board of contrast %g or more "
                             "(%d pairs meet %s)",
                             o.min_contrast, apex_ok, up ? "above" : "below"));

  // 3. Sub-pixel refinement, twice, the apex recomputed in between. Each pass refines the
  // stretch of the Hough extent (its two end points, kept as image points) seen from the
  // current apex, less the margins.
  EdgeFrame fl = best.left, fr = best.right;
  const Eigen::Vector2d lends[2] = {fl.apex + fl.t0 * fl.dir, fl.apex + fl.t1 * fl.dir};
  const Eigen::Vector2d rends[2] = {fr.apex + fr.t0 * fr.dir, fr.apex + fr.t1 * fr.dir};
  Refined rl, rr;
  for (int pass = 0; pass < 2; ++pass) {
    const double sin_apex =
        std::max(0.1, std::abs(fl.dir.x() * fr.dir.y() - fl.dir.y() * fr.dir.x()));
    // Near the apex the other edge enters the profile: keep it out by the profile's width.
    const double near = (o.profile_half_width + o.end_margin) / sin_apex;
    auto stretch = [&](EdgeFrame& f, const Eigen::Vector2d* ends) {
      const double a = f.dir.dot(ends[0] - f.apex), b = f.dir.dot(ends[1] - f.apex);
      f.t0 = std::max(std::min(a, b), near);
      f.t1 = std::max(a, b) - o.end_margin - o.profile_half_width;
    };
    stretch(fl, lends);
    stretch(fr, rends);
    if (fl.t1 - fl.t0 < 0.5 * o.min_edge_length || fr.t1 - fr.t0 < 0.5 * o.min_edge_length)
      return fail("the board's edges are too short to refine away from the apex");
    rl = refineEdge(sampler, fl, best.contrast, o);
    rr = refineEdge(sampler, fr, best.contrast, o);
    const int min_points = static_cast<int>(0.25 * o.min_edge_length);
    if (rl.line.points < min_points || rr.line.points < min_points)
      return fail(format("too few sub-pixel edge points: %d left, %d right, need %d",
                         rl.line.points, rr.line.points, min_points));
    const Eigen::Vector2d nl = rl.line.abc.head<2>(), nr = rr.line.abc.head<2>();
    Eigen::Vector2d x;
    if (!intersect(-rl.line.abc.z() * nl, perp(nl), -rr.line.abc.z() * nr, perp(nr), &x))
      return fail("the refined edges are parallel");
    auto frame = [&](const Refined& r, const EdgeFrame& old) {
      EdgeFrame f;
      f.apex = x;
      f.normal = r.line.abc.head<2>();
      f.dir = perp(f.normal);
      if (f.dir.dot(old.dir) < 0) f.dir = -f.dir;
      return f;
    };
    fl = frame(rl, fl);
    fr = frame(rr, fr);
  }
  if (rl.line.residual > o.max_residual || rr.line.residual > o.max_residual)
    return fail(
        format("the board's edges are not straight: residual %.2f px left, %.2f px "
               "right, at most %.2f px",
               rl.line.residual, rr.line.residual, o.max_residual));
  BoardEdges out;
  out.ab = rl.line;
  out.ac = rr.line;
  out.apex = fl.apex;
  out.contrast = best.contrast;
  if (reason) reason->clear();
  return out;
}

}  // namespace strata::calib
