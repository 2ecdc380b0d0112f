#include "yaml_fields.h"

#include <cmath>
#include <cstdio>
#include <limits>

#include "strata/error.h"

namespace strata::formats::detail {

namespace fs = std::filesystem;

YAML::Node loadYamlFile(const fs::path& path, const std::string& what) {
  std::error_code ec;
  if (!fs::is_regular_file(path, ec)) {
    throw InputError(what + " '" + path.string() + "' " +
                     (fs::exists(path, ec) ? "is not a regular file" : "does not exist"));
  }
  try {
    return YAML::LoadFile(path.string());
  } catch (const YAML::ParserException& e) {
    throw InputError(path.string() + ":" + std::to_string(e.mark.line + 1) +
                     ": not valid YAML: " + e.msg);
  } catch (const YAML::Exception& e) {
    throw InputError("cannot read " + what + " '" + path.string() + "': " + e.what());
  }
}

std::string messageNumber(double v) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.6g", v);
  return buf;
}

std::string YamlFields::where(const YAML::Node& at) const {
  // yaml-cpp counts lines from 0; editors and compilers count from 1.
  const int line = at.IsDefined() ? at.Mark().line : -1;
  return path_.string() + ":" + (line >= 0 ? std::to_string(line + 1) : std::string("?")) + ": ";
}

void YamlFields::fail(const YAML::Node& at, const std::string& key,
                      const std::string& reason) const {
  throw InputError(where(at) + "key '" + key + "': " + reason);
}

YAML::Node YamlFields::child(const YAML::Node& parent, const std::string& parent_key,
                             const std::string& name) const {
  const YAML::Node n = optional(parent, name);
  if (!n.IsDefined()) {
    fail(parent, join(parent_key, name),
         "missing" + (parent_key.empty() ? std::string() : " from '" + parent_key + "'"));
  }
  return n;
}

YAML::Node YamlFields::optional(const YAML::Node& parent, const std::string& name) {
  const YAML::Node n = parent[name];
  if (!n.IsDefined() || n.IsNull()) return YAML::Node(YAML::NodeType::Undefined);
  return n;
}

YAML::Node YamlFields::map(const YAML::Node& parent, const std::string& parent_key,
                           const std::string& name) const {
  const YAML::Node n = child(parent, parent_key, name);
  if (!n.IsMap()) fail(n, join(parent_key, name), "expected a map of keys");
  return n;
}

double YamlFields::number(const YAML::Node& n, const std::string& key) const {
  if (!n.IsScalar()) fail(n, key, "expected a number, got a " + kindName(n));
  double v = 0.0;
  try {
    v = n.as<double>();
  } catch (const YAML::Exception&) {
    fail(n, key, "expected a number, got '" + n.Scalar() + "'");
  }
  if (!std::isfinite(v)) fail(n, key, "expected a finite number, got '" + n.Scalar() + "'");
  return v;
}

double YamlFields::positive(const YAML::Node& n, const std::string& key,
                            const std::string& what) const {
  const double v = number(n, key);
  if (!(v > 0.0)) fail(n, key, what + " must be positive, got " + messageNumber(v));
  return v;
}

std::uint32_t YamlFields::positiveInteger(const YAML::Node& n, const std::string& key) const {
  if (!n.IsScalar()) fail(n, key, "expected a positive integer, got a " + kindName(n));
  long long v = 0;
  try {
    v = n.as<long long>();
  } catch (const YAML::Exception&) {
    fail(n, key, "expected a positive integer (pixels), got '" + n.Scalar() + "'");
  }
  if (v <= 0 || v > std::numeric_limits<std::int32_t>::max()) {
    fail(n, key, "expected a positive integer (pixels), got " + std::to_string(v));
  }
  return static_cast<std::uint32_t>(v);
}

std::vector<double> YamlFields::numbers(const YAML::Node& n, const std::string& key,
                                        std::size_t count) const {
  if (!n.IsSequence() || n.size() != count) {
    fail(n, key,
         "expected a list of " + std::to_string(count) + " numbers, got " +
             (n.IsSequence() ? "a list of " + std::to_string(n.size()) : "a " + kindName(n)));
  }
  std::vector<double> out;
  for (std::size_t i = 0; i < count; ++i) {
    out.push_back(number(n[i], key + "[" + std::to_string(i) + "]"));
  }
  return out;
}

std::string YamlFields::text(const YAML::Node& n, const std::string& key) const {
  if (!n.IsScalar()) fail(n, key, "expected a text, got a " + kindName(n));
  return n.Scalar();
}

void YamlFields::collectUnknown(const YAML::Node& n, const std::string& parent_key,
                                const std::set<std::string>& known,
                                std::vector<std::string>& out) const {
  for (auto it = n.begin(); it != n.end(); ++it) {
    const std::string name = it->first.IsScalar() ? it->first.Scalar() : "?";
    if (known.count(name) == 0) {
      out.push_back(where(it->first) + "unknown key '" + join(parent_key, name) + "' (ignored)");
    }
  }
}

std::string YamlFields::join(const std::string& a, const std::string& b) {
  return a.empty() ? b : a + "." + b;
}

std::string YamlFields::kindName(const YAML::Node& n) {
  if (n.IsMap()) return "map";
  if (n.IsSequence()) return "list";
  if (n.IsNull()) return "null value";
  return "scalar";
}

}  // namespace strata::formats::detail
