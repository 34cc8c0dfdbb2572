#include "common.h"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <filesystem>

namespace mcgim {

Progress& nullProgress() {
  static Progress progress;
  return progress;
}

Status writeFileAtomically(const std::string& path, std::string_view bytes) {
  std::string tmp = path + ".tmp-XXXXXX";
  const int fd = mkstemp(tmp.data());
  if (fd < 0) return makeError(ErrorCode::Io, path + ": cannot create temporary file: " + std::strerror(errno));
  fchmod(fd, 0644);
  size_t done = 0;
  while (done < bytes.size()) {
    const ssize_t w = ::write(fd, bytes.data() + done, bytes.size() - done);
    if (w < 0 && errno == EINTR) continue;
    if (w <= 0) {
      const std::string why = std::strerror(errno);
      close(fd);
      unlink(tmp.c_str());
      return makeError(ErrorCode::Io, path + ": write failed: " + why);
    }
    done += size_t(w);
  }
  if (close(fd) != 0) {
    const std::string why = std::strerror(errno);
    unlink(tmp.c_str());
    return makeError(ErrorCode::Io, path + ": write failed: " + why);
  }
  std::error_code ec;
  std::filesystem::rename(tmp, path, ec);
  if (ec) {
    unlink(tmp.c_str());
    return makeError(ErrorCode::Io, path + ": cannot rename temporary file: " + ec.message());
  }
  return okStatus();
}

}  // namespace mcgim
