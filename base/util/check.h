// Checks of the code's own invariants, after pbrt's CHECK and DCHECK. A failed check is a
// programming error, never bad input (bad input is an exception that names the file and the
// element): it prints the condition and its place and aborts. SBVH_DCHECK guards the hot
// paths, so it is compiled only where SBVH_DCHECKS is defined: the builders the C++ tests link
// (tests/CMakeLists.txt) and the race check's build, never the timed binaries.
#pragma once

#include <cstdio>
#include <cstdlib>

namespace util {

[[noreturn]] inline void check_failed(const char* condition, const char* file, int line) {
    std::fprintf(stderr, "%s:%d: internal check failed: %s\n", file, line, condition);
    std::abort();
}

}  // namespace util

#define SBVH_CHECK(condition) ((condition) ? void(0) : ::util::check_failed(#condition, __FILE__, __LINE__))

#if defined(SBVH_DCHECKS)
#define SBVH_DCHECK(condition) SBVH_CHECK(condition)
#else
#define SBVH_DCHECK(condition) void(0)
#endif
