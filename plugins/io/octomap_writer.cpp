#include "octomap_writer.h"

#include <octomap/OcTree.h>
#include <spdlog/spdlog.h>

#include <sstream>

#include "strata/error.h"
#include "strata/formats/atomic_file.h"
#include "strata_io_schemas.h"

namespace strata::io {

StageSpec OctomapWriter::spec() {
  StageSpec s;
  s.type = "io.octomap_writer";
  s.summary = "Writes an OcTree as an OctoMap .bt (binary) or .ot (full) file";
  s.inputs = {portSpec(kOctree, true, "the tree to write (the last received)")};
  s.params_schema = strata_schemas::io_octomap_writer;
  return s;
}

void OctomapWriter::configure(StageContext& ctx) {
  ctx_ = &ctx;
  in_ = ctx.input(kOctree);
  const std::string path = ctx.params().get<std::string>("path");
  path_ = ctx.outputPath(path);
  const std::string ext = path_.extension().string();
  if (ext == ".bt") {
    binary_ = true;
  } else if (ext == ".ot") {
    binary_ = false;
  } else {
    throw InputError("param 'path' ('" + path +
                     "') must end in .bt (binary, maximum likelihood) or .ot (full log-odds)");
  }
  received_ = &ctx.counter("trees_received");
  bytes_ = &ctx.counter("bytes_written");
}

void OctomapWriter::process(const Input& input) {
  if (const Ptr<msg::OcTree> m = input.get(in_)) {
    if (m->tree) {
      last_ = m;
      received_->add();
    }
  }
}

void OctomapWriter::finish() {
  if (ctx_ == nullptr) return;
  if (!last_) {
    ctx_->log().warn("no octree arrived: {} not written", path_.string());
    return;
  }
  std::ostringstream out(std::ios::binary);
  const bool ok = binary_ ? last_->tree->writeBinaryConst(out) : last_->tree->write(out);
  if (!ok) throw RuntimeError("OctoMap could not serialise the tree for " + path_.string());
  const std::string bytes = out.str();
  formats::AtomicFile file(path_);
  file.write(bytes);
  file.commit();
  bytes_->add(static_cast<std::int64_t>(bytes.size()));
  ctx_->log().info("wrote {} ({:.1f} kB, {} nodes{})", path_.string(), bytes.size() / 1024.0,
                   last_->tree->size(), ctx_->partial() ? ", partial run" : "");
}

}  // namespace strata::io
