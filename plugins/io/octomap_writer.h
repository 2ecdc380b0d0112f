// io.octomap_writer: the last OcTree it receives, written when the run ends as OctoMap's own
// files, which octovis, octomap_server and OctoMap's tools (bt2vrml, octree2pointcloud) open.
//
// Contract
// - Input `octree` (OcTree). Param `path`: the output file; its extension picks the format:
//   .bt (OcTree::writeBinary: maximum-likelihood, each node occupied or free, compact) or .ot
//   (AbstractOcTree::write: full log-odds). Anything else is an InputError at configure().
//   A relative path lands under `strata run --out DIR`.
// - The file is written atomically (formats::AtomicFile: temp file + rename) in finish(); a
//   run that ended early writes it all the same (the tree holds what was inserted). No tree
//   received: nothing written, and a warning.
// - Counters: trees_received, bytes_written.
#pragma once

#include <filesystem>

#include "strata/messages.h"
#include "strata/stage.h"

namespace strata::io {

class OctomapWriter : public Stage {
 public:
  static constexpr Port<msg::OcTree> kOctree{"octree"};

  static StageSpec spec();
  void configure(StageContext& ctx) override;
  void process(const Input& input) override;
  void finish() override;

 private:
  StageContext* ctx_ = nullptr;
  InputPort<msg::OcTree> in_;
  std::filesystem::path path_;
  bool binary_ = true;
  Ptr<msg::OcTree> last_;
  Counter* received_ = nullptr;
  Counter* bytes_ = nullptr;
};

}  // namespace strata::io
