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

/* The kernel's threads, started once and kept: a call on several threads
 * hands them its jobs, rather than starting threads of its own and
 * joining them.  Measured here: starting and joining one took 32 us at
 * best and 106 on average, a hand-over to a kept one 4.4 and 12.7 (a
 * small scene's render makes a few such calls, in some 0.5 ms).  One call
 * uses the pool at a time; another, meanwhile (two Python threads
 * rendering, or a job that itself runs threads), starts its own as before. */
static struct {
    pthread_mutex_t busy;         /* held by the call using the pool            */
    pthread_mutex_t lock;         /* guards what follows                         */
    pthread_cond_t go, done;
    int32_t started;              /* workers 1 .. started are running            */
    uint64_t generation;          /* a new call's jobs                           */
    int32_t wanted;               /* workers 1 .. wanted have a job in it        */
    int32_t remaining;            /* of them, not done                           */
    void *(*run)(void *);
    char *args;
    size_t arg_size;
    uint64_t seen_at_start[HT_MAX_THREADS];  /* the generation before a worker's first */
} pool = {PTHREAD_MUTEX_INITIALIZER, PTHREAD_MUTEX_INITIALIZER, PTHREAD_COND_INITIALIZER,
          PTHREAD_COND_INITIALIZER, 0, 0, 0, 0, NULL, NULL, 0, {0}};

static pthread_once_t pool_once = PTHREAD_ONCE_INIT;

/* A forked child has none of its parent's threads: its pool starts empty. */
static void pool_after_fork(void)
{
    pthread_mutex_init(&pool.busy, NULL);
    pthread_mutex_init(&pool.lock, NULL);
    pthread_cond_init(&pool.go, NULL);
    pthread_cond_init(&pool.done, NULL);
    pool.started = 0;
    pool.generation = 0;
    pool.wanted = pool.remaining = 0;
}

static void pool_register(void)
{
    (void)pthread_atfork(NULL, NULL, pool_after_fork);
}

static void *pool_worker(void *arg)
{
    const int32_t me = (int32_t)(intptr_t)arg;
    pthread_mutex_lock(&pool.lock);
    uint64_t seen = pool.seen_at_start[me];  /* (not the generation now: it may be its first) */
    for (;;) {
        while (pool.generation == seen) pthread_cond_wait(&pool.go, &pool.lock);
        seen = pool.generation;
        if (me > pool.wanted) continue;
        void *(*run)(void *) = pool.run;
        void *job = pool.args + (size_t)me * pool.arg_size;
        pthread_mutex_unlock(&pool.lock);
        run(job);
        pthread_mutex_lock(&pool.lock);
        if (--pool.remaining == 0) pthread_cond_signal(&pool.done);
    }
    return NULL;
}

/* run(args + t * arg_size) for t = 0 .. threads - 1, each but the first on
 * a thread started here, then joined: a call while the pool is in use. */
static void run_on_new_threads(int32_t threads, void *(*run)(void *), char *at, size_t arg_size)
{
    pthread_t ids[HT_MAX_THREADS];
    int started[HT_MAX_THREADS] = {0};
    for (int32_t t = 1; t < threads; t++)
        started[t] = ht__start_thread(&ids[t], run, at + (size_t)t * arg_size) == 0;
    run(at);
    for (int32_t t = 1; t < threads; t++) {
        if (started[t]) pthread_join(ids[t], NULL);
        else run(at + (size_t)t * arg_size);  /* no thread to be had: here */
    }
}

void ht__run_threads(int32_t threads, void *(*run)(void *), void *args, size_t arg_size)
{
    char *at = args;
    if (threads > HT_MAX_THREADS) threads = HT_MAX_THREADS;
    if (threads <= 1) {
        run(at);
        return;
    }
    if (pthread_mutex_trylock(&pool.busy) != 0) {
        run_on_new_threads(threads, run, at, arg_size);
        return;
    }
    (void)pthread_once(&pool_once, pool_register);
    /* Workers the pool is short of, each told the generation before its first job */
    pthread_mutex_lock(&pool.lock);
    while (pool.started < threads - 1) {
        pthread_t id;
        pool.seen_at_start[pool.started + 1] = pool.generation;
        if (ht__start_thread(&id, pool_worker, (void *)(intptr_t)(pool.started + 1)) != 0) break;
        pthread_detach(id);
        pool.started++;
    }
    pool.run = run;
    pool.args = at;
    pool.arg_size = arg_size;
    pool.wanted = pool.started < threads - 1 ? pool.started : threads - 1;
    pool.remaining = pool.wanted;
    pool.generation++;
    const int32_t wanted = pool.wanted;
    pthread_cond_broadcast(&pool.go);
    pthread_mutex_unlock(&pool.lock);
    run(at);
    for (int32_t t = wanted + 1; t < threads; t++) run(at + (size_t)t * arg_size);  /* no worker: here */
    pthread_mutex_lock(&pool.lock);
    while (pool.remaining > 0) pthread_cond_wait(&pool.done, &pool.lock);
    pthread_mutex_unlock(&pool.lock);
    pthread_mutex_unlock(&pool.busy);
}
