#include "sfvo/core/heap_reuse.h"

#include <cstdlib>
#include <cstring>

#if defined(__GLIBC__)
#include <malloc.h>
#endif

namespace sfvo {

bool keep_freed_memory_for_reuse() {
  const char* opt_out = std::getenv("SFVO_RETURN_FREED_MEMORY");
  if (opt_out != nullptr && std::strcmp(opt_out, "1") == 0) return false;
#if defined(__GLIBC__)
  // Blocks up to 1 GiB come from the heap (this also switches off glibc's dynamic threshold, which
  // stops at 32 MiB), and the heap never shrinks: a trim threshold, however high, is crossed as soon
  // as a frame's few freed blocks of a few hundred MB coalesce at the top, and the next frame then
  // faults them all in again.
  constexpr int kOneGiB = 1 << 30;
  return mallopt(M_MMAP_THRESHOLD, kOneGiB) == 1 && mallopt(M_TRIM_THRESHOLD, -1) == 1;
#else
  return false;
#endif
}

void return_free_heap_memory() {
#if defined(__GLIBC__)
  malloc_trim(0);
#endif
}

}  // namespace sfvo
