#include "plugin_registry.h"

#include <dlfcn.h>
#include <elf.h>
#include <poll.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <chrono>
#include <cstdio>
#include <functional>
#include <map>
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

#include "strata/toolchain.h"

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
constexpr const char* kToolchainSection = "strata_toolchain";
constexpr const char* kManifestSection = "strata_manifest";
// Sections larger than this are not read (a manifest is a few kB per stage).
constexpr std::uint64_t kMaxSectionBytes = 16u << 20;

// What the loader reads from a library file without loading it.
struct ElfFacts {
  bool exports_descriptor = false;
  std::vector<std::string> sections;             // every section name
  std::map<std::string, std::string> contents;   // the strata_* sections' bytes
};

// Reads the ELF headers, the section names, the strata_* sections' contents and the dynamic
// symbol table. Throws std::runtime_error on a malformed or foreign file.
//
// Not Boost's library_info: in Boost 1.74 its symbols() reads .symtab (gone after `strip`) and
// resolves names against the last string table in the file, which is usually .shstrtab, so its
// answer depends on leftover memory; and it cannot read a section's contents.
ElfFacts readElf(const fs::path& file) {
  std::ifstream in(file, std::ios::binary);
  if (!in) throw std::runtime_error("unreadable file");
  in.seekg(0, std::ios::end);
  const auto size = static_cast<std::uint64_t>(in.tellg());
  auto read = [&](std::uint64_t offset, void* out, std::uint64_t n) {
    if (offset > size || n > size - offset) throw std::runtime_error("truncated ELF file");
    in.seekg(static_cast<std::streamoff>(offset));
    in.read(static_cast<char*>(out), static_cast<std::streamsize>(n));
    if (!in) throw std::runtime_error("unreadable ELF file");
  };
  auto readBytes = [&](const Elf64_Shdr& sec) {
    if (sec.sh_type == SHT_NOBITS) return std::string();
    if (sec.sh_size > kMaxSectionBytes) throw std::runtime_error("ELF section too large");
    std::string bytes(sec.sh_size, '\0');
    read(sec.sh_offset, bytes.data(), bytes.size());
    return bytes;
  };
  Elf64_Ehdr eh{};
  read(0, &eh, sizeof eh);
  if (std::memcmp(eh.e_ident, ELFMAG, SELFMAG) != 0) throw std::runtime_error("not an ELF file");
  if (eh.e_ident[EI_CLASS] != ELFCLASS64 || eh.e_machine != EM_HOST) {
    throw std::runtime_error("ELF file for another architecture");
  }
  if (eh.e_type != ET_DYN) throw std::runtime_error("ELF file is not a shared object");
  if (eh.e_shentsize != sizeof(Elf64_Shdr) || eh.e_shstrndx >= eh.e_shnum) {
    throw std::runtime_error("malformed ELF section table");
  }
  std::vector<Elf64_Shdr> sh(eh.e_shnum);
  read(eh.e_shoff, sh.data(), sh.size() * sizeof(Elf64_Shdr));

  ElfFacts facts;
  const std::string shstr = readBytes(sh[eh.e_shstrndx]);
  for (const auto& sec : sh) {
    if (sec.sh_name >= shstr.size()) throw std::runtime_error("malformed ELF section name");
    const char* begin = shstr.data() + sec.sh_name;
    const void* nul = std::memchr(begin, '\0', shstr.size() - sec.sh_name);
    if (nul == nullptr) throw std::runtime_error("malformed ELF section name");
    std::string name(begin, static_cast<const char*>(nul));
    if (name.rfind("strata_", 0) == 0) facts.contents[name] = readBytes(sec);
    facts.sections.push_back(std::move(name));
  }

  const std::string wanted = kDescriptorSymbol;
  for (const auto& sec : sh) {
    if (sec.sh_type != SHT_DYNSYM || facts.exports_descriptor) continue;
    if (sec.sh_link >= sh.size()) throw std::runtime_error("malformed ELF symbol table");
    const std::string names = readBytes(sh[sec.sh_link]);
    if (sec.sh_size > kMaxSectionBytes) throw std::runtime_error("ELF symbol table too large");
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
      if (end != nullptr && wanted.compare(0, std::string::npos, begin, end - begin) == 0) {
        facts.exports_descriptor = true;
        break;
      }
    }
  }
  return facts;
}

// A section's text without the trailing NULs a C string in a section carries.
std::string sectionText(std::string bytes) {
  while (!bytes.empty() && bytes.back() == '\0') bytes.pop_back();
  return bytes;
}

std::vector<PortSpec> portsFromJson(const nlohmann::json& ports, bool inputs) {
  std::vector<PortSpec> out;
  for (const auto& p : ports) {
    PortSpec port;
    port.name = p.at("name").get<std::string>();
    port.type = p.at("type").get<std::string>();
    port.description = p.value("description", "");
    port.required = inputs ? p.value("required", true) : true;
    out.push_back(std::move(port));
  }
  return out;
}

// The inverse of detail::probeJson(). Throws on a malformed probe (the library is refused).
FileProbe probeFromJson(const nlohmann::json& j) {
  FileProbe p;
  if (j.is_null()) return p;
  p.param = j.value("param", "");
  for (const auto& hex : j.value("magic_hex", std::vector<std::string>{})) {
    if (hex.empty() || hex.size() % 2 != 0 ||
        hex.find_first_not_of("0123456789abcdef") != std::string::npos) {
      throw std::runtime_error("probe magic '" + hex + "' is not lowercase hex bytes");
    }
    std::string bytes;
    for (std::size_t i = 0; i < hex.size(); i += 2) {
      bytes += static_cast<char>(std::stoi(hex.substr(i, 2), nullptr, 16));
    }
    p.magic.push_back(std::move(bytes));
  }
  p.line_prefixes = j.value("line_prefixes", std::vector<std::string>{});
  p.folder_entries = j.value("folder_entries", std::vector<std::string>{});
  p.extensions = j.value("extensions", std::vector<std::string>{});
  return p;
}

// What a child process reports, or why it reported nothing.
struct ChildResult {
  bool ok = false;
  std::string output;   // what work() returned (ok), or its exception's text
  std::string failure;  // "aborted (signal 6, SIGABRT)", "timed out after 60 s", ...
};

// Runs work() in a forked child and returns its text through a pipe. Nothing the child does,
// a crash, an abort, an exit() from a static constructor, a hang, reaches this process; the
// child leaves with _exit(), so no buffer or atexit handler of this process runs twice.
ChildResult runInChild(const std::function<std::string()>& work, int timeout_s) {
  int fds[2];
  if (::pipe(fds) != 0) return {false, "", std::string("pipe: ") + std::strerror(errno)};
  std::fflush(nullptr);
  const pid_t pid = ::fork();
  if (pid < 0) {
    ::close(fds[0]);
    ::close(fds[1]);
    return {false, "", std::string("fork: ") + std::strerror(errno)};
  }
  if (pid == 0) {
    ::close(fds[0]);
    int code = 0;
    std::string text;
    try {
      text = work();
    } catch (const std::exception& e) {
      text = e.what();
      code = 3;
    } catch (...) {
      text = "unknown exception";
      code = 3;
    }
    const char* p = text.data();
    std::size_t left = text.size();
    while (left > 0) {
      const ssize_t n = ::write(fds[1], p, left);
      if (n <= 0) break;
      p += n;
      left -= static_cast<std::size_t>(n);
    }
    ::_exit(code);
  }
  ::close(fds[1]);
  std::string out;
  bool timed_out = false;
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(timeout_s);
  for (;;) {
    const auto left = std::chrono::duration_cast<std::chrono::milliseconds>(
                          deadline - std::chrono::steady_clock::now())
                          .count();
    if (left <= 0) {
      timed_out = true;
      break;
    }
    pollfd pfd{fds[0], POLLIN, 0};
    const int r = ::poll(&pfd, 1, static_cast<int>(std::min<long long>(left, 1000)));
    if (r < 0 && errno == EINTR) continue;
    if (r <= 0) continue;
    char buf[4096];
    const ssize_t n = ::read(fds[0], buf, sizeof buf);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) break;  // the child closed its end: it has exited or is exiting
    out.append(buf, static_cast<std::size_t>(n));
  }
  ::close(fds[0]);
  if (timed_out) ::kill(pid, SIGKILL);
  int status = 0;
  while (::waitpid(pid, &status, 0) < 0 && errno == EINTR) {
  }
  if (timed_out) return {false, out, "did not finish within " + std::to_string(timeout_s) + " s"};
  if (WIFSIGNALED(status)) {
    const int sig = WTERMSIG(status);
    const char* name = sigabbrev_np(sig);
    return {false, out,
            std::string("crashed (signal ") + std::to_string(sig) + (name ? ", SIG" : "") +
                (name ? name : "") + ")"};
  }
  const int code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  if (code == 3) return {false, out, "threw: " + out};
  if (code != 0) return {false, out, "exited with code " + std::to_string(code)};
  return {true, out, ""};
}

// How long loading a library in a child may take (PCL's plugin pulls in VTK: seconds).
constexpr int kProbeTimeoutSeconds = 120;

// dlopen in the child: RTLD_NOW, so that an unresolved symbol is a refusal with dlopen's
// message; RTLD_LOCAL, as in the process itself.
const StrataPluginDescriptor& openDescriptor(const fs::path& file) {
  void* handle = ::dlopen(file.c_str(), RTLD_NOW | RTLD_LOCAL);
  if (handle == nullptr) throw std::runtime_error(std::string("cannot load: ") + ::dlerror());
  const void* d = ::dlsym(handle, kDescriptorSymbol);
  if (d == nullptr) throw std::runtime_error(std::string("no ") + kDescriptorSymbol + " symbol");
  const auto& desc = *static_cast<const StrataPluginDescriptor*>(d);
  if (desc.abi_version != kPluginAbiVersion) {
    throw std::runtime_error("its descriptor says plugin ABI " + std::to_string(desc.abi_version) +
                             ", this strata has ABI " + std::to_string(kPluginAbiVersion));
  }
  return desc;
}

std::vector<std::string> descriptorTypes(const StrataPluginDescriptor& d) {
  std::vector<std::string> types;
  if (d.num_stages > 0 && d.stages == nullptr) {
    throw std::runtime_error("descriptor lists stages but has no table");
  }
  for (std::size_t i = 0; i < d.num_stages; ++i) {
    if (d.stages[i].spec == nullptr || d.stages[i].create == nullptr) {
      throw std::runtime_error("stage factory " + std::to_string(i) + " has a null function");
    }
    types.push_back(d.stages[i].spec().type);
  }
  std::sort(types.begin(), types.end());
  return types;
}

std::string joinTypes(const std::vector<std::string>& types) {
  std::string out;
  for (const auto& t : types) out += (out.empty() ? "" : ", ") + t;
  return out.empty() ? "none" : out;
}

}  // namespace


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

namespace {

std::map<std::string, std::string> fingerprintFields(const std::string& text) {
  std::map<std::string, std::string> out;
  std::stringstream in(text);
  std::string item;
  while (std::getline(in, item, ';')) {
    const auto eq = item.find('=');
    if (eq != std::string::npos) out[item.substr(0, eq)] = item.substr(eq + 1);
  }
  return out;
}

}  // namespace

std::string toolchainMismatch(const std::string& plugin, const std::string& runtime) {
  const auto p = fingerprintFields(plugin);
  const auto r = fingerprintFields(runtime);
  struct Field {
    const char* key;
    const char* what;
    const char* hint;
  };
  static const Field kFields[] = {
      {"cxx11_abi", "C++ string ABI",
       " (-D_GLIBCXX_USE_CXX11_ABI: std::string differs between the two)"},
      {"compiler", "compiler", ""},
      {"eigen", "Eigen", ""},
      {"spdlog", "spdlog", ""},
      {"fmt", "fmt", ""},
      {"boost", "Boost", ""},
  };
  std::string out;
  for (const auto& f : kFields) {
    const auto pi = p.find(f.key);
    const auto ri = r.find(f.key);
    const std::string pv = pi == p.end() ? "(unknown)" : pi->second;
    const std::string rv = ri == r.end() ? "(unknown)" : ri->second;
    // A plugin that never saw Boost's headers uses none of its types.
    if (std::string(f.key) == "boost" && pv == "none") continue;
    if (pv == rv) continue;
    out += (out.empty() ? "built with " : "; ") + std::string(f.what) + " " + pv + ", this strata with " + rv + f.hint;
  }
  if (!out.empty()) out += " (rebuild the plugin with the toolchain and libraries of this strata's SDK)";
  return out;
}

PluginLibrary::PluginLibrary(fs::path file, std::vector<std::string> types)
    : file_(std::move(file)), types_(std::move(types)) {
  std::sort(types_.begin(), types_.end());
}

PluginLibrary::~PluginLibrary() = default;

std::string PluginLibrary::load() {
  std::lock_guard<std::mutex> lock(mutex_);
  if (tried_) return refused_;
  tried_ = true;
  // First in a child: whatever the library does while loading stays there.
  const fs::path file = file_;
  const ChildResult probe = runInChild(
      [file] {
        std::string out;
        for (const auto& t : descriptorTypes(openDescriptor(file))) out += t + "\n";
        return out;
      },
      kProbeTimeoutSeconds);
  if (!probe.ok) {
    refused_ = probe.failure.rfind("threw: ", 0) == 0 ? probe.output
                                                       : "loading it " + probe.failure;
    return refused_;
  }
  std::vector<std::string> loaded_types;
  std::stringstream lines(probe.output);
  for (std::string line; std::getline(lines, line);) loaded_types.push_back(line);
  if (loaded_types != types_) {
    refused_ = "its stages (" + joinTypes(loaded_types) + ") differ from its manifest (" +
               joinTypes(types_) + "): rebuild it with strata_add_plugin()";
    return refused_;
  }
  try {
    // rtld_now: an unresolved symbol is a refusal with dlopen's message now, not a crash in the
    // middle of a run. rtld_local: plugins do not see each other's symbols, so two plugins that
    // bundle different versions of a helper library (or share an internal name) cannot
    // interpose on each other; the descriptor is found through this handle.
    auto lib = std::make_shared<boost::dll::shared_library>(
        file_, boost::dll::load_mode::rtld_now | boost::dll::load_mode::rtld_local);
    if (!lib->has(kDescriptorSymbol)) {
      refused_ = std::string("no ") + kDescriptorSymbol + " symbol (not a Strata plugin)";
      return refused_;
    }
    const auto& d = lib->get<const StrataPluginDescriptor>(kDescriptorSymbol);
    if (d.abi_version != kPluginAbiVersion) {
      refused_ = "built for plugin ABI " + std::to_string(d.abi_version) +
                 ", this strata has ABI " + std::to_string(kPluginAbiVersion);
      return refused_;
    }
    for (std::size_t i = 0; i < d.num_stages; ++i) factories_[d.stages[i].spec().type] = d.stages[i];
    lib_ = std::move(lib);
  } catch (const std::exception& e) {
    refused_ = std::string("cannot load: ") + e.what();
  } catch (...) {
    refused_ = "cannot load: its code threw a non-standard exception";
  }
  return refused_;
}

std::unique_ptr<Stage> PluginLibrary::create(const std::string& type) {
  if (std::string why = load(); !why.empty()) {
    throw std::runtime_error("plugin library " + file_.string() + " cannot be loaded: " + why);
  }
  std::lock_guard<std::mutex> lock(mutex_);
  const auto it = factories_.find(type);
  if (it == factories_.end()) {
    throw std::runtime_error("plugin library " + file_.string() + " has no stage type " + type);
  }
  auto stage = it->second.create();
  // The library stays loaded while the stage lives: the registry holds it, and the executor
  // destroys every stage before the registry.
  return stage;
}

StageSpec::ParamProblems PluginLibrary::checkParams(const std::string& type,
                                                    const nlohmann::json& params) const {
  auto run = [&type, &params](const StrataPluginDescriptor& d) {
    for (std::size_t i = 0; i < d.num_stages; ++i) {
      const StageSpec spec = d.stages[i].spec();
      if (spec.type != type) continue;
      return spec.check_params != nullptr ? spec.check_params(params) : StageSpec::ParamProblems{};
    }
    throw std::runtime_error("the library has no stage type " + type);
  };
  {
    std::lock_guard<std::mutex> lock(mutex_);
    if (lib_ != nullptr) return run(lib_->get<const StrataPluginDescriptor>(kDescriptorSymbol));
  }
  const fs::path file = file_;
  const ChildResult r = runInChild(
      [&] {
        nlohmann::json out = nlohmann::json::array();
        for (const auto& [key, message] : run(openDescriptor(file))) out.push_back({key, message});
        return out.dump();
      },
      kProbeTimeoutSeconds);
  if (!r.ok) {
    return {{"", "its params check (check_params) in plugin library " + file_.string() + " " +
                     r.failure}};
  }
  StageSpec::ParamProblems out;
  try {
    for (const auto& p : nlohmann::json::parse(r.output)) {
      out.emplace_back(p.at(0).get<std::string>(), p.at(1).get<std::string>());
    }
  } catch (const std::exception& e) {
    return {{"", "its params check in plugin library " + file_.string() +
                     " answered unreadably: " + e.what()}};
  }
  return out;
}

std::unique_ptr<Stage> StageType::make() const {
  if (library != nullptr) return library->create(spec.type);
  if (create == nullptr) throw std::logic_error("stage type " + spec.type + " has no factory");
  return create();
}

StageSpec::ParamProblems StageType::checkParams(const nlohmann::json& params) const {
  if (!has_check_params) return {};
  if (library != nullptr) return library->checkParams(spec.type, params);
  return spec.check_params != nullptr ? spec.check_params(params) : StageSpec::ParamProblems{};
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

  std::vector<std::string> declared;  // the manifest's types, once it could be read
  auto refuse = [&](std::string reason) {
    refused_.push_back({canonical, std::move(reason), declared});
    return false;
  };
  if (!fs::is_regular_file(canonical, ec)) {
    return refuse(std::string("not a shared library: ") +
                  (fs::exists(canonical, ec) ? "not a regular file" : "no such file"));
  }
  ElfFacts elf;
  try {
    elf = readElf(canonical);
  } catch (const std::exception& e) {
    return refuse(std::string("not a shared library: ") + e.what());
  }
  if (!elf.exports_descriptor) {
    return refuse(std::string("no ") + kDescriptorSymbol + " symbol (not a Strata plugin)");
  }
  // The manifest first, for the names of the types a refusal makes unavailable (a pipeline that
  // asks for one is then told which library has it and why it was refused).
  const auto manifest_it = elf.contents.find(kManifestSection);
  nlohmann::json manifest;
  std::string manifest_error;  // reported only once the library's ABI and toolchain are ours
  if (manifest_it != elf.contents.end()) {
    try {
      manifest = nlohmann::json::parse(sectionText(manifest_it->second));
      for (const auto& st : manifest.at("stages")) declared.push_back(st.at("type").get<std::string>());
    } catch (const std::exception& e) {
      declared.clear();
      manifest_error = std::string("its ") + kManifestSection + " section is unreadable: " + e.what();
    }
  }
  std::vector<std::string> markers;
  for (const auto& sec : elf.sections) {
    if (sec.rfind(kAbiSectionPrefix, 0) == 0) markers.push_back(sec.substr(std::strlen(kAbiSectionPrefix)));
  }
  if (markers.empty()) {
    return refuse(std::string("no ") + kAbiSectionPrefix +
                  "<N> ABI marker section (not built with STRATA_PLUGIN)");
  }
  for (const auto& m : markers) {
    if (m != std::to_string(kPluginAbiVersion)) {
      return refuse("built for plugin ABI " + m + ", this strata has ABI " +
                    std::to_string(kPluginAbiVersion) + " (rebuild the plugin against this strata)");
    }
  }

  const auto tc = elf.contents.find(kToolchainSection);
  if (tc == elf.contents.end()) {
    return refuse(std::string("no ") + kToolchainSection +
                  " section (built with an older Strata SDK: rebuild the plugin)");
  }
  if (std::string why = toolchainMismatch(sectionText(tc->second), STRATA_TOOLCHAIN_FINGERPRINT);
      !why.empty()) {
    return refuse(why);
  }
  if (!manifest_error.empty()) return refuse(manifest_error);
  if (manifest_it == elf.contents.end()) {
    return refuse(std::string("no ") + kManifestSection +
                  " section (build the plugin with strata_add_plugin(), which stores its stage "
                  "specs there)");
  }

  std::vector<StageType> pending;
  try {
    if (manifest.value("abi", 0u) != kPluginAbiVersion) {
      return refuse("its manifest says plugin ABI " + manifest.value("abi", nlohmann::json()).dump() +
                    ", this strata has ABI " + std::to_string(kPluginAbiVersion));
    }
    for (const auto& st : manifest.at("stages")) {
      StageType t;
      t.spec.type = st.at("type").get<std::string>();
      t.spec.summary = st.value("summary", "");
      t.spec.inputs = portsFromJson(st.value("inputs", nlohmann::json::array()), true);
      t.spec.outputs = portsFromJson(st.value("outputs", nlohmann::json::array()), false);
      t.spec.params_schema = st.value("params_schema", "");
      t.spec.probe = probeFromJson(st.value("probe", nlohmann::json()));
      t.has_check_params = st.value("check_params", false);
      pending.push_back(std::move(t));
    }
  } catch (const std::exception& e) {
    return refuse(std::string("its manifest is malformed: ") + e.what());
  }
  auto library = std::make_shared<PluginLibrary>(canonical, declared);
  const std::string plugin = manifest.value("plugin", "");
  const std::string version = manifest.value("version", "");
  for (auto& t : pending) {
    t.library = library;
    t.file = canonical;
    t.plugin_name = plugin;
    t.plugin_version = version;
  }
  if (std::string error = addTypes(std::move(pending), canonical); !error.empty()) {
    return refuse(error);
  }
  loaded_.push_back(canonical);
  return true;
}

void PluginRegistry::addBuiltin(const StrataPluginDescriptor& d) {
  std::vector<StageType> pending;
  if (d.num_stages > 0 && d.stages == nullptr) {
    throw std::logic_error("descriptor lists stages but has no table");
  }
  for (std::size_t i = 0; i < d.num_stages; ++i) {
    const StageFactory& f = d.stages[i];
    if (f.spec == nullptr || f.create == nullptr) {
      throw std::logic_error("stage factory " + std::to_string(i) + " has a null function");
    }
    StageType t;
    t.spec = f.spec();
    t.has_check_params = t.spec.check_params != nullptr;
    t.create = f.create;
    t.plugin_name = d.name != nullptr ? d.name : "";
    t.plugin_version = d.version != nullptr ? d.version : "";
    pending.push_back(std::move(t));
  }
  // A built-in is linked into the process, so a conflict is a programming error.
  if (std::string error = addTypes(std::move(pending), {}); !error.empty()) {
    throw std::logic_error(error);
  }
}

std::string PluginRegistry::addTypes(std::vector<StageType> pending, const fs::path& file) {
  // Check every type first and register nothing unless all are valid: a plugin is accepted or
  // refused as a whole, never half-registered.
  std::set<std::string> seen;
  for (auto& t : pending) {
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
  }
  for (auto& t : pending) {
    std::string key = t.spec.type;
    types_.emplace(std::move(key), std::move(t));
  }
  return "";
}

const RefusedLibrary* PluginRegistry::refusedFor(const std::string& type) const {
  for (const auto& r : refused_) {
    if (std::find(r.types.begin(), r.types.end(), type) != r.types.end()) return &r;
  }
  return nullptr;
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
