// io.octomap_writer: the written .bt and .ot read back through OctoMap's own readers with the
// same voxels; bad paths refused; no tree, no file.
#include "octomap_writer.h"

#include <gtest/gtest.h>
#include <octomap/OcTree.h>

#include <memory>

#include "strata/error.h"
#include "strata/testing.h"
#include "test_dir.h"

namespace strata::io {
namespace {

using strata::io::testing::TestDir;
using strata::testing::StageRunner;

std::shared_ptr<msg::OcTree> treeMessage() {
  auto t = std::make_shared<octomap::OcTree>(0.05);
  // A table top at 0.75 m seen from below: free up to it, occupied at it.
  for (double z = 0.3; z < 0.72; z += 0.05) t->updateNode(1.0, 0.0, z, false);
  t->updateNode(1.0, 0.0, 0.735, true);
  t->updateNode(1.0, 0.0, 0.735, true);
  auto m = std::make_shared<msg::OcTree>();
  m->header.frame_id = "map";
  m->tree = t;
  return m;
}

void run(const std::string& path, const std::filesystem::path& out, bool send = true) {
  StageRunner::Options options;
  options.out_dir = out;
  auto runner = StageRunner::of<OctomapWriter>({{"path", path}}, std::move(options));
  if (send) runner.push(OctomapWriter::kOctree, treeMessage());
  runner.finish();
}

TEST(OctomapWriter, BinaryTreeReadsBackThroughOctomapsReader) {
  TestDir dir;
  run("maps/room.bt", dir.path());
  octomap::OcTree back(0.1);
  ASSERT_TRUE(back.readBinary((dir.path() / "maps/room.bt").string()));
  EXPECT_DOUBLE_EQ(back.getResolution(), 0.05);
  ASSERT_NE(back.search(1.0, 0.0, 0.735), nullptr);
  EXPECT_TRUE(back.isNodeOccupied(back.search(1.0, 0.0, 0.735)));  // in the table top
  ASSERT_NE(back.search(1.0, 0.0, 0.5), nullptr);
  EXPECT_FALSE(back.isNodeOccupied(back.search(1.0, 0.0, 0.5)));  // under it
  EXPECT_EQ(back.search(1.0, 0.0, 1.5), nullptr);                 // never observed
  EXPECT_EQ(back.size(), treeMessage()->tree->size());
}

TEST(OctomapWriter, FullTreeKeepsTheLogOdds) {
  TestDir dir;
  run("room.ot", dir.path());
  std::unique_ptr<octomap::AbstractOcTree> a(
      octomap::AbstractOcTree::read((dir.path() / "room.ot").string()));
  auto* back = dynamic_cast<octomap::OcTree*>(a.get());
  ASSERT_NE(back, nullptr);
  const auto original = treeMessage();
  EXPECT_FLOAT_EQ(back->search(1.0, 0.0, 0.735)->getLogOdds(),
                  original->tree->search(1.0, 0.0, 0.735)->getLogOdds());
}

TEST(OctomapWriter, RefusesOtherExtensionsAndWritesNothingWithoutATree) {
  TestDir dir;
  EXPECT_THROW(run("room.pcd", dir.path()), InputError);
  run("none.bt", dir.path(), false);
  EXPECT_FALSE(std::filesystem::exists(dir.path() / "none.bt"));
}

}  // namespace
}  // namespace strata::io
