// Checkpoints that can be trusted: every record checks itself (CRC-32 over its fields and the
// study's fingerprint); a corrupt, foreign or cut-short line is dropped with a warning, never
// used; a checkpoint of other inputs or another build is refused; the journal of PVs in flight.
#include <gtest/gtest.h>

#include <unistd.h>

#include <atomic>
#include <chrono>
#include <mutex>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <thread>

#include "optimize/checkpoint.h"
#include "optimize/journal.h"
#include "tests/optimize/file_size_limit.h"

namespace cablepath {
namespace {

namespace fs = std::filesystem;
constexpr uint64_t kFingerprint = 0x1234abcd5678ef90ull;

fs::path TempDir(const std::string& name) {
  const fs::path d = fs::temp_directory_path() / ("cablepath-ckpt-" + name + "-" + std::to_string(::getpid()));
  fs::remove_all(d);
  return d;
}

RunRecord Sample(int seed) {
  RunRecord r;
  r.status = seed % 2 ? RunStatus::kOk : RunStatus::kNotSettled;
  r.message = seed % 2 ? "" : "start state not settled: \"quoted\", comma\nnewline";
  r.max_impulse = {0.1 * seed + 1e-17, 0.25 * seed, seed};
  r.max_stretch = {1.0 + 1.0 / 3.0 * seed, 0.5, 3};
  r.min_curvature = {seed ? 0.01 * seed : INFINITY, -1.0, -1};
  r.steps = 1000 + seed;
  r.stopped_early = seed % 3 == 0;
  r.settle_iterations = 7 * seed;
  r.settle_residual = std::ldexp(1.0, -40) * seed;
  r.failed_contact_queries = seed % 5 == 4 ? 2 : 0;
  return r;
}

void ExpectSame(const RunRecord& a, const RunRecord& b) {
  EXPECT_EQ(a.status, b.status);
  EXPECT_EQ(a.message, b.message);
  for (const auto& [x, y] : {std::pair{a.max_impulse, b.max_impulse}, std::pair{a.max_stretch, b.max_stretch},
                             std::pair{a.min_curvature, b.min_curvature}}) {
    EXPECT_EQ(std::memcmp(&x.value, &y.value, sizeof(double)), 0);  // bit for bit
    EXPECT_EQ(std::memcmp(&x.time, &y.time, sizeof(double)), 0);
    EXPECT_EQ(x.index, y.index);
  }
  EXPECT_EQ(a.steps, b.steps);
  EXPECT_EQ(a.stopped_early, b.stopped_early);
  EXPECT_EQ(a.settle_iterations, b.settle_iterations);
  EXPECT_EQ(std::memcmp(&a.settle_residual, &b.settle_residual, sizeof(double)), 0);
  EXPECT_EQ(a.failed_contact_queries, b.failed_contact_queries);
}

std::vector<std::string> Lines(const fs::path& p) {
  std::ifstream in(p);
  std::vector<std::string> out;
  for (std::string l; std::getline(in, l);) out.push_back(l);
  return out;
}

void WriteLines(const fs::path& p, const std::vector<std::string>& lines) {
  std::ofstream out(p, std::ios::trunc);
  for (const auto& l : lines) out << l << "\n";
}

TEST(Checkpoint, RecordsReadBackBitForBit) {
  const fs::path dir = TempDir("roundtrip");
  {
    Checkpoint c(dir.string(), "m.C3", kFingerprint, 10);
    for (int i = 0; i < 10; ++i) c.Append(i, Sample(i));
  }
  Checkpoint c(dir.string(), "m.C3", kFingerprint, 10);
  EXPECT_TRUE(c.warnings().empty());
  ASSERT_EQ(c.finished().size(), 10u);
  for (int i = 0; i < 10; ++i) ExpectSame(c.finished().at(i), Sample(i));
  fs::remove_all(dir);
}

// Records appended unsynced are in the file at once (another reader sees them: what the
// supervisor and a rerun read after a crash) and one Sync syncs them all; Sync without unsynced
// records does nothing, and a synced Append syncs at once. Sync may run on another thread beside
// the appends: every record it leaves is synced by the next.
TEST(Checkpoint, UnsyncedRecordsAreWrittenAtOnceAndSyncedTogether) {
  const fs::path dir = TempDir("sync");
  {
    Checkpoint c(dir.string(), "m.C3", kFingerprint, 400);
    EXPECT_FALSE(c.unsynced());
    for (int i = 0; i < 5; ++i) c.Append(i, Sample(i), false);
    EXPECT_TRUE(c.unsynced());
    EXPECT_EQ(c.syncs(), 0);
    Checkpoint::Contents seen = Checkpoint::Inspect(dir.string(), "m.C3", kFingerprint, 400);
    EXPECT_EQ(seen.finished.size(), 5u);
    c.Sync();
    EXPECT_FALSE(c.unsynced());
    EXPECT_EQ(c.syncs(), 1);
    c.Sync();
    EXPECT_EQ(c.syncs(), 1);
    c.Append(5, Sample(5));
    EXPECT_EQ(c.syncs(), 2);
    EXPECT_FALSE(c.unsynced());
    std::atomic<bool> stop{false};
    std::thread syncer([&] {
      while (!stop) c.Sync();
    });
    for (int i = 6; i < 400; ++i) c.Append(i, Sample(i % 10), false);
    stop = true;
    syncer.join();
    c.Sync();
    EXPECT_FALSE(c.unsynced());
  }
  Checkpoint c(dir.string(), "m.C3", kFingerprint, 400);
  EXPECT_TRUE(c.warnings().empty());
  ASSERT_EQ(c.finished().size(), 400u);
  for (int i = 0; i < 400; ++i) ExpectSame(c.finished().at(i), Sample(i < 6 ? i : i % 10));
  fs::remove_all(dir);
}

TEST(Checkpoint, EveryChangedByteOfARecordIsDetected) {
  const std::string line = Checkpoint::FormatRecord(kFingerprint, 3, Sample(3));
  int64_t index = 0;
  RunRecord r;
  std::string why;
  ASSERT_TRUE(Checkpoint::ParseRecord(kFingerprint, line, 10, &index, &r, &why)) << why;
  for (size_t i = 0; i < line.size(); ++i)
    for (unsigned char flip : {0x01, 0x10, 0x20}) {
      std::string bad = line;
      bad[i] = static_cast<char>(static_cast<unsigned char>(bad[i]) ^ flip);
      EXPECT_FALSE(Checkpoint::ParseRecord(kFingerprint, bad, 10, &index, &r, &why))
          << "byte " << i << " ^ " << int(flip) << " accepted: " << bad;
    }
  // Cut short anywhere.
  for (size_t n = 0; n < line.size(); ++n)
    EXPECT_FALSE(Checkpoint::ParseRecord(kFingerprint, line.substr(0, n), 10, &index, &r, &why)) << n;
}

TEST(Checkpoint, ForeignAndOutOfRangeRecordsAreRejected) {
  int64_t index = 0;
  RunRecord r;
  std::string why;
  // A record of another study's checkpoint (another fingerprint) fails the check.
  EXPECT_FALSE(Checkpoint::ParseRecord(kFingerprint, Checkpoint::FormatRecord(kFingerprint + 1, 3, Sample(3)), 10,
                                       &index, &r, &why));
  EXPECT_NE(why.find("checksum"), std::string::npos) << why;
  // A correctly sealed record whose index is outside the segment's PVs.
  EXPECT_FALSE(Checkpoint::ParseRecord(kFingerprint, Checkpoint::FormatRecord(kFingerprint, 10, Sample(3)), 10, &index,
                                       &r, &why));
  EXPECT_NE(why.find("index"), std::string::npos) << why;
  EXPECT_FALSE(Checkpoint::ParseRecord(kFingerprint, Checkpoint::FormatRecord(kFingerprint, -1, Sample(3)), 10, &index,
                                       &r, &why));
}

TEST(Checkpoint, DamagedLinesAreDroppedWithAWarningAndTheRestKept) {
  const fs::path dir = TempDir("damaged");
  {
    Checkpoint c(dir.string(), "m.C3", kFingerprint, 10);
    for (int i = 0; i < 6; ++i) c.Append(i, Sample(i));
  }
  const fs::path file = Checkpoint::PathOf(dir.string(), "m.C3");
  std::vector<std::string> lines = Lines(file);
  ASSERT_EQ(lines.size(), 7u);
  // Line 2 (PV 1): a digit of the stretch changed; line 3 (PV 2): its index changed to 5's;
  // line 4 (PV 3): a status outside the enum; then a foreign record and half a line.
  lines[2].replace(lines[2].find("\"max_stretch\":[\"0x1.") + 20, 1, "f");
  lines[3].replace(lines[3].find("\"index\":2"), 9, "\"index\":5");
  lines[4].replace(lines[4].find("\"status\":\"ok\""), 13, "\"status\":\"okk\"");
  lines.push_back(Checkpoint::FormatRecord(kFingerprint ^ 1, 7, Sample(7)));
  lines.push_back(Checkpoint::FormatRecord(kFingerprint, 8, Sample(8)).substr(0, 40));
  WriteLines(file, lines);
  Checkpoint c(dir.string(), "m.C3", kFingerprint, 10);
  EXPECT_EQ(c.warnings().size(), 5u);
  std::set<int64_t> got;
  for (const auto& [i, r] : c.finished()) got.insert(i);
  EXPECT_EQ(got, (std::set<int64_t>{0, 4, 5}));
  ExpectSame(c.finished().at(5), Sample(5));  // not overwritten by PV 2's record claiming index 5
  // The file was rewritten with only what passed.
  EXPECT_EQ(Lines(file).size(), 4u);
  fs::remove_all(dir);
}

TEST(Checkpoint, TwoDifferentRecordsOfOnePvAreBothDropped) {
  const fs::path dir = TempDir("conflict");
  {
    Checkpoint c(dir.string(), "x", kFingerprint, 10);
    c.Append(4, Sample(4));
    c.Append(4, Sample(5));
    c.Append(6, Sample(6));
    c.Append(6, Sample(6));  // the same record twice is one record
  }
  Checkpoint c(dir.string(), "x", kFingerprint, 10);
  EXPECT_EQ(c.finished().count(4), 0u);
  EXPECT_EQ(c.finished().count(6), 1u);
  EXPECT_EQ(c.warnings().size(), 1u);
  fs::remove_all(dir);
}

TEST(Checkpoint, OtherInputsOrBuildRefusedAndAnEmptyFileRecovered) {
  const fs::path dir = TempDir("header");
  { Checkpoint c(dir.string(), "x", kFingerprint, 10); }
  try {
    Checkpoint c(dir.string(), "x", kFingerprint + 1, 10);
    ADD_FAILURE() << "a checkpoint of another fingerprint was opened";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("other inputs or another build"), std::string::npos) << e.what();
  }
  // A 0-byte checkpoint (a full disk when it was created) is started again, with a warning.
  std::ofstream(Checkpoint::PathOf(dir.string(), "x"), std::ios::trunc);
  Checkpoint c(dir.string(), "x", kFingerprint, 10);
  EXPECT_TRUE(c.finished().empty());
  EXPECT_EQ(c.warnings().size(), 1u);
  c.Append(2, Sample(2));
  EXPECT_EQ(Lines(Checkpoint::PathOf(dir.string(), "x")).size(), 2u);
  fs::remove_all(dir);
}

TEST(Checkpoint, JournalNamesThePvsInFlight) {
  const fs::path dir = TempDir("journal");
  {
    Checkpoint c(dir.string(), "x", kFingerprint, 10);
    c.Begin(1);
    c.Begin(2);
    c.Append(1, Sample(1));
    c.Begin(3);
  }
  const Checkpoint::Contents k = Checkpoint::Inspect(dir.string(), "x", kFingerprint, 10);
  EXPECT_EQ(k.finished, (std::set<int64_t>{1}));
  EXPECT_EQ(k.in_flight, (std::set<int64_t>{2, 3}));
  // Opening it again (a new run) clears the old journal; the records stay.
  { Checkpoint c(dir.string(), "x", kFingerprint, 10); }
  const Checkpoint::Contents after = Checkpoint::Inspect(dir.string(), "x", kFingerprint, 10);
  EXPECT_TRUE(after.in_flight.empty());
  EXPECT_EQ(after.finished, (std::set<int64_t>{1}));
  fs::remove_all(dir);
}

// The fuzzer's seed checkpoint was written by an independent implementation of the format
// (Python's json and zlib.crc32, fingerprint 0123456789abcdef): the reader accepts every line of
// it, and a record formatted here is byte for byte the line there.
TEST(Checkpoint, ReadsTheFormatAsWrittenIndependently) {
  constexpr uint64_t kSeedFingerprint = 0x0123456789abcdefull;
  const std::string dir = std::string(CABLEPATH_SOURCE_DIR) + "/tests/fuzz/checkpoint";
  const Checkpoint::Contents c = Checkpoint::Inspect(dir, "segment", kSeedFingerprint, 1000);
  EXPECT_EQ(c.finished, (std::set<int64_t>{0, 1, 2, 3, 4, 5}));
  EXPECT_TRUE(c.in_flight.empty());  // PV 4 was begun, then finished
  const std::vector<std::string> lines = Lines(fs::path(dir) / "segment.ckpt");
  ASSERT_EQ(lines.size(), 8u);
  int64_t index = -1;
  RunRecord r;
  std::string why;
  ASSERT_TRUE(Checkpoint::ParseRecord(kSeedFingerprint, lines[1], 1000, &index, &r, &why)) << why;
  EXPECT_EQ(index, 0);
  EXPECT_EQ(r.max_impulse.value, 0.1875);
  EXPECT_EQ(r.max_stretch.value, 1.04);
  EXPECT_EQ(Checkpoint::FormatRecord(kSeedFingerprint, index, r), lines[1]);
  ASSERT_TRUE(Checkpoint::ParseRecord(kSeedFingerprint, lines[5], 1000, &index, &r, &why)) << why;
  EXPECT_EQ(r.status, RunStatus::kCrashed);
  EXPECT_EQ(r.message, "why, \"quoted\" \u00e9");
  EXPECT_TRUE(std::isinf(r.min_curvature.value));
}

// A test's folder, removed when the test ends, also where an assertion ends it early.
struct RemovedAtEnd {
  fs::path dir;
  ~RemovedAtEnd() { fs::remove_all(dir); }
};

// The optimizer's journal of a motion's PVs (PvJournal): records finished on two threads (calls
// serialised, as the pool does) are all in their checkpoints, bit for bit, and the journal's own
// thread syncs them without a Flush, one fdatasync for many records.
TEST(Journal, RecordsFromTwoThreadsReachTheirCheckpointsAndAreSyncedWithoutAFlush) {
  const fs::path dir = TempDir("journal");
  const RemovedAtEnd cleanup{dir};
  const std::vector<CheckpointId> ids{{"m.C3", kFingerprint, 300}, {"m.C4", kFingerprint + 1, 300}};
  constexpr int kPerPart = 200;
  {
    PvJournal journal(ids, dir.string());
    ASSERT_TRUE(journal.on());
    std::mutex calls;
    auto finish = [&](int part) {
      for (int i = 0; i < kPerPart; ++i) {
        {
          std::lock_guard<std::mutex> lock(calls);
          journal.Begin(part, i);
        }
        std::lock_guard<std::mutex> lock(calls);
        journal.Finish(part, i, Sample(i + part));
      }
    };
    std::thread other(finish, 1);
    finish(0);
    other.join();
    EXPECT_FALSE(journal.failed());
    EXPECT_NO_THROW(journal.Rethrow());
    // The journal's thread syncs every PvJournal::kSyncDelay: within seconds, with no Flush.
    const auto until = std::chrono::steady_clock::now() + std::chrono::seconds(20);
    while ((journal.Syncs(0) == 0 || journal.Syncs(1) == 0) && std::chrono::steady_clock::now() < until)
      std::this_thread::sleep_for(std::chrono::milliseconds(5));
    EXPECT_GT(journal.Syncs(0), 0);
    EXPECT_GT(journal.Syncs(1), 0);
    EXPECT_LT(journal.Syncs(0), kPerPart);  // not a sync per record
    ASSERT_EQ(journal.Finished(1).size(), static_cast<size_t>(kPerPart));
  }
  for (int part = 0; part < 2; ++part) {
    Checkpoint c(dir.string(), ids[part].name, ids[part].fingerprint, ids[part].num_pvs);
    EXPECT_TRUE(c.warnings().empty());
    ASSERT_EQ(c.finished().size(), static_cast<size_t>(kPerPart));
    for (int i = 0; i < kPerPart; ++i) ExpectSame(c.finished().at(i), Sample(i + part));
  }
}

// The first write that fails (a full disk) stops the journal: later records are not written,
// Rethrow names the file, and what was written before is kept.
TEST(Journal, AFailedWriteStopsTheJournalAndIsRethrownNamingTheFile) {
  const fs::path dir = TempDir("journal-full");
  const RemovedAtEnd cleanup{dir};
  const std::vector<CheckpointId> ids{{"m.C3", kFingerprint, 10}};
  const std::string path = Checkpoint::PathOf(dir.string(), "m.C3");
  {
    PvJournal journal(ids, dir.string());
    journal.Finish(0, 0, Sample(0));
    EXPECT_FALSE(journal.failed());
    {
      const FileSizeLimit full(fs::file_size(path));
      journal.Finish(0, 1, Sample(1));
    }
    EXPECT_TRUE(journal.failed());
    journal.Finish(0, 2, Sample(2));  // after the failure: not written
    try {
      journal.Rethrow();
      ADD_FAILURE() << "Rethrow did not throw";
    } catch (const std::runtime_error& e) {
      EXPECT_NE(std::string(e.what()).find(path), std::string::npos) << e.what();
      EXPECT_NE(std::string(e.what()).find("the study stopped"), std::string::npos) << e.what();
    }
    journal.Flush();
  }
  Checkpoint c(dir.string(), "m.C3", kFingerprint, 10);
  ASSERT_EQ(c.finished().size(), 1u);
  ExpectSame(c.finished().at(0), Sample(0));
}

// No folder, or no checkpoints: the journal is off, writes no file, and every call does nothing.
TEST(Journal, WithoutAFolderOrCheckpointsEveryCallDoesNothing) {
  PvJournal journal({{"m.C3", kFingerprint, 10}}, "");
  EXPECT_FALSE(journal.on());
  journal.Begin(0, 1);
  journal.Finish(0, 1, Sample(1));
  journal.Flush();
  EXPECT_FALSE(journal.failed());
  EXPECT_NO_THROW(journal.Rethrow());
  const fs::path dir = TempDir("journal-none");
  const RemovedAtEnd cleanup{dir};
  const PvJournal none({}, dir.string());
  EXPECT_FALSE(none.on());
  EXPECT_FALSE(fs::exists(dir) && !fs::is_empty(dir));
}

}  // namespace
}  // namespace cablepath
