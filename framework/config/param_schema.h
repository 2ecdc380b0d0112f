// A compiled JSON Schema (valijson) with the two operations Strata needs:
// validation with error paths, and filling in declared defaults.
#pragma once

#include <memory>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

namespace strata::runtime {

struct SchemaViolation {
  // Path to the offending value, as object keys and array indices
  // ({"stages", "2", "params", "block_size"}); empty for the root.
  std::vector<std::string> path;
  std::string message;  // "expected integer, got string \"abc\""
};

class ParamSchema {
 public:
  // Throws std::invalid_argument if `schema` is not a usable JSON Schema.
  explicit ParamSchema(nlohmann::json schema);
  ~ParamSchema();
  ParamSchema(ParamSchema&&) noexcept;
  ParamSchema& operator=(ParamSchema&&) noexcept;

  // Violations of the schema by `value`, most specific first; empty if valid.
  std::vector<SchemaViolation> validate(const nlohmann::json& value) const;

  // Adds every default the schema declares for a missing property, recursing
  // into nested objects ("properties") that are present or have defaults.
  void fillDefaults(nlohmann::json& value) const;

  const nlohmann::json& json() const { return json_; }

 private:
  struct Impl;
  nlohmann::json json_;
  std::unique_ptr<Impl> impl_;
};

}  // namespace strata::runtime
