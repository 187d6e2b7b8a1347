#include "optimize/checkpoint.h"

#include <cinttypes>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <stdexcept>
#include <vector>

namespace cablepath {
namespace {

constexpr const char* kMagic = "cablepath-checkpoint-2";

std::string Clean(const std::string& s) {
  std::string out = s;
  for (char& c : out)
    if (c == ',' || c == '\n' || c == '\r') c = ' ';
  return out;
}

bool ParseLine(const std::string& line, int* index, RunRecord* r) {
  if (line.size() < 2 || line.compare(line.size() - 2, 2, ",#") != 0) return false;
  std::vector<std::string> f;
  std::stringstream ss(line.substr(0, line.size() - 2));
  std::string cell;
  while (std::getline(ss, cell, ',')) f.push_back(cell);
  if (f.size() != 17) return false;
  char* end = nullptr;
  auto num = [&](const std::string& s) { return std::strtod(s.c_str(), &end); };
  *index = std::atoi(f[0].c_str());
  r->status = static_cast<RunStatus>(std::atoi(f[1].c_str()));
  r->stopped_early = f[2] == "1";
  r->steps = std::strtoll(f[3].c_str(), nullptr, 10);
  r->max_impulse = {num(f[4]), num(f[5]), std::atoi(f[6].c_str())};
  r->max_stretch = {num(f[7]), num(f[8]), std::atoi(f[9].c_str())};
  r->min_curvature = {num(f[10]), num(f[11]), std::atoi(f[12].c_str())};
  r->settle_iterations = std::atoi(f[13].c_str());
  r->settle_residual = num(f[14]);
  r->message = f[15];
  return f[16] == "end";
}

}  // namespace

uint64_t Checkpoint::Fingerprint(const std::string& text) {
  uint64_t h = 1469598103934665603ull;  // FNV-1a 64
  for (unsigned char c : text) {
    h ^= c;
    h *= 1099511628211ull;
  }
  return h;
}

Checkpoint::Checkpoint(const std::string& dir, const std::string& name, uint64_t fingerprint) {
  std::filesystem::create_directories(dir);
  path_ = (std::filesystem::path(dir) / (name + ".ckpt")).string();
  char header[96];
  std::snprintf(header, sizeof header, "%s %016" PRIx64, kMagic, fingerprint);
  if (std::filesystem::exists(path_)) {
    std::ifstream in(path_);
    std::string line;
    std::getline(in, line);
    if (line != header)
      throw std::runtime_error("checkpoint '" + path_ + "' was written for another scenario or version (header '" +
                               line + "'); remove it or choose another --out folder");
    while (std::getline(in, line)) {
      int index = -1;
      RunRecord r;
      if (ParseLine(line, &index, &r) && index >= 0) finished_[index] = r;
    }
    file_ = std::fopen(path_.c_str(), "a");
  } else {
    file_ = std::fopen(path_.c_str(), "w");
    if (file_) {
      std::fprintf(file_, "%s\n", header);
      std::fflush(file_);
    }
  }
  if (!file_) throw std::runtime_error("checkpoint '" + path_ + "': cannot be written");
}

Checkpoint::~Checkpoint() {
  if (file_) std::fclose(file_);
}

void Checkpoint::Append(int index, const RunRecord& r) {
  // A line cut short by an interruption lacks the final ",#" and is ignored when read back; the
  // leading newline keeps such a fragment from joining the next record.
  std::fprintf(file_, "\n%d,%d,%d,%" PRId64 ",%a,%a,%d,%a,%a,%d,%a,%a,%d,%d,%a,%s,end,#", index,
               static_cast<int>(r.status), r.stopped_early ? 1 : 0, static_cast<int64_t>(r.steps),
               r.max_impulse.value, r.max_impulse.time, r.max_impulse.index, r.max_stretch.value,
               r.max_stretch.time, r.max_stretch.index, r.min_curvature.value, r.min_curvature.time,
               r.min_curvature.index, r.settle_iterations, r.settle_residual, Clean(r.message).c_str());
  std::fflush(file_);
  finished_[index] = r;
}

}  // namespace cablepath
