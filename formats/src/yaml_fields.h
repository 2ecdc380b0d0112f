// Reading the keys of a small YAML file (calibration.yaml, map_server YAML) with every problem
// located: internal to strata_formats, shared by calibration_yaml.cpp and map_server.cpp.
//
// Contract
// - loadYamlFile(path, what): the parsed document. A missing path is an InputError
//   "WHAT 'PATH' does not exist" (or "is not a regular file"), a syntax error
//   "PATH:LINE: not valid YAML: reason", any other read failure "cannot read WHAT 'PATH': why".
// - YamlFields reports every problem as an InputError "PATH:LINE: key 'a.b': reason", LINE the
//   1-based line of the offending value, or of the enclosing map when the key is missing ("?"
//   when yaml-cpp knows no line). Keys are dotted paths from the document's root; list items are
//   "key[i]".
// - number(): a finite number; text that is not one, a list, a map or null is an error naming
//   what was found. positive(): also > 0. positiveInteger(): an integer in 1..2^31-1.
//   numbers(n): a list of exactly n finite numbers. text(): a scalar's text.
#pragma once

#include <yaml-cpp/yaml.h>

#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <set>
#include <string>
#include <utility>
#include <vector>

namespace strata::formats::detail {

YAML::Node loadYamlFile(const std::filesystem::path& path, const std::string& what);

// "%.6g": the numbers quoted in messages.
std::string messageNumber(double v);

class YamlFields {
 public:
  explicit YamlFields(std::filesystem::path path) : path_(std::move(path)) {}

  const std::filesystem::path& path() const { return path_; }

  // "PATH:LINE: " for the node.
  std::string where(const YAML::Node& at) const;
  [[noreturn]] void fail(const YAML::Node& at, const std::string& key,
                         const std::string& reason) const;

  // The child `name` of map `parent` (whose own key is `parent_key`, "" for the root), which
  // must exist and not be null.
  YAML::Node child(const YAML::Node& parent, const std::string& parent_key,
                   const std::string& name) const;
  // The child `name`, or an undefined node when it is absent or null.
  static YAML::Node optional(const YAML::Node& parent, const std::string& name);
  // A child that must be a map.
  YAML::Node map(const YAML::Node& parent, const std::string& parent_key,
                 const std::string& name) const;

  double number(const YAML::Node& n, const std::string& key) const;
  double positive(const YAML::Node& n, const std::string& key, const std::string& what) const;
  std::uint32_t positiveInteger(const YAML::Node& n, const std::string& key) const;
  std::vector<double> numbers(const YAML::Node& n, const std::string& key, std::size_t count) const;
  std::string text(const YAML::Node& n, const std::string& key) const;

  // Appends "PATH:LINE: unknown key 'a.b' (ignored)" for each key of map `n` outside `known`.
  void collectUnknown(const YAML::Node& n, const std::string& parent_key,
                      const std::set<std::string>& known, std::vector<std::string>& out) const;

  static std::string join(const std::string& a, const std::string& b);
  static std::string kindName(const YAML::Node& n);

 private:
  std::filesystem::path path_;
};

}  // namespace strata::formats::detail
