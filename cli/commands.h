// cablepath cli: one function per sub-command; each returns the process exit code and answers
// --help with its own usage.
#pragma once

#include <string>
#include <vector>

namespace cablepath::cli {

int Cantilever(const std::vector<std::string>& args);
int Calibrate(const std::vector<std::string>& args);
int CompareMarkers(const std::vector<std::string>& args);
int Fk(const std::vector<std::string>& args);
int MotionCsv(const std::vector<std::string>& args);
int Simulate(const std::vector<std::string>& args);
int Optimize(const std::vector<std::string>& args);
int View(const std::vector<std::string>& args);

}  // namespace cablepath::cli
