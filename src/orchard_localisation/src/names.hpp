// Small helpers on name lists shared by the core's data-file loaders (private header).
#pragma once

#include <algorithm>
#include <string>
#include <vector>

namespace orchard_localisation::names {

inline bool contains(const std::vector<std::string>& v, const std::string& s) {
  return std::find(v.begin(), v.end(), s) != v.end();
}

inline std::string joined(const std::vector<std::string>& v) {
  std::string out;
  for (const auto& s : v) out += (out.empty() ? "" : ", ") + s;
  return out;
}

}  // namespace orchard_localisation::names
