#pragma once
// Allocator tuning for frame-by-frame processing. Every frame allocates and frees the same large
// buffers (OpenCV SIFT's float pyramid on the doubled 1280x960 image alone is about 60 MB, plus
// the organised clouds of the plane extraction). glibc serves blocks above its mmap threshold
// with fresh mmap()s and returns freed heap tops to the kernel above its trim threshold, so each
// frame page-faults its buffers in again. On this machine kind (a paravirtualised VM, where a page
// fault is expensive) that was half of the front end's time: paper_scene1, BA off, median front
// end 200 -> 95 ms per frame (docs/performance.md). Keeping the buffers mapped removes it.
namespace jr {

// Raises glibc's mmap threshold to its maximum (32 MiB) and its trim threshold to 512 MiB, so
// per-frame buffers are reused instead of being unmapped and faulted in again. Peak memory is
// unchanged (it is the same buffers); memory freed below the peak is kept for reuse. Call once,
// first thing in main. Does nothing and returns false when the environment variable
// GLIBC_TUNABLES mentions glibc.malloc (the user's own setting wins), when JR_MALLOC_TUNING=0, or
// on a C library other than glibc; returns true when the thresholds were set.
bool TuneAllocatorForFrames();

}  // namespace jr
