// Levenshtein distance, for "did you mean" suggestions (types, ports, params, stage ids).
#pragma once

#include <cstddef>
#include <string>
#include <vector>

namespace strata::runtime {

// Insertions, deletions and substitutions cost 1.
std::size_t editDistance(const std::string& a, const std::string& b);

// The candidate closest to `name` if it is close enough to be a likely typo (an edit distance of
// at most max(2, |name| / 3), or one name starting with the other: "out" for "output"), else
// "". Ties go to the first candidate. Stage ids, ports and param keys all use this one rule.
std::string closestName(const std::string& name, const std::vector<std::string>& candidates);

}  // namespace strata::runtime
