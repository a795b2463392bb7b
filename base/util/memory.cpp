#include "util/memory.h"

#include <cctype>
#include <cerrno>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <limits>

namespace util {

namespace {

// A "Key:   123 kB" line of a /proc file, in bytes.
std::optional<uint64_t> proc_kib_field(const char* file, const char* key) {
    std::FILE* f = std::fopen(file, "r");
    if (!f) return std::nullopt;
    const size_t key_length = std::strlen(key);
    char line[256];
    std::optional<uint64_t> out;
    while (std::fgets(line, sizeof line, f)) {
        unsigned long long kib = 0;
        if (std::strncmp(line, key, key_length) == 0 && line[key_length] == ':' &&
            std::sscanf(line + key_length + 1, " %llu kB", &kib) == 1) {
            out = uint64_t(kib) * 1024;
            break;
        }
    }
    std::fclose(f);
    return out;
}

}  // namespace

uint64_t resident_bytes() { return proc_kib_field("/proc/self/status", "VmRSS").value_or(0); }

// VmHWM, not getrusage's ru_maxrss: Linux carries ru_maxrss over exec, so a process started
// from a large one (python, a test runner) would report its parent's peak.
uint64_t peak_resident_bytes() { return proc_kib_field("/proc/self/status", "VmHWM").value_or(0); }

std::optional<uint64_t> available_memory_bytes() { return proc_kib_field("/proc/meminfo", "MemAvailable"); }

std::string format_bytes(uint64_t bytes) {
    static const char* const units[] = {"KiB", "MiB", "GiB", "TiB", "PiB", "EiB"};
    if (bytes < 1024) return std::to_string(bytes) + " B";
    double v = double(bytes) / 1024.0;
    int u = 0;
    while (v >= 1024.0 && u < 5) v /= 1024.0, ++u;
    char text[32];
    std::snprintf(text, sizeof text, "%.2f %s", v, units[u]);
    return text;
}

std::optional<uint64_t> parse_bytes(const std::string& text) {
    if (text.empty() || !std::isdigit(static_cast<unsigned char>(text[0]))) return std::nullopt;
    errno = 0;
    char* end = nullptr;
    const unsigned long long n = std::strtoull(text.c_str(), &end, 10);
    if (errno == ERANGE) return std::nullopt;
    std::string unit(end);
    for (char& c : unit) c = char(std::tolower(static_cast<unsigned char>(c)));
    if (unit.size() >= 2 && unit.compare(unit.size() - 2, 2, "ib") == 0) unit.resize(unit.size() - 2);
    else if (!unit.empty() && unit.back() == 'b') unit.pop_back();
    int shift = 0;
    if (unit == "k") shift = 10;
    else if (unit == "m") shift = 20;
    else if (unit == "g") shift = 30;
    else if (unit == "t") shift = 40;
    else if (!unit.empty()) return std::nullopt;
    if (shift > 0 && n > (std::numeric_limits<uint64_t>::max() >> shift)) return std::nullopt;
    return uint64_t(n) << shift;
}

}  // namespace util
