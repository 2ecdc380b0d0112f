// YAML text -> nlohmann::json, keeping where every value was written.
//
// Why not a YAML adapter for the validator: those see every scalar as a string,
// so `block_size: abc` and `block_size: 15` would look alike to a schema. Here
// plain scalars are typed by the YAML 1.2 core schema:
//   null, Null, NULL, ~, (empty)           -> null
//   true/True/TRUE, false/False/FALSE      -> boolean
//   [-+]?[0-9]+, 0o[0-7]+, 0x[0-9a-fA-F]+  -> integer (beyond 64 bits: number)
//   decimals and exponents, [-+]?.inf, .nan -> number
//   anything else                           -> string
// Quoted and block scalars are always strings; the standard tags !!str, !!int,
// !!float, !!bool and !!null force a type.
//
// Positions are 1-based line and column, recorded per JSON pointer (RFC 6901,
// "" for the root) so that a schema violation's path can be turned back into a
// place in the file.
#pragma once

#include <cstddef>
#include <map>
#include <nlohmann/json.hpp>
#include <stdexcept>
#include <string>
#include <vector>

namespace strata::runtime {

struct YamlMark {
  int line = 0;    // 1-based; 0 = unknown
  int column = 0;  // 1-based
};

// Something wrong in well-formed YAML (a duplicate key, a map key that is not a
// scalar). Conversion goes on so that every such problem is reported at once.
struct YamlProblem {
  YamlMark where;
  std::string message;
};

// The text is not YAML at all; `where` and `message` come from the parser.
class YamlSyntaxError : public std::runtime_error {
 public:
  YamlSyntaxError(YamlMark where, const std::string& message);
  YamlMark where;
  std::string message;
};

struct YamlJson {
  nlohmann::json value;
  std::map<std::string, YamlMark> value_at;  // JSON pointer -> where the value starts
  std::map<std::string, YamlMark> key_at;    // JSON pointer of a map member -> its key
  std::vector<YamlProblem> problems;         // the first of duplicate keys is kept
  bool empty = false;                        // no document, or only comments

  // Where `path` was written: the member's key if it is a map member, else the
  // value (array items), else the nearest ancestor that is known.
  YamlMark locate(const std::vector<std::string>& path) const;
};

// Limits on a document, checked as it is converted (a YamlSyntaxError at the value that
// crosses one, naming the limit): at most kYamlMaxValues values (scalars, lists and maps, each
// use of an alias counted again: an alias is expanded where it is used, and nine levels of nine
// aliases would be 387 million values), nested at most kYamlMaxDepth levels. yaml-cpp's own
// parser refuses nesting beyond 2000 levels before that. Every scalar and key must be UTF-8
// (well-formed, RFC 3629): one that is not is refused at its place (the schema validator's
// string lengths read past the end of a malformed sequence; fuzz/sweep/regressions/).
constexpr std::size_t kYamlMaxValues = 100000;
constexpr int kYamlMaxDepth = 64;

// Parses the first document of `text`. Throws YamlSyntaxError.
YamlJson parseYaml(const std::string& text);

// Types one scalar: `plain` (unquoted) by the core schema above, else a string.
nlohmann::json yamlScalar(const std::string& text, bool plain);

// RFC 6901 pointer of a path of object keys and array indices ("" for the root).
std::string jsonPointer(const std::vector<std::string>& path);

}  // namespace strata::runtime
