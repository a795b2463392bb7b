// What an interval cost the process and the machine: wall time, this process's CPU time and
// involuntary context switches (getrusage), and the machine's steal time and the CPU time of
// everything else (/proc/stat, minus this process), so that a timing can say whether
// something outside it disturbed it. The thresholds that call a rep disturbed are the
// sweep's (scripts/sweep.py); this only measures.
#pragma once

#include <cstdint>

namespace util {

struct UsageSnapshot {
    double wall_ms = 0;           // monotonic clock
    double cpu_ms = 0;            // this process: user + system, all its threads
    int64_t involuntary_switches = 0;
    bool machine_valid = false;   // /proc/stat was readable
    double machine_busy_ms = 0;   // all CPUs: user + nice + system + irq + softirq
    double machine_steal_ms = 0;  // all CPUs: time the hypervisor ran something else
};

struct UsageDelta {
    double wall_ms = 0, cpu_ms = 0;
    int64_t involuntary_switches = 0;
    bool machine_valid = false;
    double steal_ms = 0;        // summed over the machine's CPUs
    double foreign_cpu_ms = 0;  // busy time of all CPUs not spent by this process (>= 0)
};

UsageSnapshot usage_now();
UsageDelta usage_between(const UsageSnapshot& start, const UsageSnapshot& end);

}  // namespace util
