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
// `strata_abi_<N>`, which the runtime reads from the file *before* loading it:
// a library built for another ABI is refused without running any of its code.
//
// The ABI version changes whenever a type that crosses the boundary changes
// (messages, StageSpec, StageContext, Stage). Rebuild plugins against the
// installed Strata when it does.
#pragma once

#include <cstddef>
#include <cstdint>
#include <memory>

#include "strata/stage.h"

#ifndef STRATA_PLUGIN_ABI_VERSION
#define STRATA_PLUGIN_ABI_VERSION 2
#endif

namespace strata {

// The ABI of the runtime that includes this header (plugins may override the
// macro only to build test fixtures for the loader).
constexpr std::uint32_t kPluginAbiVersion = 2;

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
  __attribute__((visibility("default"))) extern const StrataPluginDescriptor                  \
      strata_plugin_descriptor;                                                                \
  const StrataPluginDescriptor strata_plugin_descriptor = {                                    \
      STRATA_PLUGIN_ABI_VERSION, NAME, VERSION,                                                \
      ::strata::detail::StageFactories<__VA_ARGS__>::kList,                                    \
      sizeof(::strata::detail::StageFactories<__VA_ARGS__>::kList) /                           \
          sizeof(::strata::StageFactory)};                                                     \
  }
