#include "writer.h"

#include <octomap/OcTree.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cinttypes>
#include <cmath>
#include <cstdio>
#include <exception>
#include <fstream>
#include <mutex>
#include <opencv2/imgcodecs.hpp>
#include <thread>
#include <utility>
#include <vector>

#include "capture.h"
#include "laser.h"
#include "path.h"
#include "render.h"
#include "strata/error.h"
#include "strata/formats/calibration_yaml.h"
#include "strata/formats/carmen.h"
#include "strata/formats/map_server.h"
#include "strata/formats/time_text.h"

namespace strata::sim {
namespace {

namespace fs = std::filesystem;

constexpr const char* kMarker = ".strata-sim";
// Random streams (mixSeed's second argument).
constexpr std::uint64_t kLaserStream = 1, kOdomStream = 2, kPixelStream = 1000;
// zlib level 3: close to level 9 in size on these images at a third of the time.
const std::vector<int> kPngParams = {cv::IMWRITE_PNG_COMPRESSION, 3};

std::int64_t sampleNs(std::size_t k, double rate_hz) {
  return std::llround(static_cast<double>(k) * 1e9 / rate_hz);
}

class TextFile {
 public:
  explicit TextFile(const fs::path& path) : path_(path), f_(std::fopen(path.c_str(), "wb")) {
    if (f_ == nullptr) throw RuntimeError("cannot write " + path.string());
  }
  ~TextFile() {
    if (f_ != nullptr) std::fclose(f_);
  }
  std::FILE* get() { return f_; }
  void close() {
    const bool bad = std::ferror(f_) != 0;
    const int rc = std::fclose(f_);
    f_ = nullptr;
    if (bad || rc != 0) throw RuntimeError("error writing " + path_.string());
  }

 private:
  fs::path path_;
  std::FILE* f_;
};

void writeImage(const fs::path& path, const cv::Mat& image) {
  if (!cv::imwrite(path.string(), image, kPngParams)) {
    throw RuntimeError("cannot write " + path.string());
  }
}

std::string frameName(std::size_t k) {
  char buf[24];
  std::snprintf(buf, sizeof buf, "%06zu", k);
  return buf;
}

// Whether `dir` may be replaced: missing, empty, or made by us before.
void checkOutDir(const fs::path& dir, bool force) {
  std::error_code ec;
  if (!fs::exists(dir, ec)) return;
  if (!fs::is_directory(dir, ec)) {
    throw InputError("output " + dir.string() + " exists and is not a folder");
  }
  if (force || fs::is_empty(dir, ec) || fs::exists(dir / kMarker, ec)) return;
  throw InputError("output folder " + dir.string() +
                   " is not empty and was not written by strata sim; use --force to replace it");
}

// The resolution the simulated sensors report, as text logs record it: odometry to the
// micrometre (and microradian), ranges to 0.1 mm (rounded half to even, as printf rounds).
double micro(double v) { return std::nearbyint(v * 1e6) / 1e6; }
float tenthMm(float r) {
  return static_cast<float>(std::nearbyint(static_cast<double>(r) * 1e4) / 1e4);
}

// The scan.clf a simulation writes: its header comments (`what` says which run), and the ODOM
// and ROBOTLASER1 records with what stays fixed over the log (the laser's geometry).
struct ScanLog {
  ScanLog(const fs::path& path, const LaserConfig& lc, const std::string& what) : clf(path) {
    clf.comment("CARMEN log written by strata sim: " + what);
    clf.comment(formats::carmenLayout(formats::CarmenKind::kOdom));
    clf.comment(formats::carmenLayout(formats::CarmenKind::kRobotLaser1));
    odom_line.kind = formats::CarmenKind::kOdom;
    odom_line.host = "sim";
    scan_line.kind = formats::CarmenKind::kRobotLaser1;
    scan_line.host = "sim";
    scan_line.config.start_angle = lc.startAngle();
    scan_line.config.fov = lc.step * (lc.beams() - 1);
    scan_line.config.angular_resolution = lc.step;
    scan_line.config.max_range = lc.max_range;
    scan_line.config.accuracy = lc.range_sigma;
  }
  formats::CarmenWriter clf;
  formats::CarmenRecord odom_line;
  formats::CarmenRecord scan_line;
};

void writeScanLog(const Scene& scene, const Trajectory& traj, const fs::path& dir,
                  std::size_t& scans) {
  const LaserSim laser(scene);
  Gaussian range_noise(mixSeed(scene.seed, kLaserStream));
  const auto times = traj.sampleTimes(scene.laser.rate_hz);
  OdometryModel odom(scene.odometry, traj.at(0.0), mixSeed(scene.seed, kOdomStream));
  const LaserConfig& lc = scene.laser;

  ScanLog log(dir / "scan.clf", lc,
              "scene " + scene.name + ", seed " + std::to_string(scene.seed));
  formats::CarmenWriter& clf = log.clf;
  formats::CarmenRecord& odom_line = log.odom_line;
  formats::CarmenRecord& scan_line = log.scan_line;
  TextFile tum(dir / "trajectory.txt");
  std::fprintf(tum.get(), "# true pose of base_link in the world: t x y z qx qy qz qw\n");

  Pose2d prev_odom = odom.pose();
  const double dt = 1.0 / lc.rate_hz;
  for (std::size_t k = 0; k < times.size(); ++k) {
    const Pose2d truth = traj.at(times[k]);
    const Pose2d o = k == 0 ? odom.pose() : odom.step(truth);
    // Velocities as the odometry saw them over the last step.
    const Pose2d rel = prev_odom.inverse() * o;
    const double tv = k == 0 ? 0.0 : std::hypot(rel.x, rel.y) / dt;
    const double rv = k == 0 ? 0.0 : rel.theta / dt;
    prev_odom = o;
    const std::int64_t rel_ns = sampleNs(k, lc.rate_hz);
    const Time stamp = kEpochSeconds * kNanosPerSecond + rel_ns;
    const double logger = static_cast<double>(rel_ns) / 1e9;
    const Pose2d reported{micro(o.x), micro(o.y), micro(o.theta)};

    odom_line.stamp = stamp;
    odom_line.logger_timestamp = logger;
    odom_line.odom = reported;
    odom_line.tv = micro(tv);
    odom_line.rv = micro(rv);
    clf.write(odom_line);

    scan_line.stamp = stamp;
    scan_line.logger_timestamp = logger;
    scan_line.ranges = laser.scan(truth, &range_noise);
    for (float& r : scan_line.ranges) r = tenthMm(r);
    scan_line.laser_pose = reported;  // the laser at the robot's origin
    scan_line.robot_pose = reported;
    scan_line.tv = micro(tv);
    scan_line.rv = micro(rv);
    clf.write(scan_line);

    std::fprintf(tum.get(), "%s %.6f %.6f 0 0 0 %.9f %.9f\n",
                 formats::formatDecimalSeconds(stamp).c_str(), truth.x, truth.y,
                 std::sin(0.5 * truth.theta), std::cos(0.5 * truth.theta));
  }
  clf.close();
  tum.close();
  scans = times.size();
}

void writeGroundTruth(const Scene& scene, const fs::path& dir) {
  const GroundTruthGrid g = groundTruth(scene);
  msg::OccupancyGrid2D grid;
  grid.header.frame_id = "map";
  grid.resolution = g.resolution;
  grid.origin = {g.origin_x, g.origin_y, 0.0};
  grid.width = static_cast<std::uint32_t>(g.width);
  grid.height = static_cast<std::uint32_t>(g.height);
  grid.probability.resize(g.occupied.size());
  for (std::size_t i = 0; i < g.occupied.size(); ++i) {
    grid.probability[i] = g.occupied[i] ? 1.f : 0.f;
  }
  char band[64];
  std::snprintf(band, sizeof band, "%.9g..%.9g m", scene.ground_truth.z_min,
                scene.ground_truth.z_max);
  // map_server's thresholds and trinary pixels: occupied 0, free 254.
  formats::saveMapServerMap(
      dir / "ground_truth", grid, formats::MapServerParams{},
      {"strata sim ground truth: scene " + scene.name,
       "true occupancy of scene " + scene.name + ": boxes overlapping heights " + band});
}

// Voxel indices i of the lattice cubes [i * res, (i + 1) * res) that overlap [lo, hi] with
// positive length: the 1e-9 slack (in voxels) keeps a face on a lattice plane from reaching
// into the next voxel, as groundTruth() does for cells.
std::pair<long, long> voxelSpan(double lo, double hi, double res) {
  return {static_cast<long>(std::floor(lo / res + 1e-9)),
          static_cast<long>(std::ceil(hi / res - 1e-9)) - 1};
}

void writeGroundTruthTree(const Scene& scene, const fs::path& path) {
  const double res = scene.ground_truth.resolution;
  const auto b = scene.bounds();
  double top = 0.0;
  for (const Box& box : scene.boxes) top = std::max(top, box.max.z());
  // The ceiling, a plane the camera sees from below, fills the voxel layer just above it.
  if (scene.ceiling.present) top = std::max(top, scene.ceiling.height + res);
  const auto [x0, x1] = voxelSpan(b[0], b[2], res);
  const auto [y0, y1] = voxelSpan(b[1], b[3], res);
  const long z0 = 0, z1 = voxelSpan(0.0, top, res).second;  // from the floor up
  octomap::OcTree tree(res);
  // OctoMap's keys span +-32768 voxels around the origin.
  for (double c : {b[0], b[1], b[2], b[3], top}) {
    octomap::OcTreeKey k;
    if (!tree.coordToKeyChecked(octomap::point3d(c, c, c), k)) {
      throw InputError("scene " + scene.name + " reaches " + std::to_string(c) +
                       " m, beyond the +-" + std::to_string(32768 * res) +
                       " m an OctoMap tree holds at resolution " + std::to_string(res));
    }
  }
  const long nx = std::max(0L, x1 - x0 + 1), ny = std::max(0L, y1 - y0 + 1),
             nz = std::max(0L, z1 - z0 + 1);
  std::vector<std::uint8_t> occupied(static_cast<std::size_t>(nx * ny * nz), 0);
  for (const Box& box : scene.boxes) {
    const auto [bx0, bx1] = voxelSpan(box.min.x(), box.max.x(), res);
    const auto [by0, by1] = voxelSpan(box.min.y(), box.max.y(), res);
    const auto [bz0, bz1] = voxelSpan(box.min.z(), box.max.z(), res);
    for (long z = std::max(bz0, z0); z <= std::min(bz1, z1); ++z) {
      for (long y = std::max(by0, y0); y <= std::min(by1, y1); ++y) {
        for (long x = std::max(bx0, x0); x <= std::min(bx1, x1); ++x) {
          occupied[static_cast<std::size_t>(((z - z0) * ny + (y - y0)) * nx + (x - x0))] = 1;
        }
      }
    }
  }
  if (scene.ceiling.present) {
    const long cz = voxelSpan(scene.ceiling.height, scene.ceiling.height + res, res).first;
    if (cz >= z0 && cz <= z1) {
      std::fill(occupied.begin() + (cz - z0) * ny * nx, occupied.begin() + (cz - z0 + 1) * ny * nx,
                1);
    }
  }
  const float occ = tree.getClampingThresMaxLog(), free = tree.getClampingThresMinLog();
  auto key = [&](long i) { return tree.coordToKey((static_cast<double>(i) + 0.5) * res); };
  std::size_t i = 0;
  for (long z = z0; z <= z1; ++z) {
    for (long y = y0; y <= y1; ++y) {
      for (long x = x0; x <= x1; ++x, ++i) {
        tree.setNodeValue(octomap::OcTreeKey(key(x), key(y), key(z)), occupied[i] ? occ : free,
                          true);
      }
    }
  }
  tree.updateInnerOccupancy();
  tree.toMaxLikelihood();
  tree.prune();
  // The file OcTree::writeBinaryConst() writes, without the " done." it prints on stderr.
  std::ofstream out(path, std::ios::binary);
  out << "# Octomap OcTree binary file\n# (feel free to add / change comments, but leave the first "
         "line as it is!)\n#\nid "
      << tree.getTreeType() << "\nsize " << tree.size() << "\nres " << tree.getResolution()
      << "\ndata\n";
  tree.writeBinaryData(out);
  if (!out.flush()) throw RuntimeError("error writing " + path.string());
}

void writeCalibration(const Scene& scene, const fs::path& path) {
  const CameraConfig& c = scene.camera;
  msg::StereoCalibration cal;
  cal.left.width = static_cast<std::uint32_t>(c.width);
  cal.left.height = static_cast<std::uint32_t>(c.height);
  cal.left.fx = cal.left.fy = c.fx();  // square pixels
  cal.left.cx = c.cx();
  cal.left.cy = c.cy();
  cal.baseline = c.baseline;
  cal.laser_to_camera = laserToCamera(c);
  cal.laser_height = scene.laser.height;
  formats::saveCalibration(
      path, cal,
      "stereo calibration of scene " + scene.name + " (strata sim); see docs/formats.md");
}

// One stereo frame to render: its stamp, the robot's true pose, and the triangles in view (the
// calibration board of a capture; none in a drive).
struct FrameSpec {
  std::int64_t stamp = 0;  // ns
  Pose2d robot;
  std::vector<Triangle> triangles;
};

// stereo/ (times.txt, the images, the true disparity) and camera_trajectory.txt.
void writeFrames(const Scene& scene, const std::vector<FrameSpec>& specs, const fs::path& dir,
                 const WriteOptions& options, std::size_t& frames) {
  const fs::path stereo = dir / "stereo";
  fs::create_directories(stereo / "disparity");
  // The left camera of each frame: rendered from, and written to camera_trajectory.txt.
  std::vector<Pose2d> robot(specs.size());
  std::vector<Eigen::Isometry3d> left_camera(specs.size());
  for (std::size_t k = 0; k < specs.size(); ++k) {
    robot[k] = specs[k].robot;
    left_camera[k] = cameraPose(scene, robot[k], false);
  }
  {
    TextFile t(stereo / "times.txt");
    TextFile c(dir / "camera_trajectory.txt");
    std::fprintf(c.get(),
                 "# pose of the left camera's optical frame (z forward, x right, y down) in the "
                 "world at each stereo frame: t x y z qx qy qz qw\n");
    auto num = [](double v) { return std::abs(v) < 5e-10 ? 0.0 : v; };  // no "-0.000000000"
    for (std::size_t k = 0; k < specs.size(); ++k) {
      const std::string stamp = formats::formatDecimalSeconds(specs[k].stamp);
      std::fprintf(t.get(), "%s\n", stamp.c_str());
      const Eigen::Vector3d p = left_camera[k].translation();
      Eigen::Quaterniond q(left_camera[k].linear());
      q.normalize();
      if (q.w() < 0) q.coeffs() *= -1.0;  // one of the two signs, always the same
      std::fprintf(c.get(), "%s %.9f %.9f %.9f %.9f %.9f %.9f %.9f\n", stamp.c_str(), num(p.x()),
                   num(p.y()), num(p.z()), num(q.x()), num(q.y()), num(q.z()), num(q.w()));
    }
    t.close();
    c.close();
  }

  const Renderer renderer(scene);
  std::atomic<std::size_t> next{0}, done{0};
  std::mutex mutex;
  std::exception_ptr error;
  auto work = [&] {
    cv::Mat left, right, depth, disp16(scene.camera.height, scene.camera.width, CV_16UC1);
    for (;;) {
      const std::size_t k = next.fetch_add(1);
      if (k >= specs.size()) return;
      {
        std::lock_guard<std::mutex> lock(mutex);
        if (error) return;
      }
      try {
        // One noise stream per image, so a frame does not depend on the others.
        Gaussian noise_l(mixSeed(scene.seed, kPixelStream + 2 * k));
        Gaussian noise_r(mixSeed(scene.seed, kPixelStream + 2 * k + 1));
        renderer.render(left_camera[k], &noise_l, left, &depth, nullptr, specs[k].triangles);
        renderer.render(cameraPose(scene, robot[k], true), &noise_r, right, nullptr, nullptr,
                        specs[k].triangles);
        const cv::Mat disp = renderer.disparity(depth);
        for (int v = 0; v < disp.rows; ++v) {
          const float* d = disp.ptr<float>(v);
          std::uint16_t* o = disp16.ptr<std::uint16_t>(v);
          for (int u = 0; u < disp.cols; ++u) {
            const long q = std::lround(static_cast<double>(d[u]) * 256.0);
            o[u] = q > 0 && q <= 65535 ? static_cast<std::uint16_t>(q) : 0;
          }
        }
        const std::string name = frameName(k);
        writeImage(stereo / (name + "_left.png"), left);
        writeImage(stereo / (name + "_right.png"), right);
        writeImage(stereo / "disparity" / (name + ".png"), disp16);
        const std::size_t d = ++done;
        if (options.progress) {
          std::lock_guard<std::mutex> lock(mutex);
          options.progress("frames", d, specs.size());
        }
      } catch (...) {
        std::lock_guard<std::mutex> lock(mutex);
        if (!error) error = std::current_exception();
        return;
      }
    }
  };
  int threads =
      options.threads > 0 ? options.threads : static_cast<int>(std::thread::hardware_concurrency());
  threads = std::clamp(threads, 1, 64);
  std::vector<std::thread> pool;
  for (int i = 1; i < threads; ++i) pool.emplace_back(work);
  work();
  for (auto& t : pool) t.join();
  if (error) std::rethrow_exception(error);
  frames = specs.size();
}

// A drive's frames: the path sampled at the camera's rate.
void writeStereo(const Scene& scene, const Trajectory& traj, const fs::path& dir,
                 const WriteOptions& options, std::size_t& frames) {
  const auto times = traj.sampleTimes(scene.camera.rate_hz);
  std::vector<FrameSpec> specs(times.size());
  for (std::size_t k = 0; k < times.size(); ++k) {
    specs[k].stamp = kEpochSeconds * kNanosPerSecond + sampleNs(k, scene.camera.rate_hz);
    specs[k].robot = traj.at(times[k]);
  }
  writeFrames(scene, specs, dir, options, frames);
}

// A capture (capture.h): the robot stands still; pose i of the board is frame i, stamped
// kEpochSeconds + i * interval, and its scans_per_pose scans follow at the laser's rate from
// that stamp on. scan.clf, trajectory.txt, stereo/, camera_trajectory.txt and board.yaml.
void writeCapture(const Scene& scene, const fs::path& dir, const WriteOptions& options,
                  WriteSummary& summary) {
  const CalibrationConfig& cal = scene.calibration;
  const std::vector<BoardPose> poses = capturePoses(scene);
  const Pose2d robot = captureRobotPose(scene);
  std::vector<FrameSpec> specs(poses.size());
  std::vector<std::int64_t> stamps(poses.size());
  for (std::size_t i = 0; i < poses.size(); ++i) {
    stamps[i] =
        kEpochSeconds * kNanosPerSecond + std::llround(static_cast<double>(i) * cal.interval * 1e9);
    specs[i].stamp = stamps[i];
    specs[i].robot = robot;
    specs[i].triangles = {boardTriangle(scene, poses[i])};
  }

  // Scans and the (still) true pose. The robot does not move, so its odometry is exact.
  const LaserSim laser(scene);
  Gaussian range_noise(mixSeed(scene.seed, kLaserStream));
  const LaserConfig& lc = scene.laser;
  ScanLog log(dir / "scan.clf", lc,
              "capture " + scene.name + ", seed " + std::to_string(scene.seed) + ", " +
                  std::to_string(poses.size()) + " board poses, the robot standing still");
  formats::CarmenWriter& clf = log.clf;
  formats::CarmenRecord& odom_line = log.odom_line;
  formats::CarmenRecord& scan_line = log.scan_line;
  TextFile tum(dir / "trajectory.txt");
  std::fprintf(tum.get(), "# true pose of base_link in the world: t x y z qx qy qz qw\n");
  const Pose2d reported{micro(robot.x), micro(robot.y), micro(robot.theta)};
  odom_line.odom = reported;
  scan_line.laser_pose = reported;  // the laser at the robot's origin
  scan_line.robot_pose = reported;
  if (options.progress) options.progress("scans", 0, poses.size());
  for (std::size_t i = 0; i < poses.size(); ++i) {
    for (int j = 0; j < cal.scans_per_pose; ++j) {
      const Time stamp = stamps[i] + sampleNs(static_cast<std::size_t>(j), lc.rate_hz);
      const double logger = static_cast<double>(stamp - kEpochSeconds * kNanosPerSecond) / 1e9;
      odom_line.stamp = stamp;
      odom_line.logger_timestamp = logger;
      clf.write(odom_line);
      scan_line.stamp = stamp;
      scan_line.logger_timestamp = logger;
      scan_line.ranges = laser.scan(robot, &range_noise, specs[i].triangles);
      for (float& r : scan_line.ranges) r = tenthMm(r);
      clf.write(scan_line);
      std::fprintf(tum.get(), "%s %.6f %.6f 0 0 0 %.9f %.9f\n",
                   formats::formatDecimalSeconds(stamp).c_str(), robot.x, robot.y,
                   std::sin(0.5 * robot.theta), std::cos(0.5 * robot.theta));
      ++summary.scans;
    }
  }
  clf.close();
  tum.close();

  writeFrames(scene, specs, dir, options, summary.frames);
  {
    TextFile b(dir / "board.yaml");
    std::fputs(formatBoardYaml(scene, poses, stamps).c_str(), b.get());
    b.close();
  }
  summary.duration = poses.empty() ? 0.0
                                   : static_cast<double>(stamps.back() - stamps.front()) / 1e9 +
                                         (cal.scans_per_pose - 1) / lc.rate_hz;
}

std::uintmax_t folderBytes(const fs::path& dir) {
  std::uintmax_t total = 0;
  for (const auto& e : fs::recursive_directory_iterator(dir)) {
    if (e.is_regular_file()) total += e.file_size();
  }
  return total;
}

}  // namespace

GroundTruthGrid groundTruth(const Scene& scene) {
  GroundTruthGrid g;
  const auto b = scene.bounds();
  const double res = scene.ground_truth.resolution;
  g.resolution = res;
  g.origin_x = b[0];
  g.origin_y = b[1];
  // Cells: the 1e-9 slack keeps 8.4 / 0.05 at 168 cells, not 169, despite rounding.
  g.width = std::max(1, static_cast<int>(std::ceil((b[2] - b[0]) / res - 1e-9)));
  g.height = std::max(1, static_cast<int>(std::ceil((b[3] - b[1]) / res - 1e-9)));
  g.occupied.assign(static_cast<std::size_t>(g.width) * g.height, false);
  for (const Box& box : scene.boxes) {
    // The height band is open: a box that only touches z_min or z_max does not count.
    if (!(box.min.z() < scene.ground_truth.z_max && box.max.z() > scene.ground_truth.z_min)) {
      continue;
    }
    // Cells whose open footprint overlaps the box's: [c * res, (c + 1) * res) x ...
    const int c0 = std::max(0, static_cast<int>(std::floor((box.min.x() - b[0]) / res + 1e-9)));
    const int c1 =
        std::min(g.width - 1, static_cast<int>(std::ceil((box.max.x() - b[0]) / res - 1e-9)) - 1);
    const int r0 = std::max(0, static_cast<int>(std::floor((box.min.y() - b[1]) / res + 1e-9)));
    const int r1 =
        std::min(g.height - 1, static_cast<int>(std::ceil((box.max.y() - b[1]) / res - 1e-9)) - 1);
    for (int r = r0; r <= r1; ++r) {
      for (int c = c0; c <= c1; ++c) g.occupied[static_cast<std::size_t>(r) * g.width + c] = true;
    }
  }
  return g;
}

WriteSummary writeDataset(const Scene& scene, const fs::path& out_dir,
                          const WriteOptions& options) {
  const auto start = std::chrono::steady_clock::now();
  // Absolute and normalised, so that "out/", "." and "a/../b" name the folder itself.
  fs::path out = fs::absolute(out_dir).lexically_normal();
  if (!out.has_filename()) out = out.parent_path();
  checkOutDir(out, options.force);
  const fs::path parent = out.has_parent_path() ? out.parent_path() : fs::path(".");
  std::error_code ec;
  fs::create_directories(parent, ec);
  if (ec) throw InputError("cannot create " + parent.string() + ": " + ec.message());
  const std::string stem = out.filename().string();
  const fs::path tmp = parent / ("." + stem + ".tmp-" + std::to_string(::getpid()));
  const fs::path old = parent / ("." + stem + ".old-" + std::to_string(::getpid()));
  fs::remove_all(tmp, ec);
  fs::create_directories(tmp, ec);
  if (ec) throw InputError("cannot create " + tmp.string() + ": " + ec.message());

  WriteSummary summary;
  try {
    if (scene.calibration.present) {
      writeCalibration(scene, tmp / "calibration.yaml");
      writeCapture(scene, tmp, options, summary);
    } else {
      const Trajectory traj(scene.path);
      summary.duration = traj.duration();
      if (options.progress) options.progress("scans", 0, 1);
      writeScanLog(scene, traj, tmp, summary.scans);
      writeGroundTruth(scene, tmp);
      writeGroundTruthTree(scene, tmp / "ground_truth.bt");
      writeCalibration(scene, tmp / "calibration.yaml");
      writeStereo(scene, traj, tmp, options, summary.frames);
    }
    {
      TextFile f(tmp / "scene.yaml");
      std::fputs(scene.text.c_str(), f.get());
      f.close();
      TextFile m(tmp / kMarker);
      std::fprintf(m.get(), "strata sim\nscene: %s\nseed: %" PRIu64 "\n", scene.name.c_str(),
                   scene.seed);
      m.close();
    }
    summary.bytes = folderBytes(tmp);
    // Replace the old folder: move it aside, move the new one in, then delete the old one.
    const bool had_old = fs::exists(out);
    if (had_old) fs::rename(out, old);
    fs::rename(tmp, out);
    if (had_old) fs::remove_all(old, ec);
  } catch (...) {
    fs::remove_all(tmp, ec);
    throw;
  }
  summary.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return summary;
}

}  // namespace strata::sim
