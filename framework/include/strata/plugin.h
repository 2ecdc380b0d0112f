// How a shared library becomes a Strata plugin.
//
// A plugin exports exactly one C symbol, `strata_plugin_descriptor`: the plugin
// ABI version, its name and version, and one factory per stage type. Write it
// with the macro at the end of one source file of the plugin:
//
//   STRATA_PLUGIN("acme", "1.2.0", acme::Detector, acme::Tracker)
//
// where each stage class has `static strata::StageSpec spec()` and a default
// constructor. The macro also places an ABI marker in the ELF section
// `strata_abi_<N>` and the toolchain fingerprint (strata/toolchain.h) in the
// section `strata_toolchain`, which the runtime reads from the file *before*
// loading it: a library built for another ABI, another C++ string ABI or
// compiler, or against other Eigen / spdlog / fmt / Boost versions is refused
// without running any of its code.
//
// It also exports `strata_plugin_manifest()`, a C function that returns the
// plugin's stage specs as JSON text. strata_add_plugin() calls it once when the
// plugin builds and stores the text in the library's `strata_manifest` section:
// `strata plugins`, `describe`, `validate` and `graph` read the specs from
// there and never load the library; only a run of a pipeline that uses one of
// its stages does, after loading it once in a child process to see that it
// loads cleanly.
//
// The ABI version changes whenever a type that crosses the boundary changes
// (messages, StageSpec, StageContext, Stage) or the way plugins are found and
// loaded. Rebuild plugins against the installed Strata when it does.
#pragma once

#include <cstddef>
#include <cstdint>
#include <memory>

#include <string>

#include "strata/stage.h"
#include "strata/toolchain.h"

#ifndef STRATA_PLUGIN_ABI_VERSION
#define STRATA_PLUGIN_ABI_VERSION 4
#endif

namespace strata {

// The ABI of the runtime that includes this header (plugins may override the
// macro only to build test fixtures for the loader).
constexpr std::uint32_t kPluginAbiVersion = 4;

struct StageFactory {
  StageSpec (*spec)();
  std::unique_ptr<Stage> (*create)();
};

namespace detail {
template <class S>
std::unique_ptr<Stage> createStage() {
  return std::make_unique<S>();
}
template <class... S>
struct StageFactories {
  static constexpr StageFactory kList[] = {{&S::spec, &createStage<S>}...};
};

// The manifest: the plugin's name, version, ABI and every stage's spec as JSON text (format:
// docs/plugins.md, "The manifest"). Built by the plugin's own code, so that the text, not a
// C++ object, crosses to whoever asks (the build step that stores it may have been built with
// another toolchain).
inline nlohmann::json portsJson(const std::vector<PortSpec>& ports, bool inputs) {
  nlohmann::json out = nlohmann::json::array();
  for (const auto& p : ports) {
    nlohmann::json j{{"name", p.name}, {"type", p.type}, {"description", p.description}};
    if (inputs) j["required"] = p.required;
    out.push_back(std::move(j));
  }
  return out;
}

// A file probe (StageSpec::probe) as JSON; magic bytes as lowercase hex, since JSON text must
// be UTF-8 and a magic need not be.
inline nlohmann::json probeJson(const FileProbe& p) {
  nlohmann::json magic = nlohmann::json::array();
  for (const auto& m : p.magic) {
    static constexpr char kHex[] = "0123456789abcdef";
    std::string hex;
    for (unsigned char c : m) {
      hex += kHex[c >> 4];
      hex += kHex[c & 15];
    }
    magic.push_back(std::move(hex));
  }
  return {{"param", p.param},
          {"magic_hex", std::move(magic)},
          {"line_prefixes", p.line_prefixes},
          {"folder_entries", p.folder_entries},
          {"extensions", p.extensions}};
}

inline std::string manifestJson(const char* name, const char* version, std::uint32_t abi,
                                const char* toolchain, const StageFactory* stages,
                                std::size_t n) {
  nlohmann::json m{{"strata_manifest", 1}, {"plugin", name},       {"version", version},
                   {"abi", abi},           {"toolchain", toolchain}, {"stages", nlohmann::json::array()}};
  for (std::size_t i = 0; i < n; ++i) {
    StageSpec s;
    try {
      s = stages[i].spec();
    } catch (const std::exception& e) {
      return nlohmann::json{{"error", "spec() of stage factory " + std::to_string(i) +
                                          " threw: " + e.what()}}.dump();
    } catch (...) {
      return nlohmann::json{{"error", "spec() of stage factory " + std::to_string(i) +
                                          " threw a non-standard exception"}}.dump();
    }
    m["stages"].push_back({{"type", s.type},
                           {"summary", s.summary},
                           {"inputs", portsJson(s.inputs, true)},
                           {"outputs", portsJson(s.outputs, false)},
                           {"params_schema", s.params_schema},
                           {"check_params", s.check_params != nullptr},
                           {"probe", probeJson(s.probe)}});
  }
  return m.dump();
}
}  // namespace detail

}  // namespace strata

extern "C" {
// Layout is fixed per ABI version; abi_version stays the first member forever.
struct StrataPluginDescriptor {
  std::uint32_t abi_version;
  const char* name;
  const char* version;
  const strata::StageFactory* stages;
  std::size_t num_stages;
};
}

#define STRATA_PLUGIN_STR2(x) #x
#define STRATA_PLUGIN_STR(x) STRATA_PLUGIN_STR2(x)

#define STRATA_PLUGIN(NAME, VERSION, ...)                                                      \
  extern "C" {                                                                                 \
  __attribute__((used, section("strata_abi_" STRATA_PLUGIN_STR(STRATA_PLUGIN_ABI_VERSION))))  \
  const char strata_plugin_abi_marker[] = "strata plugin abi " STRATA_PLUGIN_STR(            \
      STRATA_PLUGIN_ABI_VERSION);                                                              \
  __attribute__((used, section("strata_toolchain"))) const char strata_plugin_toolchain[] =    \
      STRATA_TOOLCHAIN_FINGERPRINT;                                                            \
  __attribute__((visibility("default"))) extern const StrataPluginDescriptor                  \
      strata_plugin_descriptor;                                                                \
  const StrataPluginDescriptor strata_plugin_descriptor = {                                    \
      STRATA_PLUGIN_ABI_VERSION, NAME, VERSION,                                                \
      ::strata::detail::StageFactories<__VA_ARGS__>::kList,                                    \
      sizeof(::strata::detail::StageFactories<__VA_ARGS__>::kList) /                           \
          sizeof(::strata::StageFactory)};                                                     \
  __attribute__((visibility("default"))) const char* strata_plugin_manifest();                \
  const char* strata_plugin_manifest() {                                                       \
    static const std::string text = ::strata::detail::manifestJson(                            \
        NAME, VERSION, STRATA_PLUGIN_ABI_VERSION, STRATA_TOOLCHAIN_FINGERPRINT,                \
        strata_plugin_descriptor.stages, strata_plugin_descriptor.num_stages);                 \
    return text.c_str();                                                                       \
  }                                                                                            \
  }
