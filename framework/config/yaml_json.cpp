#include "yaml_json.h"

#include <yaml-cpp/eventhandler.h>
#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <cctype>
#include <cerrno>
#include <cstdio>
#include <cstdlib>
#include <limits>
#include <regex>
#include <sstream>

namespace strata::runtime {
namespace {

const std::string kTagStr = "tag:yaml.org,2002:str";
const std::string kTagInt = "tag:yaml.org,2002:int";
const std::string kTagFloat = "tag:yaml.org,2002:float";
const std::string kTagBool = "tag:yaml.org,2002:bool";
const std::string kTagNull = "tag:yaml.org,2002:null";

// yaml-cpp marks are 0-based and -1 when unknown.
YamlMark toMark(const YAML::Mark& m) {
  if (m.line < 0 || m.column < 0) return {};
  return {m.line + 1, m.column + 1};
}

std::string escapePointerToken(const std::string& token) {
  std::string out;
  for (char c : token) {
    if (c == '~') {
      out += "~0";
    } else if (c == '/') {
      out += "~1";
    } else {
      out += c;
    }
  }
  return out;
}

// The first byte offset where `s` is not well-formed UTF-8 (RFC 3629: no overlong forms, no
// surrogates, at most U+10FFFF), or npos.
std::size_t invalidUtf8(const std::string& s) {
  const auto* p = reinterpret_cast<const unsigned char*>(s.data());
  const std::size_t n = s.size();
  for (std::size_t i = 0; i < n;) {
    const unsigned c = p[i];
    std::size_t len = 0;
    unsigned lo = 0x80, hi = 0xBF;  // the allowed range of the second byte
    if (c < 0x80) {
      ++i;
      continue;
    } else if (c >= 0xC2 && c <= 0xDF) {
      len = 2;
    } else if (c >= 0xE0 && c <= 0xEF) {
      len = 3;
      if (c == 0xE0) lo = 0xA0;
      if (c == 0xED) hi = 0x9F;
    } else if (c >= 0xF0 && c <= 0xF4) {
      len = 4;
      if (c == 0xF0) lo = 0x90;
      if (c == 0xF4) hi = 0x8F;
    } else {
      return i;
    }
    if (i + len > n) return i;
    if (p[i + 1] < lo || p[i + 1] > hi) return i;
    for (std::size_t k = 2; k < len; ++k)
      if ((p[i + k] & 0xC0) != 0x80) return i;
    i += len;
  }
  return std::string::npos;
}

// Refuses text that is not UTF-8 (YAML is; the validator's string lengths assume it).
void requireUtf8(const std::string& text, YamlMark mark) {
  const std::size_t at = invalidUtf8(text);
  if (at == std::string::npos) return;
  char byte[8];
  std::snprintf(byte, sizeof byte, "0x%02X", static_cast<unsigned char>(text[at]));
  throw YamlSyntaxError(mark, std::string("text that is not UTF-8 (byte ") + byte + " at offset " +
                                  std::to_string(at) + " of the value)");
}

bool isNull(const std::string& s) {
  return s.empty() || s == "~" || s == "null" || s == "Null" || s == "NULL";
}

bool isTrue(const std::string& s) { return s == "true" || s == "True" || s == "TRUE"; }
bool isFalse(const std::string& s) { return s == "false" || s == "False" || s == "FALSE"; }

// An integer in `digits` (no sign) of `base`, with `negative` applied; beyond
// 64 bits it becomes a double rather than wrapping around.
nlohmann::json makeInteger(const std::string& digits, int base, bool negative) {
  errno = 0;
  const unsigned long long magnitude = std::strtoull(digits.c_str(), nullptr, base);
  const bool overflow = errno == ERANGE;
  constexpr auto kMaxSigned =
      static_cast<unsigned long long>(std::numeric_limits<long long>::max());
  if (!overflow) {
    if (!negative && magnitude <= kMaxSigned) return static_cast<long long>(magnitude);
    if (!negative) return magnitude;  // fits unsigned 64 bits
    if (magnitude <= kMaxSigned + 1) {
      return magnitude == kMaxSigned + 1 ? std::numeric_limits<long long>::min()
                                         : -static_cast<long long>(magnitude);
    }
  }
  // Too large for any 64-bit integer: keep the magnitude approximately.
  double d = 0;
  for (char c : digits) {
    const int v =
        std::isdigit(static_cast<unsigned char>(c)) ? c - '0' : (std::tolower(c) - 'a' + 10);
    d = d * base + v;
  }
  return negative ? -d : d;
}

// The core schema's integer and float forms; nullptr-like (discarded) when `s`
// is neither.
bool coreNumber(const std::string& s, nlohmann::json& out) {
  static const std::regex kDecimal("[-+]?[0-9]+");
  static const std::regex kOctal("0o[0-7]+");
  static const std::regex kHex("0x[0-9a-fA-F]+");
  static const std::regex kFloat("[-+]?(\\.[0-9]+|[0-9]+(\\.[0-9]*)?)([eE][-+]?[0-9]+)?");
  static const std::regex kInf("[-+]?\\.(inf|Inf|INF)");
  static const std::regex kNan("\\.(nan|NaN|NAN)");
  if (std::regex_match(s, kDecimal)) {
    const bool negative = s[0] == '-';
    const std::string digits = (s[0] == '-' || s[0] == '+') ? s.substr(1) : s;
    out = makeInteger(digits, 10, negative);
    return true;
  }
  if (std::regex_match(s, kOctal)) {
    out = makeInteger(s.substr(2), 8, false);
    return true;
  }
  if (std::regex_match(s, kHex)) {
    out = makeInteger(s.substr(2), 16, false);
    return true;
  }
  if (std::regex_match(s, kFloat)) {
    out = std::strtod(s.c_str(), nullptr);
    return true;
  }
  if (std::regex_match(s, kInf)) {
    const double inf = std::numeric_limits<double>::infinity();
    out = s[0] == '-' ? -inf : inf;
    return true;
  }
  if (std::regex_match(s, kNan)) {
    out = std::numeric_limits<double>::quiet_NaN();
    return true;
  }
  return false;
}

// Counts the documents a parser starts, and where the second one's first value is (else its
// start); ignores the rest.
struct DocumentStarts : YAML::EventHandler {
  int count = 0;
  YAML::Mark second;
  bool have_value = false;
  void at(const YAML::Mark& mark) {
    if (count == 2 && !have_value) {
      second = mark;
      have_value = true;
    }
  }
  void OnDocumentStart(const YAML::Mark& mark) override {
    if (++count == 2) second = mark;
  }
  void OnDocumentEnd() override {}
  void OnNull(const YAML::Mark& m, YAML::anchor_t) override { at(m); }
  void OnAlias(const YAML::Mark& m, YAML::anchor_t) override { at(m); }
  void OnScalar(const YAML::Mark& m, const std::string&, YAML::anchor_t,
                const std::string&) override {
    at(m);
  }
  void OnSequenceStart(const YAML::Mark& m, const std::string&, YAML::anchor_t,
                       YAML::EmitterStyle::value) override {
    at(m);
  }
  void OnSequenceEnd() override {}
  void OnMapStart(const YAML::Mark& m, const std::string&, YAML::anchor_t,
                  YAML::EmitterStyle::value) override {
    at(m);
  }
  void OnMapEnd() override {}
};

class Converter {
 public:
  explicit Converter(YamlJson& out) : out_(out) {}

  nlohmann::json convert(const YAML::Node& node, const std::string& pointer, YamlMark fallback,
                         int depth = 0) {
    YamlMark mark = toMark(node.Mark());
    // An empty value (`key:` and nothing) is marked where the next token
    // starts, often the next line; its key is the better place.
    if (node.IsNull() && fallback.line != 0) mark = fallback;
    if (mark.line == 0) mark = fallback;
    // The limits (yaml_json.h): an alias is expanded where it is used, so a few lines of
    // nested aliases would otherwise grow into billions of values.
    if (++values_ > kYamlMaxValues) {
      throw YamlSyntaxError(mark, "the document expands to more than " +
                                      std::to_string(kYamlMaxValues) +
                                      " values (the limit; every use of an alias counts)");
    }
    if (depth > kYamlMaxDepth) {
      throw YamlSyntaxError(mark, "lists and maps nested deeper than " +
                                      std::to_string(kYamlMaxDepth) + " levels (the limit)");
    }
    out_.value_at[pointer] = mark;

    switch (node.Type()) {
      case YAML::NodeType::Undefined:
      case YAML::NodeType::Null:
        return nullptr;
      case YAML::NodeType::Scalar:
        return scalar(node, mark);
      case YAML::NodeType::Sequence: {
        nlohmann::json array = nlohmann::json::array();
        std::size_t i = 0;
        for (const auto& item : node) {
          array.push_back(convert(item, pointer + "/" + std::to_string(i), mark, depth + 1));
          ++i;
        }
        return array;
      }
      case YAML::NodeType::Map: {
        nlohmann::json object = nlohmann::json::object();
        for (const auto& member : node) {
          const YAML::Node& key = member.first;
          const YamlMark key_mark = toMark(key.Mark());
          if (!key.IsScalar()) {
            out_.problems.push_back({key_mark, "map keys must be plain text, not a list or map"});
            continue;
          }
          const std::string name = key.Scalar();
          requireUtf8(name, key_mark);
          const std::string child = pointer + "/" + escapePointerToken(name);
          if (object.contains(name)) {
            const YamlMark first = out_.key_at[child];
            out_.problems.push_back({key_mark, "duplicate key \"" + name + "\" (first at line " +
                                                   std::to_string(first.line) + ")"});
            continue;
          }
          out_.key_at[child] = key_mark;
          object[name] = convert(member.second, child, key_mark, depth + 1);
        }
        return object;
      }
    }
    return nullptr;
  }

 private:
  nlohmann::json scalar(const YAML::Node& node, YamlMark mark) {
    const std::string& text = node.Scalar();
    requireUtf8(text, mark);
    const std::string& tag = node.Tag();
    if (tag == "!" || tag == kTagStr) return text;
    if (tag == kTagNull) return nullptr;
    if (tag == kTagBool) {
      if (isTrue(text)) return true;
      if (isFalse(text)) return false;
      out_.problems.push_back({mark, "\"" + text + "\" is tagged !!bool but is not true or false"});
      return text;
    }
    nlohmann::json number;
    if (tag == kTagInt || tag == kTagFloat) {
      if (coreNumber(text, number)) {
        if (tag == kTagFloat) return number.get<double>();
        if (number.is_number_integer()) return number;
      }
      out_.problems.push_back(
          {mark, "\"" + text + "\" is tagged !!" + tag.substr(18) + " but is not one"});
      return text;
    }
    // Plain ("?"), or a tag of the application's own: resolve by content.
    return yamlScalar(text, true);
  }

  YamlJson& out_;
  std::size_t values_ = 0;
};

}  // namespace

YamlSyntaxError::YamlSyntaxError(YamlMark where, const std::string& message)
    : std::runtime_error(std::to_string(where.line) + ":" + std::to_string(where.column) + ": " +
                         message),
      where(where),
      message(message) {}

nlohmann::json yamlScalar(const std::string& text, bool plain) {
  if (!plain) return text;
  if (isNull(text)) return nullptr;
  if (isTrue(text)) return true;
  if (isFalse(text)) return false;
  nlohmann::json number;
  if (coreNumber(text, number)) return number;
  return text;
}

std::string jsonPointer(const std::vector<std::string>& path) {
  std::string out;
  for (const auto& token : path) out += "/" + escapePointerToken(token);
  return out;
}

YamlMark YamlJson::locate(const std::vector<std::string>& path) const {
  for (std::size_t n = path.size() + 1; n-- > 0;) {
    const std::string pointer =
        jsonPointer(std::vector<std::string>(path.begin(), path.begin() + n));
    if (auto it = key_at.find(pointer); it != key_at.end() && it->second.line != 0) {
      return it->second;
    }
    if (auto it = value_at.find(pointer); it != value_at.end() && it->second.line != 0) {
      return it->second;
    }
  }
  return {};
}

YamlJson parseYaml(const std::string& text) {
  // The text first: UTF-8 without control characters other than tab, line feed and carriage
  // return (YAML 1.2, section 5.1). yaml-cpp takes NUL bytes as a UTF-16 or UTF-32 stream and
  // some malformed bytes as an endless run of nodes (the fuzzer's finds in
  // fuzz/pipeline/regressions and fuzz/sweep/regressions: gigabytes within a minute).
  {
    const std::size_t bad = invalidUtf8(text);
    std::size_t control = std::string::npos;
    for (std::size_t i = 0; i < text.size() && i < bad; ++i) {
      const unsigned char c = static_cast<unsigned char>(text[i]);
      if ((c < 0x20 && c != '\t' && c != '\n' && c != '\r') || c == 0x7F) {
        control = i;
        break;
      }
    }
    const std::size_t at = std::min(bad, control);
    if (at != std::string::npos) {
      YamlMark mark{1, 1};
      for (std::size_t i = 0; i < at; ++i) {
        if (text[i] == '\n') {
          ++mark.line;
          mark.column = 1;
        } else if ((static_cast<unsigned char>(text[i]) & 0xC0) != 0x80) {
          ++mark.column;
        }
      }
      char byte[8];
      std::snprintf(byte, sizeof byte, "0x%02X", static_cast<unsigned char>(text[at]));
      throw YamlSyntaxError(mark, at == bad ? std::string("the file is not UTF-8 (byte ") + byte + ")"
                                            : std::string("control character ") + byte +
                                                  " (YAML allows tab, line feed and carriage return)");
    }
  }
  // The first document, then at most the start of a second (never YAML::LoadAll: on some
  // malformed input yaml-cpp's parser yields documents without end).
  YAML::Node root;
  bool second = false;
  YamlMark second_at;
  try {
    root = YAML::Load(text);
    std::istringstream in(text);
    YAML::Parser parser(in);
    DocumentStarts starts;
    for (int n = 0; n < 2 && parser.HandleNextDocument(starts); ++n) {
    }
    second = starts.count > 1;
    second_at = toMark(starts.second);
  } catch (const YAML::ParserException& e) {
    throw YamlSyntaxError(toMark(e.mark), e.msg);
  } catch (const YAML::Exception& e) {
    throw YamlSyntaxError(toMark(e.mark), e.msg);
  }
  YamlJson out;
  // A file of only comments or whitespace has no document, or a null one.
  out.empty = !root.IsDefined() || root.IsNull();
  Converter converter(out);
  out.value = converter.convert(root, "", YamlMark{1, 1});
  // A second document would be ignored silently by a plain load.
  if (second) {
    out.problems.push_back({second_at, "a second YAML document (after ---) is not allowed here"});
  }
  return out;
}

}  // namespace strata::runtime
