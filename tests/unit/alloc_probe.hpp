// The largest single heap allocation (operator new) since the last reset, for tests that check that hostile input
// is rejected without allocating what it claims. alloc_probe.cpp replaces the global operator new of the test binary.
#pragma once

#include <cstddef>

namespace mocart::test {
void resetLargestAllocation();
size_t largestAllocation();
/// How many heap allocations (operator new, every form) the process has made so far: the difference over a loop is
/// its allocations (tests that check a hot path allocates nothing per message).
size_t allocationCount();
}  // namespace mocart::test
