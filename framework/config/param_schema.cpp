#include "param_schema.h"

#include <algorithm>
#include <regex>
#include <stdexcept>

// valijson aborts the process on a bad schema unless told to throw.
#define VALIJSON_USE_EXCEPTIONS 1
#include <valijson/adapters/nlohmann_json_adapter.hpp>
#include <valijson/schema.hpp>
#include <valijson/schema_parser.hpp>
#include <valijson/validation_results.hpp>
#include <valijson/validator.hpp>

#include "edit_distance.h"

namespace strata::runtime {

using nlohmann::json;

namespace {

// Accepts only an empty object (or nothing): the schema of a stage without params.
json noParamsSchema() { return json{{"type", "object"}, {"additionalProperties", false}}; }

bool hasKey(const json& s, const char* key) { return s.is_object() && s.contains(key); }

// Strata rejects keys a schema does not list (DESIGN.md: "Unknown keys are
// errors"), even when the plugin's schema forgot `additionalProperties: false`.
// So every object schema that lists properties is closed, unless it says how to
// treat other keys. Branches of allOf/anyOf/oneOf/not/if are left open: closing
// them would reject the keys that a sibling branch lists.
void closeObjects(json& s, bool may_close) {
  if (!s.is_object()) return;
  const bool open_rule = hasKey(s, "additionalProperties") || hasKey(s, "patternProperties");
  if (may_close && hasKey(s, "properties") && !open_rule) s["additionalProperties"] = false;
  for (const char* key : {"properties", "patternProperties", "definitions", "$defs"}) {
    if (hasKey(s, key) && s[key].is_object()) {
      for (auto& [name, sub] : s[key].items()) closeObjects(sub, true);
    }
  }
  for (const char* key : {"additionalProperties", "additionalItems", "contains"}) {
    if (hasKey(s, key)) closeObjects(s[key], true);
  }
  if (hasKey(s, "items")) {
    if (s["items"].is_array()) {
      for (auto& sub : s["items"]) closeObjects(sub, true);
    } else {
      closeObjects(s["items"], true);
    }
  }
  for (const char* key : {"allOf", "anyOf", "oneOf"}) {
    if (hasKey(s, key) && s[key].is_array()) {
      for (auto& sub : s[key]) closeObjects(sub, false);
    }
  }
  for (const char* key : {"not", "if", "then", "else"}) {
    if (hasKey(s, key)) closeObjects(s[key], false);
  }
}

// Follows local "$ref"s ("#/definitions/x"); remote ones are not supported.
const json* deref(const json& root, const json* s) {
  for (int hops = 0; s != nullptr && hops < 32; ++hops) {
    if (!s->is_object() || !s->contains("$ref") || !(*s)["$ref"].is_string()) return s;
    const std::string ref = (*s)["$ref"];
    if (ref.empty() || ref[0] != '#') return nullptr;
    try {
      const json::json_pointer pointer(ref.substr(1));
      s = root.contains(pointer) ? &root.at(pointer) : nullptr;
    } catch (const json::exception&) {
      return nullptr;
    }
  }
  return s;
}

bool isIndex(const std::string& token) {
  return !token.empty() && std::all_of(token.begin(), token.end(), ::isdigit);
}

// The subschema that applies to the member `token` of a value with schema `s`.
const json* childSchema(const json& root, const json* s, const std::string& token) {
  s = deref(root, s);
  if (s == nullptr || !s->is_object()) return nullptr;
  if (auto it = s->find("properties"); it != s->end() && it->is_object() && it->contains(token)) {
    return deref(root, &(*it)[token]);
  }
  if (auto it = s->find("patternProperties"); it != s->end() && it->is_object()) {
    for (const auto& [pattern, sub] : it->items()) {
      try {
        if (std::regex_search(token, std::regex(pattern))) return deref(root, &sub);
      } catch (const std::regex_error&) {
      }
    }
  }
  if (auto it = s->find("additionalProperties"); it != s->end() && it->is_object()) {
    return deref(root, &*it);
  }
  if (auto it = s->find("items"); it != s->end() && isIndex(token)) {
    if (it->is_object()) return deref(root, &*it);
    const std::size_t i = std::stoul(token);
    if (it->is_array() && i < it->size()) return deref(root, &(*it)[i]);
    if (auto extra = s->find("additionalItems"); extra != s->end() && extra->is_object()) {
      return deref(root, &*extra);
    }
  }
  return nullptr;
}

const json* schemaAt(const json& root, const std::vector<std::string>& path) {
  const json* s = deref(root, &root);
  for (const auto& token : path) {
    s = childSchema(root, s, token);
    if (s == nullptr) return nullptr;
  }
  return s;
}

const json* valueAt(const json& value, const std::vector<std::string>& path) {
  const json* v = &value;
  for (const auto& token : path) {
    if (v->is_object() && v->contains(token)) {
      v = &(*v)[token];
    } else if (v->is_array() && isIndex(token) && std::stoul(token) < v->size()) {
      v = &(*v)[std::stoul(token)];
    } else {
      return nullptr;
    }
  }
  return v;
}

std::string shorten(const std::string& s, std::size_t n = 40) {
  return s.size() <= n ? s : s.substr(0, n - 3) + "...";
}

// JSON in YAML flow style with spaces, as a person writes it: [0.25, 0.75].
std::string flow(const json& v) {
  if (v.is_array()) {
    std::string out = "[";
    for (std::size_t i = 0; i < v.size(); ++i) out += (i > 0 ? ", " : "") + flow(v[i]);
    return out + "]";
  }
  if (v.is_object()) {
    std::string out = "{";
    for (auto it = v.begin(); it != v.end(); ++it) {
      out += (it == v.begin() ? "" : ", ") + json(it.key()).dump() + ": " + flow(it.value());
    }
    return out + "}";
  }
  return v.dump();
}

// `string "abc"`, `integer 5`, `number 0.5`, `boolean true`, `null`, `array [1, 2]`.
std::string describe(const json& v) {
  switch (v.type()) {
    case json::value_t::string:
      return "string " + shorten(v.dump());
    case json::value_t::number_integer:
    case json::value_t::number_unsigned:
      return "integer " + v.dump();
    case json::value_t::number_float:
      return "number " + v.dump();
    case json::value_t::boolean:
      return "boolean " + v.dump();
    case json::value_t::null:
      return "null";
    case json::value_t::array:
      return "array " + shorten(flow(v));
    case json::value_t::object:
      return v.empty() ? "empty map" : "map";
    default:
      return v.type_name();
  }
}

std::string joinValues(const json& values, const std::string& last_sep) {
  std::string out;
  for (std::size_t i = 0; i < values.size(); ++i) {
    if (i > 0) out += i + 1 == values.size() ? last_sep : ", ";
    out += values[i].is_string() ? values[i].get<std::string>() : values[i].dump();
  }
  return out;
}

bool startsWith(const std::string& s, const std::string& prefix) {
  return s.compare(0, prefix.size(), prefix) == 0;
}

// valijson reports "the value under here failed" at every level above a real
// problem; those add nothing once the problem itself is listed.
bool isWrapper(const std::string& description) {
  return startsWith(description, "Failed to validate") &&
         description != "Failed to validate against exactly one child schema.";
}

// Rewrites one valijson description into what a pipeline author can act on,
// using the subschema and the value at the error's path.
std::string readable(const std::string& description, const json* schema, const json* value) {
  const std::string got = value != nullptr ? describe(*value) : "nothing";
  auto number = [&](const char* key) -> std::string {
    return schema != nullptr && hasKey(*schema, key) ? (*schema)[key].dump() : "";
  };
  if (startsWith(description, "Value type not permitted")) {
    if (schema != nullptr && hasKey(*schema, "type")) {
      const json& type = (*schema)["type"];
      const std::string expected =
          type.is_array() ? joinValues(type, " or ") : type.get<std::string>();
      return "expected " + expected + ", got " + got;
    }
    return "wrong type: got " + got;
  }
  if (startsWith(description, "Failed to match against any enum")) {
    if (schema != nullptr && hasKey(*schema, "enum")) {
      std::string options;
      for (const auto& e : (*schema)["enum"]) options += (options.empty() ? "" : ", ") + flow(e);
      return "expected one of " + options + ", got " + got;
    }
  }
  if (startsWith(description, "Failed to match expected value set by 'const'") && schema &&
      hasKey(*schema, "const")) {
    return "expected " + flow((*schema)["const"]) + ", got " + got;
  }
  if (startsWith(description, "Missing required property '")) {
    const auto begin = description.find('\'') + 1;
    const auto end = description.rfind('\'');
    return "missing required key \"" + description.substr(begin, end - begin) + "\"";
  }
  if (startsWith(description, "Failed to match regex specified by 'pattern'") && schema &&
      hasKey(*schema, "pattern")) {
    return got + " does not match the pattern " + (*schema)["pattern"].get<std::string>();
  }
  struct Bound {
    const char* prefix;
    const char* key;
    const char* text;
  };
  // Longer prefixes first: "greater than or equal to" before "greater than".
  static const Bound kBounds[] = {
      {"Expected number greater than or equal to", "minimum", "must be >= "},
      {"Expected number greater than", "exclusiveMinimum", "must be > "},
      {"Expected number less than or equal to", "maximum", "must be <= "},
      {"Expected number less than", "exclusiveMaximum", "must be < "},
      {"Value should be a multiple of", "multipleOf", "must be a multiple of "},
  };
  for (const auto& b : kBounds) {
    if (startsWith(description, b.prefix)) {
      const std::string limit = number(b.key);
      if (!limit.empty()) return b.text + limit + ", got " + got;
    }
  }
  struct Count {
    const char* prefix;
    const char* key;
    const char* text;
    const char* unit;  // plural
    const char* one;   // singular
  };
  static const Count kCounts[] = {
      {"Array should contain no fewer than", "minItems", "must have at least ", " items", " item"},
      {"Array should contain no more than", "maxItems", "must have at most ", " items", " item"},
      {"String should be no fewer than", "minLength", "must be at least ", " characters long",
       " character long"},
      {"String should be no more than", "maxLength", "must be at most ", " characters long",
       " character long"},
      {"Object should have no fewer than", "minProperties", "must have at least ", " keys", " key"},
      {"Object should have no more than", "maxProperties", "must have at most ", " keys", " key"},
  };
  for (const auto& c : kCounts) {
    if (startsWith(description, c.prefix)) {
      const std::string limit = number(c.key);
      if (!limit.empty()) return c.text + limit + (limit == "1" ? c.one : c.unit) + ", got " + got;
    }
  }
  std::string text = description;
  if (!text.empty() && text.back() == '.') text.pop_back();
  if (!text.empty()) text[0] = static_cast<char>(std::tolower(static_cast<unsigned char>(text[0])));
  return text;
}

// Keys not listed by a closed object schema. Done here rather than through
// valijson, which names only the first unknown key and not what is allowed.
void unknownKeys(const json& root, const json* schema, const json& value,
                 std::vector<std::string>& path, std::vector<SchemaViolation>& out) {
  schema = deref(root, schema);
  if (schema == nullptr || !schema->is_object()) return;
  if (value.is_object()) {
    const auto additional = schema->find("additionalProperties");
    const bool closed =
        additional != schema->end() && additional->is_boolean() && !additional->get<bool>();
    const json* props = hasKey(*schema, "properties") && (*schema)["properties"].is_object()
                            ? &(*schema)["properties"]
                            : nullptr;
    for (const auto& [key, member] : value.items()) {
      path.push_back(key);
      if (const json* sub = childSchema(root, schema, key); sub != nullptr) {
        unknownKeys(root, sub, member, path, out);
      } else if (closed) {
        std::string message = "unknown key \"" + key + "\"";
        if (props == nullptr || props->empty()) {
          message += " (no keys are allowed here)";
        } else {
          std::string allowed;
          std::vector<std::string> names;
          for (const auto& [name, unused] : props->items()) {
            allowed += (allowed.empty() ? "" : ", ") + name;
            names.push_back(name);
          }
          const std::string best = closestName(key, names);
          if (!best.empty()) message += "; did you mean \"" + best + "\"?";
          message += " (allowed: " + allowed + ")";
        }
        out.push_back({path, message});
      }
      path.pop_back();
    }
  } else if (value.is_array()) {
    for (std::size_t i = 0; i < value.size(); ++i) {
      path.push_back(std::to_string(i));
      if (const json* sub = childSchema(root, schema, path.back()); sub != nullptr) {
        unknownKeys(root, sub, value[i], path, out);
      }
      path.pop_back();
    }
  }
}

bool isPrefix(const std::vector<std::string>& prefix, const std::vector<std::string>& path) {
  return prefix.size() <= path.size() && std::equal(prefix.begin(), prefix.end(), path.begin());
}

void fill(const json& root, const json* schema, json& value) {
  schema = deref(root, schema);
  if (schema == nullptr || !value.is_object() || !hasKey(*schema, "properties")) return;
  const json& props = (*schema)["properties"];
  if (!props.is_object()) return;
  for (const auto& [key, sub_ref] : props.items()) {
    const json* sub = deref(root, &sub_ref);
    if (sub == nullptr || !sub->is_object()) continue;
    if (!value.contains(key)) {
      if (!sub->contains("default")) continue;
      value[key] = (*sub)["default"];
    }
    fill(root, sub, value[key]);
  }
}

}  // namespace

// Inside ParamSchema, `json` names the accessor, so the type is spelled out.
struct ParamSchema::Impl {
  nlohmann::json closed;  // json_ with unlisted keys forbidden; what is validated against
  valijson::Schema compiled;
};

ParamSchema::ParamSchema(nlohmann::json schema) : impl_(std::make_unique<Impl>()) {
  // Null, "" and {} all mean "no params"; a string is schema text.
  if (schema.is_string()) {
    const std::string text = schema.get<std::string>();
    if (text.empty()) {
      schema = nullptr;
    } else {
      try {
        schema = nlohmann::json::parse(text);
      } catch (const nlohmann::json::exception& e) {
        throw std::invalid_argument(std::string("params schema is not JSON: ") + e.what());
      }
    }
  }
  if (schema.is_null() || (schema.is_object() && schema.empty())) schema = noParamsSchema();
  if (!schema.is_object()) throw std::invalid_argument("a JSON Schema must be an object");
  json_ = std::move(schema);
  impl_->closed = json_;
  closeObjects(impl_->closed, true);
  // A root that says nothing about its keys takes none (the same rule as above).
  nlohmann::json& root = impl_->closed;
  if (!hasKey(root, "properties") && !hasKey(root, "additionalProperties") &&
      !hasKey(root, "patternProperties") && !hasKey(root, "$ref") && !hasKey(root, "allOf") &&
      !hasKey(root, "anyOf") && !hasKey(root, "oneOf")) {
    root["additionalProperties"] = false;
  }
  try {
    valijson::SchemaParser parser(valijson::SchemaParser::kDraft7);
    valijson::adapters::NlohmannJsonAdapter adapter(impl_->closed);
    parser.populateSchema(adapter, impl_->compiled);
  } catch (const std::exception& e) {
    throw std::invalid_argument(std::string("not a usable JSON Schema: ") + e.what());
  }
}

ParamSchema::~ParamSchema() = default;
ParamSchema::ParamSchema(ParamSchema&&) noexcept = default;
ParamSchema& ParamSchema::operator=(ParamSchema&&) noexcept = default;

std::vector<SchemaViolation> ParamSchema::validate(const nlohmann::json& value) const {
  const nlohmann::json& root = impl_->closed;
  valijson::ValidationResults results;
  try {
    valijson::Validator validator(valijson::Validator::kStrongTypes);
    valijson::adapters::NlohmannJsonAdapter target(value);
    validator.validate(impl_->compiled, target, &results);
  } catch (const std::exception& e) {
    // A pattern std::regex cannot compile, for one: the schema's fault, reported as such.
    return {{{}, std::string("the schema could not be applied: ") + e.what()}};
  }

  struct Raw {
    std::vector<std::string> path;
    std::string description;
  };
  std::vector<Raw> raw;
  for (const auto& error : results) {
    Raw r;
    // Context is {"<root>", "[stages]", "[2]", ...}.
    for (std::size_t i = 1; i < error.context.size(); ++i) {
      const std::string& c = error.context[i];
      r.path.push_back(
          c.size() >= 2 && c.front() == '[' && c.back() == ']' ? c.substr(1, c.size() - 2) : c);
    }
    r.description = error.description;
    // Unknown keys are found below, with better messages.
    if (startsWith(r.description, "Object contains a property that could not be validated")) {
      continue;
    }
    raw.push_back(std::move(r));
  }

  // A value of the wrong type fails its enum, bounds and so on as well: the
  // type is the one thing to say about it.
  std::vector<std::vector<std::string>> wrong_type;
  for (const auto& r : raw) {
    if (startsWith(r.description, "Value type not permitted")) wrong_type.push_back(r.path);
  }
  raw.erase(std::remove_if(raw.begin(), raw.end(),
                           [&](const Raw& r) {
                             return !startsWith(r.description, "Value type not permitted") &&
                                    !isWrapper(r.description) &&
                                    std::find(wrong_type.begin(), wrong_type.end(), r.path) !=
                                        wrong_type.end();
                           }),
            raw.end());

  std::vector<SchemaViolation> out;
  std::vector<std::string> path;
  unknownKeys(root, &root, value, path, out);
  for (const auto& r : raw) {
    if (isWrapper(r.description)) {
      const bool explained =
          std::any_of(raw.begin(), raw.end(),
                      [&](const Raw& other) {
                        return !isWrapper(other.description) && isPrefix(r.path, other.path);
                      }) ||
          std::any_of(out.begin(), out.end(),
                      [&](const SchemaViolation& o) { return isPrefix(r.path, o.path); });
      if (explained) continue;
    }
    SchemaViolation v{r.path,
                      readable(r.description, schemaAt(root, r.path), valueAt(value, r.path))};
    const bool seen = std::any_of(out.begin(), out.end(), [&](const SchemaViolation& o) {
      return o.path == v.path && o.message == v.message;
    });
    if (!seen) out.push_back(std::move(v));
  }
  // Most specific first; equally deep ones keep document order.
  std::stable_sort(out.begin(), out.end(), [](const SchemaViolation& a, const SchemaViolation& b) {
    return a.path.size() > b.path.size();
  });
  return out;
}

void ParamSchema::fillDefaults(nlohmann::json& value) const {
  if (value.is_null()) value = nlohmann::json::object();
  fill(impl_->closed, &impl_->closed, value);
}

}  // namespace strata::runtime
