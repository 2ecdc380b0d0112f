// Exceptions that stages throw to report failures to the runtime. Nothing else
// should cross the plugin boundary; the runtime catches any std::exception all
// the same, names the stage, and ends the run cleanly.
#pragma once

#include <stdexcept>
#include <string>

namespace strata {

// Bad input: a parameter value the schema could not rule out, a missing or
// malformed input file. The run exits with code 2.
class InputError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// A failure while running (I/O error, broken invariant). The run exits with 1.
class RuntimeError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

}  // namespace strata
