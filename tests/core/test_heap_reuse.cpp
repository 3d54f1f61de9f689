#include <catch2/catch.hpp>

#include <unistd.h>

#include <cstdio>
#include <cstdlib>
#include <cstring>

#if defined(__GLIBC__)
#include <malloc.h>
#endif

#include "sfvo/core/heap_reuse.h"

// mallinfo2 (size_t fields) exists from glibc 2.33 on; older C libraries only run the opt-out case.
#if defined(__GLIBC__) && (__GLIBC__ > 2 || (__GLIBC__ == 2 && __GLIBC_MINOR__ >= 33))
#define SFVO_HAS_MALLINFO2 1
#endif

TEST_CASE("a freed large block stays in the heap for the next allocation", "[core]") {
#if defined(SFVO_HAS_MALLINFO2)
  REQUIRE(sfvo::keep_freed_memory_for_reuse());
  // 256 MiB, far above glibc's default mmap threshold (at most 32 MiB): without the setting the
  // block is a mapping of its own (hblkhd) and goes back to the kernel on free.
  constexpr std::size_t kBytes = std::size_t{256} << 20;
  void* block = std::malloc(kBytes);
  REQUIRE(block != nullptr);
  std::memset(block, 1, kBytes);
  const auto in_use = mallinfo2();
  CHECK(in_use.hblkhd < kBytes);
  std::free(block);
  const auto freed = mallinfo2();
  INFO("free bytes the heap holds after the free: " << freed.fordblks);
  CHECK(freed.fordblks >= kBytes);
#elif !defined(__GLIBC__)
  CHECK_FALSE(sfvo::keep_freed_memory_for_reuse());
#endif
}

TEST_CASE("SFVO_RETURN_FREED_MEMORY=1 leaves the heap's settings alone", "[core]") {
  setenv("SFVO_RETURN_FREED_MEMORY", "1", 1);
  const bool changed = sfvo::keep_freed_memory_for_reuse();
  unsetenv("SFVO_RETURN_FREED_MEMORY");
  CHECK_FALSE(changed);
}

TEST_CASE("return_free_heap_memory hands a kept block's pages back to the kernel", "[core]") {
#if defined(SFVO_HAS_MALLINFO2)
  REQUIRE(sfvo::keep_freed_memory_for_reuse());
  // A small block allocated after the big one keeps the heap's top from shrinking at the free, as
  // a trace's graph nodes did between a pass's tensors: only a trim of free pages wherever they lie
  // gives the memory back.
  constexpr std::size_t kBytes = std::size_t{192} << 20;
  auto resident_bytes = [] {
    long pages = 0, resident = 0;
    FILE* statm = std::fopen("/proc/self/statm", "r");
    REQUIRE(statm != nullptr);
    REQUIRE(std::fscanf(statm, "%ld %ld", &pages, &resident) == 2);
    std::fclose(statm);
    return static_cast<double>(resident) * static_cast<double>(sysconf(_SC_PAGESIZE));
  };
  void* block = std::malloc(kBytes);
  REQUIRE(block != nullptr);
  std::memset(block, 1, kBytes);
  void* pin = std::malloc(64);
  REQUIRE(pin != nullptr);
  std::free(block);
  const double kept = resident_bytes();
  sfvo::return_free_heap_memory();
  const double trimmed = resident_bytes();
  INFO("resident before and after the trim: " << kept / (1 << 20) << " and " << trimmed / (1 << 20) << " MiB");
  CHECK(kept - trimmed > 0.9 * static_cast<double>(kBytes));
  std::free(pin);
#endif
}
