#include "host/runtime/memory_reuse.h"

#include <cstdlib>  // defines __GLIBC__ where the C library is glibc

#if defined(__GLIBC__)
#include <malloc.h>
#endif

namespace semfuse::host {

void keep_freed_memory_for_reuse() {
#if defined(__GLIBC__)
  // Blocks up to glibc's largest allowed threshold (32 MiB on 64-bit
  // systems) come from the heap, where a freed block is reused; larger ones
  // (whole meshes, volume downloads) are rare and still get their own
  // mapping. Setting the threshold also turns off its adaptive growth.
  mallopt(M_MMAP_THRESHOLD, 32 << 20);
  // Never trim the heap top: the next frame would fault it in again.
  mallopt(M_TRIM_THRESHOLD, -1);
#endif
}

}  // namespace semfuse::host
