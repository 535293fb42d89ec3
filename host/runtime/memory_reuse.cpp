#include "host/runtime/memory_reuse.h"

#include <cstdlib>  // defines __GLIBC__ where the C library is glibc

#if defined(__GLIBC__)
#include <malloc.h>
#endif

namespace semfuse::host {

void keep_freed_memory_for_reuse() {
#if defined(__GLIBC__)
  // Every block comes from the heap, where a freed block is reused, split
  // or merged with its neighbours. Blocks past glibc's largest threshold
  // (32 MiB on 64-bit systems) would otherwise each get a fresh mapping:
  // whole meshes, volume downloads and, on a CPU device (lavapipe), every
  // large buffer of device memory, which the CRF frees and allocates again
  // within one run. (If the heap cannot grow, glibc still maps.) With no
  // mappings allowed, the mmap threshold no longer matters.
  mallopt(M_MMAP_MAX, 0);
  // Never trim the heap top: the next frame would fault it in again.
  mallopt(M_TRIM_THRESHOLD, -1);
#endif
}

}  // namespace semfuse::host
