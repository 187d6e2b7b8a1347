#include "optimize/files.h"

#include <cctype>
#include <cstdio>

#include <fcntl.h>
#include <sys/file.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstring>
#include <filesystem>
#include <stdexcept>

#ifndef CABLEPATH_BUILD_ID
#error "CABLEPATH_BUILD_ID is set by optimize/CMakeLists.txt"
#endif

namespace cablepath {
namespace fs = std::filesystem;
namespace {

[[noreturn]] void Fail(const std::string& what, const std::string& path, int err) {
  throw std::runtime_error(what + " '" + path + "': " + std::strerror(err));
}

// The temporary beside `path`: same folder, so that the rename is atomic.
std::string TempOf(const std::string& path) { return path + ".tmp"; }

// Writes and syncs the temporary of `path`; removes it on failure.
void WriteTemp(const std::string& path, const std::string& text) {
  const std::string tmp = TempOf(path);
  const int fd = ::open(tmp.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
  if (fd < 0) Fail("cannot write", tmp, errno);
  try {
    WriteAll(fd, text.data(), text.size(), tmp);
    if (::fsync(fd) != 0) Fail("cannot write", tmp, errno);
  } catch (...) {
    ::close(fd);
    ::unlink(tmp.c_str());
    throw;
  }
  if (::close(fd) != 0) {
    const int err = errno;
    ::unlink(tmp.c_str());
    Fail("cannot write", tmp, err);
  }
}

std::string FolderOf(const std::string& path) {
  const fs::path parent = fs::path(path).parent_path();
  return parent.empty() ? std::string(".") : parent.string();
}

fs::path Resolved(const std::string& p) {
  std::error_code ec;
  fs::path r = fs::weakly_canonical(fs::absolute(p, ec), ec);
  return ec ? fs::absolute(p).lexically_normal() : r;
}

// Why the atomic rename may not put a file at `path` ("" where it may): a folder, or what the
// rename would replace rather than write, a device (/dev/null), a pipe or a symbolic link.
std::string NotAFileToReplace(const std::string& path) {
  std::error_code ec;
  const fs::file_status st = fs::symlink_status(path, ec);
  if (ec || !fs::exists(st) || fs::is_regular_file(st)) return "";
  if (fs::is_directory(st)) return "it is a folder";
  return std::string("it exists and is not a regular file (") +
         (fs::is_symlink(st) ? "a symbolic link" : "a device, pipe or socket") + "); name a new file or a regular one";
}

bool IsInside(const fs::path& inner, const fs::path& outer) {
  auto i = inner.begin();
  for (auto o = outer.begin(); o != outer.end(); ++o, ++i) {
    if (o->empty()) continue;  // trailing separator
    if (i == inner.end() || *i != *o) return false;
  }
  return true;
}

}  // namespace

void WriteAll(int fd, const char* data, size_t size, const std::string& path) {
  while (size > 0) {
    const ssize_t n = ::write(fd, data, size);
    if (n < 0) {
      if (errno == EINTR) continue;
      Fail("cannot write", path, errno);
    }
    if (n == 0) Fail("cannot write", path, ENOSPC);
    data += n;
    size -= static_cast<size_t>(n);
  }
}

void SyncDirectory(const std::string& dir) {
  const int fd = ::open(dir.c_str(), O_RDONLY | O_DIRECTORY | O_CLOEXEC);
  if (fd < 0) Fail("cannot open folder", dir, errno);
  const int rc = ::fsync(fd);
  const int err = errno;
  ::close(fd);
  if (rc != 0 && err != EINVAL) Fail("cannot sync folder", dir, err);
}

void WriteFileAtomically(const std::string& path, const std::string& text) { WriteFilesAtomically({{path, text}}); }

void WriteFilesAtomically(const std::vector<std::pair<std::string, std::string>>& files) {
  StagedFiles set;
  for (const auto& [path, text] : files) set.Stage(path, text);
  set.Commit();
}

StagedFiles::~StagedFiles() {
  for (const std::string& path : staged_) ::unlink(TempOf(path).c_str());
}

void StagedFiles::Stage(const std::string& path, const std::string& text) {
  if (const std::string why = NotAFileToReplace(path); !why.empty())
    throw std::runtime_error("cannot write '" + path + "': " + why);
  {
    std::lock_guard<std::mutex> lock(mu_);
    if (std::find(staged_.begin(), staged_.end(), path) != staged_.end() ||
        std::find(writing_.begin(), writing_.end(), path) != writing_.end())
      throw std::logic_error("StagedFiles: '" + path + "' staged twice");
    writing_.push_back(path);
  }
  try {
    WriteTemp(path, text);  // removes its temporary if it throws
  } catch (...) {
    std::lock_guard<std::mutex> lock(mu_);
    writing_.erase(std::find(writing_.begin(), writing_.end(), path));
    throw;
  }
  std::lock_guard<std::mutex> lock(mu_);
  writing_.erase(std::find(writing_.begin(), writing_.end(), path));
  staged_.push_back(path);
}

void StagedFiles::Commit() {
  std::lock_guard<std::mutex> lock(mu_);
  if (!writing_.empty()) throw std::logic_error("StagedFiles: Commit while '" + writing_.front() + "' is staged");
  std::vector<std::string> folders;
  while (!staged_.empty()) {
    const std::string path = staged_.front();
    const std::string tmp = TempOf(path);
    if (::rename(tmp.c_str(), path.c_str()) != 0) {
      const int err = errno;
      Fail("cannot rename '" + tmp + "' to", path, err);  // the destructor removes the rest
    }
    staged_.erase(staged_.begin());
    const std::string folder = FolderOf(path);
    if (std::find(folders.begin(), folders.end(), folder) == folders.end()) folders.push_back(folder);
  }
  for (const std::string& folder : folders) SyncDirectory(folder);
}

uint64_t TextDigest(const std::string& text, uint64_t h) {
  for (unsigned char c : text) {  // FNV-1a 64
    h ^= c;
    h *= 1099511628211ull;
  }
  return h;
}

std::string FileSafe(const std::string& name) {
  std::string out;
  for (char c : name) out += (std::isalnum(static_cast<unsigned char>(c)) || c == '-' || c == '_') ? c : '_';
  return out;
}

std::string FileSafePair(const std::string& a, const std::string& sep, const std::string& b) {
  std::string name = FileSafe(a) + sep + FileSafe(b);
  if (FileSafe(a) != a || FileSafe(b) != b) {
    char d[20];
    std::snprintf(d, sizeof d, "~%08llx", static_cast<unsigned long long>(TextDigest(a + '\n' + b) & 0xffffffffull));
    name += d;
  }
  return name;
}

uint64_t FileDigest(const std::string& path) {
  const int fd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC);
  if (fd < 0) Fail("cannot read", path, errno);
  uint64_t h = 1469598103934665603ull;
  char buf[1 << 16];
  for (;;) {
    const ssize_t n = ::read(fd, buf, sizeof buf);
    if (n < 0) {
      if (errno == EINTR) continue;
      const int err = errno;
      ::close(fd);
      Fail("cannot read", path, err);
    }
    if (n == 0) break;
    h = TextDigest(std::string(buf, static_cast<size_t>(n)), h);
  }
  ::close(fd);
  return h;
}

std::string BuildId() { return CABLEPATH_BUILD_ID; }

DirectoryLock::DirectoryLock(const std::string& dir) {
  const std::string path = (fs::path(dir) / ".lock").string();
  fd_ = ::open(path.c_str(), O_RDWR | O_CREAT | O_CLOEXEC, 0644);
  if (fd_ < 0) Fail("cannot open the lock file", path, errno);
  if (::flock(fd_, LOCK_EX | LOCK_NB) != 0) {
    const int err = errno;
    ::close(fd_);
    fd_ = -1;
    if (err == EWOULDBLOCK)
      throw std::runtime_error("output folder '" + dir + "' is in use by another cablepath run (it holds '" + path +
                               "'); wait for it or choose another --out folder");
    Fail("cannot lock", path, err);
  }
}

DirectoryLock::~DirectoryLock() {
  if (fd_ >= 0) ::close(fd_);
}

void CheckOutputFile(const std::string& what, const std::string& path) {
  if (const std::string why = NotAFileToReplace(path); !why.empty())
    throw std::invalid_argument("option " + what + ": '" + path + "': " + why);
}

void CheckOutputPath(const std::string& what, const std::string& output, const std::vector<std::string>& inputs) {
  const fs::path out = Resolved(output);
  for (const std::string& in : inputs) {
    const fs::path p = Resolved(in);
    if (out == p || IsInside(out, p))
      throw std::invalid_argument("option " + what + ": '" + output + "' " + (out == p ? "is" : "lies inside") +
                                  " the input '" + in + "'; write the outputs elsewhere");
  }
}

}  // namespace cablepath
