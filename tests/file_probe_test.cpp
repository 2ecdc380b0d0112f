// The drivers' file probes (StageSpec::probe) as `strata info` matches them: which rule wins,
// and what counts as a match. End to end through a plugin's manifest: cli_test.cpp (Info*).
#include "file_probe.h"

#include <gtest/gtest.h>

#include "test_support.h"

namespace {

namespace fs = std::filesystem;
using strata::FileProbe;
using strata::runtime::probeStrength;

FileProbe carmenLike() {
  FileProbe p;
  p.param = "path";
  p.line_prefixes = {"FLASER", "ODOM"};
  p.extensions = {".clf", ".log.gz"};
  return p;
}

TEST(FileProbe, ContentIsStrongerThanTheName) {
  const FileProbe p = carmenLike();
  EXPECT_EQ(probeStrength(p, "a.clf", false, "# comment\n\nFLASER 3 1 2 3\n"), 3);
  EXPECT_EQ(probeStrength(p, "no_extension", false, "  ODOM 0 0 0\n"), 3);
  EXPECT_EQ(probeStrength(p, "a.clf", false, "something else\n"), 1);
  EXPECT_EQ(probeStrength(p, "A.LOG.GZ", false, "\x1f\x8b\x08"), 1);  // any case
  EXPECT_EQ(probeStrength(p, "a.txt", false, "something else\n"), 0);
}

TEST(FileProbe, ALinePrefixIsAWholeWordOfATextFile) {
  const FileProbe p = carmenLike();
  EXPECT_EQ(probeStrength(p, "x", false, "ODOMETRY 1 2\n"), 0);
  EXPECT_EQ(probeStrength(p, "x", false, "ODOM\n"), 3);
  EXPECT_EQ(probeStrength(p, "x", false, "ODOM\t1\n"), 3);
  // Binary (a NUL in the head) is never read as lines.
  EXPECT_EQ(probeStrength(p, "x", false, std::string("ODOM 1\n\0\0", 9)), 0);
  // Only the first 20 lines that are not comments are looked at.
  std::string late;
  for (int i = 0; i < 20; ++i) late += "junk " + std::to_string(i) + "\n";
  EXPECT_EQ(probeStrength(p, "x", false, late + "ODOM 1\n"), 0);
  EXPECT_EQ(probeStrength(p, "x", false, std::string(30, '\n') + "# c\nODOM 1\n"), 3);
}

TEST(FileProbe, MagicIsBytesAtTheStart) {
  FileProbe p;
  p.param = "path";
  p.magic = {std::string("\x89PNG\0", 5)};
  EXPECT_EQ(probeStrength(p, "x", false, std::string("\x89PNG\0rest", 9)), 3);
  EXPECT_EQ(probeStrength(p, "x", false, std::string("\x89PNG\1rest", 9)), 0);
  EXPECT_EQ(probeStrength(p, "x", false, "\x89PN"), 0);  // shorter than the magic
  EXPECT_EQ(probeStrength(p, "x", false, " \x89PNG"), 0);
}

TEST(FileProbe, FolderEntriesMatchOnlyFolders) {
  strata::testing::TempDir tmp("strata_probe");
  const fs::path dir = tmp.path();
  tmp.write("times.txt", "0.0\n");
  FileProbe p;
  p.param = "path";
  p.folder_entries = {"scan.clf", "times.txt"};
  EXPECT_EQ(probeStrength(p, dir, true, ""), 2);
  p.folder_entries = {"scan.clf"};
  EXPECT_EQ(probeStrength(p, dir, true, ""), 0);
  // A file is never matched by folder entries, nor a folder by content or name.
  p.folder_entries = {"times.txt"};
  p.extensions = {".txt"};
  EXPECT_EQ(probeStrength(p, dir / "times.txt", false, "0.0\n"), 1);
  EXPECT_EQ(probeStrength(carmenLike(), dir, true, ""), 0);
}

TEST(FileProbe, AStageWithoutAPathParamMatchesNothing) {
  FileProbe p = carmenLike();
  p.param.clear();
  EXPECT_EQ(probeStrength(p, "a.clf", false, "FLASER 1\n"), 0);
}

}  // namespace
