/* The threads of dhkin's compiled batches: how many, and running a worker on them.
 *
 * Shared by the C modules of the package (included, each gets its own static copy). A batch runs
 * over one thread per core the process may use (its CPU affinity), or over DHKIN_NUM_THREADS
 * threads when that environment variable holds a positive integer, never more threads than it
 * has chunks of work; the workers take chunks from a shared counter, so a thread that cannot
 * start only leaves its share to the others.
 */
#ifndef DHKIN_THREADS_H
#define DHKIN_THREADS_H

#include <pthread.h>
#include <sched.h>
#include <stddef.h>
#include <stdlib.h>
#include <unistd.h>

#define DHKIN_MAX_THREADS 64

/* DHKIN_NUM_THREADS if it is a positive integer, else the cores this process may run on */
static int dhkin_available_cores(void) {
    const char *env = getenv("DHKIN_NUM_THREADS");
    if (env != NULL && *env != '\0') {
        char *end;
        long v = strtol(env, &end, 10);
        if (*end == '\0' && v > 0)
            return v > DHKIN_MAX_THREADS ? DHKIN_MAX_THREADS : (int)v;
    }
    cpu_set_t set;
    if (sched_getaffinity(0, sizeof set, &set) == 0) {
        int n = CPU_COUNT(&set);
        if (n > 0)
            return n;
    }
    long n = sysconf(_SC_NPROCESSORS_ONLN);
    return n > 0 ? (int)n : 1;
}

/* the threads for `chunks` chunks of work: `requested` (0 or less: dhkin_available_cores()),
 * at most one per chunk and DHKIN_MAX_THREADS, at least 1 */
static long dhkin_thread_count(long requested, long chunks) {
    long threads = requested > 0 ? requested : (chunks > 1 ? dhkin_available_cores() : 1);
    if (threads > chunks)
        threads = chunks;
    if (threads > DHKIN_MAX_THREADS)
        threads = DHKIN_MAX_THREADS;
    return threads < 1 ? 1 : threads;
}

/* worker(args + t·stride) for t = 0..count−1, the first in the calling thread; returns when all
 * are done. Call it with the GIL released. */
static void dhkin_run_threads(void *(*worker)(void *), void *args, size_t stride, long count) {
    pthread_t tid[DHKIN_MAX_THREADS];
    long started = 0;
    for (long t = 1; t < count && t < DHKIN_MAX_THREADS; t++) {
        if (pthread_create(&tid[started], NULL, worker, (char *)args + (size_t)t * stride) != 0)
            break; /* fewer threads: the others take more chunks */
        started++;
    }
    worker(args);
    for (long t = 0; t < started; t++)
        pthread_join(tid[t], NULL);
}

#endif
