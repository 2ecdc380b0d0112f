#include "plugin_registry.h"

#include <elf.h>

#include <algorithm>
#include <boost/dll/runtime_symbol_info.hpp>
#include <boost/dll/shared_library.hpp>
#include <cctype>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <ios>
#include <nlohmann/json.hpp>
#include <numeric>
#include <set>
#include <sstream>
#include <stdexcept>
#include <system_error>
#include <vector>

// clang-format off
// Boost 1.74's library_info.hpp uses std::vector without including it.
#include <vector>
#include <boost/dll/library_info.hpp>
// clang-format on

namespace strata::runtime {

namespace fs = std::filesystem;

namespace {

#if defined(__x86_64__)
constexpr int EM_HOST = EM_X86_64;
#elif defined(__aarch64__)
constexpr int EM_HOST = EM_AARCH64;
#else
#error "plugin inspection supports x86_64 and aarch64 only"
#endif

// "family.name", the pattern the pipeline schema allows for `type`:
// ^[a-z][a-z0-9_]*\.[a-z0-9_]+$. A type that no pipeline file could name is
// a plugin bug, better reported at load time than as an unusable type.
bool validTypeName(const std::string& type) {
  const auto dot = type.find('.');
  if (dot == std::string::npos || dot == 0 || dot + 1 == type.size()) return false;
  if (!std::islower(static_cast<unsigned char>(type[0]))) return false;
  for (std::size_t i = 0; i < type.size(); ++i) {
    const auto c = static_cast<unsigned char>(type[i]);
    if (i == dot) continue;
    if (!(std::islower(c) || std::isdigit(c) || c == '_')) return false;
  }
  return true;
}

std::string describeOrigin(const fs::path& file) {
  return file.empty() ? std::string("(built in)") : file.string();
}

constexpr const char* kDescriptorSymbol = "strata_plugin_descriptor";
constexpr const char* kAbiSectionPrefix = "strata_abi_";

// Whether the ELF file exports `name` as a defined, default-visibility symbol
// of its dynamic symbol table, the table dlsym() searches. Throws
// std::runtime_error on a malformed file.
//
// Not library_info::symbols(): in Boost 1.74 it reads .symtab (gone after
// `strip`) and resolves names against the last string table in the file, which
// is usually .shstrtab, so its answer depends on leftover memory.
bool exportsSymbol(const fs::path& file, const std::string& name) {
  std::ifstream in(file, std::ios::binary);
  in.seekg(0, std::ios::end);
  const auto size = static_cast<std::uint64_t>(in.tellg());
  auto read = [&](std::uint64_t offset, void* out, std::uint64_t n) {
    if (offset > size || n > size - offset) throw std::runtime_error("truncated ELF file");
    in.seekg(static_cast<std::streamoff>(offset));
    in.read(static_cast<char*>(out), static_cast<std::streamsize>(n));
    if (!in) throw std::runtime_error("unreadable ELF file");
  };
  Elf64_Ehdr eh{};
  read(0, &eh, sizeof eh);
  if (std::memcmp(eh.e_ident, ELFMAG, SELFMAG) != 0) throw std::runtime_error("not an ELF file");
  if (eh.e_ident[EI_CLASS] != ELFCLASS64 || eh.e_machine != EM_HOST) {
    throw std::runtime_error("ELF file for another architecture");
  }
  if (eh.e_type != ET_DYN) throw std::runtime_error("ELF file is not a shared object");
  if (eh.e_shentsize != sizeof(Elf64_Shdr)) throw std::runtime_error("malformed ELF section table");
  std::vector<Elf64_Shdr> sh(eh.e_shnum);
  read(eh.e_shoff, sh.data(), sh.size() * sizeof(Elf64_Shdr));
  for (const auto& sec : sh) {
    if (sec.sh_type != SHT_DYNSYM) continue;
    if (sec.sh_link >= sh.size()) throw std::runtime_error("malformed ELF symbol table");
    const Elf64_Shdr& strtab = sh[sec.sh_link];
    std::vector<char> names(strtab.sh_size);
    read(strtab.sh_offset, names.data(), names.size());
    std::vector<Elf64_Sym> syms(sec.sh_size / sizeof(Elf64_Sym));
    read(sec.sh_offset, syms.data(), syms.size() * sizeof(Elf64_Sym));
    for (const auto& sym : syms) {
      const auto bind = ELF64_ST_BIND(sym.st_info);
      if (sym.st_shndx == SHN_UNDEF || (bind != STB_GLOBAL && bind != STB_WEAK) ||
          ELF64_ST_VISIBILITY(sym.st_other) != STV_DEFAULT || sym.st_name >= names.size()) {
        continue;
      }
      const char* begin = names.data() + sym.st_name;
      const char* end =
          static_cast<const char*>(std::memchr(begin, '\0', names.size() - sym.st_name));
      if (end != nullptr && name.compare(0, std::string::npos, begin, end - begin) == 0)
        return true;
    }
  }
  return false;
}

// Reads the file's ELF headers without loading it, and returns why it must not
// be loaded, or "" if it may. Nothing of the library runs here: a plugin built
// for another ABI could crash in its static constructors, so the ABI marker
// section is checked on disk first.
std::string inspect(const fs::path& file) {
  std::error_code ec;
  if (!fs::is_regular_file(file, ec)) {
    return std::string("not a shared library: ") +
           (fs::exists(file, ec) ? "not a regular file" : "no such file");
  }
  std::vector<std::string> sections;
  bool has_descriptor = false;
  try {
    boost::dll::library_info info(file);
    sections = info.sections();
    has_descriptor = exportsSymbol(file, kDescriptorSymbol);
  } catch (const std::ios_base::failure&) {
    // library_info reads with stream exceptions on: a short read means the
    // headers point past the end of the file.
    return "not a shared library: unreadable or truncated file";
  } catch (const std::exception& e) {
    return std::string("not a shared library: ") + e.what();
  }

  if (!has_descriptor) {
    return std::string("no ") + kDescriptorSymbol + " symbol (not a Strata plugin)";
  }
  std::vector<std::string> markers;
  for (const auto& s : sections) {
    if (s.rfind(kAbiSectionPrefix, 0) == 0) {
      markers.push_back(s.substr(std::strlen(kAbiSectionPrefix)));
    }
  }
  if (markers.empty()) {
    return std::string("no ") + kAbiSectionPrefix +
           "<N> ABI marker section (not built with STRATA_PLUGIN)";
  }
  for (const auto& m : markers) {
    if (m != std::to_string(kPluginAbiVersion)) {
      return "built for plugin ABI " + m + ", this strata has ABI " +
             std::to_string(kPluginAbiVersion) + " (rebuild the plugin against this strata)";
    }
  }
  return "";
}

}  // namespace

std::size_t editDistance(const std::string& a, const std::string& b) {
  // Two-row Levenshtein: insertions, deletions and substitutions cost 1.
  std::vector<std::size_t> prev(b.size() + 1), cur(b.size() + 1);
  std::iota(prev.begin(), prev.end(), std::size_t{0});
  for (std::size_t i = 1; i <= a.size(); ++i) {
    cur[0] = i;
    for (std::size_t j = 1; j <= b.size(); ++j) {
      const std::size_t subst = prev[j - 1] + (a[i - 1] == b[j - 1] ? 0 : 1);
      cur[j] = std::min({prev[j] + 1, cur[j - 1] + 1, subst});
    }
    std::swap(prev, cur);
  }
  return prev[b.size()];
}

std::vector<fs::path> PluginRegistry::defaultSearchPath() {
  std::vector<fs::path> dirs;
  // The executable's own prefix first, so a build tree and an install tree each
  // find their own plugins without configuration. An unreadable /proc/self/exe
  // only loses that entry.
  try {
    const fs::path exe = boost::dll::program_location();
    dirs.push_back((exe.parent_path() / ".." / STRATA_PLUGIN_SUBDIR).lexically_normal());
  } catch (const std::exception&) {
  }
  if (const char* env = std::getenv("STRATA_PLUGIN_PATH")) {
    std::stringstream in(env);
    std::string entry;
    while (std::getline(in, entry, ':')) {
      if (!entry.empty()) dirs.emplace_back(entry);
    }
  }
  return dirs;
}

void PluginRegistry::loadDirectories(const std::vector<fs::path>& dirs) {
  for (const auto& dir : dirs) {
    std::error_code ec;
    if (!fs::is_directory(dir, ec)) continue;
    std::vector<fs::path> files;
    for (fs::directory_iterator it(dir, ec), end; !ec && it != end; it.increment(ec)) {
      std::error_code fec;
      if (it->path().extension() == ".so" && it->is_regular_file(fec)) files.push_back(it->path());
    }
    // Name order makes "which of two duplicates wins" the same on every machine.
    std::sort(files.begin(), files.end());
    for (const auto& f : files) loadLibrary(f);
  }
}

bool PluginRegistry::loadLibrary(const fs::path& file) {
  std::error_code ec;
  fs::path canonical = fs::weakly_canonical(file, ec);
  if (ec) canonical = fs::absolute(file, ec);
  // The same directory can be on the path twice (build dir also named in
  // STRATA_PLUGIN_PATH): loading it again would only report duplicate types.
  if (std::find(loaded_.begin(), loaded_.end(), canonical) != loaded_.end()) return true;
  for (const auto& r : refused_) {
    if (r.file == canonical) return false;  // already examined and reported once
  }

  auto refuse = [&](std::string reason) {
    refused_.push_back({canonical, std::move(reason)});
    return false;
  };
  try {
    if (std::string why = inspect(canonical); !why.empty()) return refuse(why);

    // rtld_now: an unresolved symbol is a refusal with dlopen's message now,
    // not a crash in the middle of a run. rtld_local: plugins do not see each
    // other's symbols, so two plugins that bundle different versions of a
    // helper library (or share an internal name) cannot interpose on each
    // other; the descriptor is found through this handle, so nothing needs to
    // be global.
    auto lib = std::make_shared<boost::dll::shared_library>(
        canonical, boost::dll::load_mode::rtld_now | boost::dll::load_mode::rtld_local);
    if (!lib->has(kDescriptorSymbol)) {
      return refuse(std::string("no ") + kDescriptorSymbol + " symbol (not a Strata plugin)");
    }
    const auto& d = lib->get<const StrataPluginDescriptor>(kDescriptorSymbol);
    // The marker section could in principle disagree with the descriptor (a
    // hand-written descriptor); the field is authoritative once loaded.
    if (d.abi_version != kPluginAbiVersion) {
      return refuse("built for plugin ABI " + std::to_string(d.abi_version) +
                    ", this strata has ABI " + std::to_string(kPluginAbiVersion) +
                    " (rebuild the plugin against this strata)");
    }
    if (std::string error = addDescriptor(d, lib, canonical); !error.empty()) {
      return refuse(error);
    }
  } catch (const std::exception& e) {
    return refuse(std::string("cannot load: ") + e.what());
  } catch (...) {
    return refuse("cannot load: unknown exception");
  }
  loaded_.push_back(canonical);
  return true;
}

void PluginRegistry::addBuiltin(const StrataPluginDescriptor& descriptor) {
  const std::string error = addDescriptor(descriptor, nullptr, {});
  // A built-in is linked into the process, so a conflict is a programming error.
  if (!error.empty()) throw std::logic_error(error);
}

std::string PluginRegistry::addDescriptor(const StrataPluginDescriptor& d,
                                          const std::shared_ptr<boost::dll::shared_library>& lib,
                                          const fs::path& file) {
  const std::string plugin = d.name != nullptr ? d.name : "";
  if (d.num_stages > 0 && d.stages == nullptr) return "descriptor lists stages but has no table";

  // Build every type first and register nothing unless all are valid: a
  // plugin is accepted or refused as a whole, never half-registered.
  std::vector<StageType> pending;
  std::set<std::string> seen;
  for (std::size_t i = 0; i < d.num_stages; ++i) {
    const StageFactory& f = d.stages[i];
    if (f.spec == nullptr || f.create == nullptr) {
      return "stage factory " + std::to_string(i) + " has a null function";
    }
    StageType t;
    try {
      t.spec = f.spec();
    } catch (const std::exception& e) {
      return "spec() of stage factory " + std::to_string(i) + " threw: " + e.what();
    }
    const std::string& type = t.spec.type;
    if (!validTypeName(type)) {
      return "stage type \"" + type +
             "\" is not a valid type name (expected family.name: lower case, digits, _)";
    }
    if (!seen.insert(type).second) {
      return "stage type \"" + type + "\" is declared twice in " + describeOrigin(file);
    }
    if (auto it = types_.find(type); it != types_.end()) {
      return "stage type \"" + type + "\" from " + describeOrigin(file) +
             " is already registered by " + describeOrigin(it->second.file);
    }
    try {
      nlohmann::json schema =
          t.spec.params_schema.empty()
              ? nlohmann::json{{"type", "object"}, {"additionalProperties", false}}
              : nlohmann::json::parse(t.spec.params_schema);
      t.schema = std::make_shared<const ParamSchema>(std::move(schema));
    } catch (const std::exception& e) {
      return "stage type \"" + type + "\" has an unusable params schema: " + e.what();
    }
    t.create = f.create;
    t.library = lib;
    t.file = file;
    t.plugin_name = plugin;
    t.plugin_version = d.version != nullptr ? d.version : "";
    pending.push_back(std::move(t));
  }
  for (auto& t : pending) {
    std::string key = t.spec.type;
    types_.emplace(std::move(key), std::move(t));
  }
  return "";
}

const StageType* PluginRegistry::find(const std::string& type) const {
  const auto it = types_.find(type);
  return it == types_.end() ? nullptr : &it->second;
}

std::vector<std::string> PluginRegistry::types() const {
  std::vector<std::string> out;
  out.reserve(types_.size());
  for (const auto& [name, t] : types_) out.push_back(name);
  return out;  // std::map iterates in sorted order
}

std::vector<std::string> PluginRegistry::closest(const std::string& type, std::size_t n) const {
  // Rank by edit distance; a shared prefix or family ("map." for "map.grd")
  // counts as close even when the distance is large, because a user who got
  // the family right most likely wants a type of that family.
  const std::size_t limit = std::max<std::size_t>(3, type.size() / 3);
  const auto dot = type.find('.');
  const std::string family = dot == std::string::npos ? type : type.substr(0, dot);
  struct Candidate {
    std::size_t distance;
    const std::string* name;
  };
  std::vector<Candidate> candidates;
  for (const auto& [name, t] : types_) {
    const std::size_t d = editDistance(type, name);
    const auto name_dot = name.find('.');
    const bool same_family =
        !family.empty() && name.compare(0, name_dot, family) == 0 && family.size() == name_dot;
    const bool prefix = !type.empty() && name.compare(0, type.size(), type) == 0;
    if (d <= limit || same_family || prefix) candidates.push_back({d, &name});
  }
  std::stable_sort(candidates.begin(), candidates.end(),
                   [](const Candidate& a, const Candidate& b) { return a.distance < b.distance; });
  std::vector<std::string> out;
  for (std::size_t i = 0; i < candidates.size() && i < n; ++i) out.push_back(*candidates[i].name);
  return out;
}

}  // namespace strata::runtime
