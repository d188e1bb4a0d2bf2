#include "mocart/seq.hpp"

#include <mocart/cart_pose_t.hpp>
#include <mocart/encoders_t.hpp>
#include <mocart/ground_truth_t.hpp>
#include <mocart/gyro_t.hpp>
#include <mocart/markers_world_t.hpp>
#include <mocart/mocap_frame_t.hpp>
#include <mocart/raw_bytes_t.hpp>

namespace mocart {

bool typeCarriesSeq(uint64_t fp) {
  static const uint64_t kTypes[] = {
      static_cast<uint64_t>(encoders_t::getHash()),      static_cast<uint64_t>(gyro_t::getHash()),
      static_cast<uint64_t>(mocap_frame_t::getHash()),   static_cast<uint64_t>(cart_pose_t::getHash()),
      static_cast<uint64_t>(markers_world_t::getHash()), static_cast<uint64_t>(ground_truth_t::getHash()),
      static_cast<uint64_t>(raw_bytes_t::getHash())};
  for (uint64_t t : kTypes) {
    if (t == fp) return true;
  }
  return false;
}

}  // namespace mocart
