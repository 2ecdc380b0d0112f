// Strata message base: every value that flows between stages.
//
// Contract
// - Messages are immutable once published: stages build a message through a
//   std::shared_ptr<T>, fill it, and hand it to an OutputPort, after which it is
//   only ever seen as std::shared_ptr<const T> (Ptr<T>) and may be shared by any
//   number of consumers on any thread.
// - Every message carries a Header: a stamp in int64 nanoseconds (the time the
//   measurement was taken, not the time it was processed) and a frame id
//   (REP 103 / REP 105 names: "map", "odom", "base_link", "laser", "camera").
// - Each concrete type names itself with STRATA_MESSAGE("Name"). Ports are typed
//   by this name, and the runtime checks the wiring of a pipeline by comparing
//   names before any message flows. Third-party types should use a prefix
//   ("acme/Detection") so they cannot collide with the core types.
#pragma once

#include <cstdint>
#include <memory>
#include <string>

namespace strata {

// Nanoseconds. Datasets keep their own epoch (Unix time for most logs).
using Time = std::int64_t;

constexpr Time kNanosPerSecond = 1'000'000'000;
inline double toSeconds(Time t) { return static_cast<double>(t) * 1e-9; }
inline Time fromSeconds(double s) {
  return static_cast<Time>(s >= 0 ? s * 1e9 + 0.5 : s * 1e9 - 0.5);
}

struct Header {
  Time stamp = 0;
  std::string frame_id;
};

class Message {
 public:
  virtual ~Message() = default;
  // The registered type name, e.g. "LaserScan". Equal names mean equal layout.
  virtual const char* typeName() const noexcept = 0;

  Header header;
};

template <class T>
using Ptr = std::shared_ptr<const T>;
using MessagePtr = std::shared_ptr<const Message>;

// Declares the type name of a message struct; use inside the struct body.
#define STRATA_MESSAGE(NAME)                                                   \
  static constexpr const char* kTypeName = NAME;                               \
  const char* typeName() const noexcept override { return kTypeName; }

}  // namespace strata
