// cablepath optimize: checked file I/O for everything a run writes (docs/RELIABILITY.md). Every
// write is checked and a failure names the file and the system's reason (errno); final outputs
// are written atomically (a temporary beside the file, fsync, rename), so a reader sees the old
// file or the new one, never a half-written one, and a failed write leaves no temporary behind.
#pragma once

#include <cstdint>
#include <mutex>
#include <string>
#include <utility>
#include <vector>

namespace cablepath {

// Writes `text` to `path` atomically. Throws std::runtime_error naming the file and errno.
void WriteFileAtomically(const std::string& path, const std::string& text);

// Writes several files as one: every temporary is written and synced first, and only then are
// they renamed; if any write fails, none is renamed (the old files stay as they were) and no
// temporary is left. Throws std::runtime_error naming the file and errno.
void WriteFilesAtomically(const std::vector<std::pair<std::string, std::string>>& files);

// WriteFilesAtomically in steps, for a set whose texts are ready at different times: Stage writes
// a file's temporary and syncs it (from any thread); Commit renames the staged files into place, in
// the order they were staged, and syncs each folder once. A set destroyed before Commit, or whose
// Stage or Commit threw, leaves no temporary behind and renames nothing more (a rename that fails
// leaves the files before it renamed, as WriteFilesAtomically). A path is staged once; Commit
// beside a Stage still writing is refused (std::logic_error). Throws as WriteFilesAtomically.
class StagedFiles {
 public:
  StagedFiles() = default;
  ~StagedFiles();
  StagedFiles(const StagedFiles&) = delete;
  StagedFiles& operator=(const StagedFiles&) = delete;
  void Stage(const std::string& path, const std::string& text);
  void Commit();

 private:
  std::mutex mu_;
  std::vector<std::string> writing_;  // paths whose temporaries are being written
  std::vector<std::string> staged_;   // paths whose temporaries are written
};

// Writes `size` bytes to the open descriptor `fd` (retrying short writes and EINTR). Throws
// std::runtime_error "cannot write '<path>': <reason>".
void WriteAll(int fd, const char* data, size_t size, const std::string& path);

// fsync of a folder, so that a rename in it survives a power cut. Throws as WriteAll.
void SyncDirectory(const std::string& dir);

// FNV-1a 64 of a file's bytes. Throws std::runtime_error if it cannot be read.
uint64_t FileDigest(const std::string& path);
uint64_t TextDigest(const std::string& text, uint64_t seed = 1469598103934665603ull);
// `name` with every character but letters, digits, '-' and '_' replaced by '_', so that a name
// from a scenario never leaves the folder it is written to.
std::string FileSafe(const std::string& name);
// FileSafe(a) + sep + FileSafe(b), with "~" and a digest of the raw names appended where FileSafe
// changed either, so that two pairs of names never share one file name.
std::string FileSafePair(const std::string& a, const std::string& sep, const std::string& b);

// The build's identity: the project version and the source's `git describe` at configure time
// (docs/RELIABILITY.md). Checkpoints from another build are not reused.
std::string BuildId();

// An exclusive lock on `dir/.lock` (flock), held for the object's life: two runs never share
// one output folder. Throws std::runtime_error if another process holds it. A child made by
// fork() shares the lock.
class DirectoryLock {
 public:
  explicit DirectoryLock(const std::string& dir);
  ~DirectoryLock();
  DirectoryLock(const DirectoryLock&) = delete;
  DirectoryLock& operator=(const DirectoryLock&) = delete;

 private:
  int fd_ = -1;
};

// Refuses an output path (a file to write or a folder to write into) that is, or lies inside, one
// of `inputs` (files and folders, compared after resolving links and '..'). `what` names the
// option (e.g. "--out"). Throws std::invalid_argument naming both paths.
void CheckOutputPath(const std::string& what, const std::string& output, const std::vector<std::string>& inputs);

// Refuses, before any work, a file to write that the atomic write would refuse at its end (a
// folder, a device, a pipe, a symbolic link: StagedFiles::Stage). `what` names the option.
// Throws std::invalid_argument.
void CheckOutputFile(const std::string& what, const std::string& path);

}  // namespace cablepath
