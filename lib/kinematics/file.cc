// SPDX-License-Identifier: Apache-2.0
#include "kinematics/file.h"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>

#include "absl/status/status.h"
#include "absl/strings/str_cat.h"

namespace kin {
namespace {

absl::Status SystemError(int error, const std::string& path) {
  return absl::ErrnoToStatus(error, absl::StrCat("cannot read '", path, "'"));
}

absl::Status TooLarge(const std::string& path, size_t size, size_t max_bytes) {
  return absl::ResourceExhaustedError(absl::StrCat("cannot read '", path, "': ", size,
                                                   " bytes is more than the limit of ", max_bytes,
                                                   " bytes"));
}

}  // namespace

absl::StatusOr<std::string> ReadFile(const std::string& path, size_t max_bytes) {
  const int fd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC);
  if (fd < 0) return SystemError(errno, path);
  struct Closer {
    int fd;
    ~Closer() { ::close(fd); }
  } closer{fd};
  struct stat st {};
  if (::fstat(fd, &st) != 0) return SystemError(errno, path);
  if (S_ISDIR(st.st_mode)) {
    return absl::InvalidArgumentError(
        absl::StrCat("cannot read '", path, "': it is a directory, not a file"));
  }
  std::string out;
  // A regular file says its size; pipes and devices are read until EOF, within the cap.
  if (S_ISREG(st.st_mode)) {
    if (static_cast<size_t>(st.st_size) > max_bytes) {
      return TooLarge(path, static_cast<size_t>(st.st_size), max_bytes);
    }
    out.reserve(static_cast<size_t>(st.st_size));
  }
  char buffer[1 << 16];
  while (true) {
    const ssize_t n = ::read(fd, buffer, sizeof buffer);
    if (n < 0) {
      if (errno == EINTR) continue;
      return SystemError(errno, path);
    }
    if (n == 0) break;
    if (out.size() + static_cast<size_t>(n) > max_bytes) {
      return TooLarge(path, out.size() + static_cast<size_t>(n), max_bytes);
    }
    out.append(buffer, static_cast<size_t>(n));
  }
  return out;
}

}  // namespace kin
