// ParamSchema: validation in strict mode with readable messages and paths,
// unknown keys, and defaults.
#include "param_schema.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <stdexcept>

namespace strata::runtime {
namespace {

using nlohmann::json;
using ::testing::ElementsAre;
using ::testing::HasSubstr;
using ::testing::IsEmpty;
using ::testing::Not;
using ::testing::SizeIs;

// A stereo-matcher-like params schema: scalars with bounds and an enum, a
// nested object and an array.
const json kSchema = json::parse(R"json({
  "type": "object",
  "additionalProperties": false,
  "properties": {
    "block_size": {"type": "integer", "minimum": 1, "default": 15},
    "method": {"type": "string", "enum": ["bm", "sgbm"], "default": "bm"},
    "scale": {"type": "number", "exclusiveMinimum": 0},
    "path": {"type": "string"},
    "quantiles": {"type": "array", "items": {"type": "number"}, "maxItems": 2,
                  "default": [0.25, 0.75]},
    "filter": {
      "type": "object",
      "properties": {
        "min": {"type": "number", "default": 0.1},
        "max": {"type": "number"},
        "mode": {"$ref": "#/definitions/mode"}
      }
    },
    "limits": {"type": "object", "properties": {"low": {"type": "number", "default": -1}},
               "default": {}},
    "extra": {"type": "object"}
  },
  "definitions": {"mode": {"type": "string", "enum": ["soft", "hard"]}}
})json");

std::vector<std::string> messages(const std::vector<SchemaViolation>& vs) {
  std::vector<std::string> out;
  for (const auto& v : vs) out.push_back(v.message);
  return out;
}

TEST(ParamSchema, AcceptsValidValue) {
  const ParamSchema schema(kSchema);
  EXPECT_THAT(schema.validate(json::parse(R"({"block_size": 9, "method": "sgbm", "scale": 0.5,
      "quantiles": [0.1, 0.9], "filter": {"min": 0, "max": 3, "mode": "hard"}})")),
              IsEmpty());
  EXPECT_THAT(schema.validate(json::object()), IsEmpty());
}

TEST(ParamSchema, WrongTypeNamesExpectedAndGot) {
  const ParamSchema schema(kSchema);
  const auto vs = schema.validate(json{{"block_size", "abc"}});
  ASSERT_THAT(vs, SizeIs(1));
  EXPECT_THAT(vs[0].path, ElementsAre("block_size"));
  // Only the type is mentioned, not the minimum that a string cannot meet either.
  EXPECT_EQ(vs[0].message, "expected integer, got string \"abc\"");
}

TEST(ParamSchema, StrictTypesDoNotConvert) {
  const ParamSchema schema(kSchema);
  // A float is not an integer even when whole, and a number is not a string.
  EXPECT_EQ(messages(schema.validate(json{{"block_size", 5.0}})),
            std::vector<std::string>{"expected integer, got number 5.0"});
  EXPECT_EQ(messages(schema.validate(json{{"path", 5}})),
            std::vector<std::string>{"expected string, got integer 5"});
  EXPECT_EQ(messages(schema.validate(json{{"block_size", true}})),
            std::vector<std::string>{"expected integer, got boolean true"});
  // An integer is a number.
  EXPECT_THAT(schema.validate(json{{"scale", 2}}), IsEmpty());
}

TEST(ParamSchema, UnknownKeySuggestsAndListsAllowed) {
  const ParamSchema schema(kSchema);
  const auto vs = schema.validate(json{{"blok_size", 3}});
  ASSERT_THAT(vs, SizeIs(1));
  EXPECT_THAT(vs[0].path, ElementsAre("blok_size"));
  EXPECT_EQ(vs[0].message,
            "unknown key \"blok_size\"; did you mean \"block_size\"? (allowed: block_size, extra, "
            "filter, limits, method, path, quantiles, scale)");
}

TEST(ParamSchema, EveryUnknownKeyIsReported) {
  const ParamSchema schema(kSchema);
  const auto vs = schema.validate(json{{"zzz", 1}, {"yyy", 2}});
  ASSERT_THAT(vs, SizeIs(2));
  EXPECT_THAT(vs[0].message, HasSubstr("unknown key \"yyy\""));
  EXPECT_THAT(vs[1].message, HasSubstr("unknown key \"zzz\""));
  EXPECT_THAT(vs[0].message, Not(HasSubstr("did you mean")));
}

TEST(ParamSchema, ObjectsThatListPropertiesAreClosedByDefault) {
  // "filter" says nothing about additionalProperties: Strata still rejects unlisted keys.
  const ParamSchema schema(kSchema);
  const auto vs = schema.validate(json::parse(R"({"filter": {"maxx": 1}})"));
  ASSERT_THAT(vs, SizeIs(1));
  EXPECT_THAT(vs[0].path, ElementsAre("filter", "maxx"));
  EXPECT_THAT(vs[0].message, HasSubstr("did you mean \"max\"?"));
  // An object schema without properties is free-form.
  EXPECT_THAT(schema.validate(json::parse(R"({"extra": {"anything": [1]}})")), IsEmpty());
}

TEST(ParamSchema, EmptySchemaAcceptsOnlyEmptyObject) {
  for (const json& s : {json::object(), json(nullptr), json("")}) {
    const ParamSchema schema(s);
    EXPECT_THAT(schema.validate(json::object()), IsEmpty()) << s.dump();
    const auto vs = schema.validate(json{{"path", "x"}});
    ASSERT_THAT(vs, SizeIs(1)) << s.dump();
    EXPECT_EQ(vs[0].message, "unknown key \"path\" (no keys are allowed here)");
  }
}

TEST(ParamSchema, SchemaTextIsParsed) {
  const ParamSchema schema(json(R"({"type": "object", "properties": {"n": {"type": "integer"}}})"));
  EXPECT_THAT(schema.validate(json{{"n", 1}}), IsEmpty());
  EXPECT_THAT(schema.validate(json{{"n", "1"}}), SizeIs(1));
}

TEST(ParamSchema, BoundsAndEnumsSayWhatIsAllowed) {
  const ParamSchema schema(kSchema);
  EXPECT_EQ(messages(schema.validate(json{{"block_size", 0}})),
            std::vector<std::string>{"must be >= 1, got integer 0"});
  EXPECT_EQ(messages(schema.validate(json{{"scale", 0}})),
            std::vector<std::string>{"must be > 0, got integer 0"});
  EXPECT_EQ(messages(schema.validate(json{{"method", "census"}})),
            std::vector<std::string>{"expected one of \"bm\", \"sgbm\", got string \"census\""});
  EXPECT_EQ(messages(schema.validate(json{{"quantiles", {0.1, 0.2, 0.3}}})),
            std::vector<std::string>{"must have at most 2 items, got array [0.1, 0.2, 0.3]"});
}

TEST(ParamSchema, RequiredKeyIsNamed) {
  const ParamSchema schema(json::parse(
      R"({"type": "object", "required": ["path"], "properties": {"path": {"type": "string"}}})"));
  const auto vs = schema.validate(json::object());
  ASSERT_THAT(vs, SizeIs(1));
  EXPECT_THAT(vs[0].path, IsEmpty());
  EXPECT_EQ(vs[0].message, "missing required key \"path\"");
}

TEST(ParamSchema, NestedPathsPointAtTheValue) {
  const ParamSchema schema(kSchema);
  auto vs = schema.validate(json::parse(R"({"filter": {"max": "high"}})"));
  ASSERT_THAT(vs, SizeIs(1));
  EXPECT_THAT(vs[0].path, ElementsAre("filter", "max"));
  EXPECT_EQ(vs[0].message, "expected number, got string \"high\"");

  vs = schema.validate(json::parse(R"({"quantiles": [0.1, "a"]})"));
  ASSERT_THAT(vs, SizeIs(1));
  EXPECT_THAT(vs[0].path, ElementsAre("quantiles", "1"));
  EXPECT_EQ(vs[0].message, "expected number, got string \"a\"");

  // Through a $ref.
  vs = schema.validate(json::parse(R"({"filter": {"mode": "medium"}})"));
  ASSERT_THAT(vs, SizeIs(1));
  EXPECT_THAT(vs[0].path, ElementsAre("filter", "mode"));
  EXPECT_EQ(vs[0].message, "expected one of \"soft\", \"hard\", got string \"medium\"");
}

TEST(ParamSchema, AllProblemsReportedWithoutSummaries) {
  const ParamSchema schema(kSchema);
  const auto vs =
      schema.validate(json::parse(R"({"block_size": "x", "method": 1, "filter": {"max": []},
                                     "nope": 0})"));
  const auto ms = messages(vs);
  EXPECT_THAT(ms, SizeIs(4));
  for (const auto& m : ms) EXPECT_THAT(m, Not(HasSubstr("Failed to validate")));
  // Most specific first.
  EXPECT_THAT(vs[0].path, ElementsAre("filter", "max"));
}

TEST(ParamSchema, RootMustBeAnObject) {
  const ParamSchema schema(kSchema);
  const auto vs = schema.validate(json::array());
  ASSERT_THAT(vs, SizeIs(1));
  EXPECT_EQ(vs[0].message, "expected object, got array []");
}

TEST(ParamSchema, FillDefaultsAddsMissingOnly) {
  const ParamSchema schema(kSchema);
  json v = json::parse(R"({"block_size": 9, "filter": {"max": 2}})");
  schema.fillDefaults(v);
  EXPECT_EQ(v["block_size"], 9);  // present values stay
  EXPECT_EQ(v["method"], "bm");
  EXPECT_EQ(v["quantiles"], json({0.25, 0.75}));
  EXPECT_EQ(v["filter"], json::parse(R"({"min": 0.1, "max": 2})"));  // recursed: present
  EXPECT_EQ(v["limits"], json::parse(R"({"low": -1})"));             // recursed: defaulted
  EXPECT_FALSE(v.contains("scale"));                                 // no default
  EXPECT_FALSE(v.contains("extra"));
  // The filled value is still valid.
  EXPECT_THAT(schema.validate(v), IsEmpty());
}

TEST(ParamSchema, FillDefaultsDoesNotCreateObjectsWithoutDefault) {
  const ParamSchema schema(kSchema);
  json v = json::object();
  schema.fillDefaults(v);
  EXPECT_FALSE(v.contains("filter"));
  json none;  // null: no params at all
  schema.fillDefaults(none);
  EXPECT_EQ(none["block_size"], 15);
}

TEST(ParamSchema, RejectsUnusableSchemas) {
  EXPECT_THROW(ParamSchema(json::array()), std::invalid_argument);
  EXPECT_THROW(ParamSchema(json("{not json")), std::invalid_argument);
  EXPECT_THROW(ParamSchema(json::parse(R"({"properties": {"a": {"$ref": "other.json#/x"}}})")),
               std::invalid_argument);
}

TEST(ParamSchema, KeepsTheSchemaJson) {
  ParamSchema schema(kSchema);
  EXPECT_EQ(schema.json()["properties"]["block_size"]["default"], 15);
  // Moving keeps it usable.
  ParamSchema moved(std::move(schema));
  EXPECT_THAT(moved.validate(json{{"block_size", "x"}}), SizeIs(1));
}

}  // namespace
}  // namespace strata::runtime
