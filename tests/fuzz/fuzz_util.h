// Shared by the fuzz targets: the input written to a file in a private temporary folder (the
// loaders read paths), and the rule that every error must be a std::exception.
#pragma once

#include <unistd.h>

#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <string>

namespace cablepath::fuzz {

inline std::string Folder() {
  static const std::string dir = [] {
    const auto d = std::filesystem::temp_directory_path() / ("cablepath-fuzz-" + std::to_string(::getpid()));
    std::filesystem::create_directories(d);
    return d.string();
  }();
  return dir;
}

inline std::string WriteInput(const uint8_t* data, size_t size, const std::string& name) {
  const std::string path = Folder() + "/" + name;
  std::FILE* f = std::fopen(path.c_str(), "wb");
  if (f) {
    std::fwrite(data, 1, size, f);
    std::fclose(f);
  }
  return path;
}

}  // namespace cablepath::fuzz
