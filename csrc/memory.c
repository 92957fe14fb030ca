/* memory.c - what the kernel asks of the system's memory: advice on the
 * arrays it is handed, and its threads' stacks. */
#define _DEFAULT_SOURCE  /* madvise and its advice, outside strict C99 */

#include <limits.h>
#include <stdint.h>
#include <unistd.h>

#include "halftone.h"
#include "internal.h"

#if defined(__linux__)
#include <sys/mman.h>
#endif
#if defined(__GLIBC__)
#include <malloc.h>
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

int ht_keep_freed_memory(size_t mmap_threshold, size_t trim_threshold)
{
#if defined(__GLIBC__) && defined(M_MMAP_THRESHOLD) && defined(M_TRIM_THRESHOLD)
    /* glibc hands back the top of its heap once 128 KiB of it is free and
     * maps larger blocks on their own, both adjusted as it goes; setting
     * either fixes both, so both are set. */
    if (mmap_threshold > INT_MAX || trim_threshold > INT_MAX) return 0;
    return mallopt(M_MMAP_THRESHOLD, (int)mmap_threshold) == 1
        && mallopt(M_TRIM_THRESHOLD, (int)trim_threshold) == 1;
#else
    (void)mmap_threshold;
    (void)trim_threshold;
    return 0;
#endif
}

/* Room for the deepest path (the recursion of the subdivision, then an
 * anti-aliased pixel's exact areas) many times over; only what is used is
 * ever paged in. */
#define HT_THREAD_STACK ((size_t)4 << 20)

int ht__start_thread(pthread_t *id, void *(*run)(void *), void *arg)
{
    pthread_attr_t attr;
    if (pthread_attr_init(&attr) != 0) return pthread_create(id, NULL, run, arg);
    (void)pthread_attr_setstacksize(&attr, HT_THREAD_STACK);  /* else the default */
    const int status = pthread_create(id, &attr, run, arg);
    pthread_attr_destroy(&attr);
    return status;
}

void ht__run_threads(int32_t threads, void *(*run)(void *), void *args, size_t arg_size)
{
    pthread_t ids[HT_MAX_THREADS];
    int started[HT_MAX_THREADS] = {0};
    char *at = args;
    if (threads > HT_MAX_THREADS) threads = HT_MAX_THREADS;
    for (int32_t t = 1; t < threads; t++)
        started[t] = ht__start_thread(&ids[t], run, at + (size_t)t * arg_size) == 0;
    run(at);
    for (int32_t t = 1; t < threads; t++) {
        if (started[t]) pthread_join(ids[t], NULL);
        else run(at + (size_t)t * arg_size);  /* no thread to be had: here */
    }
}
