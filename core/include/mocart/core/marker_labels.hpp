// Marker labels resolved once per stream layout: a mocap stream keeps its labels, in the same order, frame after
// frame, so the string work of finding the wanted markers is done when the layout changes, not per frame.
#pragma once

#include "mocart/core/samples.hpp"

#include <cstdint>
#include <string>
#include <unordered_map>
#include <vector>

namespace mocart {

/// Which of a list of wanted labels each marker of a frame carries. A marker index is resolved (one hash lookup)
/// only when the label at it changes; an unchanged layout costs one comparison per marker and no allocation.
class MarkerLabels {
 public:
  MarkerLabels() = default;
  /// The wanted labels, numbered in order; a label listed twice keeps its first number.
  explicit MarkerLabels(const std::vector<std::string>& wanted);
  void add(const std::string& label);
  /// Any label wanted at all.
  bool any() const { return !labels_.empty(); }
  size_t size() const { return labels_.size(); }
  const std::vector<std::string>& labels() const { return labels_; }
  /// For each marker index of f: the number of its label (into labels()), or -1 if not wanted. A label at two
  /// indices of one frame counts at the first only.
  const std::vector<int>& resolve(const MocapFrame& f);
  /// Times an index had to be resolved by its label (a new layout), for tests.
  int64_t resolutions() const { return resolutions_; }

 private:
  std::vector<std::string> labels_;
  std::unordered_map<std::string, int> number_;
  std::vector<std::string> seen_;  // the label at each index when it was last resolved
  std::vector<int> slot_;          // and its number
  int64_t seen_layout_ = 0;        // the MocapFrame::layout_id of the frame last resolved (0: none known)
  int64_t resolutions_ = 0;
};

}  // namespace mocart
