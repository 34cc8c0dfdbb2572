#include "common.h"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <filesystem>
#include <utility>

namespace mcgim {

Progress& nullProgress() {
  static Progress progress;
  return progress;
}

Result<AtomicFile> AtomicFile::create(const std::string& path) {
  AtomicFile file;
  file.path_ = path;
  file.tmp_ = path + ".tmp-XXXXXX";
  file.fd_ = mkstemp(file.tmp_.data());
  if (file.fd_ < 0) {
    file.tmp_.clear();
    return makeError(ErrorCode::Io, path + ": cannot create temporary file: " + std::strerror(errno));
  }
  fchmod(file.fd_, 0644);
  return file;
}

AtomicFile::AtomicFile(AtomicFile&& other) noexcept
    : path_(std::move(other.path_)), tmp_(std::exchange(other.tmp_, {})), fd_(std::exchange(other.fd_, -1)) {}

AtomicFile::~AtomicFile() {
  if (fd_ >= 0) close(fd_);
  if (!tmp_.empty()) unlink(tmp_.c_str());
}

Status AtomicFile::write(std::string_view bytes) {
  size_t done = 0;
  while (done < bytes.size()) {
    const ssize_t w = ::write(fd_, bytes.data() + done, bytes.size() - done);
    if (w < 0 && errno == EINTR) continue;
    if (w <= 0) return makeError(ErrorCode::Io, path_ + ": write failed: " + std::strerror(errno));
    done += size_t(w);
  }
  return okStatus();
}

Status AtomicFile::commit() {
  if (fd_ >= 0 && close(std::exchange(fd_, -1)) != 0)
    return makeError(ErrorCode::Io, path_ + ": write failed: " + std::strerror(errno));
  std::error_code ec;
  std::filesystem::rename(tmp_, path_, ec);
  if (ec) return makeError(ErrorCode::Io, path_ + ": cannot rename temporary file: " + ec.message());
  tmp_.clear();
  return okStatus();
}

Status writeFileAtomically(const std::string& path, std::string_view bytes) {
  auto file = AtomicFile::create(path);
  if (!file) return file.error();
  if (auto s = file->write(bytes); !s) return s;
  return file->commit();
}

}  // namespace mcgim
