#include "edit_distance.h"

#include <algorithm>
#include <numeric>
#include <vector>

namespace strata::runtime {

std::size_t editDistance(const std::string& a, const std::string& b) {
  // Two-row Levenshtein: insertions, deletions and substitutions cost 1.
  std::vector<std::size_t> prev(b.size() + 1), cur(b.size() + 1);
  std::iota(prev.begin(), prev.end(), std::size_t{0});
  for (std::size_t i = 1; i <= a.size(); ++i) {
    cur[0] = i;
    for (std::size_t j = 1; j <= b.size(); ++j) {
      const std::size_t subst = prev[j - 1] + (a[i - 1] == b[j - 1] ? 0 : 1);
      cur[j] = std::min({prev[j] + 1, cur[j - 1] + 1, subst});
    }
    std::swap(prev, cur);
  }
  return prev[b.size()];
}

std::string closestName(const std::string& name, const std::vector<std::string>& candidates) {
  std::size_t best_distance = std::max<std::size_t>(2, name.size() / 3) + 1;
  std::string best;
  for (const auto& c : candidates) {
    const bool prefix = !name.empty() && !c.empty() &&
                        (c.compare(0, name.size(), name) == 0 || name.compare(0, c.size(), c) == 0);
    const std::size_t d = prefix ? 1 : editDistance(name, c);
    if (d < best_distance) {
      best_distance = d;
      best = c;
    }
  }
  return best;
}

}  // namespace strata::runtime
