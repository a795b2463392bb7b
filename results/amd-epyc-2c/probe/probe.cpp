// The scratch host-speed probe that probe_corr.py runs: a fixed arithmetic loop and a fixed memory stream.
#include <chrono>
#include <cstdio>
#include <cstdint>
#include <vector>
int main() {
    using C = std::chrono::steady_clock;
    auto t0 = C::now();
    uint64_t x = 88172645463325252ull; double acc = 0;
    for (int i = 0; i < 40000000; ++i) { x ^= x << 13; x ^= x >> 7; x ^= x << 17; acc += double(x & 1023) * 1e-3; }
    auto t1 = C::now();
    std::vector<uint64_t> buf(8u << 20);  // 64 MB
    for (size_t i = 0; i < buf.size(); ++i) buf[i] = i;
    uint64_t s = 0;
    for (int rep = 0; rep < 3; ++rep) for (size_t i = 0; i < buf.size(); i += 8) s += buf[i] ^ buf[(i * 2654435761u) % buf.size()];
    auto t2 = C::now();
    std::printf("%.3f %.3f %g %llu\n", std::chrono::duration<double, std::milli>(t1 - t0).count(),
                std::chrono::duration<double, std::milli>(t2 - t1).count(), acc, (unsigned long long)s);
}
