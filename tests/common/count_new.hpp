#pragma once
// Include in exactly one source of a test program: replaces the global operator new for the whole
// binary and counts every call, so a test can assert that a hot path allocates nothing. Not for
// the sanitizer builds, which own operator new themselves.

#include <atomic>
#include <cstdlib>
#include <new>

namespace flatfloor::tests {
inline std::atomic<long> allocations{0};
}  // namespace flatfloor::tests

// GCC pairs gtest's inlined `new` with free() below and warns, though both sides are replaced.
#pragma GCC diagnostic ignored "-Wmismatched-new-delete"

void* operator new(std::size_t size) {
  ++flatfloor::tests::allocations;
  if (void* p = std::malloc(size == 0 ? 1 : size)) return p;
  throw std::bad_alloc();
}
void operator delete(void* p) noexcept { std::free(p); }
void operator delete(void* p, std::size_t) noexcept { std::free(p); }
