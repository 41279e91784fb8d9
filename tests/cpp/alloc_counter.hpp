// Counts heap allocations: replaces the global operator new/delete of the one test executable that
// includes this header (include it in exactly one translation unit). Set g_counting around the
// calls under test and read g_allocations.
#pragma once

#include <atomic>
#include <cstdlib>
#include <new>

// malloc/free back every new/delete here, so the pairs match.
#if defined(__GNUC__) && !defined(__clang__)
#pragma GCC diagnostic ignored "-Wmismatched-new-delete"
#endif

static std::atomic<long> g_allocations{0};
static std::atomic<bool> g_counting{false};

void* operator new(std::size_t n) {
  if (g_counting.load()) g_allocations.fetch_add(1);
  if (void* p = std::malloc(n ? n : 1)) return p;
  throw std::bad_alloc();
}
void operator delete(void* p) noexcept { std::free(p); }
void operator delete(void* p, std::size_t) noexcept { std::free(p); }
void* operator new[](std::size_t n) { return operator new(n); }
void operator delete[](void* p) noexcept { std::free(p); }
void operator delete[](void* p, std::size_t) noexcept { std::free(p); }
