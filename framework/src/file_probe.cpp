#include "file_probe.h"

#include <algorithm>
#include <cctype>
#include <fstream>
#include <vector>

#include "strata/error.h"

namespace strata::runtime {
namespace {

namespace fs = std::filesystem;

constexpr std::size_t kHeadBytes = 64 * 1024;
constexpr int kLinesLooked = 20;  // non-comment lines a line prefix may be found in

std::string lower(std::string s) {
  std::transform(s.begin(), s.end(), s.begin(),
                 [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  return s;
}

std::string readHead(const fs::path& file) {
  std::ifstream in(file, std::ios::binary);
  if (!in) throw InputError("cannot read " + file.string());
  std::string head(kHeadBytes, '\0');
  in.read(head.data(), static_cast<std::streamsize>(head.size()));
  head.resize(static_cast<std::size_t>(in.gcount()));
  return head;
}

// A line prefix matches a whole word: "ODOM 1 2" and "ODOM" match "ODOM", "ODOMETRY" does not.
bool linesStartWith(const std::string& head, const std::vector<std::string>& prefixes) {
  if (prefixes.empty() || head.find('\0') != std::string::npos) return false;  // not text
  std::size_t pos = 0;
  int looked = 0;
  while (pos < head.size() && looked < kLinesLooked) {
    std::size_t end = head.find('\n', pos);
    const bool last = end == std::string::npos;
    if (last) end = head.size();
    std::string_view line(head.data() + pos, end - pos);
    pos = end + 1;
    const std::size_t first = line.find_first_not_of(" \t\r");
    if (first == std::string_view::npos || line[first] == '#') continue;
    line.remove_prefix(first);
    if (last && head.size() == kHeadBytes) break;  // a line cut by the head's end
    ++looked;
    for (const auto& p : prefixes) {
      if (line.size() >= p.size() && line.compare(0, p.size(), p) == 0 &&
          (line.size() == p.size() || std::isspace(static_cast<unsigned char>(line[p.size()])))) {
        return true;
      }
    }
  }
  return false;
}

std::string describe(const FileProbe& p) {
  std::vector<std::string> parts;
  auto list = [](const std::vector<std::string>& v) {
    std::string out;
    for (const auto& s : v) out += (out.empty() ? "" : " ") + s;
    return out;
  };
  for (const auto& m : p.magic) {
    std::string printable;
    for (unsigned char c : m) printable += std::isprint(c) ? static_cast<char>(c) : '.';
    parts.push_back("files starting \"" + printable + "\"");
  }
  if (!p.line_prefixes.empty()) parts.push_back("text lines starting " + list(p.line_prefixes));
  if (!p.folder_entries.empty()) parts.push_back("folders holding " + list(p.folder_entries));
  if (!p.extensions.empty()) parts.push_back("files named *" + list(p.extensions));
  std::string out;
  for (const auto& s : parts) out += (out.empty() ? "" : "; ") + s;
  return out;
}

}  // namespace

int probeStrength(const FileProbe& probe, const fs::path& path, bool is_folder,
                  const std::string& head) {
  if (probe.param.empty()) return 0;
  if (is_folder) {
    for (const auto& e : probe.folder_entries) {
      std::error_code ec;
      if (fs::exists(path / e, ec)) return 2;
    }
    return 0;
  }
  for (const auto& m : probe.magic) {
    if (!m.empty() && head.compare(0, m.size(), m) == 0) return 3;
  }
  if (linesStartWith(head, probe.line_prefixes)) return 3;
  const std::string name = lower(path.filename().string());
  for (const auto& ext : probe.extensions) {
    const std::string e = lower(ext);
    if (!e.empty() && name.size() > e.size() && name.compare(name.size() - e.size(), e.size(), e) == 0) {
      return 1;
    }
  }
  return 0;
}

std::string detectDriver(const fs::path& path, const PluginRegistry& registry) {
  std::error_code ec;
  if (!fs::exists(path, ec)) throw InputError("cannot read " + path.string() + ": no such file");
  const bool folder = fs::is_directory(path, ec);
  const std::string head = folder ? std::string() : readHead(path);
  int best = 0;
  std::vector<std::string> winners;
  std::string known;
  for (const auto& type : registry.types()) {
    const StageType* t = registry.find(type);
    if (t == nullptr || t->spec.probe.param.empty()) continue;
    known += "\n  " + type + ": " + describe(t->spec.probe);
    const int s = probeStrength(t->spec.probe, path, folder, head);
    if (s == 0 || s < best) continue;
    if (s > best) winners.clear();
    best = s;
    winners.push_back(type);
  }
  if (winners.size() == 1) return winners.front();
  if (winners.empty()) {
    throw InputError(path.string() + ": no loaded driver recognises this " +
                     (folder ? "folder" : "file") + "; name one with --driver. The drivers read" +
                     (known.empty() ? std::string(" nothing (no driver plugin loaded)") : ":" + known));
  }
  std::string names;
  for (const auto& w : winners) names += (names.empty() ? "" : ", ") + w;
  throw InputError(path.string() + ": more than one driver recognises it (" + names +
                   "); name one with --driver");
}

}  // namespace strata::runtime
