#include "cloud_writer.h"

#include <pcl/PCLPointCloud2.h>
#include <pcl/conversions.h>
#include <pcl/io/pcd_io.h>
#include <pcl/io/ply_io.h>
#include <pcl/point_cloud.h>
#include <pcl/point_types.h>
#include <spdlog/spdlog.h>

#include <cctype>
#include <cmath>
#include <cstdio>
#include <exception>
#include <system_error>

#include "strata/formats/atomic_file.h"
#include "strata_cloud_schemas.h"

namespace strata::cloud {
namespace {

namespace fs = std::filesystem;

const char* extension(CloudFormat f) { return f == CloudFormat::kPcd ? "pcd" : "ply"; }

pcl::PointCloud<pcl::PointXYZ> toPcl(const msg::PointCloud& in) {
  pcl::PointCloud<pcl::PointXYZ> out;
  out.resize(in.points.size());
  bool dense = true;
  for (std::size_t i = 0; i < in.points.size(); ++i) {
    const Eigen::Vector3f& p = in.points[i];
    out[i] = pcl::PointXYZ(p.x(), p.y(), p.z());
    dense = dense && std::isfinite(p.x()) && std::isfinite(p.y()) && std::isfinite(p.z());
  }
  out.width = static_cast<std::uint32_t>(in.points.size());
  out.height = 1;
  out.is_dense = dense;
  out.sensor_origin_ =
      Eigen::Vector4f(in.sensor_origin.x(), in.sensor_origin.y(), in.sensor_origin.z(), 0.f);
  out.sensor_orientation_ = Eigen::Quaternionf::Identity();
  return out;
}

// PCL's writers, into `file`; returns PCL's status (0: written).
int writeWithPcl(const pcl::PointCloud<pcl::PointXYZ>& cloud, const std::string& file,
                 const CloudFileOptions& options) {
  // 9 significant digits: every float prints to a string that reads back to it.
  constexpr int kAsciiPrecision = 9;
  if (options.format == CloudFormat::kPcd) {
    if (options.binary) return pcl::io::savePCDFileBinary(file, cloud);
    pcl::PCDWriter writer;
    return writer.writeASCII(file, cloud, kAsciiPrecision);
  }
  if (options.binary) return pcl::io::savePLYFileBinary(file, cloud);
  pcl::PCLPointCloud2 blob;
  pcl::toPCLPointCloud2(cloud, blob);
  pcl::PLYWriter writer;
  return writer.writeASCII(file, blob, cloud.sensor_origin_, cloud.sensor_orientation_,
                           kAsciiPrecision, /*use_camera=*/true);
}

bool isCloudFileName(const std::string& name, const char* ext) {
  const std::string suffix = std::string(".") + ext;
  if (name.size() < 6 + suffix.size()) return false;
  if (name.compare(name.size() - suffix.size(), suffix.size(), suffix) != 0) return false;
  for (std::size_t i = 0; i + suffix.size() < name.size(); ++i) {
    if (!std::isdigit(static_cast<unsigned char>(name[i]))) return false;
  }
  return true;
}

}  // namespace

std::string cloudFileName(std::uint64_t index, CloudFormat format) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%06llu.%s", static_cast<unsigned long long>(index),
                extension(format));
  return buf;
}

void writeCloudFile(const msg::PointCloud& cloud, const fs::path& target,
                    const CloudFileOptions& options) {
  const pcl::PointCloud<pcl::PointXYZ> pc = toPcl(cloud);
  // PCL writes files by name: it writes the temporary in place, AtomicFile renames it.
  formats::AtomicFile file(target);
  int status = 0;
  std::string why;
  try {
    status = writeWithPcl(pc, file.tempPath().string(), options);
  } catch (const std::exception& e) {
    status = -1;
    why = e.what();
  }
  if (status != 0) {
    throw RuntimeError("cannot write point cloud file '" + target.string() + "': PCL's " +
                       extension(options.format) + " writer failed" +
                       (why.empty() ? " (status " + std::to_string(status) + ")" : ": " + why));
  }
  file.commit();
}

StageSpec CloudWriterStage::spec() {
  StageSpec s;
  s.type = "io.cloud_writer";
  s.summary = "Writes point clouds as PCD or PLY files NNNNNN.<format> with PCL, atomically";
  s.inputs = {
      portSpec(kCloud, true, "points to write; sensor_origin becomes the file's viewpoint")};
  s.params_schema = strata_schemas::io_cloud_writer;
  return s;
}

void CloudWriterStage::configure(StageContext& ctx) {
  ctx_ = &ctx;
  in_ = ctx.input(kCloud);
  const Params& p = ctx.params();
  const std::string format = p.get<std::string>("format");
  if (format == "pcd") {
    options_.format = CloudFormat::kPcd;
  } else if (format == "ply") {
    options_.format = CloudFormat::kPly;
  } else {
    throw InputError("param 'format' ('" + format + "') must be 'pcd' or 'ply'");
  }
  options_.binary = p.get<bool>("binary");
  const std::int64_t every = p.get<std::int64_t>("every");
  if (every < 1) throw InputError("param 'every' (" + std::to_string(every) + ") must be >= 1");
  every_ = static_cast<std::uint64_t>(every);

  const std::string path = p.get<std::string>("path");
  folder_ = ctx.outputPath(path);
  std::error_code ec;
  fs::create_directories(folder_, ec);
  if (ec || !fs::is_directory(folder_)) {
    throw InputError("param 'path': cannot create the folder '" + folder_.string() +
                     "': " + (ec ? ec.message() : std::string("a file of that name exists")));
  }
  // A folder we may create but not write in (permissions, read-only mount) fails here, before
  // the run, rather than at the first cloud.
  try {
    formats::AtomicFile probe(folder_ / cloudFileName(0, options_.format));  // never committed
  } catch (const RuntimeError& e) {
    throw InputError("param 'path': cannot write in the folder '" + folder_.string() +
                     "': " + e.what());
  }
  std::size_t old = 0;
  for (const fs::directory_entry& e : fs::directory_iterator(folder_, ec)) {
    old += isCloudFileName(e.path().filename().string(), extension(options_.format)) ? 1 : 0;
  }
  if (old > 0) {
    ctx.log().warn(
        "folder '{}' already holds {} .{} files: this run's replace those with the "
        "same index, the others stay",
        folder_.string(), old, extension(options_.format));
  }
  clouds_written_ = &ctx.counter("clouds_written");
  points_written_ = &ctx.counter("points_written");
}

void CloudWriterStage::process(const Input& input) {
  const Ptr<msg::PointCloud> cloud = input.get(in_);
  if (!cloud) return;
  const std::uint64_t n = received_++;
  if (n % every_ != 0) return;
  writeCloudFile(*cloud, folder_ / cloudFileName(written_, options_.format), options_);
  ++written_;
  clouds_written_->add();
  points_written_->add(static_cast<std::int64_t>(cloud->points.size()));
}

void CloudWriterStage::finish() {
  ctx_->log().info("wrote {} of {} clouds to '{}'{}", written_, received_, folder_.string(),
                   ctx_->partial() ? " (the run ended early)" : "");
}

}  // namespace strata::cloud
