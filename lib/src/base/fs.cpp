#include "stylefill/base/fs.hpp"

#include <dirent.h>
#include <fcntl.h>
#include <sys/file.h>
#include <stdio.h>
#include <sys/stat.h>
#include <unistd.h>

#include <atomic>
#include <cerrno>
#include <chrono>
#include <cstring>
#include <algorithm>
#include <filesystem>

namespace stylefill {

namespace {

std::string errno_text(const char* what, int err) { return std::string(what) + ": " + std::strerror(err); }

// A name for a temporary file next to `name`, different on every call.
std::string temporary_name(std::string_view name) {
  static std::atomic<unsigned long long> counter{0};
  const unsigned long long salt =
      static_cast<unsigned long long>(std::chrono::steady_clock::now().time_since_epoch().count());
  const unsigned long long n = counter.fetch_add(1) ^ (salt << 20) ^ static_cast<unsigned long long>(::getpid());
  static const char* digits = "0123456789abcdefghijklmnopqrstuvwxyz";
  std::string out;
  out.reserve(name.size() + 13);
  out.append(".").append(name).append(".tmp");
  unsigned long long v = n;
  for (int i = 0; i < 8; ++i, v /= 36) out.push_back(digits[v % 36]);
  return out;
}

}  // namespace

Result<InputFile> InputFile::open(const std::string& path) {
  const int fd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC | O_NONBLOCK | O_NOCTTY);
  if (fd < 0) return make_error(ErrorCode::io, errno_text("cannot open file", errno), path);
  struct stat st {};
  if (::fstat(fd, &st) != 0) {
    const int err = errno;
    ::close(fd);
    return make_error(ErrorCode::io, errno_text("cannot read file size", err), path);
  }
  if (!S_ISREG(st.st_mode)) {
    ::close(fd);
    return make_error(ErrorCode::io, S_ISDIR(st.st_mode) ? "is a folder, not a file" : "is not a regular file", path);
  }
  // Reads of a regular file never block; clear the flag all the same.
  ::fcntl(fd, F_SETFL, ::fcntl(fd, F_GETFL) & ~O_NONBLOCK);
  return InputFile(fd, static_cast<std::size_t>(st.st_size), path);
}

InputFile::~InputFile() {
  if (fd_ >= 0) ::close(fd_);
}

Result<std::size_t> InputFile::read(char* out, std::size_t n) {
  for (;;) {
    const ssize_t got = ::read(fd_, out, n);
    if (got >= 0) return static_cast<std::size_t>(got);
    if (errno != EINTR) return make_error(ErrorCode::io, errno_text("read failed", errno), path_);
  }
}

Result<std::string> read_file(const std::string& path, std::size_t max_bytes) {
  SF_ASSIGN(InputFile in, InputFile::open(path));
  if (in.size() > max_bytes)
    return make_error(ErrorCode::validation, "file is larger than the " + std::to_string(max_bytes) + "-byte limit",
                      path);
  std::string text(in.size(), '\0');
  std::size_t done = 0;
  while (done < text.size()) {
    SF_ASSIGN(const std::size_t got, in.read(text.data() + done, text.size() - done));
    if (got == 0) break;  // shrank while we read
    done += got;
  }
  text.resize(done);
  char probe = 0;  // grew while we read: the limit still holds
  SF_ASSIGN(const std::size_t more, in.read(&probe, 1));
  if (more > 0)
    return make_error(ErrorCode::io, "file changed while it was read", path);
  return text;
}

Status write_file_atomic(const std::string& path, std::string_view data) {
  namespace fs = std::filesystem;
  const fs::path target(path);
  const fs::path dir = target.has_parent_path() ? target.parent_path() : fs::path(".");
  auto folder = Dir::open(dir.string(), /*follow_last=*/true);
  if (!folder.ok()) {
    Error e = folder.take_error();
    e.message = "cannot write into the folder: " + e.message;
    e.file = path;
    return e;
  }
  Status st = folder->write_file_atomic(target.filename().string(), data);
  if (!st.ok()) {
    Error e = st.take_error();
    e.file = path;
    return e;
  }
  return {};
}

Result<Dir> Dir::open(const std::string& path, bool follow_last) {
  const int flags = O_RDONLY | O_DIRECTORY | O_CLOEXEC | (follow_last ? 0 : O_NOFOLLOW);
  const int fd = ::open(path.c_str(), flags);
  if (fd < 0) {
    const int err = errno;
    if (err == ELOOP) return make_error(ErrorCode::io, "is a symbolic link; links are not followed", path);
    if (err == ENOTDIR) return make_error(ErrorCode::io, "exists and is not a folder", path);
    return make_error(ErrorCode::io, errno_text("cannot open folder", err), path);
  }
  return Dir(fd, path);
}

Dir::~Dir() {
  if (fd_ >= 0) ::close(fd_);
}

std::string Dir::child(std::string_view name) const {
  return path_.empty() || path_.back() == '/' ? path_ + std::string(name) : path_ + "/" + std::string(name);
}

Result<Dir::Kind> Dir::kind(const std::string& name) const {
  struct stat st {};
  if (::fstatat(fd_, name.c_str(), &st, AT_SYMLINK_NOFOLLOW) != 0) {
    if (errno == ENOENT) return Kind::missing;
    return make_error(ErrorCode::io, errno_text("cannot look at it", errno), child(name));
  }
  if (S_ISLNK(st.st_mode)) return Kind::link;
  if (S_ISDIR(st.st_mode)) return Kind::folder;
  if (S_ISREG(st.st_mode)) return Kind::file;
  return Kind::other;
}

Result<Dir> Dir::subdir(const std::string& name, bool create) const {
  if (name.empty() || name == "." || name == ".." || name.find('/') != std::string::npos)
    return make_error(ErrorCode::internal, "not a single folder name", child(name));
  if (create && ::mkdirat(fd_, name.c_str(), 0755) != 0 && errno != EEXIST)
    return make_error(ErrorCode::io, errno_text("cannot create folder", errno), child(name));
  const int fd = ::openat(fd_, name.c_str(), O_RDONLY | O_DIRECTORY | O_NOFOLLOW | O_CLOEXEC);
  if (fd < 0) {
    const int err = errno;
    SF_ASSIGN(const Kind k, kind(name));
    if (k == Kind::link) return make_error(ErrorCode::io, "is a symbolic link; links are not followed", child(name));
    if (k != Kind::folder && k != Kind::missing)
      return make_error(ErrorCode::io, "exists and is not a folder", child(name));
    return make_error(ErrorCode::io, errno_text("cannot open folder", err), child(name));
  }
  return Dir(fd, child(name));
}

Status Dir::write_file_atomic(const std::string& name, std::string_view data) const {
  const std::string shown = child(name);
  std::string tmp;
  int fd = -1;
  for (int attempt = 0; attempt < 100 && fd < 0; ++attempt) {
    tmp = temporary_name(name);
    fd = ::openat(fd_, tmp.c_str(), O_WRONLY | O_CREAT | O_EXCL | O_NOFOLLOW | O_CLOEXEC, 0644);
    if (fd < 0 && errno != EEXIST)
      return make_error(ErrorCode::io, errno_text("cannot create temporary file", errno), shown);
  }
  if (fd < 0) return make_error(ErrorCode::io, "cannot create temporary file: every name is taken", shown);
  auto fail = [&](const char* what) {
    const std::string msg = errno_text(what, errno);
    ::close(fd);
    ::unlinkat(fd_, tmp.c_str(), 0);
    return Status(make_error(ErrorCode::io, msg, shown));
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
    const std::string msg = errno_text("close failed", errno);
    ::unlinkat(fd_, tmp.c_str(), 0);
    return make_error(ErrorCode::io, msg, shown);
  }
  if (::renameat(fd_, tmp.c_str(), fd_, name.c_str()) != 0) {
    const int err = errno;
    ::unlinkat(fd_, tmp.c_str(), 0);
    if (err == EISDIR) return make_error(ErrorCode::io, "is a folder, not a file", shown);
    return make_error(ErrorCode::io, errno_text("rename failed", err), shown);
  }
  ::fsync(fd_);
  return {};
}

Status Dir::remove_file(const std::string& name) const {
  SF_ASSIGN(const Kind k, kind(name));
  if (k == Kind::missing) return {};
  if (k == Kind::folder) return make_error(ErrorCode::io, "is a folder, not a file", child(name));
  if (::unlinkat(fd_, name.c_str(), 0) != 0 && errno != ENOENT)
    return make_error(ErrorCode::io, errno_text("cannot remove it", errno), child(name));
  return {};
}

Status Dir::write_new_file(const std::string& name, std::string_view data) const {
  const int fd = ::openat(fd_, name.c_str(), O_WRONLY | O_CREAT | O_EXCL | O_NOFOLLOW | O_CLOEXEC, 0644);
  if (fd < 0) return make_error(ErrorCode::io, errno_text("cannot create file", errno), child(name));
  std::size_t done = 0;
  while (done < data.size()) {
    const ssize_t n = ::write(fd, data.data() + done, data.size() - done);
    if (n < 0) {
      if (errno == EINTR) continue;
      const std::string msg = errno_text("write failed", errno);
      ::close(fd);
      return make_error(ErrorCode::io, msg, child(name));
    }
    done += static_cast<std::size_t>(n);
  }
  if (::close(fd) != 0) return make_error(ErrorCode::io, errno_text("close failed", errno), child(name));
  return {};
}

Status Dir::sync_filesystem() const {
  if (::syncfs(fd_) != 0) return make_error(ErrorCode::io, errno_text("syncfs failed", errno), path_);
  return {};
}

Result<std::vector<std::string>> Dir::list() const {
  // fdopendir takes the descriptor it is given: list through a duplicate.
  const int fd = ::openat(fd_, ".", O_RDONLY | O_DIRECTORY | O_CLOEXEC);
  if (fd < 0) return make_error(ErrorCode::io, errno_text("cannot list folder", errno), path_);
  DIR* d = ::fdopendir(fd);
  if (!d) {
    const int err = errno;
    ::close(fd);
    return make_error(ErrorCode::io, errno_text("cannot list folder", err), path_);
  }
  std::vector<std::string> names;
  errno = 0;
  while (const dirent* e = ::readdir(d)) {
    const std::string_view n(e->d_name);
    if (n != "." && n != "..") names.emplace_back(n);
    errno = 0;
  }
  const int err = errno;
  ::closedir(d);
  if (err != 0) return make_error(ErrorCode::io, errno_text("cannot list folder", err), path_);
  std::sort(names.begin(), names.end());
  return names;
}

Status Dir::remove_tree(const std::string& name) const {
  SF_ASSIGN(const Kind k, kind(name));
  if (k == Kind::missing) return {};
  if (k == Kind::folder) {
    SF_ASSIGN(const Dir sub, subdir(name, /*create=*/false));
    SF_ASSIGN(const std::vector<std::string> names, sub.list());
    for (const std::string& n : names) SF_TRY(sub.remove_tree(n));
    if (::unlinkat(fd_, name.c_str(), AT_REMOVEDIR) != 0 && errno != ENOENT)
      return make_error(ErrorCode::io, errno_text("cannot remove folder", errno), child(name));
    return {};
  }
  if (::unlinkat(fd_, name.c_str(), 0) != 0 && errno != ENOENT)
    return make_error(ErrorCode::io, errno_text("cannot remove it", errno), child(name));
  return {};
}

Status Dir::rename(const std::string& from, const std::string& to, Rename mode) const {
  const unsigned flags = mode == Rename::exchange ? RENAME_EXCHANGE : RENAME_NOREPLACE;
  if (::renameat2(fd_, from.c_str(), fd_, to.c_str(), flags) != 0) {
    const int err = errno;
    if (err == EEXIST) return make_error(ErrorCode::conflict, "exists already", child(to));
    if (err == EINVAL || err == ENOSYS)
      return make_error(ErrorCode::io,
                        errno_text(mode == Rename::exchange ? "this filesystem cannot swap folders atomically "
                                                              "(renameat2 RENAME_EXCHANGE)"
                                                            : "this filesystem cannot rename without replacing "
                                                              "(renameat2 RENAME_NOREPLACE)",
                                   err),
                        child(to));
    return make_error(ErrorCode::io, errno_text("rename failed", err), child(to));
  }
  return {};
}

Status Dir::sync() const {
  if (::fsync(fd_) != 0) return make_error(ErrorCode::io, errno_text("fsync of the folder failed", errno), path_);
  return {};
}

Result<Dir> Dir::make_new_subdir(const std::string& name) const {
  if (name.empty() || name == "." || name == ".." || name.find('/') != std::string::npos)
    return make_error(ErrorCode::internal, "not a single folder name", child(name));
  if (::mkdirat(fd_, name.c_str(), 0755) != 0) {
    if (errno == EEXIST) return make_error(ErrorCode::conflict, "exists already", child(name));
    return make_error(ErrorCode::io, errno_text("cannot create folder", errno), child(name));
  }
  return subdir(name, /*create=*/false);
}

Result<bool> Dir::try_lock() const {
  if (::flock(fd_, LOCK_EX | LOCK_NB) == 0) return true;
  if (errno == EWOULDBLOCK) return false;
  return make_error(ErrorCode::io, errno_text("cannot lock folder", errno), path_);
}

Result<Dir::Identity> Dir::identity(const std::string& name) const {
  struct stat st {};
  if (::fstatat(fd_, name.c_str(), &st, AT_SYMLINK_NOFOLLOW) != 0)
    return make_error(ErrorCode::io, errno_text("cannot look at it", errno), child(name));
  return Identity{static_cast<unsigned long long>(st.st_dev), static_cast<unsigned long long>(st.st_ino),
                  static_cast<unsigned>(st.st_mode)};
}

Result<std::string> Dir::read_file(const std::string& name, std::size_t max_bytes) const {
  const int fd = ::openat(fd_, name.c_str(), O_RDONLY | O_NOFOLLOW | O_NONBLOCK | O_CLOEXEC | O_NOCTTY);
  if (fd < 0) return make_error(ErrorCode::io, errno_text("cannot open file", errno), child(name));
  struct stat st {};
  if (::fstat(fd, &st) != 0 || !S_ISREG(st.st_mode) || static_cast<std::size_t>(st.st_size) > max_bytes) {
    ::close(fd);
    return make_error(ErrorCode::io, "is not a regular file of at most " + std::to_string(max_bytes) + " bytes",
                      child(name));
  }
  std::string text(static_cast<std::size_t>(st.st_size), '\0');
  std::size_t done = 0;
  while (done < text.size()) {
    const ssize_t got = ::read(fd, text.data() + done, text.size() - done);
    if (got < 0 && errno == EINTR) continue;
    if (got <= 0) break;
    done += static_cast<std::size_t>(got);
  }
  ::close(fd);
  text.resize(done);
  return text;
}

Status Dir::set_mode(unsigned mode) const {
  if (::fchmod(fd_, static_cast<mode_t>(mode & 07777)) != 0)
    return make_error(ErrorCode::io, errno_text("chmod failed", errno), path_);
  return {};
}

}  // namespace stylefill
