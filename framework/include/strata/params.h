// The validated parameters of one stage instance.
//
// By the time a stage sees its Params, the runtime has checked them against the
// stage's JSON Schema (types, ranges, enums, no unknown keys) and filled in every
// default the schema declares. A stage's configure() checks only what a schema
// cannot express (relations between params, files that must exist) and reports
// a violation with InputError naming the param.
#pragma once

#include <string>

#include <nlohmann/json.hpp>

#include "strata/error.h"

namespace strata {

class Params {
 public:
  Params() : json_(nlohmann::json::object()) {}
  explicit Params(nlohmann::json json) : json_(std::move(json)) {}

  bool has(const std::string& key) const { return json_.contains(key) && !json_[key].is_null(); }

  // The value of `key` as T (any type nlohmann::json converts to: numbers,
  // bool, std::string, std::vector<...>). Throws InputError naming the key when
  // it is missing or of another type.
  template <class T>
  T get(const std::string& key) const {
    if (!has(key)) throw InputError("param '" + key + "' is not set and has no default");
    try {
      return json_.at(key).get<T>();
    } catch (const nlohmann::json::exception& e) {
      throw InputError("param '" + key + "': " + e.what());
    }
  }
  template <class T>
  T get(const std::string& key, const T& fallback) const {
    return has(key) ? get<T>(key) : fallback;
  }

  const nlohmann::json& json() const { return json_; }

 private:
  nlohmann::json json_;
};

}  // namespace strata
