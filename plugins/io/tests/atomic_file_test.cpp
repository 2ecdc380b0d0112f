#include "atomic_file.h"

#include <gtest/gtest.h>
#include <sys/stat.h>

#include <fstream>
#include <string>

#include "strata/error.h"
#include "test_dir.h"

namespace strata::io {
namespace {

namespace fs = std::filesystem;
using testing::slurp;
using testing::TestDir;

TEST(AtomicFile, CreatesParentDirectoriesAndLeavesNoTemporary) {
  TestDir dir;
  const fs::path target = dir.path() / "a" / "b" / "map.pgm";
  const std::string bytes("P5\n2 1\n255\n\x00\xff", 13);  // binary content survives
  writeFileAtomically(target, bytes);
  EXPECT_EQ(slurp(target), bytes);
  EXPECT_EQ(TestDir::entries(target.parent_path()), 1u);
}

TEST(AtomicFile, ReplacesAnOldFileOnlyOnCommit) {
  TestDir dir;
  const fs::path target = dir.path() / "traj.txt";
  writeFileAtomically(target, "old\n");
  {
    AtomicFile f(target);
    f.write("new ");
    f.write("contents\n");
    EXPECT_EQ(f.tempPath().parent_path(), target.parent_path());  // same filesystem
    EXPECT_TRUE(fs::exists(f.tempPath()));
    EXPECT_EQ(slurp(target), "old\n");  // readers still see the old file
    f.commit();
    EXPECT_FALSE(fs::exists(f.tempPath()));
  }
  EXPECT_EQ(slurp(target), "new contents\n");
  EXPECT_EQ(TestDir::entries(dir.path()), 1u);
}

TEST(AtomicFile, AbandonedWriteRemovesTemporaryAndKeepsTarget) {
  TestDir dir;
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
  EXPECT_FALSE(fs::exists(temp));
  EXPECT_EQ(slurp(target), "old\n");
  EXPECT_EQ(TestDir::entries(dir.path()), 1u);
}

TEST(AtomicFile, FilePermissionsFollowTheUmaskNotMkstemp) {
  TestDir dir;
  const fs::path target = dir.path() / "out.txt";
  const mode_t old = ::umask(022);
  writeFileAtomically(target, "x");
  ::umask(old);
  const auto perms = fs::status(target).permissions();
  EXPECT_EQ(perms & fs::perms::all, fs::perms::owner_read | fs::perms::owner_write |
                                        fs::perms::group_read | fs::perms::others_read);
}

TEST(AtomicFile, UnusableLocationsThrowRuntimeErrorNamingThePath) {
  TestDir dir;
  const fs::path blocker = dir.path() / "plain_file";
  writeFileAtomically(blocker, "x");
  const fs::path target = blocker / "sub" / "out.txt";  // parent is a file
  try {
    writeFileAtomically(target, "y");
    FAIL() << "expected RuntimeError";
  } catch (const RuntimeError& e) {
    EXPECT_NE(std::string(e.what()).find(target.string()), std::string::npos) << e.what();
  }
  // Renaming onto an existing directory fails at commit; the temporary goes away.
  const fs::path as_dir = dir.path() / "is_a_dir";
  fs::create_directories(as_dir / "inner");
  EXPECT_THROW(writeFileAtomically(as_dir, "z"), RuntimeError);
  EXPECT_EQ(TestDir::entries(dir.path()), 2u);
}

}  // namespace
}  // namespace strata::io
