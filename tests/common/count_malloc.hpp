#pragma once
// Include in exactly one source of a test program: interposes glibc's malloc family for the whole
// binary and counts every allocation, which catches operator new (it calls malloc) and Eigen's
// own aligned_malloc alike: counting operator new alone misses the latter. Under a sanitizer,
// which owns malloc, nothing is interposed: FLATFLOOR_COUNT_MALLOC is then undefined and a test
// skips itself.

#include <atomic>
#include <cstddef>

#if defined(__has_feature)
#if __has_feature(address_sanitizer)
#define FLATFLOOR_UNDER_ASAN 1
#endif
#endif
#if defined(__SANITIZE_ADDRESS__)
#define FLATFLOOR_UNDER_ASAN 1
#endif

#if defined(__GLIBC__) && !defined(FLATFLOOR_UNDER_ASAN)
#define FLATFLOOR_COUNT_MALLOC 1
#endif

namespace flatfloor::tests {
inline std::atomic<long> allocations{0};
}  // namespace flatfloor::tests

#ifdef FLATFLOOR_COUNT_MALLOC
// glibc's manual ("Replacing malloc"): malloc, free, calloc and realloc are replaced together.
extern "C" {
void* __libc_malloc(std::size_t);
void* __libc_calloc(std::size_t, std::size_t);
void* __libc_realloc(void*, std::size_t);
void __libc_free(void*);

void* malloc(std::size_t size) {
  ++flatfloor::tests::allocations;
  return __libc_malloc(size);
}
void* calloc(std::size_t n, std::size_t size) {
  ++flatfloor::tests::allocations;
  return __libc_calloc(n, size);
}
void* realloc(void* p, std::size_t size) {
  ++flatfloor::tests::allocations;
  return __libc_realloc(p, size);
}
void free(void* p) { __libc_free(p); }
}
#endif
