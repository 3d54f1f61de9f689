#pragma once

namespace sfvo {

/// Makes the C heap keep freed large blocks for reuse instead of handing them back to the kernel.
///
/// Why: glibc serves blocks above its mmap threshold (at most 32 MiB by default) with fresh pages
/// and unmaps them on free, so every page of every such tensor is faulted in again on first touch.
/// LibTorch on the CPU frees and reallocates tensors of hundreds of MiB at every layer (the
/// confidence head's attention scores at 480x640: 4 x 4800 x 4800 floats, 368 MB), and on the
/// project's dev machine those faults cost more than ten times the arithmetic: one encoder layer
/// took 3.0 s with fresh pages and 0.24 s with reused ones, a 480x640 frame 45.6 s and 6.5 s
/// (docs/benchmarks.md). The price is a resident size that stays near the peak instead of falling
/// between frames.
///
/// Every program calls this through run_main, the test runner at start-up; a program embedding the
/// library calls it once before its first large allocation. Returns false, changing nothing, where
/// the environment has SFVO_RETURN_FREED_MEMORY=1 (for a machine short of memory), the C library is
/// not glibc or it refuses the settings.
bool keep_freed_memory_for_reuse();

/// Hands the heap's free pages back to the kernel now, wherever they lie (glibc's malloc_trim; a
/// no-op elsewhere). For a program that keeps freed memory and then builds long-lived objects
/// among its tensors: a TorchScript trace's graph nodes pinned the freed blocks of each traced pass
/// (an export at 320x448 grew by 2 GB a method, 8.5 GB in all; 480x640 ran out of 23 GB), so the
/// exporter calls this after each method.
void return_free_heap_memory();

}  // namespace sfvo
