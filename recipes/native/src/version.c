/* The library's version: callers may check which kernels it holds (recipes/native). */
#include <stdint.h>

int64_t bp_kernels_version(void) { return 1; }
