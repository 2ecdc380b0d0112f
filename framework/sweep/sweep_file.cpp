#include "sweep_file.h"

#include <fstream>
#include <map>
#include <set>
#include <sstream>

#include "param_schema.h"
#include "sweep_schema.h"
#include "yaml_json.h"

namespace strata::sweep {

using nlohmann::json;
using runtime::Diagnostic;
using runtime::PipelineError;
using runtime::YamlJson;

namespace {

const runtime::ParamSchema& sweepSchema() {
  static const runtime::ParamSchema schema(json::parse(strata_schemas::sweep_schema));
  return schema;
}

class Loader {
 public:
  Loader(const YamlJson& y, std::string file) : y_(y), file_(std::move(file)) {}

  SourceLocation at(const std::vector<std::string>& path) const {
    const runtime::YamlMark m = y_.locate(path);
    return {file_, m.line, m.column};
  }

  std::vector<Override> overrides(const std::vector<std::string>& path,
                                  std::vector<Diagnostic>& diags) const {
    std::vector<Override> out;
    const json* v = &y_.value;
    for (const auto& k : path) {
      if (v->is_object() && v->contains(k)) {
        v = &(*v)[k];
      } else if (v->is_array() && std::stoul(k) < v->size()) {
        v = &(*v)[std::stoul(k)];
      } else {
        return out;
      }
    }
    for (std::size_t i = 0; i < v->size(); ++i) {
      std::vector<std::string> item = path;
      item.push_back(std::to_string(i));
      const std::string text = (*v)[i].get<std::string>();
      try {
        Override o = runtime::parseOverride(text);
        o.where = at(item);
        out.push_back(std::move(o));
      } catch (const PipelineError& e) {
        diags.push_back({at(item), e.diagnostics().empty() ? std::string(e.what())
                                                           : e.diagnostics().front().message});
      }
    }
    return out;
  }

 private:
  const YamlJson& y_;
  std::string file_;
};

}  // namespace

SweepFile loadSweepFile(const std::filesystem::path& path) {
  const std::string name = path.string();
  std::ifstream in(path, std::ios::binary);
  if (!in || std::filesystem::is_directory(path)) {
    throw PipelineError({{SourceLocation{}, "cannot read sweep file " + name}});
  }
  std::ostringstream text;
  text << in.rdbuf();
  YamlJson y;
  try {
    y = runtime::parseYaml(text.str());
  } catch (const runtime::YamlSyntaxError& e) {
    throw PipelineError(
        {{SourceLocation{name, e.where.line, e.where.column}, "YAML syntax error: " + e.message}});
  }
  if (y.empty) throw PipelineError({{SourceLocation{name, 0, 0}, "empty sweep file"}});
  Loader l(y, name);
  std::vector<Diagnostic> diags;
  for (const auto& p : y.problems) diags.push_back({{name, p.where.line, p.where.column}, p.message});
  for (const auto& v : sweepSchema().validate(y.value)) {
    const bool unknown_key = v.message.rfind("unknown key", 0) == 0;
    std::string subject;
    const std::size_t n = unknown_key && !v.path.empty() ? v.path.size() - 1 : v.path.size();
    for (std::size_t i = 0; i < n; ++i) subject += (subject.empty() ? "" : ".") + v.path[i];
    diags.push_back({l.at(v.path), (subject.empty() ? "" : subject + ": ") + v.message});
  }
  if (!diags.empty()) throw PipelineError(std::move(diags));

  const json& j = y.value;
  SweepFile s;
  s.file = name;
  s.name = j["sweep"].get<std::string>();
  s.pipeline = j["pipeline"].get<std::string>();
  s.pipeline_where = l.at({"pipeline"});
  std::set<std::string> dataset_names;
  for (std::size_t i = 0; i < j["datasets"].size(); ++i) {
    const json& d = j["datasets"][i];
    const std::string idx = std::to_string(i);
    Dataset ds;
    ds.name = d["name"].get<std::string>();
    ds.where = l.at({"datasets", idx});
    ds.path = d.value("path", "");
    ds.scene = d.value("scene", "");
    if (ds.path.empty() == ds.scene.empty()) {
      diags.push_back({ds.where, "dataset '" + ds.name +
                                     "': give either path (a log or folder) or scene (rendered "
                                     "by strata sim), not " +
                                     (ds.path.empty() ? "neither" : "both")});
    }
    if (d.contains("seeds") && ds.scene.empty()) {
      diags.push_back({l.at({"datasets", idx, "seeds"}),
                       "dataset '" + ds.name + "': seeds are for a scene dataset"});
    }
    if (d.contains("sim_set") && ds.scene.empty()) {
      diags.push_back({l.at({"datasets", idx, "sim_set"}),
                       "dataset '" + ds.name + "': sim_set is for a scene dataset"});
    }
    if (d.contains("seeds")) {
      std::set<int> seen;
      for (const auto& seed : d["seeds"]) {
        if (!seen.insert(seed.get<int>()).second) {
          diags.push_back({l.at({"datasets", idx, "seeds"}),
                           "dataset '" + ds.name + "': seed " + seed.dump() + " twice"});
        }
        ds.seeds.push_back(seed.get<int>());
      }
    } else if (!ds.scene.empty()) {
      ds.seeds = {1};
    }
    if (d.contains("sim_set")) {
      for (const auto& x : d["sim_set"]) ds.sim_set.push_back(x.get<std::string>());
    }
    ds.set = l.overrides({"datasets", idx, "set"}, diags);
    if (!dataset_names.insert(ds.name).second) {
      diags.push_back({ds.where, "dataset name '" + ds.name + "' used twice"});
    }
    s.datasets.push_back(std::move(ds));
  }
  std::set<std::string> axis_names;
  for (std::size_t a = 0; a < j["axes"].size(); ++a) {
    const json& ax = j["axes"][a];
    const std::string ai = std::to_string(a);
    Axis axis;
    axis.name = ax["name"].get<std::string>();
    axis.where = l.at({"axes", ai});
    if (!axis_names.insert(axis.name).second) {
      diags.push_back({axis.where, "axis name '" + axis.name + "' used twice"});
    }
    std::set<std::string> variant_names;
    for (std::size_t v = 0; v < ax["variants"].size(); ++v) {
      const std::string vi = std::to_string(v);
      Variant var;
      var.name = ax["variants"][v]["name"].get<std::string>();
      var.where = l.at({"axes", ai, "variants", vi});
      var.set = l.overrides({"axes", ai, "variants", vi, "set"}, diags);
      if (!variant_names.insert(var.name).second) {
        diags.push_back({var.where, "axis '" + axis.name + "': variant name '" + var.name +
                                        "' used twice"});
      }
      axis.variants.push_back(std::move(var));
    }
    s.axes.push_back(std::move(axis));
  }

  const std::size_t n_axes = s.axes.size();
  const json points = j.value("points", json("all"));
  if (points.is_string() && points.get<std::string>() == "all") {
    std::vector<int> p(n_axes, 0);
    while (true) {
      s.points.push_back(p);
      int k = static_cast<int>(n_axes) - 1;
      while (k >= 0 && ++p[static_cast<std::size_t>(k)] ==
                           static_cast<int>(s.axes[static_cast<std::size_t>(k)].variants.size())) {
        p[static_cast<std::size_t>(k)] = 0;
        --k;
      }
      if (k < 0) break;
    }
  } else if (points.is_string()) {  // one_at_a_time
    s.points.push_back(std::vector<int>(n_axes, 0));
    for (std::size_t a = 0; a < n_axes; ++a) {
      for (std::size_t v = 1; v < s.axes[a].variants.size(); ++v) {
        std::vector<int> p(n_axes, 0);
        p[a] = static_cast<int>(v);
        s.points.push_back(p);
      }
    }
  } else {
    std::set<std::vector<int>> seen;
    for (std::size_t i = 0; i < points.size(); ++i) {
      std::vector<int> p(n_axes, 0);
      for (const auto& [axis, variant] : points[i].items()) {
        const std::vector<std::string> where = {"points", std::to_string(i), axis};
        std::size_t a = 0;
        while (a < n_axes && s.axes[a].name != axis) ++a;
        if (a == n_axes) {
          diags.push_back({l.at(where), "point " + std::to_string(i + 1) + ": no axis '" + axis + "'"});
          continue;
        }
        const auto& vs = s.axes[a].variants;
        std::size_t v = 0;
        while (v < vs.size() && vs[v].name != variant.get<std::string>()) ++v;
        if (v == vs.size()) {
          diags.push_back({l.at(where), "point " + std::to_string(i + 1) + ": axis '" + axis +
                                            "' has no variant '" + variant.get<std::string>() + "'"});
          continue;
        }
        p[a] = static_cast<int>(v);
      }
      if (!seen.insert(p).second) {
        diags.push_back({l.at({"points", std::to_string(i)}),
                         "point " + std::to_string(i + 1) + " is listed twice"});
      }
      s.points.push_back(p);
    }
  }
  if (!diags.empty()) throw PipelineError(std::move(diags));
  return s;
}

std::vector<Override> substituteData(const std::vector<Override>& set, const std::string& data) {
  std::vector<Override> out = set;
  for (auto& o : out) {
    for (std::size_t at = o.value.find("{data}"); at != std::string::npos;
         at = o.value.find("{data}", at + data.size())) {
      o.value.replace(at, 6, data);
    }
  }
  return out;
}

std::string pointName(const SweepFile& sweep, const std::vector<int>& point) {
  std::string out;
  for (std::size_t a = 0; a < sweep.axes.size(); ++a) {
    out += (out.empty() ? "" : ",") + sweep.axes[a].name + "=" +
           sweep.axes[a].variants[static_cast<std::size_t>(point[a])].name;
  }
  return out.empty() ? "base" : out;
}

}  // namespace strata::sweep
