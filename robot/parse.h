// cablepath robot: strict number parsing for the text inputs (CSV motions, scenario files, the
// command line): the whole string must be one number.
#pragma once

#include <exception>
#include <string>

namespace cablepath {

// Parses `s` as a double. Returns false if it is empty, has anything after the number, or is not
// a number; `*value` may then be NaN or infinite only if the text said so (callers check).
inline bool ParseWholeDouble(const std::string& s, double* value) {
  size_t used = 0;
  try {
    *value = std::stod(s, &used);
  } catch (const std::exception&) {
    return false;
  }
  return !s.empty() && used == s.size();
}

}  // namespace cablepath
