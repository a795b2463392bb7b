// The process's and the machine's memory, as Linux reports them: what this process has
// resident (now and at its peak) and what the machine could still give it.
#pragma once

#include <cstdint>
#include <optional>
#include <string>

namespace util {

// Bytes resident now and at the process's peak (VmRSS and VmHWM of /proc/self/status); 0
// where the system does not say.
uint64_t resident_bytes();
uint64_t peak_resident_bytes();

// MemAvailable of /proc/meminfo: the kernel's estimate of the memory a new allocation can get
// without swapping. Empty where /proc/meminfo does not say.
std::optional<uint64_t> available_memory_bytes();

// "6.25 GiB", "512.00 MiB", "900 B": for messages.
std::string format_bytes(uint64_t bytes);

// "8G", "512M", "64k", "1000" (bytes; binary units, case-insensitive, an optional trailing
// "iB" or "B"): the byte count, or empty for anything else.
std::optional<uint64_t> parse_bytes(const std::string& text);

}  // namespace util
