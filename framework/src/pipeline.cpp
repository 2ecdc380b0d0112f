#include "pipeline.h"

#include <algorithm>
#include <cerrno>
#include <cstring>
#include <fstream>
#include <regex>
#include <set>
#include <sstream>

#include "param_schema.h"
#include "pipeline_schema.h"
#include "yaml_json.h"

namespace strata::runtime {

using nlohmann::json;

namespace {
namespace fs = std::filesystem;

const char kSetFile[] = "--set";

SourceLocation setLocation() { return {kSetFile, 0, 0}; }
bool fromSet(const SourceLocation& where) { return where.file == kSetFile; }

const ParamSchema& pipelineSchema() {
  static const ParamSchema schema(json::parse(strata_schemas::pipeline_schema));
  return schema;
}

std::vector<std::string> split(const std::string& s, char sep) {
  std::vector<std::string> out;
  std::string::size_type begin = 0;
  while (true) {
    const auto end = s.find(sep, begin);
    out.push_back(s.substr(begin, end == std::string::npos ? std::string::npos : end - begin));
    if (end == std::string::npos) return out;
    begin = end + 1;
  }
}

std::string join(const std::vector<std::string>& parts, const std::string& sep) {
  std::string out;
  for (std::size_t i = 0; i < parts.size(); ++i) out += (i > 0 ? sep : "") + parts[i];
  return out;
}

std::string unescapePointerToken(const std::string& token) {
  std::string out;
  for (std::size_t i = 0; i < token.size(); ++i) {
    if (token[i] == '~' && i + 1 < token.size()) {
      out += token[i + 1] == '1' ? '/' : '~';
      ++i;
    } else {
      out += token[i];
    }
  }
  return out;
}

bool isIndex(const std::string& token) {
  return !token.empty() && std::all_of(token.begin(), token.end(), ::isdigit);
}

// "stages[1].params.size", for messages about the pipeline file itself.
std::string readablePath(const std::vector<std::string>& path) {
  std::string out;
  for (const auto& token : path) {
    if (isIndex(token)) {
      out += "[" + token + "]";
    } else {
      out += (out.empty() ? "" : ".") + token;
    }
  }
  return out;
}

std::string didYouMean(const std::string& suggestion) {
  return suggestion.empty() ? "" : "; did you mean '" + suggestion + "'?";
}

// A param value as it would be written after `--set k=`.
std::string flagValue(const json& v) { return v.is_string() ? v.get<std::string>() : v.dump(); }

std::string describePorts(const std::vector<PortSpec>& ports) {
  std::vector<std::string> names;
  for (const auto& p : ports) names.push_back(p.name);
  return join(names, ", ");
}

int findPort(const std::vector<PortSpec>& ports, const std::string& name) {
  for (std::size_t i = 0; i < ports.size(); ++i) {
    if (ports[i].name == name) return static_cast<int>(i);
  }
  return -1;
}

// Records where each param (and each nested key, as "a.b" or "list.0") of
// stage `index` was written.
void collectParamMarks(const YamlJson& y, const std::string& file, std::size_t index,
                       StageDecl& decl) {
  const std::string prefix = "/stages/" + std::to_string(index) + "/params/";
  auto record = [&](const std::map<std::string, YamlMark>& marks) {
    for (auto it = marks.lower_bound(prefix); it != marks.end(); ++it) {
      if (it->first.compare(0, prefix.size(), prefix) != 0) break;
      std::vector<std::string> tokens = split(it->first.substr(prefix.size()), '/');
      for (auto& t : tokens) t = unescapePointerToken(t);
      const std::string key = join(tokens, ".");
      if (decl.params_where.count(key) == 0 && it->second.line != 0) {
        decl.params_where[key] = {file, it->second.line, it->second.column};
      }
    }
  };
  record(y.key_at);    // a member is where its key is
  record(y.value_at);  // an array item is where its value is
}

PipelineDoc buildDoc(const YamlJson& y, const std::string& file) {
  auto at = [&](const std::string& pointer, const std::map<std::string, YamlMark>& marks,
                const SourceLocation& fallback) {
    auto it = marks.find(pointer);
    if (it == marks.end() || it->second.line == 0) return fallback;
    return SourceLocation{file, it->second.line, it->second.column};
  };
  const json& v = y.value;
  PipelineDoc doc;
  doc.file = file;
  doc.name = v.at("pipeline").get<std::string>();
  doc.version = v.value("version", 1);
  const json& stages = v.at("stages");
  for (std::size_t i = 0; i < stages.size(); ++i) {
    const json& s = stages[i];
    const std::string base = "/stages/" + std::to_string(i);
    StageDecl decl;
    decl.id = s.at("id").get<std::string>();
    decl.type = s.at("type").get<std::string>();
    decl.where = at(base, y.value_at, SourceLocation{file, 0, 0});
    decl.type_where = at(base + "/type", y.value_at, decl.where);
    if (s.contains("params")) decl.params = s["params"];
    decl.params_block_where = at(base + "/params", y.value_at, decl.where);
    collectParamMarks(y, file, i, decl);
    if (s.contains("in")) {
      for (const auto& [port, ref] : s["in"].items()) {
        // The schema's pattern guarantees exactly one '.'.
        const std::string text = ref.get<std::string>();
        const auto dot = text.find('.');
        decl.in[port] = PortRef{text.substr(0, dot), text.substr(dot + 1)};
        decl.in_where[port] =
            at(jsonPointer({"stages", std::to_string(i), "in", port}), y.key_at, decl.where);
      }
    }
    doc.stages.push_back(std::move(decl));
  }
  return doc;
}

bool validSegment(const std::string& s) {
  return !s.empty() && std::all_of(s.begin(), s.end(), [](char c) {
    return std::isalnum(static_cast<unsigned char>(c)) || c == '_' || c == '-';
  });
}

std::string malformedMessage(const std::string& text) {
  return "malformed --set '" + text +
         "': expected stage.param=value, stage.param.sub=value or stage.type=TYPE";
}

// Applies one override to `doc`, or says why it cannot be.
void applyOverride(PipelineDoc& doc, const Override& ov, std::vector<Diagnostic>& diags) {
  const std::string flag = "--set " + ov.key + "=" + ov.value;
  // Where the override was written: a sweep file's line, else the command line.
  const SourceLocation here = ov.where.file.empty() ? setLocation() : ov.where;
  const std::vector<std::string> parts = split(ov.key, '.');
  if (parts.size() < 2 || !std::all_of(parts.begin(), parts.end(), validSegment)) {
    diags.push_back({here, malformedMessage(ov.key + "=" + ov.value)});
    return;
  }
  auto stage = std::find_if(doc.stages.begin(), doc.stages.end(),
                            [&](const StageDecl& s) { return s.id == parts[0]; });
  if (stage == doc.stages.end()) {
    std::vector<std::string> ids;
    for (const auto& s : doc.stages) ids.push_back(s.id);
    const std::string suggestion = closestName(parts[0], ids);
    diags.push_back({here, flag + ": no stage '" + parts[0] + "' in " + doc.file +
                                        (suggestion.empty() ? " (stages: " + join(ids, ", ") + ")"
                                                            : didYouMean(suggestion))});
    return;
  }
  if (parts.size() >= 2 && parts[1] == "in") {
    // Rewiring: ID.in.PORT=STAGE.PORT, checked afterwards like the file's wiring.
    static const std::regex kRef("^[A-Za-z_][A-Za-z0-9_]*\\.[A-Za-z_][A-Za-z0-9_]*$");
    if (parts.size() != 3) {
      diags.push_back({here, flag + ": rewire one input as " + parts[0] +
                                          ".in.PORT=STAGE.PORT"});
      return;
    }
    if (!std::regex_match(ov.value, kRef)) {
      diags.push_back({here, flag + ": an input is wired to STAGE.PORT, like log.scan"});
      return;
    }
    const auto dot = ov.value.find('.');
    stage->in[parts[2]] = PortRef{ov.value.substr(0, dot), ov.value.substr(dot + 1)};
    stage->in_where[parts[2]] = here;
    return;
  }

  json value;
  try {
    YamlJson parsed = parseYaml(ov.value);
    if (!parsed.problems.empty()) {
      diags.push_back({here, flag + ": " + parsed.problems.front().message});
      return;
    }
    value = std::move(parsed.value);
  } catch (const YamlSyntaxError& e) {
    diags.push_back({here, flag + ": the value is not valid YAML: " + e.message});
    return;
  }

  if (parts.size() == 2 && parts[1] == "type") {
    if (!value.is_string()) {
      diags.push_back({here, flag + ": a stage type must be text, like map.grid2d"});
      return;
    }
    stage->type = value.get<std::string>();
    stage->type_where = here;
    return;
  }

  // Walk to the parent of the target, creating maps on the way.
  json* node = &stage->params;
  std::string dotted;
  for (std::size_t i = 1; i + 1 < parts.size(); ++i) {
    dotted += (dotted.empty() ? "" : ".") + parts[i];
    json* child = nullptr;
    if (node->is_array()) {
      if (!isIndex(parts[i]) || std::stoul(parts[i]) >= node->size()) {
        diags.push_back({here, flag + ": '" + parts[i] +
                                            "' is not an index of a list of " +
                                            std::to_string(node->size()) + " items"});
        return;
      }
      child = &(*node)[std::stoul(parts[i])];
    } else {
      child = &(*node)[parts[i]];
    }
    if (child->is_null()) {
      *child = json::object();
      stage->params_where[dotted] = here;
    }
    if (!child->is_object() && !child->is_array()) {
      diags.push_back({here, flag + ": param '" + dotted + "' of stage '" + stage->id +
                                          "' is a " + child->type_name() +
                                          ", not a map, so it has no '" + parts[i + 1] + "'"});
      return;
    }
    node = child;
  }
  const std::string& last = parts.back();
  if (node->is_array()) {
    if (!isIndex(last) || std::stoul(last) >= node->size()) {
      diags.push_back({here, flag + ": '" + last + "' is not an index of param '" +
                                          dotted + "' (it has " + std::to_string(node->size()) +
                                          " items)"});
      return;
    }
    (*node)[std::stoul(last)] = std::move(value);
  } else {
    (*node)[last] = std::move(value);
  }
  // Everything at and under the target now comes from the flag.
  const std::string target = join(std::vector<std::string>(parts.begin() + 1, parts.end()), ".");
  for (auto it = stage->params_where.begin(); it != stage->params_where.end();) {
    const bool under =
        it->first == target || it->first.compare(0, target.size() + 1, target + ".") == 0;
    it = under ? stage->params_where.erase(it) : std::next(it);
  }
  stage->params_where[target] = here;
}

// The place a param violation at `path` (inside the params) points at, and the
// dotted key that place belongs to.
std::pair<SourceLocation, std::string> paramLocation(const StageDecl& decl,
                                                     const std::vector<std::string>& path) {
  for (std::size_t n = path.size(); n > 0; --n) {
    const std::string key = join(std::vector<std::string>(path.begin(), path.begin() + n), ".");
    if (auto it = decl.params_where.find(key); it != decl.params_where.end()) {
      return {it->second, key};
    }
  }
  return {decl.params_block_where, ""};
}

const json* paramAt(const json& params, const std::string& dotted) {
  const json* v = &params;
  for (const auto& token : split(dotted, '.')) {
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

std::string quoteDot(const std::string& s) {
  std::string out = "\"";
  for (char c : s) {
    if (c == '"' || c == '\\') out += '\\';
    if (c == '\n') {
      out += "\\n";
      continue;
    }
    out += c;
  }
  return out + "\"";
}

// Orders diagnostics of the pipeline file by position; --set ones (no
// position) come first, in the order the flags were given.
void sortDiagnostics(std::vector<Diagnostic>& diags) {
  std::stable_sort(diags.begin(), diags.end(), [](const Diagnostic& a, const Diagnostic& b) {
    const bool fa = !fromSet(a.where), fb = !fromSet(b.where);
    if (fa != fb) return fb;
    if (!fa) return false;
    if (a.where.line != b.where.line) return a.where.line < b.where.line;
    return a.where.column < b.where.column;
  });
}

}  // namespace

std::string SourceLocation::str() const {
  std::string out = file;
  if (line > 0) {
    out += ":" + std::to_string(line);
    if (column > 0) out += ":" + std::to_string(column);
  }
  return out;
}

std::string Diagnostic::str() const {
  const std::string at = where.str();
  return (at.empty() ? "" : at + ": ") + "error: " + message;
}

PipelineError::PipelineError(std::vector<Diagnostic> diagnostics)
    : std::runtime_error(diagnostics.empty() ? std::string("error: invalid pipeline")
                                             : diagnostics.front().str()),
      diagnostics_(std::move(diagnostics)) {}

Override parseOverride(const std::string& text) {
  const auto eq = text.find('=');
  if (eq == std::string::npos) throw PipelineError({{setLocation(), malformedMessage(text)}});
  Override ov{text.substr(0, eq), text.substr(eq + 1)};
  const std::vector<std::string> parts = split(ov.key, '.');
  if (parts.size() < 2 || !std::all_of(parts.begin(), parts.end(), validSegment)) {
    throw PipelineError({{setLocation(), malformedMessage(text)}});
  }
  return ov;
}

PipelineDoc loadPipelineFile(const fs::path& file, const std::vector<Override>& overrides) {
  const std::string name = file.string();
  auto unreadable = [&](int err) {
    // No position: the message names the file, which is all there is to say.
    return PipelineError({{SourceLocation{}, "cannot read " + name + ": " + std::strerror(err)}});
  };
  std::error_code ec;
  if (fs::is_directory(file, ec)) throw unreadable(EISDIR);
  errno = 0;
  std::ifstream in(file, std::ios::binary);
  if (!in) throw unreadable(errno != 0 ? errno : ENOENT);
  std::ostringstream text;
  text << in.rdbuf();
  if (in.bad()) throw unreadable(errno != 0 ? errno : EIO);
  return loadPipelineText(text.str(), name, overrides);
}

PipelineDoc loadPipelineText(const std::string& text, const std::string& name,
                             const std::vector<Override>& overrides) {
  auto at = [&](YamlMark m) { return SourceLocation{name, m.line, m.column}; };
  YamlJson y;
  try {
    y = parseYaml(text);
  } catch (const YamlSyntaxError& e) {
    throw PipelineError({{at(e.where), "YAML syntax error: " + e.message}});
  }
  if (y.empty) throw PipelineError({{SourceLocation{name, 0, 0}, "empty pipeline file"}});

  std::vector<Diagnostic> diags;
  for (const auto& p : y.problems) diags.push_back({at(p.where), p.message});
  for (const auto& v : pipelineSchema().validate(y.value)) {
    // An unknown key is named in the message: say whose key it is.
    const bool unknown_key = v.message.rfind("unknown key", 0) == 0;
    const std::string subject = readablePath(
        unknown_key ? std::vector<std::string>(v.path.begin(), v.path.end() - 1) : v.path);
    diags.push_back({at(y.locate(v.path)), (subject.empty() ? "" : subject + ": ") + v.message});
  }
  if (!diags.empty()) {
    sortDiagnostics(diags);
    throw PipelineError(std::move(diags));
  }

  PipelineDoc doc = buildDoc(y, name);
  for (const auto& ov : overrides) applyOverride(doc, ov, diags);
  if (!diags.empty()) throw PipelineError(std::move(diags));
  return doc;
}

ResolvedPipeline resolvePipeline(PipelineDoc doc, const PluginRegistry& registry) {
  std::vector<Diagnostic> diags;
  const std::size_t n = doc.stages.size();
  ResolvedPipeline out;
  out.types.assign(n, nullptr);

  // Ids first: wiring refers to stages by id (the first of duplicates wins).
  std::map<std::string, int> index_of;
  std::vector<std::string> ids;
  for (std::size_t i = 0; i < n; ++i) {
    const StageDecl& s = doc.stages[i];
    auto [it, inserted] = index_of.emplace(s.id, static_cast<int>(i));
    if (inserted) {
      ids.push_back(s.id);
    } else {
      const StageDecl& first = doc.stages[it->second];
      diags.push_back({s.where, "duplicate stage id '" + s.id + "' (first defined at line " +
                                    std::to_string(first.where.line) + ")"});
    }
  }

  // Types and params.
  for (std::size_t i = 0; i < n; ++i) {
    StageDecl& s = doc.stages[i];
    const std::string set_prefix =
        fromSet(s.type_where) ? "--set " + s.id + ".type=" + s.type + ": " : "";
    const StageType* type = registry.find(s.type);
    if (type == nullptr) {
      if (const RefusedLibrary* refused = registry.refusedFor(s.type)) {
        diags.push_back({s.type_where, set_prefix + "stage type '" + s.type +
                                           "' is in plugin library " + refused->file.string() +
                                           ", which was refused: " + refused->reason});
        continue;
      }
      const auto close = registry.closest(s.type, 1);
      diags.push_back({s.type_where, set_prefix + "unknown stage type '" + s.type + "'" +
                                         (close.empty() ? " (`strata plugins` lists the types)"
                                                        : didYouMean(close.front()))});
      continue;
    }
    out.types[i] = type;
    const std::size_t before_params = diags.size();
    for (const auto& v : type->schema->validate(s.params)) {
      const auto [where, key] = paramLocation(s, v.path);
      std::string subject;
      if (fromSet(where)) {
        const json* value = paramAt(s.params, key);
        subject = "--set " + s.id + "." + key + "=" + (value ? flagValue(*value) : "");
      } else {
        const bool unknown_key = v.message.rfind("unknown key", 0) == 0;
        const auto& p =
            unknown_key ? std::vector<std::string>(v.path.begin(), v.path.end() - 1) : v.path;
        subject = s.id + (p.empty() ? "" : "." + join(p, "."));
      }
      diags.push_back({where, subject + ": " + v.message});
    }
    type->schema->fillDefaults(s.params);
    if (type->has_check_params && diags.size() == before_params) {
      for (const auto& [key, message] : type->checkParams(s.params)) {
        if (key.empty()) {
          diags.push_back({s.where, "stage '" + s.id + "': " + message});
          continue;
        }
        const auto [where, found] = paramLocation(s, split(key, '.'));
        diags.push_back({where, s.id + "." + key + ": " + message});
      }
    }
  }

  // Wiring.
  std::vector<std::vector<std::pair<int, int>>> incoming(n);  // per stage: (from stage, edge)
  for (std::size_t i = 0; i < n; ++i) {
    const StageDecl& s = doc.stages[i];
    const StageType* type = out.types[i];
    for (const auto& [port, ref] : s.in) {
      const SourceLocation where = s.in_where.count(port) ? s.in_where.at(port) : s.where;
      // A wire from the command line is named by its flag; its messages are the file's.
      const std::string flag =
          fromSet(where) ? "--set " + s.id + ".in." + port + "=" + ref.stage + "." + ref.port + ": "
                         : "";
      const std::string wire = flag + "input '" + port + "' of stage '" + s.id + "': ";
      int to_port = -1;
      if (type != nullptr) {
        const auto& inputs = type->spec.inputs;
        to_port = findPort(inputs, port);
        if (to_port < 0) {
          std::vector<std::string> names;
          for (const auto& p : inputs) names.push_back(p.name);
          diags.push_back(
              {where, flag + "stage '" + s.id + "' (" + s.type + ") has no input port '" + port + "'" +
                          (inputs.empty() ? " (it has no inputs)"
                                          : didYouMean(closestName(port, names)) +
                                                " (inputs: " + describePorts(inputs) + ")")});
        }
      }
      auto up = index_of.find(ref.stage);
      if (up == index_of.end()) {
        diags.push_back({where, wire + "no stage '" + ref.stage + "' in the pipeline" +
                                    didYouMean(closestName(ref.stage, ids))});
        continue;
      }
      const int from = up->second;
      const StageType* up_type = out.types[from];
      if (up_type == nullptr) continue;  // already reported
      const auto& outputs = up_type->spec.outputs;
      const int from_port = findPort(outputs, ref.port);
      if (from_port < 0) {
        std::vector<std::string> names;
        for (const auto& p : outputs) names.push_back(p.name);
        diags.push_back(
            {where, wire + "stage '" + ref.stage + "' (" + up_type->spec.type +
                        ") has no output port '" + ref.port + "'" +
                        (outputs.empty() ? " (it has no outputs)"
                                         : didYouMean(closestName(ref.port, names)) +
                                               " (outputs: " + describePorts(outputs) + ")")});
        continue;
      }
      if (to_port < 0) continue;
      const std::string& expects = type->spec.inputs[to_port].type;
      const std::string& carries = outputs[from_port].type;
      if (expects != carries) {
        diags.push_back({where, flag + "stage '" + s.id + "': port " + port + " expects " + expects +
                                    " but " + ref.stage + "." + ref.port + " carries " + carries});
        continue;
      }
      incoming[i].push_back({from, static_cast<int>(out.edges.size())});
      out.edges.push_back({from, from_port, static_cast<int>(i), to_port});
    }
    if (type != nullptr) {
      for (const auto& p : type->spec.inputs) {
        if (p.required && s.in.count(p.name) == 0) {
          diags.push_back({s.where, "stage '" + s.id + "' (" + s.type + "): required input '" +
                                        p.name + "' (" + p.type + ") is not wired"});
        }
      }
    }
  }

  // Kahn's algorithm; among ready stages the earliest in the file goes first.
  std::vector<int> indegree(n, 0);
  for (const Edge& e : out.edges) ++indegree[e.to_stage];
  std::set<int> ready;
  for (std::size_t i = 0; i < n; ++i) {
    if (indegree[i] == 0) ready.insert(static_cast<int>(i));
  }
  std::vector<bool> placed(n, false);
  while (!ready.empty()) {
    const int s = *ready.begin();
    ready.erase(ready.begin());
    out.order.push_back(s);
    placed[s] = true;
    for (const Edge& e : out.edges) {
      if (e.from_stage == s && --indegree[e.to_stage] == 0) ready.insert(e.to_stage);
    }
  }
  // Every stage left over has an unplaced upstream stage, so walking upstream
  // from one must come back round: that loop is a cycle. Report each once.
  std::vector<bool> reported(n, false);
  for (std::size_t start = 0; start < n; ++start) {
    if (placed[start] || reported[start]) continue;
    std::vector<int> walk;
    std::vector<int> edge_into;  // edge_into[k]: the edge by which walk[k] is fed from walk[k+1]
    std::map<int, std::size_t> seen;
    int cur = static_cast<int>(start);
    while (seen.count(cur) == 0) {
      seen[cur] = walk.size();
      walk.push_back(cur);
      const auto& in = incoming[cur];
      const auto up = std::find_if(in.begin(), in.end(),
                                   [&](const std::pair<int, int>& p) { return !placed[p.first]; });
      edge_into.push_back(up->second);
      cur = up->first;
    }
    // walk[seen[cur]..] is the cycle, downstream to upstream.
    std::vector<int> cycle(walk.begin() + seen[cur], walk.end());
    std::vector<int> cycle_edges(edge_into.begin() + seen[cur], edge_into.end());
    const bool known = std::any_of(cycle.begin(), cycle.end(), [&](int s) { return reported[s]; });
    for (int s : walk) reported[s] = true;
    if (known) continue;
    // Say it in data-flow order, starting from the stage earliest in the file.
    std::reverse(cycle.begin(), cycle.end());
    std::reverse(cycle_edges.begin(), cycle_edges.end());
    const auto first = std::min_element(cycle.begin(), cycle.end()) - cycle.begin();
    std::rotate(cycle.begin(), cycle.begin() + first, cycle.end());
    std::rotate(cycle_edges.begin(), cycle_edges.begin() + first, cycle_edges.end());
    std::vector<std::string> names;
    for (int s : cycle) names.push_back(doc.stages[s].id);
    names.push_back(names.front());
    // Point at the wire that feeds the first stage from the last one.
    const Edge& closing = out.edges[cycle_edges.front()];
    const StageDecl& target = doc.stages[closing.to_stage];
    const std::string& port = out.types[closing.to_stage]->spec.inputs[closing.to_port].name;
    const SourceLocation where =
        target.in_where.count(port) ? target.in_where.at(port) : target.where;
    diags.push_back({where, "cycle: " + join(names, " -> ")});
  }

  if (!diags.empty()) {
    sortDiagnostics(diags);
    throw PipelineError(std::move(diags));
  }
  out.doc = std::move(doc);
  return out;
}

void loadStageLibraries(const ResolvedPipeline& pipeline) {
  std::vector<Diagnostic> diags;
  for (std::size_t i = 0; i < pipeline.types.size(); ++i) {
    const StageType* type = pipeline.types[i];
    if (type == nullptr || type->library == nullptr) continue;
    const std::string why = type->library->load();
    if (why.empty()) continue;
    const StageDecl& s = pipeline.doc.stages[i];
    diags.push_back({s.type_where, "stage '" + s.id + "' (" + s.type + "): plugin library " +
                                       type->library->file().string() +
                                       " cannot be loaded: " + why});
  }
  if (!diags.empty()) throw PipelineError(std::move(diags));
}

std::string toDot(const ResolvedPipeline& pipeline) {
  const auto& stages = pipeline.doc.stages;
  std::string out = "digraph " + quoteDot(pipeline.doc.name) + " {\n";
  out += "  rankdir=LR;\n  node [shape=box];\n";
  for (const auto& s : stages) {
    // "\n" inside a DOT label is a line break; quoteDot keeps the backslash.
    out += "  " + quoteDot(s.id) + " [label=" + quoteDot(s.id + "\n" + s.type) + "];\n";
  }
  for (const Edge& e : pipeline.edges) {
    const PortSpec& from = pipeline.types[e.from_stage]->spec.outputs[e.from_port];
    const PortSpec& to = pipeline.types[e.to_stage]->spec.inputs[e.to_port];
    out += "  " + quoteDot(stages[e.from_stage].id) + " -> " + quoteDot(stages[e.to_stage].id) +
           " [label=" + quoteDot(from.name + "\u2192" + to.name + " (" + from.type + ")") + "];\n";
  }
  return out + "}\n";
}

}  // namespace strata::runtime
