#include "mocart/seq.hpp"

#include "mocart/channels.hpp"
#include "mocart/wire.hpp"

#include <algorithm>
#include <vector>

namespace mocart {

bool typeCarriesSeq(uint64_t fp) {
  // The types of the channel table's numbered channels (their types are fixed at build time).
  static const std::vector<uint64_t> types = [] {
    std::vector<uint64_t> v;
    for (const channels::Info& c : channels::all()) {
      const uint64_t type_fp = c.numbered ? wire::fingerprintOf(c.type.substr(c.type.find('.') + 1)) : 0;
      if (type_fp && std::find(v.begin(), v.end(), type_fp) == v.end()) v.push_back(type_fp);
    }
    return v;
  }();
  return std::find(types.begin(), types.end(), fp) != types.end();
}

}  // namespace mocart
