// Atomic file output: a reader of the target path sees either the old file or the complete new
// one, never a half-written file, even if the process dies mid-write. Every writer of a result
// file uses it (io.trajectory_writer, io.map_writer, io.octomap_writer, io.cloud_writer,
// eval.detection, saveMapServerMap()).
//
// Contract
// - AtomicFile(target) creates the target's missing parent directories and opens a temporary
//   file next to the target (same directory, hence same filesystem, so rename() is atomic),
//   named ".<target name>.tmp.<pid>.<n>" and created with mode 0666 minus the umask, as a plain
//   open() of the target would be.
// - write() appends bytes; commit() flushes them to disk (fsync) and renames the temporary
//   over the target, replacing any old file. After commit() the object is spent.
// - A library that writes files only by name (PCL's PCD and PLY writers) may write tempPath()
//   instead of calling write(), provided it writes that file in place (opens and truncates it,
//   does not replace it by a rename of its own): commit() flushes and renames the same file.
// - Destroying an AtomicFile that was not committed removes the temporary and leaves the
//   target untouched: an exception between open and commit never leaves a partial file.
// - Every failure throws strata::RuntimeError naming the path and the OS error.
#pragma once

#include <filesystem>
#include <string_view>

namespace strata::formats {

class AtomicFile {
 public:
  explicit AtomicFile(std::filesystem::path target);
  ~AtomicFile();
  AtomicFile(const AtomicFile&) = delete;
  AtomicFile& operator=(const AtomicFile&) = delete;

  void write(std::string_view bytes);
  void commit();

  const std::filesystem::path& target() const { return target_; }
  const std::filesystem::path& tempPath() const { return temp_; }

 private:
  void discard() noexcept;

  std::filesystem::path target_;
  std::filesystem::path temp_;
  int fd_ = -1;
  bool committed_ = false;
};

// Writes `bytes` to `target` atomically (see AtomicFile).
void writeFileAtomically(const std::filesystem::path& target, std::string_view bytes);

}  // namespace strata::formats
