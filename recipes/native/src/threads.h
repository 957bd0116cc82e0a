/* Threads for the kernels that split work (frames.c, growth.c, growth_topology.c): POSIX
 * threads, or Win32's where there are none, behind one small interface, and how many
 * threads the growth kernels split a job of n items over (growth.c: 1 below the configured
 * size, else the configured count or the online CPUs, at most 4; bp_growth_walk_config sets
 * both, for the tests). Results never depend on the thread count: each job that splits puts
 * its parts back in order. */
#ifndef BP_THREADS_H
#define BP_THREADS_H

#include <stdint.h>

int64_t bp_growth_threads(int64_t n);

/* A thread function is declared BP_THREAD_FN(name, arg) { ...; BP_THREAD_END; }.
 * bp_thread_start returns 0 when the thread runs. */
#if defined(_WIN32)
#define WIN32_LEAN_AND_MEAN
#define NOMINMAX
#include <windows.h>
#undef near /* <windows.h> defines near and far as nothing; the kernels use both as names */
#undef far
typedef HANDLE bp_thread;
#define BP_THREAD_FN(name, arg) static DWORD WINAPI name(LPVOID arg)
#define BP_THREAD_END return 0
static inline int bp_thread_start(bp_thread *t, LPTHREAD_START_ROUTINE fn, void *arg) {
    *t = CreateThread(NULL, 0, fn, arg, 0, NULL);
    return *t != NULL ? 0 : -1;
}
static inline void bp_thread_join(bp_thread t) {
    WaitForSingleObject(t, INFINITE);
    CloseHandle(t);
}
static inline void bp_thread_detach(bp_thread t) { CloseHandle(t); }
static inline void bp_thread_yield(void) { SwitchToThread(); }
static inline long bp_online_cpus(void) {
    SYSTEM_INFO s;
    GetSystemInfo(&s);
    return (long)s.dwNumberOfProcessors;
}
#else
#include <pthread.h>
#include <sched.h>
#include <unistd.h>
typedef pthread_t bp_thread;
#define BP_THREAD_FN(name, arg) static void *name(void *arg)
#define BP_THREAD_END return NULL
static inline int bp_thread_start(bp_thread *t, void *(*fn)(void *), void *arg) {
    return pthread_create(t, NULL, fn, arg);
}
static inline void bp_thread_join(bp_thread t) { pthread_join(t, NULL); }
static inline void bp_thread_detach(bp_thread t) { pthread_detach(t); }
static inline void bp_thread_yield(void) { sched_yield(); }
static inline long bp_online_cpus(void) { return sysconf(_SC_NPROCESSORS_ONLN); }
#endif

#endif
