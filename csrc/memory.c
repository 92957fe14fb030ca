/* memory.c - advice to the system on memory the kernel is handed. */
#define _DEFAULT_SOURCE  /* madvise and its advice, outside strict C99 */

#include <stdint.h>
#include <unistd.h>

#include "halftone.h"

#if defined(__linux__)
#include <sys/mman.h>
#endif

void ht_advise_sparse(void *p, size_t bytes)
{
#if defined(__linux__) && defined(MADV_NOHUGEPAGE)
    const long page = sysconf(_SC_PAGESIZE);
    if (!p || page <= 0) return;
    /* whole pages inside [p, p + bytes): madvise takes page-aligned ranges */
    const uintptr_t start = ((uintptr_t)p + (uintptr_t)page - 1) & ~((uintptr_t)page - 1);
    const uintptr_t end = ((uintptr_t)p + bytes) & ~((uintptr_t)page - 1);
    if (end > start) (void)madvise((void *)start, end - start, MADV_NOHUGEPAGE);  /* advice only */
#else
    (void)p;
    (void)bytes;
#endif
}
