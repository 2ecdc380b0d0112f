// strata-plugin-manifest: the build step of strata_add_plugin() that asks a freshly linked
// plugin for its stage specs and writes them, checked, as the manifest JSON that the build then
// stores in the library's `strata_manifest` section (docs/plugins.md, "The manifest").
//
//   strata-plugin-manifest [--no-schema-check] LIBRARY OUTPUT [SCHEMA_FILE...]
//   strata-plugin-manifest --check-schemas SCHEMA_FILE...
//
// The second form runs before the plugin compiles, on the schema files strata_add_plugin()
// embeds: strict JSON (a trailing comma is an error, "file:line:column: error: ..."), then the
// same checks as below.
//
// The plugin's own code serializes its specs (strata_plugin_manifest(), a C function returning
// text), so this tool works for a plugin built with another toolchain than its own. Each stage's
// params schema is then compiled as the runtime compiles it (ParamSchema): a schema the runtime
// would refuse fails the build here, naming the stage type and, when one of SCHEMA_FILE is named
// after it (`<type>.json`), the file. Exit 0: OUTPUT written; 1: the plugin or a schema is
// unusable; 2: bad arguments.
//
// STRATA_PLUGIN_MANIFEST=1 is set while the plugin is loaded, so that a loader test fixture can
// behave differently here than when `strata` loads it.
#include <dlfcn.h>

#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <map>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "param_schema.h"

namespace {

namespace fs = std::filesystem;

int fail(const std::string& where, const std::string& message) {
  std::fprintf(stderr, "%s: error: %s\n", where.c_str(), message.c_str());
  return 1;
}

// "line L, column C" of byte `offset` in `text` (nlohmann reports byte offsets).
std::string lineColumn(const std::string& text, std::size_t offset) {
  std::size_t line = 1, column = 1;
  for (std::size_t i = 0; i < text.size() && i + 1 < offset; ++i) {
    if (text[i] == '\n') {
      ++line;
      column = 1;
    } else {
      ++column;
    }
  }
  return std::to_string(line) + ":" + std::to_string(column);
}

// Checks one params schema as the runtime will use it; prints each problem at `where`
// and returns how many there were.
int checkSchema(const std::string& schema_text, const std::string& where, const std::string& type) {
  nlohmann::json schema;
  try {
    schema = nlohmann::json::parse(schema_text);
  } catch (const nlohmann::json::parse_error& e) {
    fail(where + ":" + lineColumn(schema_text, e.byte),
         "params schema" + (type.empty() ? std::string() : " of " + type) +
             " is not JSON: " + e.what());
    return 1;
  }
  int problems = 0;
  try {
    strata::runtime::ParamSchema compiled(schema);
    // Every default must satisfy the schema it sits in: the runtime fills it in unchecked.
    nlohmann::json filled = nlohmann::json::object();
    compiled.fillDefaults(filled);
    for (const auto& v : compiled.validate(filled)) {
      // A required key has no default by design; a pipeline must give it.
      if (v.message.rfind("missing required key", 0) == 0) continue;
      std::string path;
      for (const auto& p : v.path) path += (path.empty() ? "" : ".") + p;
      fail(where, "the default of '" + path + "' violates the schema: " + v.message);
      ++problems;
    }
  } catch (const std::exception& e) {
    fail(where, "params schema" + (type.empty() ? std::string() : " of " + type) + ": " +
                    e.what());
    ++problems;
  }
  return problems;
}

}  // namespace

int main(int argc, char** argv) {
  if (argc >= 2 && std::string(argv[1]) == "--check-schemas") {
    int problems = 0;
    for (int i = 2; i < argc; ++i) {
      std::ifstream in(argv[i], std::ios::binary);
      if (!in) {
        fail(argv[i], "cannot read");
        ++problems;
        continue;
      }
      const std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
      problems += checkSchema(text, argv[i], "");
    }
    return problems > 0 ? 1 : 0;
  }
  bool check_schemas = true;
  std::vector<std::string> args;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--no-schema-check") {
      check_schemas = false;
    } else {
      args.push_back(a);
    }
  }
  if (args.size() < 2) {
    std::fprintf(stderr,
                 "usage: strata-plugin-manifest [--no-schema-check] LIBRARY OUTPUT "
                 "[SCHEMA_FILE...]\n");
    return 2;
  }
  const std::string library = args[0];
  const fs::path output = args[1];
  std::map<std::string, fs::path> schema_files;  // stage type -> file
  for (std::size_t i = 2; i < args.size(); ++i) {
    const fs::path f = args[i];
    std::string stem = f.filename().string();
    if (stem.size() > 5 && stem.compare(stem.size() - 5, 5, ".json") == 0) {
      stem.resize(stem.size() - 5);
    }
    schema_files[stem] = f;
  }

  ::setenv("STRATA_PLUGIN_MANIFEST", "1", 1);
  void* handle = ::dlopen(library.c_str(), RTLD_NOW | RTLD_LOCAL);
  if (handle == nullptr) return fail(library, std::string("cannot load: ") + ::dlerror());
  using ManifestFn = const char* (*)();
  auto fn = reinterpret_cast<ManifestFn>(::dlsym(handle, "strata_plugin_manifest"));
  if (fn == nullptr) {
    return fail(library,
                "no strata_plugin_manifest symbol (a plugin declares its stages with "
                "STRATA_PLUGIN, strata/plugin.h)");
  }
  const char* raw = fn();
  if (raw == nullptr) return fail(library, "strata_plugin_manifest() returned null");
  const std::string text = raw;

  nlohmann::json manifest;
  try {
    manifest = nlohmann::json::parse(text);
  } catch (const std::exception& e) {
    return fail(library, std::string("the plugin's manifest is not JSON: ") + e.what());
  }
  if (manifest.contains("error")) {
    return fail(library, manifest["error"].get<std::string>());
  }
  int problems = 0;
  if (check_schemas) {
    for (const auto& stage : manifest.value("stages", nlohmann::json::array())) {
      const std::string type = stage.value("type", "");
      const std::string schema_text = stage.value("params_schema", "");
      const auto file = schema_files.find(type);
      const std::string where =
          file != schema_files.end() ? file->second.string() : library + " (stage " + type + ")";
      if (!schema_text.empty()) problems += checkSchema(schema_text, where, type);
    }
  }
  if (problems > 0) return 1;

  const fs::path tmp = output.string() + ".tmp";
  {
    std::ofstream out(tmp, std::ios::binary | std::ios::trunc);
    out << text;
    if (!out) return fail(output.string(), "cannot write");
  }
  std::error_code ec;
  fs::rename(tmp, output, ec);
  if (ec) return fail(output.string(), "cannot write: " + ec.message());
  return 0;
}
