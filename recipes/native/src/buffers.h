/* Growable buffers for the kernels (growth.c, growth_topology.c). */
#ifndef BP_BUFFERS_H
#define BP_BUFFERS_H

#include <stdint.h>
#include <stdlib.h>
#if defined(__linux__)
#include <sys/mman.h>
#endif

/* a buffer grown to hold at least `need` items of `size` bytes (doubling); large ones asked
 * for in transparent huge pages (a 4 KiB page fault costs ~4 us here); 0 when out of memory */
static inline int grow(void **buf, int64_t *cap, int64_t need, size_t size) {
    if (need <= *cap) return 1;
    int64_t c = *cap > 0 ? *cap : 1024;
    while (c < need) c *= 2;
    void *q = realloc(*buf, (size_t)c * size);
    if (q == NULL) return 0;
#if defined(__linux__) && defined(MADV_HUGEPAGE)
    size_t bytes = (size_t)c * size, page = 4096;
    if (bytes >= ((size_t)4 << 20)) {
        uintptr_t from = ((uintptr_t)q + page - 1) / page * page;
        madvise((void *)from, ((uintptr_t)q + bytes - from) / page * page, MADV_HUGEPAGE);
    }
#endif
    *buf = q;
    *cap = c;
    return 1;
}

#endif
