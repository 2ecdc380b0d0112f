// Atomic files: the bytes written arrive whole, no temporary is left behind, and the target is
// untouched by a write that fails or throws before commit().
#include "strata/formats/atomic_file.h"

#include <gtest/gtest.h>
#include <sys/stat.h>

#include <cstdio>
#include <filesystem>
#include <stdexcept>
#include <string>

#include "strata/error.h"
#include "test_support.h"

namespace strata::formats {
namespace {

namespace fs = std::filesystem;
using strata::testing::readFile;
using strata::testing::TempDir;

std::size_t entries(const fs::path& dir) {
  std::size_t n = 0;
  for ([[maybe_unused]] const auto& e : fs::directory_iterator(dir)) ++n;
  return n;
}

TEST(AtomicFile, CreatesParentDirectoriesAndLeavesNoTemporary) {
  TempDir dir("strata_atomic");
  const fs::path target = dir.path() / "a" / "b" / "map.pgm";
  const std::string bytes("P5\n2 1\n255\n\x00\xff", 13);  // binary content survives
  writeFileAtomically(target, bytes);
  EXPECT_EQ(readFile(target), bytes);
  EXPECT_EQ(entries(target.parent_path()), 1u);
}

TEST(AtomicFile, ReplacesAnOldFileOnlyOnCommit) {
  TempDir dir("strata_atomic");
  const fs::path target = dir.path() / "traj.txt";
  writeFileAtomically(target, "old\n");
  {
    AtomicFile f(target);
    f.write("new ");
    f.write("contents\n");
    EXPECT_EQ(f.target(), target);
    EXPECT_EQ(f.tempPath().parent_path(), target.parent_path());  // same filesystem
    EXPECT_EQ(f.tempPath().filename().string().rfind(".traj.txt.tmp.", 0), 0u);
    EXPECT_TRUE(fs::exists(f.tempPath()));
    EXPECT_EQ(readFile(target), "old\n");  // readers still see the old file
    f.commit();
    EXPECT_FALSE(fs::exists(f.tempPath()));
    EXPECT_THROW(f.write("more"), RuntimeError);  // spent
    EXPECT_THROW(f.commit(), RuntimeError);
  }
  EXPECT_EQ(readFile(target), "new contents\n");
  EXPECT_EQ(entries(dir.path()), 1u);
}

TEST(AtomicFile, AbandonedWriteRemovesTemporaryAndKeepsTarget) {
  TempDir dir("strata_atomic");
  const fs::path target = dir.path() / "traj.txt";
  writeFileAtomically(target, "old\n");
  fs::path temp;
  try {
    AtomicFile f(target);
    temp = f.tempPath();
    f.write("half a fi");
    throw std::runtime_error("failure mid-write");
  } catch (const std::runtime_error&) {
  }
  EXPECT_FALSE(temp.empty());
  EXPECT_FALSE(fs::exists(temp));
  EXPECT_EQ(readFile(target), "old\n");
  EXPECT_EQ(entries(dir.path()), 1u);
  // A new target abandoned the same way is never created.
  const fs::path fresh = dir.path() / "never.txt";
  {
    AtomicFile f(fresh);
    f.write("x");
  }
  EXPECT_FALSE(fs::exists(fresh));
  EXPECT_EQ(entries(dir.path()), 1u);
}

TEST(AtomicFile, ALibraryMayWriteTheTemporaryByName) {
  // As PCL's writers do: open the temporary by its path, write it in place, then commit.
  TempDir dir("strata_atomic");
  const fs::path target = dir.path() / "cloud.pcd";
  writeFileAtomically(target, "old\n");
  {
    AtomicFile f(target);
    std::FILE* out = std::fopen(f.tempPath().c_str(), "wb");
    ASSERT_NE(out, nullptr);
    std::fputs("written by name\n", out);
    std::fclose(out);
    EXPECT_EQ(readFile(target), "old\n");
    f.commit();
  }
  EXPECT_EQ(readFile(target), "written by name\n");
  EXPECT_EQ(entries(dir.path()), 1u);
}

TEST(AtomicFile, FilePermissionsFollowTheUmaskNotMkstemp) {
  TempDir dir("strata_atomic");
  const fs::path target = dir.path() / "out.txt";
  const mode_t old = ::umask(022);
  writeFileAtomically(target, "x");
  ::umask(old);
  const auto perms = fs::status(target).permissions();
  EXPECT_EQ(perms & fs::perms::all, fs::perms::owner_read | fs::perms::owner_write |
                                        fs::perms::group_read | fs::perms::others_read);
}

TEST(AtomicFile, UnusableLocationsThrowRuntimeErrorNamingThePath) {
  TempDir dir("strata_atomic");
  const fs::path blocker = dir.path() / "plain_file";
  writeFileAtomically(blocker, "x");
  const fs::path target = blocker / "sub" / "out.txt";  // parent is a file
  try {
    writeFileAtomically(target, "y");
    FAIL() << "expected RuntimeError";
  } catch (const RuntimeError& e) {
    EXPECT_NE(std::string(e.what()).find(target.string()), std::string::npos) << e.what();
  }
  // Renaming onto an existing directory fails at commit: the error names both paths, the
  // temporary goes away and the directory is untouched.
  const fs::path as_dir = dir.path() / "is_a_dir";
  fs::create_directories(as_dir / "inner");
  try {
    writeFileAtomically(as_dir, "z");
    FAIL() << "expected RuntimeError";
  } catch (const RuntimeError& e) {
    EXPECT_NE(std::string(e.what()).find("cannot rename"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find(as_dir.string()), std::string::npos) << e.what();
  }
  EXPECT_TRUE(fs::is_directory(as_dir / "inner"));
  EXPECT_EQ(entries(dir.path()), 2u);
  EXPECT_THROW(AtomicFile(dir.path() / ""), RuntimeError);  // no file name
}

}  // namespace
}  // namespace strata::formats
