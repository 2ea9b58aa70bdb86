#include "stylefill/transfer/spectrum_cache.hpp"

namespace stylefill::transfer {

std::shared_ptr<const ClipSpectrum> SpectrumCache::find(const std::shared_ptr<const motion::Motion>& motion,
                                                        const std::vector<motion::DofInfo>& layout) const {
  std::lock_guard<std::mutex> lock(mutex_);
  const auto it = entries_.find(motion.get());
  if (it == entries_.end() || it->second.motion.lock() != motion || it->second.layout != layout) return nullptr;
  return it->second.spectrum;
}

void SpectrumCache::put(const std::shared_ptr<const motion::Motion>& motion, const std::vector<motion::DofInfo>& layout,
                        std::shared_ptr<const ClipSpectrum> spectrum) {
  std::lock_guard<std::mutex> lock(mutex_);
  entries_[motion.get()] = Entry{motion, layout, std::move(spectrum)};
}

std::size_t SpectrumCache::size() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return entries_.size();
}

}  // namespace stylefill::transfer
