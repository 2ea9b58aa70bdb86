#include "stylefill/corpus/lock.hpp"

#include <fcntl.h>
#include <sys/file.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>

namespace stylefill::corpus {

namespace {

// "pid 123" and "import" from a lock file holding "123 import\n" (or "123\n").
std::pair<std::string, std::string> read_holder(int fd) {
  char buf[64] = {};
  const ssize_t n = ::pread(fd, buf, sizeof buf - 1, 0);
  std::string text = n > 0 ? std::string(buf, static_cast<std::size_t>(n)) : "";
  while (!text.empty() && (text.back() == '\n' || text.back() == ' ')) text.pop_back();
  const auto space = text.find(' ');
  std::string pid = text.substr(0, space), command = space == std::string::npos ? "" : text.substr(space + 1);
  if (pid.empty() || pid.find_first_not_of("0123456789") != std::string::npos) pid = "unknown";
  if (command.empty() || command.find_first_not_of("abcdefghijklmnopqrstuvwxyz") != std::string::npos)
    command = "enhance or import";
  return {"pid " + pid, command};
}

}  // namespace

Result<WriterLock> WriterLock::acquire(const std::string& db_path, std::string_view command) {
  const std::string path = db_path + ".lock";
  const int fd = ::open(path.c_str(), O_RDWR | O_CREAT | O_CLOEXEC | O_NOFOLLOW | O_NONBLOCK, 0644);
  if (fd < 0) {
    const int err = errno;
    if (err == ELOOP) return make_error(ErrorCode::io, "lock file is a symbolic link; remove it", path);
    return make_error(ErrorCode::io, std::string("cannot create the corpus lock file: ") + std::strerror(err), path);
  }
  struct stat st {};
  if (::fstat(fd, &st) != 0 || !S_ISREG(st.st_mode)) {
    ::close(fd);
    return make_error(ErrorCode::io, "lock file is not a regular file; remove it", path);
  }
  if (::flock(fd, LOCK_EX | LOCK_NB) != 0) {
    const int err = errno;
    const auto [pid, holder] = read_holder(fd);
    ::close(fd);
    if (err == EWOULDBLOCK)
      return make_error(ErrorCode::conflict,
                        "another stylefill " + holder + " is running on this corpus (" + pid + ", holding " + path +
                            "); wait for it to finish",
                        db_path);
    return make_error(ErrorCode::io, std::string("cannot lock: ") + std::strerror(err), path);
  }
  const std::string text = std::to_string(::getpid()) + " " + std::string(command) + "\n";
  if (::ftruncate(fd, 0) == 0) {
    [[maybe_unused]] const ssize_t w = ::pwrite(fd, text.data(), text.size(), 0);
  }
  return WriterLock(fd);
}

WriterLock::~WriterLock() {
  if (fd_ >= 0) ::close(fd_);  // closing the descriptor releases the flock
}

}  // namespace stylefill::corpus
