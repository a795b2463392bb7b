// Ambient occlusion on an OpenCL 1.2 device (PoCL on the CPU here): kernels/ao.cl traced
// over a GpuBvh. One work-item per 4 x 2 pixel block: its 8 closest-hit primary rays as one
// packet, then each hit pixel's spp any-hit AO rays in packets of 8 (see ao.cl).
#pragma once

#include "render/ao_types.h"
#include "render/cpu_reference.h"
#include "render/gpu_bvh.h"
#include "core/intersect.h"

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

namespace rt {

struct ClDeviceInfo {
    int index = 0;             // flat index over all platforms' devices, in platform order
    std::string platform, platform_version;
    std::string device, device_version, driver;
    std::string type;          // "cpu", "gpu", "accelerator", "other"
    uint32_t compute_units = 0;
};

// Every device of every platform; empty when no OpenCL platform is installed.
std::vector<ClDeviceInfo> list_cl_devices();

// Where ao.cl is read from: $SBVH_KERNEL_DIR/ao.cl when that is set (and then only there),
// else <executable dir>/kernels/ao.cl, else the source tree's kernel folder compiled into
// the library. Throws std::runtime_error naming every path tried when none exists.
std::string find_kernel_file();

struct ClTiming {
    double kernel_ms = 0.0;    // profiling events: CL_PROFILING_COMMAND_START to END
    double wall_ms = 0.0;      // host clock: enqueue to image read back
};

class OpenClRenderer {
public:
    // Opens device `device_index` of list_cl_devices() and compiles ao.cl (from
    // `kernel_path`, else find_kernel_file()). Throws std::runtime_error on a bad index
    // (naming the devices there are), a missing kernel file or a build failure (with log).
    explicit OpenClRenderer(int device_index = 0, const std::string& kernel_path = "");
    ~OpenClRenderer();
    OpenClRenderer(const OpenClRenderer&) = delete;
    OpenClRenderer& operator=(const OpenClRenderer&) = delete;

    const ClDeviceInfo& device() const;
    const std::string& kernel_path() const;

    // Copies the tree to the device; rebuilds the program when its stack is too shallow.
    void upload(const GpuBvh& bvh);

    // Renders with the uploaded tree; throws std::runtime_error on invalid params.
    AoImage render(const CameraRays& camera, const AoParams& params, ClTiming* timing = nullptr);

    // Traces rays through the kernel's traversal, closest hit (or any hit); for tests. Each
    // run of kPacketRays rays (from index 0 on, in steps of kPacketRays) that share their
    // origin and tmax goes as one packet, as a block's primary rays or a pixel's AO rays do
    // in render(); other rays go alone. RayHit::slot is not filled in; for any_hit, `hit`
    // alone says whether it is blocked. Throws std::invalid_argument for a ray whose tmin
    // is not 0.
    std::vector<RayHit> trace(const std::vector<sbvh::Ray>& rays, bool any_hit);

    // Work-group size in work-items (each a 4 x 2 pixel block); 8 x 8 by default, which
    // measured as well as any other on PoCL's CPU device.
    void set_local_size(int x, int y);

private:
    struct Impl;
    std::unique_ptr<Impl> impl_;
};

}  // namespace rt
