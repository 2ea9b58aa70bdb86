#pragma once
// File helpers shared by every module: bounded reads of regular files, and
// crash-safe writes, by path or inside an open folder without following links.

#include <cstddef>
#include <string>
#include <string_view>
#include <vector>

#include "stylefill/base/result.hpp"

namespace stylefill {

// Reads a whole regular file into memory; refuses files over `max_bytes`, and
// anything that is not a regular file (a FIFO or device would block or never end).
Result<std::string> read_file(const std::string& path, std::size_t max_bytes = std::size_t{1} << 30);

// An open regular file for reading in pieces (bvh/reader.cpp streams through one).
// Opening never blocks: FIFOs, devices and folders are refused.
class InputFile {
 public:
  static Result<InputFile> open(const std::string& path);
  InputFile(InputFile&& o) noexcept : fd_(o.fd_), size_(o.size_), path_(std::move(o.path_)) { o.fd_ = -1; }
  InputFile& operator=(InputFile&&) = delete;
  ~InputFile();
  // Size when opened.
  std::size_t size() const { return size_; }
  const std::string& path() const { return path_; }
  // Reads up to `n` bytes into `out`; 0 at the end of the file.
  Result<std::size_t> read(char* out, std::size_t n);

 private:
  InputFile(int fd, std::size_t size, std::string path) : fd_(fd), size_(size), path_(std::move(path)) {}
  int fd_ = -1;
  std::size_t size_ = 0;
  std::string path_;
};

// Writes `data` to `path` so that a crash leaves either the old file or the new one:
// a temporary file in the same folder, fsync, rename, fsync of the folder. The folder
// part of `path` is followed as given; a link at `path` itself is replaced.
Status write_file_atomic(const std::string& path, std::string_view data);

// An open folder, for writing below it without ever following a symbolic link:
// every name is one path component resolved against the descriptor with O_NOFOLLOW,
// so a link planted below the folder (even one swapped in while we write) is refused,
// never followed, and nothing lands outside it.
class Dir {
 public:
  // Opens the folder `path`. With `follow_last` false its last component must not be a
  // symbolic link (the components above it are the caller's choice).
  static Result<Dir> open(const std::string& path, bool follow_last);
  Dir(Dir&& o) noexcept : fd_(o.fd_), path_(std::move(o.path_)) { o.fd_ = -1; }
  Dir& operator=(Dir&&) = delete;
  ~Dir();

  const std::string& path() const { return path_; }
  // path() + "/" + name, for messages.
  std::string child(std::string_view name) const;

  enum class Kind { missing, file, folder, link, other };
  // What `name` is, without following a link.
  Result<Kind> kind(const std::string& name) const;
  // The folder `name` inside this one, created (0755) when missing and `create`.
  // A link or a non-folder there is an io error naming it.
  Result<Dir> subdir(const std::string& name, bool create) const;
  // Writes the file `name` crash-safely (temporary file created with O_EXCL, fsync,
  // rename, fsync of the folder). A link at `name` is replaced, never followed; on
  // failure the temporary file is removed and an old `name` is left as it was.
  Status write_file_atomic(const std::string& name, std::string_view data) const;
  // Removes the file or link `name` if it exists (never a folder).
  Status remove_file(const std::string& name) const;
  // Creates the file `name`, which must not exist yet (O_EXCL, no link followed), and
  // writes `data`, without fsync: for a staging folder that nobody sees until it is
  // renamed into place after sync_filesystem().
  Status write_new_file(const std::string& name, std::string_view data) const;
  // Flushes everything written on this folder's filesystem to disk (syncfs(2)).
  Status sync_filesystem() const;
  // The names in this folder, sorted, without "." and "..".
  Result<std::vector<std::string>> list() const;
  // Removes `name` whatever it is: a file, a link (never followed) or a whole folder
  // tree, every level opened with O_NOFOLLOW. A missing `name` is not an error.
  Status remove_tree(const std::string& name) const;
  // Renames `from` to `to` inside this folder. no_replace fails with a conflict when
  // `to` exists; exchange swaps two existing entries atomically (renameat2
  // RENAME_EXCHANGE: a reader sees the old `to` or the new one, never neither). The
  // rename is durable only after sync().
  enum class Rename { no_replace, exchange };
  Status rename(const std::string& from, const std::string& to, Rename mode) const;
  // fsync of this folder (makes renames and creations in it durable).
  Status sync() const;
  // Creates the folder `name`, which must not exist (a conflict if it does), and opens it.
  Result<Dir> make_new_subdir(const std::string& name) const;
  // Takes an exclusive flock on this folder without waiting: false when another open
  // file description holds it. Held until this Dir is destroyed.
  Result<bool> try_lock() const;
  // The device and inode of `name` (not following a link), to tell later whether the
  // entry there is still the same one.
  struct Identity {
    unsigned long long device = 0, inode = 0;
    unsigned mode = 0;
    bool operator==(const Identity& o) const { return device == o.device && inode == o.inode; }
  };
  Result<Identity> identity(const std::string& name) const;
  // Reads the regular file `name` (a link there is refused, never followed), up to `max_bytes`.
  Result<std::string> read_file(const std::string& name, std::size_t max_bytes) const;
  // chmod of this folder itself.
  Status set_mode(unsigned mode) const;

 private:
  Dir(int fd, std::string path) : fd_(fd), path_(std::move(path)) {}
  int fd_ = -1;
  std::string path_;
};

}  // namespace stylefill
