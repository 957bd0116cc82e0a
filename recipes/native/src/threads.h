/* How many threads the growth kernels split a job of n items over (growth.c: 1 below the
 * configured size or on Windows, else the configured count or the online CPUs, at most 4;
 * bp_growth_walk_config sets both, for the tests). Results never depend on it: each job
 * that splits puts its parts back in order. */
#ifndef BP_THREADS_H
#define BP_THREADS_H

#include <stdint.h>

int64_t bp_growth_threads(int64_t n);

#endif
