#include "mocart/core/marker_labels.hpp"

namespace mocart {

MarkerLabels::MarkerLabels(const std::vector<std::string>& wanted) {
  for (const std::string& l : wanted) add(l);
}

void MarkerLabels::add(const std::string& label) {
  if (number_.emplace(label, static_cast<int>(labels_.size())).second) labels_.push_back(label);
  seen_.clear();  // resolve again with the new label
  slot_.clear();
  seen_layout_ = 0;
}

const std::vector<int>& MarkerLabels::resolve(const MocapFrame& f) {
  const size_t n = f.markers.size();
  // The layout resolved last: the same labels at the same indices, nothing to compare.
  if (f.layout_id != 0 && f.layout_id == seen_layout_ && seen_.size() == n) return slot_;
  seen_layout_ = f.layout_id;
  if (seen_.size() != n) seen_.resize(n), slot_.resize(n, -1);
  bool changed = false;
  for (size_t i = 0; i < n; ++i) {
    if (f.markers[i].label == seen_[i]) continue;
    seen_[i] = f.markers[i].label;
    const auto it = number_.find(seen_[i]);
    slot_[i] = it == number_.end() ? -1 : it->second;
    ++resolutions_;
    changed = true;
  }
  if (changed) {
    // A label at two indices of one frame: only the first is it.
    std::vector<bool> taken(labels_.size(), false);
    for (size_t i = 0; i < n; ++i) {
      if (slot_[i] < 0) continue;
      if (taken[static_cast<size_t>(slot_[i])]) {
        slot_[i] = -1;
      } else {
        taken[static_cast<size_t>(slot_[i])] = true;
      }
    }
  }
  return slot_;
}

}  // namespace mocart
