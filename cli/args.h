// cablepath cli: a small, strict command-line option reader. Every option must be known; each
// error names the option and the offending value.
#pragma once

#include <cmath>
#include <map>
#include <set>
#include <stdexcept>
#include <string>
#include <vector>

#include "robot/parse.h"

namespace cablepath::cli {

class Args {
 public:
  // argv after the command name. `flags` take no value; `options` take one.
  Args(const std::vector<std::string>& argv, const std::set<std::string>& options,
       const std::set<std::string>& flags) {
    for (size_t i = 0; i < argv.size(); ++i) {
      const std::string& a = argv[i];
      if (a.rfind("--", 0) == 0) {
        std::string key = a, value;
        const size_t eq = a.find('=');
        if (eq != std::string::npos) {
          key = a.substr(0, eq);
          value = a.substr(eq + 1);
        }
        if (flags.count(key)) {
          flags_.insert(key);
        } else if (options.count(key)) {
          if (eq == std::string::npos) {
            if (i + 1 >= argv.size()) throw std::invalid_argument("option " + key + " needs a value");
            value = argv[++i];
          }
          values_[key] = value;
        } else {
          throw std::invalid_argument("unknown option " + key);
        }
      } else {
        positional_.push_back(a);
      }
    }
  }
  bool Flag(const std::string& k) const { return flags_.count(k) > 0; }
  bool Has(const std::string& k) const { return values_.count(k) > 0; }
  std::string String(const std::string& k, const std::string& def = "") const {
    auto it = values_.find(k);
    return it == values_.end() ? def : it->second;
  }
  double Number(const std::string& k, double def) const {
    auto it = values_.find(k);
    if (it == values_.end()) return def;
    return ParseNumber(k, it->second);
  }
  double RequiredNumber(const std::string& k) const {
    if (!Has(k)) throw std::invalid_argument("missing required option " + k);
    return Number(k, 0.0);
  }
  const std::vector<std::string>& positional() const { return positional_; }

  static double ParseNumber(const std::string& k, const std::string& s) {
    double v = 0;
    if (!ParseWholeDouble(s, &v) || !std::isfinite(v))
      throw std::invalid_argument("option " + k + ": not a finite number: '" + s + "'");
    return v;
  }

 private:
  std::map<std::string, std::string> values_;
  std::set<std::string> flags_;
  std::vector<std::string> positional_;
};

}  // namespace cablepath::cli
