#pragma once
// Whole-clip spectra of decomposed clips, computed once and shared within one run: a
// fill builds one style database per style, every one of them reads the same neutral
// clips, and the fill's targets are neutral clips too. An entry belongs to a Motion
// object (immutable; a clip decomposed again, or released and loaded again, misses) and
// to the layout it was computed on; a lookup on another layout misses. The databases'
// spectra have no phases; a target's, which has, replaces its clip's entry.

#include <map>
#include <memory>
#include <mutex>
#include <vector>

#include "stylefill/transfer/core.hpp"

namespace stylefill::transfer {

class SpectrumCache {
 public:
  // The spectra of `motion` on `layout`, or null. Thread safe.
  std::shared_ptr<const ClipSpectrum> find(const std::shared_ptr<const motion::Motion>& motion,
                                           const std::vector<motion::DofInfo>& layout) const;
  // Keeps `spectrum` (of `motion` on `layout`), replacing an entry on another layout. Thread safe.
  void put(const std::shared_ptr<const motion::Motion>& motion, const std::vector<motion::DofInfo>& layout,
           std::shared_ptr<const ClipSpectrum> spectrum);
  std::size_t size() const;

 private:
  struct Entry {
    std::weak_ptr<const motion::Motion> motion;  // expired: the address may be another Motion's now
    std::vector<motion::DofInfo> layout;
    std::shared_ptr<const ClipSpectrum> spectrum;
  };
  mutable std::mutex mutex_;
  std::map<const motion::Motion*, Entry> entries_;
};

}  // namespace stylefill::transfer
