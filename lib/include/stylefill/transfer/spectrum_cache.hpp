#pragma once
// Whole-clip spectra of library clips, computed once and shared by the style databases
// of one run: a fill builds one database per style, and every one of them reads the
// same neutral clips. An entry belongs to the clip's Motion object (immutable; a clip
// decomposed again, or released and loaded again, misses) and to the layout it was
// computed on; a lookup on another layout misses.

#include <cstdint>
#include <map>
#include <memory>
#include <mutex>
#include <vector>

#include "stylefill/transfer/core.hpp"
#include "stylefill/transfer/style_db.hpp"

namespace stylefill::transfer {

class SpectrumCache {
 public:
  // The spectra of `clip` on `layout`, or null. Thread safe.
  std::shared_ptr<const ClipSpectrum> find(const LibraryClip& clip, const std::vector<motion::DofInfo>& layout) const;
  // Keeps `spectrum` (of `clip` on `layout`), replacing an entry on another layout. Thread safe.
  void put(const LibraryClip& clip, const std::vector<motion::DofInfo>& layout,
           std::shared_ptr<const ClipSpectrum> spectrum);
  std::size_t size() const;

 private:
  struct Entry {
    std::weak_ptr<const motion::Motion> motion;
    std::vector<motion::DofInfo> layout;
    std::shared_ptr<const ClipSpectrum> spectrum;
  };
  mutable std::mutex mutex_;
  std::map<std::int64_t, Entry> entries_;
};

}  // namespace stylefill::transfer
