#include "stylefill/base/npz.hpp"

#include <dirent.h>
#include <fcntl.h>
#include <stdio.h>
#include <sys/file.h>
#include <sys/stat.h>
#include <unistd.h>

#include <array>
#include <atomic>
#include <cerrno>
#include <chrono>
#include <cstring>
#include <filesystem>
#include <optional>
#include <set>

#include "stylefill/base/sha256.hpp"

namespace stylefill {

namespace {

constexpr std::string_view kTmpTag = ".stylefill-npz-";
constexpr std::uint16_t kDosDate = (0 << 9) | (1 << 5) | 1;  // 1980-01-01
constexpr std::uint32_t kMax32 = 0xFFFFFFFFu;

std::array<std::uint32_t, 256> crc_table() {
  std::array<std::uint32_t, 256> t{};
  for (std::uint32_t i = 0; i < 256; ++i) {
    std::uint32_t c = i;
    for (int k = 0; k < 8; ++k) c = (c & 1) ? 0xEDB88320u ^ (c >> 1) : c >> 1;
    t[i] = c;
  }
  return t;
}

void put16(std::string& s, std::uint64_t v) {
  for (int i = 0; i < 2; ++i) s.push_back(static_cast<char>((v >> (8 * i)) & 0xFF));
}
void put32(std::string& s, std::uint64_t v) {
  for (int i = 0; i < 4; ++i) s.push_back(static_cast<char>((v >> (8 * i)) & 0xFF));
}
void put64(std::string& s, std::uint64_t v) {
  for (int i = 0; i < 8; ++i) s.push_back(static_cast<char>((v >> (8 * i)) & 0xFF));
}

std::string errno_text(const std::string& what, int err) { return what + ": " + std::strerror(err); }

// Local file header; a ZIP64 entry carries both sizes in its extra field.
std::string local_header(const std::string& name, std::uint64_t size, bool zip64, std::uint32_t crc) {
  std::string h;
  put32(h, 0x04034b50);
  put16(h, zip64 ? 45 : 20);
  put16(h, 0);  // flags
  put16(h, 0);  // stored
  put16(h, 0);  // time 00:00
  put16(h, kDosDate);
  put32(h, crc);
  put32(h, zip64 ? kMax32 : size);
  put32(h, zip64 ? kMax32 : size);
  put16(h, name.size());
  put16(h, zip64 ? 20 : 0);
  h += name;
  if (zip64) {
    put16(h, 0x0001);
    put16(h, 16);
    put64(h, size);
    put64(h, size);
  }
  return h;
}

std::size_t local_header_size(const std::string& name, bool zip64) { return 30 + name.size() + (zip64 ? 20 : 0); }

// Removes temporary files of `base` in `folder_fd` that no writer holds (flock).
void remove_stale(int folder_fd, const std::string& base) {
  const int dup = ::dup(folder_fd);
  if (dup < 0) return;
  DIR* d = ::fdopendir(dup);
  if (!d) {
    ::close(dup);
    return;
  }
  const std::string prefix = "." + base + std::string(kTmpTag);
  std::vector<std::string> stale;
  while (const dirent* e = ::readdir(d))
    if (std::string_view(e->d_name).rfind(prefix, 0) == 0) stale.emplace_back(e->d_name);
  ::closedir(d);
  for (const std::string& n : stale) {
    const int fd = ::openat(folder_fd, n.c_str(), O_RDONLY | O_NOFOLLOW | O_NONBLOCK | O_CLOEXEC);
    if (fd < 0) continue;
    struct stat st {};
    if (::fstat(fd, &st) == 0 && S_ISREG(st.st_mode) && ::flock(fd, LOCK_EX | LOCK_NB) == 0)
      ::unlinkat(folder_fd, n.c_str(), 0);
    ::close(fd);
  }
}

}  // namespace

std::uint32_t crc32(std::string_view bytes, std::uint32_t crc) {
  static const std::array<std::uint32_t, 256> table = crc_table();
  crc = ~crc;
  for (const char c : bytes) crc = table[(crc ^ static_cast<unsigned char>(c)) & 0xFF] ^ (crc >> 8);
  return ~crc;
}

std::string npy_header(const NpyType& type, std::span<const std::int64_t> shape) {
  std::string dict = "{'descr': '" + type.descr + "', 'fortran_order': False, 'shape': (";
  for (std::size_t i = 0; i < shape.size(); ++i) dict += std::to_string(shape[i]) + (shape.size() == 1 ? "," : i + 1 < shape.size() ? ", " : "");
  dict += "), }";
  const std::size_t unpadded = 10 + dict.size() + 1;
  dict.append((64 - unpadded % 64) % 64, ' ');
  dict += '\n';
  std::string h = "\x93NUMPY";
  h.push_back('\x01');
  h.push_back('\x00');
  put16(h, dict.size());
  return h + dict;
}

namespace {

// The code points of UTF-8 `v`, or nullopt when it is not valid UTF-8.
std::optional<std::vector<std::uint32_t>> code_points(std::string_view v) {
  std::vector<std::uint32_t> out;
  for (std::size_t i = 0; i < v.size();) {
    const auto b = static_cast<unsigned char>(v[i]);
    const int extra = b < 0x80 ? 0 : (b >> 5) == 6 ? 1 : (b >> 4) == 14 ? 2 : (b >> 3) == 30 ? 3 : -1;
    if (extra < 0 || i + static_cast<std::size_t>(extra) >= v.size() + (extra == 0 ? 1 : 0)) return std::nullopt;
    std::uint32_t cp = extra == 0 ? b : b & (0x3F >> extra);
    for (int k = 1; k <= extra; ++k) {
      const auto c = static_cast<unsigned char>(v[i + k]);
      if ((c >> 6) != 2) return std::nullopt;
      cp = (cp << 6) | (c & 0x3F);
    }
    const std::uint32_t least[] = {0, 0x80, 0x800, 0x10000};
    if (cp < least[extra] || cp > 0x10FFFF || (cp >= 0xD800 && cp <= 0xDFFF)) return std::nullopt;
    out.push_back(cp);
    i += static_cast<std::size_t>(extra) + 1;
  }
  return out;
}

}  // namespace

Result<std::pair<NpyType, std::string>> npy_text_array(std::span<const std::string> values, const std::string& what) {
  std::vector<std::vector<std::uint32_t>> all;
  std::size_t width = 1;
  for (const std::string& v : values) {
    auto cps = code_points(v);
    if (!cps) return make_error(ErrorCode::validation, what + ": a value is not valid UTF-8");
    width = std::max(width, cps->size());
    all.push_back(std::move(*cps));
  }
  std::string out;
  out.reserve(values.size() * width * 4);
  for (const auto& cps : all) {
    for (const std::uint32_t cp : cps) put32(out, cp);
    out.append(4 * (width - cps.size()), '\0');
  }
  return std::pair<NpyType, std::string>(npy_text(width), std::move(out));
}

Error NpzWriter::io(const std::string& what, int err) const {
  return make_error(ErrorCode::io, errno_text(what, err), path_);
}

Result<NpzWriter> NpzWriter::create(const std::string& path, Options options) {
  namespace fs = std::filesystem;
  const fs::path target(path);
  const std::string base = target.filename().string();
  if (base.empty() || base == "." || base == "..")
    return make_error(ErrorCode::io, "give the output file by name", path);
  NpzWriter w;
  w.options_ = options;
  w.path_ = path;
  w.folder_ = target.has_parent_path() ? target.parent_path().string() : ".";
  w.folder_fd_ = ::open(w.folder_.c_str(), O_RDONLY | O_DIRECTORY | O_CLOEXEC);
  if (w.folder_fd_ < 0) return w.io("cannot open the folder " + w.folder_, errno);
  remove_stale(w.folder_fd_, base);
  for (int attempt = 0; attempt < 100; ++attempt) {
    SF_TRY(w.open_temporary(base));
    // Between the create and the lock another writer's stale sweep may have taken the
    // file for a killed writer's and unlinked it: then start again with a new name.
    struct stat held {}, named {};
    if (::fstat(w.fd_, &held) == 0 && ::fstatat(w.folder_fd_, w.tmp_.c_str(), &named, AT_SYMLINK_NOFOLLOW) == 0 &&
        held.st_ino == named.st_ino && held.st_dev == named.st_dev)
      return w;
    ::close(w.fd_);
    w.fd_ = -1;
  }
  return make_error(ErrorCode::io, "cannot create a temporary file that stays in place", path);
}

Status NpzWriter::open_temporary(const std::string& base) {
  static std::atomic<unsigned> counter{0};
  for (int attempt = 0; attempt < 100 && fd_ < 0; ++attempt) {
    const auto salt = static_cast<unsigned long long>(std::chrono::steady_clock::now().time_since_epoch().count()) ^
                      (static_cast<unsigned long long>(counter.fetch_add(1)) << 48);
    tmp_ = "." + base + std::string(kTmpTag) + std::to_string(::getpid()) + "-" +
           sha256_hex(std::to_string(salt)).substr(0, 8);
    fd_ = ::openat(folder_fd_, tmp_.c_str(), O_RDWR | O_CREAT | O_EXCL | O_NOFOLLOW | O_CLOEXEC, 0644);
    if (fd_ < 0 && errno != EEXIST) return io("cannot create a temporary file", errno);
  }
  if (fd_ < 0) return make_error(ErrorCode::io, "cannot create a temporary file: every name is taken", path_);
  if (::flock(fd_, LOCK_EX | LOCK_NB) != 0) return io("cannot lock the temporary file", errno);
  return {};
}

NpzWriter::NpzWriter(NpzWriter&& o) noexcept
    : options_(o.options_), path_(std::move(o.path_)), folder_(std::move(o.folder_)), tmp_(std::move(o.tmp_)),
      fd_(o.fd_), folder_fd_(o.folder_fd_), entries_(std::move(o.entries_)), end_(o.end_), laid_out_(o.laid_out_),
      committed_(o.committed_) {
  o.fd_ = -1;
  o.folder_fd_ = -1;
}

NpzWriter::~NpzWriter() {
  if (fd_ >= 0) {
    if (!committed_) ::unlinkat(folder_fd_, tmp_.c_str(), 0);
    ::close(fd_);
  }
  if (folder_fd_ >= 0) ::close(folder_fd_);
}

Result<int> NpzWriter::declare(const std::string& name, const NpyType& type, std::vector<std::int64_t> shape,
                               std::string bytes) {
  if (laid_out_) return make_error(ErrorCode::internal, "npz array '" + name + "' declared after lay_out", path_);
  for (const Entry& e : entries_)
    if (e.name == name + ".npy") return make_error(ErrorCode::internal, "npz array '" + name + "' declared twice", path_);
  std::uint64_t count = 1;
  for (const std::int64_t d : shape) {
    if (d < 0) return make_error(ErrorCode::internal, "npz array '" + name + "' has a negative dimension", path_);
    count *= static_cast<std::uint64_t>(d);
  }
  Entry e;
  e.name = name + ".npy";
  e.header = npy_header(type, shape);
  e.data_size = count * type.item_size;
  if (!bytes.empty() && bytes.size() != e.data_size)
    return make_error(ErrorCode::internal, "npz array '" + name + "': " + std::to_string(bytes.size()) +
                                               " bytes given for " + std::to_string(e.data_size), path_);
  e.bytes = std::move(bytes);
  entries_.push_back(std::move(e));
  return static_cast<int>(entries_.size()) - 1;
}

Status NpzWriter::pwrite_all(std::uint64_t offset, std::string_view bytes) const {
  std::size_t done = 0;
  while (done < bytes.size()) {
    const ssize_t n = ::pwrite(fd_, bytes.data() + done, bytes.size() - done, static_cast<off_t>(offset + done));
    if (n < 0) {
      if (errno == EINTR) continue;
      return io("write failed", errno);
    }
    done += static_cast<std::size_t>(n);
  }
  return {};
}

Status NpzWriter::lay_out() {
  std::uint64_t at = 0;
  for (Entry& e : entries_) {
    const std::uint64_t size = e.header.size() + e.data_size;
    e.zip64 = size >= options_.zip64_limit || at >= options_.zip64_limit;
    e.local_offset = at;
    e.data_offset = at + local_header_size(e.name, e.zip64) + e.header.size();
    at = e.data_offset + e.data_size;
  }
  end_ = at;
  if (::ftruncate(fd_, static_cast<off_t>(end_)) != 0) return io("cannot size the temporary file", errno);
  for (const Entry& e : entries_) {
    SF_TRY(pwrite_all(e.data_offset - e.header.size(), e.header));
    if (!e.bytes.empty()) SF_TRY(pwrite_all(e.data_offset, e.bytes));
  }
  laid_out_ = true;
  return {};
}

Status NpzWriter::write(int array, std::uint64_t offset, std::string_view bytes) {
  if (!laid_out_ || array < 0 || array >= static_cast<int>(entries_.size()))
    return make_error(ErrorCode::internal, "npz write before lay_out or to an unknown array", path_);
  const Entry& e = entries_[array];
  if (offset + bytes.size() > e.data_size)
    return make_error(ErrorCode::internal, "npz write past the end of '" + e.name + "'", path_);
  return pwrite_all(e.data_offset + offset, bytes);
}

Result<std::uint32_t> NpzWriter::crc_of(const Entry& e) const {
  std::uint32_t crc = 0;
  std::string buf(std::size_t{1} << 20, '\0');
  std::uint64_t at = e.data_offset - e.header.size();
  const std::uint64_t stop = e.data_offset + e.data_size;
  while (at < stop) {
    const std::size_t want = static_cast<std::size_t>(std::min<std::uint64_t>(buf.size(), stop - at));
    const ssize_t n = ::pread(fd_, buf.data(), want, static_cast<off_t>(at));
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) return io("cannot read back the temporary file", n < 0 ? errno : EIO);
    crc = crc32(std::string_view(buf.data(), static_cast<std::size_t>(n)), crc);
    at += static_cast<std::uint64_t>(n);
  }
  return crc;
}

std::string NpzWriter::central_directory(const std::vector<std::uint32_t>& crcs) const {
  std::string cd;
  for (std::size_t i = 0; i < entries_.size(); ++i) {
    const Entry& e = entries_[i];
    const std::uint64_t size = e.header.size() + e.data_size;
    const bool big_size = e.zip64, big_offset = e.local_offset >= options_.zip64_limit;
    std::string extra;
    if (big_size) {
      put64(extra, size);
      put64(extra, size);
    }
    if (big_offset) put64(extra, e.local_offset);
    if (!extra.empty()) {
      std::string head;
      put16(head, 0x0001);
      put16(head, extra.size());
      extra = head + extra;
    }
    put32(cd, 0x02014b50);
    put16(cd, e.zip64 ? 45 : 20);  // made by: MS-DOS, spec version
    put16(cd, e.zip64 ? 45 : 20);
    put16(cd, 0);
    put16(cd, 0);
    put16(cd, 0);
    put16(cd, kDosDate);
    put32(cd, crcs[i]);
    put32(cd, big_size ? kMax32 : size);
    put32(cd, big_size ? kMax32 : size);
    put16(cd, e.name.size());
    put16(cd, extra.size());
    put16(cd, 0);  // comment
    put16(cd, 0);  // disk
    put16(cd, 0);  // internal attributes
    put32(cd, 0);  // external attributes
    put32(cd, big_offset ? kMax32 : e.local_offset);
    cd += e.name;
    cd += extra;
  }
  const std::uint64_t count = entries_.size(), cd_offset = end_, cd_size = cd.size();
  const bool zip64 = count >= 0xFFFF || cd_offset >= options_.zip64_limit || cd_size >= options_.zip64_limit;
  if (zip64) {
    put32(cd, 0x06064b50);
    put64(cd, 44);
    put16(cd, 45);
    put16(cd, 45);
    put32(cd, 0);
    put32(cd, 0);
    put64(cd, count);
    put64(cd, count);
    put64(cd, cd_size);
    put64(cd, cd_offset);
    put32(cd, 0x07064b50);
    put32(cd, 0);
    put64(cd, cd_offset + cd_size);
    put32(cd, 1);
  }
  put32(cd, 0x06054b50);
  put16(cd, 0);
  put16(cd, 0);
  put16(cd, zip64 ? 0xFFFF : count);
  put16(cd, zip64 ? 0xFFFF : count);
  put32(cd, zip64 ? kMax32 : cd_size);
  put32(cd, zip64 ? kMax32 : cd_offset);
  put16(cd, 0);
  return cd;
}

Status NpzWriter::commit() {
  if (!laid_out_ || committed_) return make_error(ErrorCode::internal, "npz commit before lay_out or twice", path_);
  std::vector<std::uint32_t> crcs;
  for (const Entry& e : entries_) {
    SF_ASSIGN(const std::uint32_t crc, crc_of(e));
    crcs.push_back(crc);
    SF_TRY(pwrite_all(e.local_offset, local_header(e.name, e.header.size() + e.data_size, e.zip64, crc)));
  }
  SF_TRY(pwrite_all(end_, central_directory(crcs)));
  const std::string base = std::filesystem::path(path_).filename().string();
  struct stat old {};
  if (options_.replace && ::fstatat(folder_fd_, base.c_str(), &old, AT_SYMLINK_NOFOLLOW) == 0 &&
      ::fchmod(fd_, old.st_mode & 07777) != 0)
    return io("cannot keep the replaced file's permissions", errno);
  if (::fsync(fd_) != 0) return io("fsync failed", errno);
  const unsigned flags = options_.replace ? 0 : RENAME_NOREPLACE;
  if (::renameat2(folder_fd_, tmp_.c_str(), folder_fd_, base.c_str(), flags) != 0) {
    const int err = errno;
    if (err == EEXIST) return make_error(ErrorCode::conflict, "a file appeared there while the archive was written", path_);
    return io("cannot rename into place", err);
  }
  committed_ = true;
  if (::fsync(folder_fd_) != 0) warning_ = errno_text("the file is in place but may not be durable yet (folder fsync)", errno);
  return {};
}

}  // namespace stylefill
