// The largest single heap allocation (operator new) since the last reset, for tests that check that hostile input
// is rejected without allocating what it claims. alloc_probe.cpp replaces the global operator new of the test binary.
#pragma once

#include <cstddef>

namespace mocart::test {
void resetLargestAllocation();
size_t largestAllocation();
}  // namespace mocart::test
