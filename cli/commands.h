// cablepath cli: one function per sub-command; each returns the process exit code.
#pragma once

#include <string>
#include <vector>

namespace cablepath::cli {

int Cantilever(const std::vector<std::string>& args);

}  // namespace cablepath::cli
