#include "engine/output_file.h"

#include <fcntl.h>
#include <sys/stat.h>
#include <time.h>
#include <unistd.h>

#include <atomic>
#include <cerrno>
#include <cstdint>
#include <cstring>

#include "base/mix.h"

namespace cellar {
namespace {

// Six characters of [A-Za-z0-9] that differ between calls, processes and runs; O_EXCL makes a
// clash harmless (the next name is tried), so they need not be unpredictable.
std::string TemporarySuffix() {
  static std::atomic<uint64_t> calls{0};
  struct timespec now;
  ::clock_gettime(CLOCK_REALTIME, &now);
  uint64_t z =
      SplitMix64Finalize((uint64_t(now.tv_sec) * 1000000000ull + uint64_t(now.tv_nsec)) ^
                         (uint64_t(::getpid()) << 40) ^ (calls.fetch_add(1) * kSplitMix64Gamma));
  static constexpr char kAlphabet[] =
      "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789";
  std::string s(6, 'A');
  for (char& c : s) {
    c = kAlphabet[z % 62];
    z /= 62;
  }
  return s;
}

}  // namespace

OutputFile::~OutputFile() {
  if (file_ != nullptr) std::fclose(file_);
  if (fd_ >= 0) ::close(fd_);
  if (!committed_ && !temp_path_.empty()) ::unlink(temp_path_.c_str());
}

Status OutputFile::Open(const std::string& path) {
  path_ = path;
  const size_t slash = path.rfind('/');
  const std::string dir = slash == std::string::npos ? "."
                          : slash == 0               ? "/"
                                                     : path.substr(0, slash);
  const std::string name = slash == std::string::npos ? path : path.substr(slash + 1);
  if (name.empty() || name == "." || name == "..") {
    return Status::IOError(path + ": names a directory, not a file");
  }
  // What writing the file in place would refuse is refused here too; a directory or a device
  // would otherwise be replaced by the rename.
  struct stat st;
  bool replaces = false;
  if (::stat(path.c_str(), &st) == 0) {
    if (S_ISDIR(st.st_mode)) return Status::IOError(path + ": " + std::strerror(EISDIR));
    if (!S_ISREG(st.st_mode)) return Status::IOError(path + ": not a regular file");
    if (::access(path.c_str(), W_OK) != 0) {
      return Status::IOError(path + ": cannot be replaced: " + std::strerror(errno));
    }
    replaces = true;
  } else if (errno != ENOENT) {
    return Status::IOError(path + ": " + std::strerror(errno));
  }
  // The name stays within NAME_MAX however long the file's own name is.
  const std::string prefix = dir + "/." + name.substr(0, 200) + ".cellar-";
  for (int attempt = 0; fd_ < 0; ++attempt) {
    temp_path_ = prefix + TemporarySuffix();
    fd_ = ::open(temp_path_.c_str(), O_WRONLY | O_CREAT | O_EXCL | O_CLOEXEC, 0666);
    if (fd_ < 0 && (errno != EEXIST || attempt == 100)) {
      const int err = errno;
      temp_path_.clear();
      return Status::IOError(path + ": cannot create a file in " + dir + ": " + std::strerror(err));
    }
  }
  // Best effort, as the bits of a file written in place: the data is what matters.
  if (replaces) (void)::fchmod(fd_, st.st_mode & 07777);
  // The descriptor stays this object's: the stream has no close function.
  file_ = ::fopencookie(this, "wb", cookie_io_functions_t{nullptr, WriteToFile, nullptr, nullptr});
  if (file_ == nullptr) return Status::IOError(path + ": fopencookie: " + std::strerror(errno));
  // Large writes (images, OBJ files of millions of lines): fewer system calls.
  std::setvbuf(file_, nullptr, _IOFBF, 1 << 20);
  return Status::OK();
}

Status OutputFile::Finish() {
  if (finish_called_) return finished_;
  finish_called_ = true;
  if (file_ == nullptr) {
    finished_ = Status::IOError(path_ + ": not open for writing");
    return finished_;
  }
  const bool flushed = std::fclose(file_) == 0;  // writes what the buffer holds
  file_ = nullptr;
  int err = write_errno_ != 0 ? write_errno_ : flushed ? 0 : EIO;
  // On disk before the rename: after a crash the new name never holds a part of the data.
  if (err == 0 && ::fsync(fd_) != 0) err = errno;
  if (::close(fd_) != 0 && err == 0) err = errno;
  fd_ = -1;
  if (err != 0) finished_ = Status::IOError(path_ + ": write failed: " + std::strerror(err));
  return finished_;
}

ssize_t OutputFile::WriteToFile(void* self, const char* data, size_t size) {
  auto* out = static_cast<OutputFile*>(self);
  for (size_t done = 0; done < size;) {
    const ssize_t n = ::write(out->fd_, data + done, size - done);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) {
      if (out->write_errno_ == 0) out->write_errno_ = n < 0 ? errno : EIO;
      return -1;
    }
    done += size_t(n);
  }
  return ssize_t(size);
}

Status OutputFile::Commit() {
  Status s = Finish();
  if (s.ok() && ::rename(temp_path_.c_str(), path_.c_str()) != 0) {
    s = Status::IOError(path_ + ": cannot rename " + temp_path_ +
                        " over it: " + std::strerror(errno));
  }
  if (!s.ok()) {
    if (!temp_path_.empty()) ::unlink(temp_path_.c_str());
    temp_path_.clear();
    return s;
  }
  committed_ = true;
  return Status::OK();
}

}  // namespace cellar
