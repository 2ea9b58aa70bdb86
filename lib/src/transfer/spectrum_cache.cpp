#include "stylefill/transfer/spectrum_cache.hpp"

namespace stylefill::transfer {

std::shared_ptr<const ClipSpectrum> SpectrumCache::find(const LibraryClip& clip,
                                                        const std::vector<motion::DofInfo>& layout) const {
  std::lock_guard<std::mutex> lock(mutex_);
  const auto it = entries_.find(clip.id);
  if (it == entries_.end() || it->second.motion.lock() != clip.motion || it->second.layout != layout) return nullptr;
  return it->second.spectrum;
}

void SpectrumCache::put(const LibraryClip& clip, const std::vector<motion::DofInfo>& layout,
                        std::shared_ptr<const ClipSpectrum> spectrum) {
  std::lock_guard<std::mutex> lock(mutex_);
  entries_[clip.id] = Entry{clip.motion, layout, std::move(spectrum)};
}

std::size_t SpectrumCache::size() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return entries_.size();
}

}  // namespace stylefill::transfer
