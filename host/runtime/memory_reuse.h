#pragma once
// Keeps the process's freed heap memory for reuse instead of handing it back
// to the kernel. semfuse allocates and frees the same large buffers every
// frame (decoded images, their conversions, the driver's per-submission
// memory); glibc's defaults serve buffers above an adaptive threshold with
// fresh mmap()s and trim the heap top after frees, so each frame faults its
// buffers in again. A page fault costs well under a microsecond on bare
// metal but 12-14 us on the virtual machines semfuse is benchmarked on,
// where the defaults made decoding a ScanNet .sens frame (640x480) 2.8x and
// a 100-frame reconstruction 1.7x slower (docs/benchmarks.md). On a CPU
// device the same holds for device memory, which lavapipe takes from
// malloc: a CRF run frees about a third of what it allocates and allocates
// it again. Peak memory barely moves: the heap never shrinks, but a freed
// block is reused before it grows (3% more peak host memory on a
// reconstruction with the CRF).
//
// Call once at the start of main(), before threads start. A no-op where the
// C library is not glibc.

namespace semfuse::host {

void keep_freed_memory_for_reuse();

}  // namespace semfuse::host
