// The toolchain fingerprint: what a plugin and the runtime must share beyond Strata's own ABI
// number for C++ objects to cross between them safely.
//
// Each field is taken from the translation unit that expands STRATA_TOOLCHAIN_FINGERPRINT, so the
// runtime's copy says how `strata` was built and a plugin's copy (placed in its ELF section
// `strata_toolchain` by STRATA_PLUGIN) says how the plugin was built. The runtime compares them
// field by field, from the file on disk, before any of the plugin's code runs:
//   cxx11_abi  libstdc++'s string ABI (-D_GLIBCXX_USE_CXX11_ABI=0 changes std::string and
//              std::list, which StageSpec and every message carry)
//   compiler   family and major version (gcc-12, clang-15): the C++ ABI of the standard
//              library's inline code and of the vtables is only promised within one
//   eigen      Eigen's version: the messages hold Eigen types by value
//   spdlog,fmt the logger the runtime hands to stages (StageContext::log())
//   boost      the Boost the SDK was built with (the runtime's Boost.DLL; a plugin that uses
//              Boost itself must use the same)
// Format: "key=value;key=value;...", keys in the order above.
#pragma once

#include <Eigen/Core>
#include <spdlog/version.h>
#include <spdlog/fmt/fmt.h>

#if __has_include(<boost/version.hpp>)
#include <boost/version.hpp>
#endif

#define STRATA_TC_STR2(x) #x
#define STRATA_TC_STR(x) STRATA_TC_STR2(x)

#if defined(_GLIBCXX_USE_CXX11_ABI)
#define STRATA_TC_CXX11_ABI STRATA_TC_STR(_GLIBCXX_USE_CXX11_ABI)
#else
#define STRATA_TC_CXX11_ABI "none"
#endif

#if defined(__clang__)
#define STRATA_TC_COMPILER "clang-" STRATA_TC_STR(__clang_major__)
#elif defined(__GNUC__)
#define STRATA_TC_COMPILER "gcc-" STRATA_TC_STR(__GNUC__)
#else
#define STRATA_TC_COMPILER "unknown"
#endif

#define STRATA_TC_EIGEN \
  STRATA_TC_STR(EIGEN_WORLD_VERSION) "." STRATA_TC_STR(EIGEN_MAJOR_VERSION) "." STRATA_TC_STR(EIGEN_MINOR_VERSION)
#define STRATA_TC_SPDLOG \
  STRATA_TC_STR(SPDLOG_VER_MAJOR) "." STRATA_TC_STR(SPDLOG_VER_MINOR) "." STRATA_TC_STR(SPDLOG_VER_PATCH)
#define STRATA_TC_FMT STRATA_TC_STR(FMT_VERSION)

#if defined(BOOST_LIB_VERSION)
#define STRATA_TC_BOOST BOOST_LIB_VERSION
#else
#define STRATA_TC_BOOST "none"
#endif

#define STRATA_TOOLCHAIN_FINGERPRINT                                                        \
  "cxx11_abi=" STRATA_TC_CXX11_ABI ";compiler=" STRATA_TC_COMPILER ";eigen=" STRATA_TC_EIGEN \
  ";spdlog=" STRATA_TC_SPDLOG ";fmt=" STRATA_TC_FMT ";boost=" STRATA_TC_BOOST
