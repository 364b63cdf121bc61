#pragma once
// "Did you mean …?" for mistyped names on the command line (docs/errors.md, section 1).
#include <cstddef>
#include <optional>
#include <string>
#include <vector>

namespace psmc::io {

/// Damerau–Levenshtein distance (optimal string alignment): insertions, deletions, substitutions
/// and transpositions of two adjacent characters, each costing 1.
std::size_t edit_distance(const std::string& a, const std::string& b);

/// The candidate closest to `word` by edit_distance, if it is within max(2, |word| / 3) (ties:
/// the first); nullopt when none is that close.
std::optional<std::string> closest_name(const std::string& word, const std::vector<std::string>& candidates);

}  // namespace psmc::io
