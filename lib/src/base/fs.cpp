#include "stylefill/base/fs.hpp"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <filesystem>
#include <fstream>

namespace stylefill {

Result<std::string> read_file(const std::string& path, std::size_t max_bytes) {
  std::ifstream in(path, std::ios::binary | std::ios::ate);
  if (!in) return make_error(ErrorCode::io, std::string("cannot open file: ") + std::strerror(errno), path);
  const std::streamoff size = in.tellg();
  if (size < 0) return make_error(ErrorCode::io, "cannot read file size", path);
  if (static_cast<std::size_t>(size) > max_bytes)
    return make_error(ErrorCode::validation,
                      "file is larger than the " + std::to_string(max_bytes) + "-byte limit", path);
  std::string text(static_cast<std::size_t>(size), '\0');
  in.seekg(0);
  if (size > 0 && !in.read(text.data(), size)) return make_error(ErrorCode::io, "read failed", path);
  return text;
}

Status write_file_atomic(const std::string& path, const std::string& data) {
  namespace fs = std::filesystem;
  const fs::path target(path);
  const fs::path dir = target.has_parent_path() ? target.parent_path() : fs::path(".");
  std::string tmpl = (dir / ("." + target.filename().string() + ".tmpXXXXXX")).string();
  const int fd = ::mkstemp(tmpl.data());
  if (fd < 0) return make_error(ErrorCode::io, std::string("cannot create temporary file: ") + std::strerror(errno), path);
  auto fail = [&](const char* what) {
    const std::string msg = std::string(what) + ": " + std::strerror(errno);
    ::close(fd);
    ::unlink(tmpl.c_str());
    return Status(make_error(ErrorCode::io, msg, path));
  };
  std::size_t done = 0;
  while (done < data.size()) {
    const ssize_t n = ::write(fd, data.data() + done, data.size() - done);
    if (n < 0) {
      if (errno == EINTR) continue;
      return fail("write failed");
    }
    done += static_cast<std::size_t>(n);
  }
  if (::fchmod(fd, 0644) != 0) return fail("chmod failed");
  if (::fsync(fd) != 0) return fail("fsync failed");
  if (::close(fd) != 0) {
    ::unlink(tmpl.c_str());
    return make_error(ErrorCode::io, std::string("close failed: ") + std::strerror(errno), path);
  }
  if (::rename(tmpl.c_str(), path.c_str()) != 0) {
    const std::string msg = std::string("rename failed: ") + std::strerror(errno);
    ::unlink(tmpl.c_str());
    return make_error(ErrorCode::io, msg, path);
  }
  const int dfd = ::open(dir.c_str(), O_RDONLY | O_DIRECTORY);
  if (dfd >= 0) {
    ::fsync(dfd);
    ::close(dfd);
  }
  return {};
}

}  // namespace stylefill
