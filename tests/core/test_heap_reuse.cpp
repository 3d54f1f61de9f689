#include <catch2/catch.hpp>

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
