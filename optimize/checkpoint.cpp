#include "optimize/checkpoint.h"

#include <fcntl.h>
#include <unistd.h>

#include <array>
#include <cerrno>
#include <cinttypes>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <limits>
#include <sstream>
#include <stdexcept>

#include <nlohmann/json.hpp>

#include "optimize/files.h"

namespace cablepath {
namespace {

using nlohmann::json;
namespace fs = std::filesystem;

constexpr const char* kFormat = "cablepath-checkpoint-3";
// A record is well under 1 KiB plus its message; longer lines are not parsed at all.
constexpr size_t kMaxLine = 1 << 16;
constexpr size_t kMaxMessage = 4096;

// CRC-32 (IEEE 802.3, reflected, polynomial 0xEDB88320): detects every error of up to 32
// consecutive bits, so any single flipped byte of a line.
uint32_t Crc32(const std::string& s) {
  static const std::array<uint32_t, 256> table = [] {
    std::array<uint32_t, 256> t{};
    for (uint32_t i = 0; i < 256; ++i) {
      uint32_t c = i;
      for (int k = 0; k < 8; ++k) c = (c & 1) ? 0xEDB88320u ^ (c >> 1) : c >> 1;
      t[i] = c;
    }
    return t;
  }();
  uint32_t c = 0xFFFFFFFFu;
  for (unsigned char b : s) c = table[(c ^ b) & 0xFF] ^ (c >> 8);
  return c ^ 0xFFFFFFFFu;
}

std::string Hex64(uint64_t v) {
  char b[24];
  std::snprintf(b, sizeof b, "%016" PRIx64, v);
  return b;
}

std::string HexFloat(double v) {
  char b[40];
  std::snprintf(b, sizeof b, "%a", v);
  return b;
}

// The fields' text as checked: the study's fingerprint, then the line without its "crc".
std::string CrcOf(uint64_t fingerprint, const json& fields) {
  char b[12];
  std::snprintf(b, sizeof b, "%08" PRIx32,
                Crc32(Hex64(fingerprint) + "\n" + fields.dump(-1, ' ', false, json::error_handler_t::replace)));
  return b;
}

std::string Sealed(uint64_t fingerprint, json fields) {
  fields["crc"] = CrcOf(fingerprint, fields);
  return fields.dump(-1, ' ', false, json::error_handler_t::replace);
}

// Parses a line and checks its CRC; returns its fields without "crc", or null with `why`.
json Unseal(uint64_t fingerprint, const std::string& line, std::string* why) {
  if (line.size() > kMaxLine) {
    *why = "longer than " + std::to_string(kMaxLine) + " bytes";
    return nullptr;
  }
  json j = json::parse(line, nullptr, false);
  if (j.is_discarded() || !j.is_object()) {
    *why = "not a JSON object (cut short?)";
    return nullptr;
  }
  const auto crc = j.find("crc");
  if (crc == j.end() || !crc->is_string()) {
    *why = "no checksum";
    return nullptr;
  }
  const std::string expected = *crc;
  j.erase("crc");
  if (CrcOf(fingerprint, j) != expected) {
    *why = "checksum mismatch (a corrupt line, or one from another study's checkpoint)";
    return nullptr;
  }
  return j;
}

bool Int(const json& j, const char* key, int64_t lo, int64_t hi, int64_t* v) {
  const auto it = j.find(key);
  if (it == j.end() || !it->is_number_integer()) return false;
  const int64_t x = it->get<int64_t>();
  if (x < lo || x > hi) return false;
  *v = x;
  return true;
}

bool Double(const json& j, double* v) {
  if (!j.is_string()) return false;
  const std::string s = j;
  if (s.empty()) return false;
  char* end = nullptr;
  *v = std::strtod(s.c_str(), &end);
  return end == s.c_str() + s.size();
}

json ExtremeJson(const Extreme& e) { return json::array({HexFloat(e.value), HexFloat(e.time), e.index}); }

bool ParseExtreme(const json& j, const char* key, Extreme* e) {
  const auto it = j.find(key);
  if (it == j.end() || !it->is_array() || it->size() != 3) return false;
  int64_t index = 0;
  const json& a = *it;
  if (!Double(a[0], &e->value) || !Double(a[1], &e->time) || !a[2].is_number_integer()) return false;
  index = a[2].get<int64_t>();
  if (index < -1 || index > std::numeric_limits<int>::max()) return false;
  e->index = static_cast<int>(index);
  return true;
}

std::string HeaderLine(uint64_t fingerprint) {
  return Sealed(fingerprint, json{{"format", kFormat}, {"fingerprint", Hex64(fingerprint)}});
}

// The fingerprint a header line names, or false if it is no valid header.
bool HeaderFingerprint(const std::string& line, std::string* fingerprint_hex) {
  json j = json::parse(line, nullptr, false);
  if (j.is_discarded() || !j.is_object()) return false;
  const auto f = j.find("format"), p = j.find("fingerprint");
  if (f == j.end() || p == j.end() || !f->is_string() || !p->is_string() || *f != kFormat) return false;
  *fingerprint_hex = p->get<std::string>();
  return true;
}

std::vector<std::string> ReadLines(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw std::runtime_error("cannot read checkpoint '" + path + "': " + std::strerror(errno));
  std::vector<std::string> lines;
  for (std::string l; std::getline(in, l);) lines.push_back(l);
  if (in.bad()) throw std::runtime_error("cannot read checkpoint '" + path + "': " + std::strerror(errno));
  return lines;
}

}  // namespace

std::string Checkpoint::PathOf(const std::string& dir, const std::string& name) {
  return (fs::path(dir) / (name + ".ckpt")).string();
}

std::string Checkpoint::SealForTesting(uint64_t fingerprint, const std::string& json_object) {
  json j = json::parse(json_object, nullptr, false);
  if (j.is_discarded() || !j.is_object()) return "";
  j.erase("crc");
  return Sealed(fingerprint, j);
}

std::string Checkpoint::FormatRecord(uint64_t fingerprint, int64_t index, const RunRecord& r) {
  const std::string message = r.message.size() > kMaxMessage ? r.message.substr(0, kMaxMessage) : r.message;
  return Sealed(fingerprint, json{{"index", index},
                                  {"status", RunStatusName(r.status)},
                                  {"stopped_early", r.stopped_early},
                                  {"steps", static_cast<int64_t>(r.steps)},
                                  {"max_impulse", ExtremeJson(r.max_impulse)},
                                  {"max_stretch", ExtremeJson(r.max_stretch)},
                                  {"min_curvature", ExtremeJson(r.min_curvature)},
                                  {"settle_iterations", r.settle_iterations},
                                  {"settle_residual", HexFloat(r.settle_residual)},
                                  {"failed_contact_queries", r.failed_contact_queries},
                                  {"message", message}});
}

bool Checkpoint::ParseRecord(uint64_t fingerprint, const std::string& line, int64_t num_pvs, int64_t* index,
                             RunRecord* r, std::string* why) {
  const json j = Unseal(fingerprint, line, why);
  if (j.is_null()) return false;
  if (j.size() != 11 || !j.contains("index")) {
    *why = "not a record";
    return false;
  }
  auto bad = [&](const char* field) {
    *why = std::string("invalid field '") + field + "'";
    return false;
  };
  int64_t v = 0;
  if (!Int(j, "index", 0, num_pvs - 1, index)) return bad("index");
  const auto st = j.find("status");
  if (st == j.end() || !st->is_string() || !ParseRunStatus(st->get<std::string>(), &r->status)) return bad("status");
  const auto se = j.find("stopped_early");
  if (se == j.end() || !se->is_boolean()) return bad("stopped_early");
  r->stopped_early = se->get<bool>();
  if (!Int(j, "steps", 0, std::numeric_limits<int64_t>::max(), &v)) return bad("steps");
  r->steps = v;
  if (!ParseExtreme(j, "max_impulse", &r->max_impulse)) return bad("max_impulse");
  if (!ParseExtreme(j, "max_stretch", &r->max_stretch)) return bad("max_stretch");
  if (!ParseExtreme(j, "min_curvature", &r->min_curvature)) return bad("min_curvature");
  if (!Int(j, "settle_iterations", 0, std::numeric_limits<int>::max(), &v)) return bad("settle_iterations");
  r->settle_iterations = static_cast<int>(v);
  const auto sr = j.find("settle_residual");
  if (sr == j.end() || !Double(*sr, &r->settle_residual)) return bad("settle_residual");
  if (!Int(j, "failed_contact_queries", 0, std::numeric_limits<int64_t>::max(), &r->failed_contact_queries))
    return bad("failed_contact_queries");
  const auto m = j.find("message");
  if (m == j.end() || !m->is_string() || m->get_ref<const std::string&>().size() > kMaxMessage) return bad("message");
  r->message = m->get<std::string>();
  return true;
}

namespace {

// A `begin` line's PV index, or -1.
int64_t BeginIndex(uint64_t fingerprint, const std::string& line, int64_t num_pvs) {
  std::string why;
  const json j = Unseal(fingerprint, line, &why);
  int64_t index = -1;
  if (j.is_null() || j.size() != 1 || !Int(j, "begin", 0, num_pvs - 1, &index)) return -1;
  return index;
}

}  // namespace

std::string Checkpoint::SetAsideStale(const std::string& dir, const std::string& name, uint64_t fingerprint) {
  const std::string path = PathOf(dir, name);
  if (!fs::exists(path)) return "";
  const std::vector<std::string> lines = ReadLines(path);
  std::string header_fp;
  if (lines.empty() || !HeaderFingerprint(lines[0], &header_fp) || header_fp == Hex64(fingerprint)) return "";
  // Only an intact header (its checksum right for the fingerprint it names) is another study's;
  // a damaged one is the constructor's to report, its records checked one by one.
  uint64_t other = 0;
  const bool hex = header_fp.size() == 16 && header_fp.find_first_not_of("0123456789abcdef") == std::string::npos;
  if (hex) other = std::stoull(header_fp, nullptr, 16);
  if (!hex || lines[0] != HeaderLine(other)) return "";
  // Never over an earlier one (the same build's checkpoint set aside twice): numbered after it.
  std::string stale = path + "." + header_fp + ".stale";
  for (int n = 1; fs::exists(stale); ++n) stale = path + "." + header_fp + ".stale." + std::to_string(n);
  std::error_code ec;
  fs::rename(path, stale, ec);
  if (ec) throw std::runtime_error("cannot set aside checkpoint '" + path + "' as '" + stale + "': " + ec.message());
  return stale;
}

Checkpoint::Checkpoint(const std::string& dir, const std::string& name, uint64_t fingerprint, int64_t num_pvs)
    : path_(PathOf(dir, name)), fingerprint_(fingerprint) {
  std::error_code ec;
  fs::create_directories(dir, ec);
  if (ec) throw std::runtime_error("cannot create checkpoint folder '" + dir + "': " + ec.message());
  std::vector<std::string> kept;  // record lines, in index order
  if (fs::exists(path_)) {
    const std::vector<std::string> lines = ReadLines(path_);
    std::string header_fp;
    if (!lines.empty() && HeaderFingerprint(lines[0], &header_fp) && header_fp != Hex64(fingerprint))
      throw std::runtime_error("checkpoint '" + path_ +
                               "' was written for other inputs or another build "
                               "(fingerprint " +
                               header_fp + ", this study's is " + Hex64(fingerprint) +
                               "); remove it or choose another --out folder");
    if (lines.empty() || lines[0] != HeaderLine(fingerprint))
      warnings_.push_back("checkpoint '" + path_ + "': header missing or damaged; its records are checked one by one");
    std::map<int64_t, std::string> line_of;
    std::set<int64_t> conflicting;
    for (size_t n = lines.empty() ? 0 : 1; n < lines.size(); ++n) {
      const std::string& line = lines[n];
      if (line.empty()) continue;
      if (n == 0 && line == HeaderLine(fingerprint)) continue;
      if (BeginIndex(fingerprint, line, num_pvs) >= 0) continue;  // journal of an earlier run
      int64_t index = -1;
      RunRecord r;
      std::string why;
      if (!ParseRecord(fingerprint, line, num_pvs, &index, &r, &why)) {
        const bool last = n + 1 == lines.size();
        warnings_.push_back("checkpoint '" + path_ + "' line " + std::to_string(n + 1) + " dropped: " + why +
                            (last ? " (the last line: an interrupted write)" : "") + "; its PV is simulated again");
        continue;
      }
      const std::string canonical = FormatRecord(fingerprint, index, r);
      auto it = line_of.find(index);
      if (it != line_of.end() && it->second != canonical) conflicting.insert(index);
      line_of[index] = canonical;
      finished_[index] = r;
    }
    for (int64_t index : conflicting) {
      warnings_.push_back("checkpoint '" + path_ + "': PV " + std::to_string(index) +
                          " has two different records; both dropped, the PV is simulated again");
      finished_.erase(index);
      line_of.erase(index);
    }
    for (const auto& [index, line] : line_of) kept.push_back(line);
  }
  // Rewritten atomically: the header, then the records that passed (no garbage, no old journal).
  std::string text = HeaderLine(fingerprint) + "\n";
  for (const std::string& l : kept) text += l + "\n";
  WriteFileAtomically(path_, text);
  fd_ = ::open(path_.c_str(), O_WRONLY | O_APPEND | O_CLOEXEC);
  if (fd_ < 0) throw std::runtime_error("cannot write checkpoint '" + path_ + "': " + std::strerror(errno));
}

Checkpoint::~Checkpoint() {
  if (fd_ >= 0) ::close(fd_);
}

void Checkpoint::WriteLine(const std::string& line, bool sync) {
  const std::string text = line + "\n";
  WriteAll(fd_, text.data(), text.size(), path_);
  if (!sync) return;
  if (::fdatasync(fd_) != 0)
    throw std::runtime_error("cannot write checkpoint '" + path_ + "': " + std::strerror(errno));
  ++syncs_;
}

void Checkpoint::Sync() {
  // The flag is cleared before the sync: a write that ended before covers this sync; one after
  // sets it again.
  if (!unsynced_.exchange(false)) return;
  if (::fdatasync(fd_) != 0) {
    unsynced_ = true;
    throw std::runtime_error("cannot write checkpoint '" + path_ + "': " + std::strerror(errno));
  }
  ++syncs_;
}

// Not synced: the journal is read by the supervisor after its worker died, on the same running
// system, whose page cache has the line once write() returned. A power loss loses at most the
// marks of PVs that had not finished, which the rerun simulates anyway. (One fdatasync per PV
// less: 3-5 s of a 30 s study on one thread went waiting on them.)
void Checkpoint::Begin(int64_t index) { WriteLine(Sealed(fingerprint_, json{{"begin", index}}), false); }

void Checkpoint::Append(int64_t index, const RunRecord& r, bool sync) {
  WriteLine(FormatRecord(fingerprint_, index, r), sync);
  if (!sync) unsynced_ = true;  // after the write: Sync covers it
  finished_[index] = r;
}

Checkpoint::Contents Checkpoint::Inspect(const std::string& dir, const std::string& name, uint64_t fingerprint,
                                         int64_t num_pvs) {
  Contents c;
  const std::string path = PathOf(dir, name);
  if (!fs::exists(path)) return c;
  std::set<int64_t> begun;
  for (const std::string& line : ReadLines(path)) {
    const int64_t b = BeginIndex(fingerprint, line, num_pvs);
    if (b >= 0) {
      begun.insert(b);
      continue;
    }
    int64_t index = -1;
    RunRecord r;
    std::string why;
    if (ParseRecord(fingerprint, line, num_pvs, &index, &r, &why)) c.finished.insert(index);
  }
  for (int64_t b : begun)
    if (!c.finished.count(b)) c.in_flight.insert(b);
  return c;
}

}  // namespace cablepath
