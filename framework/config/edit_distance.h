// Levenshtein distance, for "did you mean" suggestions (types, ports, params, stage ids).
#pragma once

#include <cstddef>
#include <string>

namespace strata::runtime {

// Insertions, deletions and substitutions cost 1.
std::size_t editDistance(const std::string& a, const std::string& b);

}  // namespace strata::runtime
