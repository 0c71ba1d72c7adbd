// RT_ASSERT: a debug-only precondition check for kernels (which never throw).
#pragma once

#include <cstdio>
#include <cstdlib>

#if defined(RT_DEBUG)
#define RT_ASSERT(cond)                                                                        \
    do {                                                                                       \
        if (!(cond)) {                                                                         \
            std::fprintf(stderr, "%s:%d: assertion failed: %s\n", __FILE__, __LINE__, #cond);  \
            std::abort();                                                                      \
        }                                                                                      \
    } while (0)
#else
#define RT_ASSERT(cond) ((void)0)
#endif
