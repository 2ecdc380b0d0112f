#include "strata/formats/atomic_file.h"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <atomic>
#include <cerrno>
#include <cstring>
#include <string>
#include <system_error>

#include "strata/error.h"

namespace strata::formats {
namespace {

std::string osError(int err) { return std::strerror(err); }

// Distinguishes temporaries of several writers in one process (threads, stages).
std::atomic<unsigned> g_temp_counter{0};

}  // namespace

AtomicFile::AtomicFile(std::filesystem::path target) : target_(std::move(target)) {
  if (target_.empty() || !target_.has_filename()) {
    throw RuntimeError("cannot write '" + target_.string() + "': not a file path");
  }
  const std::filesystem::path dir = target_.parent_path();
  if (!dir.empty()) {
    std::error_code ec;
    std::filesystem::create_directories(dir, ec);
    if (ec) {
      throw RuntimeError("cannot create directory '" + dir.string() + "' for '" + target_.string() +
                         "': " + ec.message());
    }
  }
  // Retry on the (unlikely) name clash with a leftover of an earlier process of the same pid.
  for (int attempt = 0; attempt < 100; ++attempt) {
    const std::string name = "." + target_.filename().string() + ".tmp." +
                             std::to_string(::getpid()) + "." +
                             std::to_string(g_temp_counter.fetch_add(1));
    temp_ = dir.empty() ? std::filesystem::path(name) : dir / name;
    fd_ = ::open(temp_.c_str(), O_WRONLY | O_CREAT | O_EXCL | O_CLOEXEC, 0666);
    if (fd_ >= 0) return;
    if (errno != EEXIST) break;
  }
  const int err = errno;
  throw RuntimeError("cannot create temporary file '" + temp_.string() + "' for '" +
                     target_.string() + "': " + osError(err));
}

AtomicFile::~AtomicFile() {
  if (!committed_) discard();
}

void AtomicFile::discard() noexcept {
  if (fd_ >= 0) {
    ::close(fd_);
    fd_ = -1;
  }
  if (!temp_.empty()) ::unlink(temp_.c_str());
}

void AtomicFile::write(std::string_view bytes) {
  if (fd_ < 0) throw RuntimeError("write to '" + target_.string() + "' after commit");
  const char* p = bytes.data();
  std::size_t left = bytes.size();
  while (left > 0) {
    const ssize_t n = ::write(fd_, p, left);
    if (n < 0) {
      if (errno == EINTR) continue;
      throw RuntimeError("cannot write '" + temp_.string() + "': " + osError(errno));
    }
    p += n;
    left -= static_cast<std::size_t>(n);
  }
}

void AtomicFile::commit() {
  if (fd_ < 0) throw RuntimeError("commit of '" + target_.string() + "' twice");
  // Data must be on disk before the rename makes it visible, or a crash could leave the new
  // name pointing at an empty file.
  if (::fsync(fd_) != 0) {
    throw RuntimeError("cannot flush '" + temp_.string() + "': " + osError(errno));
  }
  const int fd = fd_;
  fd_ = -1;
  if (::close(fd) != 0) {
    throw RuntimeError("cannot close '" + temp_.string() + "': " + osError(errno));
  }
  if (::rename(temp_.c_str(), target_.c_str()) != 0) {
    throw RuntimeError("cannot rename '" + temp_.string() + "' to '" + target_.string() +
                       "': " + osError(errno));
  }
  committed_ = true;
  // Make the rename itself durable; failing here loses nothing already visible, so ignore it.
  const std::filesystem::path dir = target_.parent_path().empty() ? "." : target_.parent_path();
  const int dfd = ::open(dir.c_str(), O_RDONLY | O_DIRECTORY | O_CLOEXEC);
  if (dfd >= 0) {
    ::fsync(dfd);
    ::close(dfd);
  }
}

void writeFileAtomically(const std::filesystem::path& target, std::string_view bytes) {
  AtomicFile file(target);
  file.write(bytes);
  file.commit();
}

}  // namespace strata::formats
