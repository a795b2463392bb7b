// One Embree device per process, made with "threads=N" so that every Embree call of the
// process (rtcBuildBVH, rtcCommitScene) runs on at most N threads; and what the reports say
// about it. Embree errors become std::runtime_error.
#pragma once

#include <embree3/rtcore.h>
#include <nlohmann/json.hpp>

#include <string>

namespace embree_tool {

class Device {
public:
    explicit Device(int threads);
    ~Device();
    Device(const Device&) = delete;
    Device& operator=(const Device&) = delete;

    RTCDevice get() const { return device_; }
    int threads() const { return threads_; }

    // Throws std::runtime_error naming `what` when Embree recorded an error since the last call.
    void check(const char* what) const;

    // {"name": "embree", "version": "3.13.5", "tasking": "TBB", "threads": N, ...}: the
    // report's runtime, where the sbvh binaries describe their OpenMP runtime.
    nlohmann::json describe() const;

private:
    RTCDevice device_ = nullptr;
    int threads_ = 1;
};

// Threads of this process now (/proc/self/status), or -1 where it cannot be read. Counted
// before the device and after the work, it shows that Embree's task system kept to the
// device's thread count.
int process_threads();

}  // namespace embree_tool
