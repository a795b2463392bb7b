#include "util/resource_usage.h"

#include <sys/resource.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cstdio>

namespace util {
namespace {

double ms_of(const timeval& t) { return double(t.tv_sec) * 1e3 + double(t.tv_usec) * 1e-3; }

// The first line of /proc/stat: jiffies of all CPUs by state. /proc/stat's resolution is one
// jiffy (USER_HZ, usually 10 ms) per CPU, which bounds what a short rep can see.
bool read_proc_stat(double& busy_ms, double& steal_ms) {
    std::FILE* f = std::fopen("/proc/stat", "r");
    if (!f) return false;
    unsigned long long user = 0, nice = 0, system = 0, idle = 0, iowait = 0, irq = 0, softirq = 0, steal = 0;
    const int n = std::fscanf(f, "cpu %llu %llu %llu %llu %llu %llu %llu %llu", &user, &nice, &system, &idle,
                              &iowait, &irq, &softirq, &steal);
    std::fclose(f);
    if (n < 7) return false;
    const double ms_per_jiffy = 1e3 / double(sysconf(_SC_CLK_TCK));
    busy_ms = double(user + nice + system + irq + softirq) * ms_per_jiffy;  // guest time is inside user
    steal_ms = n >= 8 ? double(steal) * ms_per_jiffy : 0.0;
    return true;
}

}  // namespace

UsageSnapshot usage_now() {
    UsageSnapshot s;
    s.wall_ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now().time_since_epoch()).count();
    rusage ru{};
    if (getrusage(RUSAGE_SELF, &ru) == 0) {
        s.cpu_ms = ms_of(ru.ru_utime) + ms_of(ru.ru_stime);
        s.involuntary_switches = ru.ru_nivcsw;
    }
    s.machine_valid = read_proc_stat(s.machine_busy_ms, s.machine_steal_ms);
    return s;
}

UsageDelta usage_between(const UsageSnapshot& a, const UsageSnapshot& b) {
    UsageDelta d;
    d.wall_ms = b.wall_ms - a.wall_ms;
    d.cpu_ms = b.cpu_ms - a.cpu_ms;
    d.involuntary_switches = b.involuntary_switches - a.involuntary_switches;
    d.machine_valid = a.machine_valid && b.machine_valid;
    if (d.machine_valid) {
        d.steal_ms = std::max(0.0, b.machine_steal_ms - a.machine_steal_ms);
        d.foreign_cpu_ms = std::max(0.0, (b.machine_busy_ms - a.machine_busy_ms) - d.cpu_ms);
    }
    return d;
}

}  // namespace util
