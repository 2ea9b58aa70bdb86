#pragma once
// NumPy's .npz archive: a ZIP file (stored, uncompressed) of .npy arrays (format 1.0),
// which numpy.load opens without pickle. Written in three steps so that arrays larger
// than memory stream: declare every array (name, dtype, shape), lay the archive out,
// then write each array's bytes at any offset (pwrite into a temporary file beside the
// target) and commit: CRC-32s, the ZIP directories (ZIP64 records where an entry or
// the archive passes 4 GiB), fsync and one rename. The same declarations and bytes give
// the same file: entries in declaration order, a fixed 1980-01-01 timestamp, no host data.

#include <cstdint>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "stylefill/base/result.hpp"

namespace stylefill {

// One array's NumPy type: `descr` as .npy writes it ("<f8", "<i8", "|b1", "<U12",
// "|S40") and its item size in bytes.
struct NpyType {
  std::string descr;
  std::size_t item_size = 0;
};
inline NpyType npy_f8() { return {"<f8", 8}; }
inline NpyType npy_i8() { return {"<i8", 8}; }
inline NpyType npy_bool() { return {"|b1", 1}; }
// Fixed-width text of `width` code points (UTF-32 little-endian); ASCII input only.
inline NpyType npy_text(std::size_t width) { return {"<U" + std::to_string(width), 4 * width}; }
// Fixed-width bytes, e.g. a JSON document as a 0-d array (numpy gives a bytes object).
inline NpyType npy_bytes(std::size_t width) { return {"|S" + std::to_string(width), width}; }

// The .npy header (magic, version 1.0, the dict padded to a multiple of 64 bytes).
std::string npy_header(const NpyType& type, std::span<const std::int64_t> shape);

// UTF-8 strings as the bytes of an "<U{width}" array (UTF-32LE), width = the longest in
// code points (at least 1). Invalid UTF-8 is an error naming `what`.
Result<std::pair<NpyType, std::string>> npy_text_array(std::span<const std::string> values, const std::string& what);

class NpzWriter {
 public:
  struct Options {
    // Entries whose size, or offset, reaches this many bytes get ZIP64 records. Only
    // tests lower it (to check ZIP64 archives on small data).
    std::uint64_t zip64_limit = 0xFFFFFFFFull;
    // Replace an existing file at the path (keeping its permission bits); false: the
    // final rename refuses to (renameat2 RENAME_NOREPLACE), a conflict error.
    bool replace = false;
  };

  // A writer for `path`: the folder part is followed as given; the temporary file is
  // ".NAME.stylefill-npz-PID-RANDOM" beside it, flocked while it is written. Unlocked
  // ones (left by a killed writer) are removed first.
  static Result<NpzWriter> create(const std::string& path, Options options);
  static Result<NpzWriter> create(const std::string& path) { return create(path, Options{}); }
  NpzWriter(NpzWriter&& o) noexcept;
  NpzWriter& operator=(NpzWriter&&) = delete;
  ~NpzWriter();  // removes the temporary file unless committed

  // Declares array `name` (the key numpy.load gives; "a/b" is allowed) before lay_out.
  // Returns its handle. `bytes`, when given, is its whole data (small arrays); else the
  // data comes through write(). Duplicate names are an error.
  Result<int> declare(const std::string& name, const NpyType& type, std::vector<std::int64_t> shape,
                      std::string bytes = {});
  // Fixes every entry's place and writes the given bytes; afterwards only write and commit.
  Status lay_out();
  // Writes `bytes` into array `array`'s data at byte `offset` (bounds checked).
  Status write(int array, std::uint64_t offset, std::string_view bytes);
  // Checksums, directories, fsync, then the rename to `path` and an fsync of the folder.
  // Once renamed the file is in place: a failing folder fsync is a warning, not an error.
  Status commit();
  // What went wrong after the file was in place ("" when nothing did).
  const std::string& warning() const { return warning_; }
  // Bytes of the archive (valid after lay_out).
  std::uint64_t size() const { return end_; }

 private:
  struct Entry {
    std::string name;  // "key.npy"
    std::string header;
    std::uint64_t data_size = 0;  // bytes after the .npy header
    std::string bytes;            // given at declare
    std::uint64_t local_offset = 0, data_offset = 0;
    bool zip64 = false;
  };
  NpzWriter() = default;
  Status open_temporary(const std::string& base);  // a new flocked ".BASE.stylefill-npz-..." in the folder
  Status pwrite_all(std::uint64_t offset, std::string_view bytes) const;
  Result<std::uint32_t> crc_of(const Entry& e) const;
  std::string central_directory(const std::vector<std::uint32_t>& crcs) const;
  Error io(const std::string& what, int err) const;

  Options options_;
  std::string path_, folder_, tmp_;
  int fd_ = -1, folder_fd_ = -1;
  std::vector<Entry> entries_;
  std::uint64_t end_ = 0;
  bool laid_out_ = false, committed_ = false;
  std::string warning_;
};

// CRC-32 (ISO-HDLC, as ZIP uses) of `bytes`, continuing from `crc` (0 to start).
std::uint32_t crc32(std::string_view bytes, std::uint32_t crc = 0);

}  // namespace stylefill
