#include "util/hash.h"

#include <cstdio>

namespace util {

std::string hex64(uint64_t value) {
    char buf[17];
    std::snprintf(buf, sizeof buf, "%016llx", (unsigned long long)value);
    return buf;
}

}  // namespace util
