#include "tools/embree/device.h"

#include <fstream>
#include <mutex>
#include <stdexcept>
#include <thread>

namespace embree_tool {
namespace {

// Embree reports errors through a callback (and rtcGetDeviceError); the first message since
// the last check is kept so that the exception can say what went wrong, not only its code.
std::mutex error_mutex;
std::string error_message;

void on_error(void*, RTCError code, const char* message) {
    std::lock_guard<std::mutex> lock(error_mutex);
    if (error_message.empty())
        error_message = "error " + std::to_string(int(code)) + (message ? std::string(": ") + message : "");
}

const char* tasking_name(ssize_t t) {
    switch (t) {
        case 0: return "internal";
        case 1: return "TBB";
        case 2: return "PPL";
        default: return "unknown";
    }
}

}  // namespace

Device::Device(int threads) : threads_(threads) {
    // set_affinity stays off (Embree's default): the sbvh variants do not pin their threads either.
    const std::string config = "threads=" + std::to_string(threads) + ",verbose=0";
    device_ = rtcNewDevice(config.c_str());
    if (!device_)
        throw std::runtime_error("embree: rtcNewDevice(\"" + config + "\") failed: error " +
                                 std::to_string(int(rtcGetDeviceError(nullptr))));
    rtcSetDeviceErrorFunction(device_, on_error, nullptr);
}

Device::~Device() { rtcReleaseDevice(device_); }

void Device::check(const char* what) const {
    const RTCError code = rtcGetDeviceError(device_);
    std::string message;
    {
        std::lock_guard<std::mutex> lock(error_mutex);
        message.swap(error_message);
    }
    if (code != RTC_ERROR_NONE || !message.empty())
        throw std::runtime_error(std::string("embree: ") + what + ": " +
                                 (message.empty() ? "error " + std::to_string(int(code)) : message));
}

nlohmann::json Device::describe() const {
    return {{"name", "embree"},
            {"version", RTC_VERSION_STRING},  // the headers compiled against
            {"library_version", rtcGetDeviceProperty(device_, RTC_DEVICE_PROPERTY_VERSION)},  // the library loaded
            {"tasking", tasking_name(rtcGetDeviceProperty(device_, RTC_DEVICE_PROPERTY_TASKING_SYSTEM))},
            {"threads", threads_},
            // Embree's TBB tasking caps its threads at the hardware's.
            {"hardware_threads", std::thread::hardware_concurrency()},
            {"config", "threads=" + std::to_string(threads_)}};
}

int process_threads() {
    std::ifstream in("/proc/self/status");
    std::string line;
    while (std::getline(in, line))
        if (line.rfind("Threads:", 0) == 0) return std::stoi(line.substr(8));
    return -1;
}

}  // namespace embree_tool
