// Checked, atomic output: a write that fails (here: the file-size limit, as a full disk would)
// names the file and the reason, leaves the old files as they were and no temporary behind; the
// output-folder lock; outputs never over inputs.
#include <gtest/gtest.h>

#include <sys/resource.h>
#include <sys/stat.h>
#include <unistd.h>

#include <atomic>
#include <csignal>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <thread>

#include "optimize/files.h"
#include "tests/optimize/file_size_limit.h"

namespace cablepath {
namespace {

namespace fs = std::filesystem;

fs::path TempDir(const std::string& name) {
  const fs::path d = fs::temp_directory_path() / ("cablepath-files-" + name + "-" + std::to_string(::getpid()));
  fs::remove_all(d);
  fs::create_directories(d);
  return d;
}

std::string Read(const fs::path& p) {
  std::ifstream in(p);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

TEST(Files, AFailedWriteChangesNothingAndLeavesNoTemporary) {
  const fs::path d = TempDir("limit");
  const std::string a = (d / "pvs.csv").string(), b = (d / "result.json").string();
  WriteFilesAtomically({{a, "old a"}, {b, "old b"}});
  std::string error;
  {
    FileSizeLimit limit(4096);
    try {
      WriteFilesAtomically({{a, "new a"}, {b, std::string(10000, 'x')}});
    } catch (const std::runtime_error& e) {
      error = e.what();
    }
  }
  EXPECT_NE(error.find(b + ".tmp"), std::string::npos) << error;
  EXPECT_NE(error.find("File too large"), std::string::npos) << error;
  // Both old (never one new and one old), and nothing else in the folder.
  EXPECT_EQ(Read(a), "old a");
  EXPECT_EQ(Read(b), "old b");
  int files = 0;
  for (const auto& e : fs::directory_iterator(d)) files += e.is_regular_file();
  EXPECT_EQ(files, 2);
  WriteFilesAtomically({{a, "new a"}, {b, "new b"}});
  EXPECT_EQ(Read(a), "new a");
  EXPECT_EQ(Read(b), "new b");
  fs::remove_all(d);
}

TEST(Files, StagedFilesFromThreadsCommitInOrderAndLeaveNoTemporary) {
  const fs::path d = TempDir("staged");
  const std::string a = (d / "a.csv").string(), b = (d / "b.json").string(), c = (d / "c.csv").string();
  WriteFilesAtomically({{a, "old a"}, {b, "old b"}});
  auto files_in = [&] {
    int n = 0;
    for (const auto& e : fs::directory_iterator(d)) n += e.is_regular_file() || e.is_directory();
    return n;
  };
  {  // destroyed before Commit: the old files, no temporary
    StagedFiles set;
    std::thread one([&] { set.Stage(a, "new a"); });
    std::thread other([&] { set.Stage(b, "new b"); });
    one.join();
    other.join();
    EXPECT_TRUE(fs::exists(a + ".tmp"));
    EXPECT_TRUE(fs::exists(b + ".tmp"));
    EXPECT_EQ(Read(a), "old a");
  }
  EXPECT_EQ(Read(a), "old a");
  EXPECT_EQ(Read(b), "old b");
  EXPECT_EQ(files_in(), 2);
  {  // a Stage that fails (a folder in the way) leaves the set as it was; committed, the others
    fs::create_directories(c);
    StagedFiles set;
    std::thread other([&] { set.Stage(b, "new b"); });
    other.join();
    EXPECT_THROW(set.Stage(c, "new c"), std::runtime_error);
    EXPECT_THROW(set.Stage(b, "again"), std::logic_error);
    set.Stage(a, "new a");
    set.Commit();
    fs::remove(c);
  }
  EXPECT_EQ(Read(a), "new a");
  EXPECT_EQ(Read(b), "new b");
  EXPECT_EQ(files_in(), 2);
  {  // one path staged by two threads at once: one writes it, the other is refused
    StagedFiles set;
    std::atomic<int> refused{0};
    auto stage = [&](const std::string& text) {
      try {
        set.Stage(a, text);
      } catch (const std::logic_error&) {
        ++refused;
      }
    };
    std::thread one(stage, std::string(1 << 20, 'x')), other(stage, std::string(1 << 20, 'y'));
    one.join();
    other.join();
    EXPECT_EQ(refused.load(), 1);
    set.Commit();
    const std::string got = Read(a);
    EXPECT_TRUE(got == std::string(1 << 20, 'x') || got == std::string(1 << 20, 'y'));
    WriteFileAtomically(a, "new a");
  }
  {  // a rename that fails (the target now a folder): the files before it renamed, no temporary
    StagedFiles set;
    set.Stage(a, "newer a");
    set.Stage(c, "c");
    set.Stage(b, "newer b");
    fs::create_directories(c + "/x");  // rename(2) onto a non-empty folder fails
    EXPECT_THROW(set.Commit(), std::runtime_error);
  }
  EXPECT_EQ(Read(a), "newer a");
  EXPECT_EQ(Read(b), "new b");
  EXPECT_FALSE(fs::exists(b + ".tmp"));
  EXPECT_FALSE(fs::exists(c + ".tmp"));
  fs::remove_all(d);
}

TEST(Files, AFolderIsNotOverwritten) {
  const fs::path d = TempDir("folder");
  fs::create_directories(d / "out.csv");
  EXPECT_THROW(WriteFileAtomically((d / "out.csv").string(), "x"), std::runtime_error);
  EXPECT_FALSE(fs::exists(d / "out.csv.tmp"));
  fs::remove_all(d);
}

TEST(Files, APipeOrALinkIsNotReplaced) {
  // The rename once put a regular file in place of whatever was at the path: `motion --out
  // /dev/full` turned the device into a file.
  const fs::path d = TempDir("special");
  const fs::path fifo = d / "pipe.csv", target = d / "target.csv", link = d / "link.csv";
  ASSERT_EQ(::mkfifo(fifo.c_str(), 0644), 0);
  std::ofstream(target) << "kept\n";
  fs::create_symlink(target, link);
  for (const fs::path& p : {fifo, link}) {
    try {
      WriteFileAtomically(p.string(), "x");
      ADD_FAILURE() << p << " was written";
    } catch (const std::runtime_error& e) {
      EXPECT_NE(std::string(e.what()).find("exists and is not a regular file"), std::string::npos) << e.what();
    }
    EXPECT_FALSE(fs::exists(p.string() + ".tmp"));
  }
  EXPECT_TRUE(fs::is_fifo(fs::symlink_status(fifo)));
  EXPECT_TRUE(fs::is_symlink(fs::symlink_status(link)));
  std::ifstream in(target);
  std::string kept;
  std::getline(in, kept);
  EXPECT_EQ(kept, "kept");
  fs::remove_all(d);
}

TEST(Files, OneRunPerOutputFolder) {
  const fs::path d = TempDir("lock");
  {
    const DirectoryLock first(d.string());
    try {
      const DirectoryLock second(d.string());
      ADD_FAILURE() << "two locks on one folder";
    } catch (const std::runtime_error& e) {
      EXPECT_NE(std::string(e.what()).find("in use by another cablepath run"), std::string::npos) << e.what();
    }
  }
  const DirectoryLock again(d.string());  // released with the first
  fs::remove_all(d);
}

TEST(Files, OutputsNeverOverInputs) {
  const fs::path d = TempDir("inputs");
  std::ofstream(d / "s.yaml") << "x";
  fs::create_directories(d / "meshes");
  const std::vector<std::string> inputs{(d / "s.yaml").string(), (d / "meshes").string()};
  EXPECT_THROW(CheckOutputPath("--out", (d / "s.yaml").string(), inputs), std::invalid_argument);
  EXPECT_THROW(CheckOutputPath("--out", (d / "meshes" / ".." / "s.yaml").string(), inputs), std::invalid_argument);
  EXPECT_THROW(CheckOutputPath("--out", (d / "meshes" / "out").string(), inputs), std::invalid_argument);
  EXPECT_NO_THROW(CheckOutputPath("--out", (d / "out").string(), inputs));
  EXPECT_NO_THROW(CheckOutputPath("--out", d.string(), inputs));  // beside the inputs is fine
  fs::remove_all(d);
}

}  // namespace
}  // namespace cablepath
