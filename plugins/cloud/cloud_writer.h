// io.cloud_writer: writes point clouds as PCD or PLY files with PCL's writers.
//
// Contract
// - Input `cloud` (PointCloud); no outputs.
// - Param `path`: a folder, through ctx.outputPath(). configure() creates it (and its parents)
//   and checks that a file can be created in it; a folder that cannot be made or written is an
//   InputError naming it. Files of an earlier run with the same index are replaced.
// - Params `format` ("pcd" | "ply") and `binary` (true: PCL's binary writers,
//   pcl::io::savePCDFileBinary / savePLYFileBinary, floats stored bitwise; false: ASCII with 9
//   significant digits, enough to read back the same floats). Param `every` (N >= 1): the 1st,
//   (N+1)th, (2N+1)th, ... clouds received are written.
// - File names NNNNNN.pcd / NNNNNN.ply: the index of the written cloud (000000 first, more
//   digits past 999999). Each file is written atomically (formats::AtomicFile: PCL writes a
//   temporary ".NNNNNN.<ext>.tmp.<pid>.<n>" in the same folder, which is flushed to disk and
//   renamed over the target), so a reader never sees half a file; a failed write removes the
//   temporary and is a RuntimeError naming the file.
// - Each file holds the points as given (x, y, z, width = count, height 1; is_dense false when
//   any point is not finite, which PCD keeps and PCL's PLY writer skips) and the cloud's
//   sensor_origin as pcl::PointCloud::sensor_origin_ (orientation identity): PCD's VIEWPOINT
//   line, which PCL writes with 6 significant digits, and PLY's camera element (view_px..pz,
//   floats; PCL 1.13's PLY reader parses it but returns (0, 0, 0): PCL issue #5761, fixed in
//   1.14). An empty cloud is written too (POINTS 0), so file indices stay every-th clouds.
//   frame_id and stamp are not stored (neither format has a field for them).
// - Counters: clouds_written, points_written.
#pragma once

#include <cstdint>
#include <filesystem>
#include <string>

#include "strata/messages.h"
#include "strata/stage.h"

namespace strata::cloud {

enum class CloudFormat { kPcd, kPly };

// How a file is written: io.cloud_writer's params format and binary (its schema owns their
// defaults; configure() sets both).
struct CloudFileOptions {
  CloudFormat format = CloudFormat::kPcd;
  bool binary = false;
};

// Writes `cloud` to `target` atomically (temporary in the same folder + rename). Throws
// RuntimeError naming the file on failure.
void writeCloudFile(const msg::PointCloud& cloud, const std::filesystem::path& target,
                    const CloudFileOptions& options);

// "000042.pcd" for index 42.
std::string cloudFileName(std::uint64_t index, CloudFormat format);

class CloudWriterStage : public Stage {
 public:
  static constexpr Port<msg::PointCloud> kCloud{"cloud"};

  static StageSpec spec();

  void configure(StageContext& ctx) override;
  void process(const Input& input) override;
  void finish() override;

  // What configure() read from the params: the folder (through ctx.outputPath()), the file
  // options and `every`.
  const std::filesystem::path& folder() const { return folder_; }
  const CloudFileOptions& fileOptions() const { return options_; }
  std::uint64_t every() const { return every_; }

 private:
  StageContext* ctx_ = nullptr;
  std::filesystem::path folder_;
  CloudFileOptions options_;
  std::uint64_t every_ = 0;
  std::uint64_t received_ = 0;
  std::uint64_t written_ = 0;
  InputPort<msg::PointCloud> in_;
  Counter* clouds_written_ = nullptr;
  Counter* points_written_ = nullptr;
};

}  // namespace strata::cloud
