#include "render/opencl_renderer.h"

#include "util/stopwatch.h"

#include <CL/cl.h>

#include <unistd.h>

#include <algorithm>
#include <cstdlib>
#include <fstream>
#include <sstream>
#include <stdexcept>
#include <sys/stat.h>

namespace rt {
namespace {

std::string cl_error_name(cl_int e) {
    switch (e) {
    case CL_DEVICE_NOT_FOUND: return "CL_DEVICE_NOT_FOUND";
    case CL_DEVICE_NOT_AVAILABLE: return "CL_DEVICE_NOT_AVAILABLE";
    case CL_COMPILER_NOT_AVAILABLE: return "CL_COMPILER_NOT_AVAILABLE";
    case CL_MEM_OBJECT_ALLOCATION_FAILURE: return "CL_MEM_OBJECT_ALLOCATION_FAILURE";
    case CL_OUT_OF_RESOURCES: return "CL_OUT_OF_RESOURCES";
    case CL_OUT_OF_HOST_MEMORY: return "CL_OUT_OF_HOST_MEMORY";
    case CL_BUILD_PROGRAM_FAILURE: return "CL_BUILD_PROGRAM_FAILURE";
    case CL_INVALID_VALUE: return "CL_INVALID_VALUE";
    case CL_INVALID_DEVICE: return "CL_INVALID_DEVICE";
    case CL_INVALID_BINARY: return "CL_INVALID_BINARY";
    case CL_INVALID_BUILD_OPTIONS: return "CL_INVALID_BUILD_OPTIONS";
    case CL_INVALID_KERNEL_ARGS: return "CL_INVALID_KERNEL_ARGS";
    case CL_INVALID_WORK_GROUP_SIZE: return "CL_INVALID_WORK_GROUP_SIZE";
    case CL_INVALID_WORK_ITEM_SIZE: return "CL_INVALID_WORK_ITEM_SIZE";
    case CL_INVALID_BUFFER_SIZE: return "CL_INVALID_BUFFER_SIZE";
    case CL_INVALID_GLOBAL_WORK_SIZE: return "CL_INVALID_GLOBAL_WORK_SIZE";
    case -1001: return "CL_PLATFORM_NOT_FOUND_KHR";
    default: return "OpenCL error " + std::to_string(e);
    }
}

void check(cl_int e, const char* what) {
    if (e != CL_SUCCESS) throw std::runtime_error(std::string("OpenCL: ") + what + " failed: " + cl_error_name(e));
}

std::string platform_string(cl_platform_id p, cl_platform_info what) {
    size_t n = 0;
    if (clGetPlatformInfo(p, what, 0, nullptr, &n) != CL_SUCCESS || n == 0) return "";
    std::string s(n, '\0');
    clGetPlatformInfo(p, what, n, s.data(), nullptr);
    s.resize(s.find('\0') == std::string::npos ? s.size() : s.find('\0'));
    return s;
}

std::string device_string(cl_device_id d, cl_device_info what) {
    size_t n = 0;
    if (clGetDeviceInfo(d, what, 0, nullptr, &n) != CL_SUCCESS || n == 0) return "";
    std::string s(n, '\0');
    clGetDeviceInfo(d, what, n, s.data(), nullptr);
    s.resize(s.find('\0') == std::string::npos ? s.size() : s.find('\0'));
    return s;
}

struct FlatDevice {
    cl_platform_id platform;
    cl_device_id device;
    ClDeviceInfo info;
};

std::vector<FlatDevice> enumerate() {
    std::vector<FlatDevice> out;
    cl_uint np = 0;
    // No ICD or no platform: the loader answers CL_PLATFORM_NOT_FOUND_KHR; that is "none".
    if (clGetPlatformIDs(0, nullptr, &np) != CL_SUCCESS || np == 0) return out;
    std::vector<cl_platform_id> platforms(np);
    if (clGetPlatformIDs(np, platforms.data(), nullptr) != CL_SUCCESS) return out;
    for (cl_platform_id p : platforms) {
        cl_uint nd = 0;
        if (clGetDeviceIDs(p, CL_DEVICE_TYPE_ALL, 0, nullptr, &nd) != CL_SUCCESS || nd == 0) continue;
        std::vector<cl_device_id> devices(nd);
        if (clGetDeviceIDs(p, CL_DEVICE_TYPE_ALL, nd, devices.data(), nullptr) != CL_SUCCESS) continue;
        for (cl_device_id d : devices) {
            FlatDevice f{p, d, {}};
            f.info.index = int(out.size());
            f.info.platform = platform_string(p, CL_PLATFORM_NAME);
            f.info.platform_version = platform_string(p, CL_PLATFORM_VERSION);
            f.info.device = device_string(d, CL_DEVICE_NAME);
            f.info.device_version = device_string(d, CL_DEVICE_VERSION);
            f.info.driver = device_string(d, CL_DRIVER_VERSION);
            cl_device_type type = 0;
            clGetDeviceInfo(d, CL_DEVICE_TYPE, sizeof(type), &type, nullptr);
            f.info.type = (type & CL_DEVICE_TYPE_GPU) ? "gpu"
                          : (type & CL_DEVICE_TYPE_CPU) ? "cpu"
                          : (type & CL_DEVICE_TYPE_ACCELERATOR) ? "accelerator"
                                                                 : "other";
            cl_uint cu = 0;
            clGetDeviceInfo(d, CL_DEVICE_MAX_COMPUTE_UNITS, sizeof(cu), &cu, nullptr);
            f.info.compute_units = cu;
            out.push_back(f);
        }
    }
    return out;
}

bool file_exists(const std::string& path) {
    struct stat st {};
    return ::stat(path.c_str(), &st) == 0 && S_ISREG(st.st_mode);
}

std::string executable_dir() {
    char buf[4096];
    const ssize_t n = ::readlink("/proc/self/exe", buf, sizeof(buf) - 1);
    if (n <= 0) return "";
    std::string path(buf, size_t(n));
    const size_t slash = path.rfind('/');
    return slash == std::string::npos ? "" : path.substr(0, slash);
}

std::string read_text(const std::string& path) {
    std::ifstream in(path, std::ios::binary);
    if (!in) throw std::runtime_error("render: cannot read kernel file " + path);
    std::ostringstream ss;
    ss << in.rdbuf();
    return ss.str();
}

// The kernel's text with each `#include "name"` line replaced by the file beside it, so that
// the build needs no include path. OpenCL implementations cache built programs by their
// source text, and not all of them look into included files: a changed header must change
// the text itself.
std::string kernel_source(const std::string& path) {
    const size_t slash = path.rfind('/');
    const std::string dir = slash == std::string::npos ? "" : path.substr(0, slash + 1);
    const std::string file = path.substr(dir.size());
    const std::string directive = "#include \"";
    std::istringstream in(read_text(path));
    std::string out, line;
    for (int number = 1; std::getline(in, line); ++number) {
        if (line.compare(0, directive.size(), directive) == 0 && line.size() > directive.size() + 1 &&
            line.back() == '"') {
            const std::string name = line.substr(directive.size(), line.size() - directive.size() - 1);
            out += "#line 1 \"" + name + "\"\n" + read_text(dir + name) + "\n#line " + std::to_string(number + 1) +
                   " \"" + file + "\"\n";
        } else {
            out += line + '\n';
        }
    }
    return out;
}

}  // namespace

std::vector<ClDeviceInfo> list_cl_devices() {
    std::vector<ClDeviceInfo> out;
    for (const FlatDevice& f : enumerate()) out.push_back(f.info);
    return out;
}

std::string find_kernel_file() {
    if (const char* env = std::getenv("SBVH_KERNEL_DIR"); env && *env) {
        const std::string path = std::string(env) + "/ao.cl";
        if (!file_exists(path))
            throw std::runtime_error("render: kernel file " + path + " not found (from SBVH_KERNEL_DIR)");
        return path;
    }
    std::vector<std::string> tried;
    const std::string exe = executable_dir();
    if (!exe.empty()) tried.push_back(exe + "/kernels/ao.cl");
#ifdef SBVH_KERNEL_DIR
    tried.push_back(std::string(SBVH_KERNEL_DIR) + "/ao.cl");
#endif
    std::string list;
    for (const std::string& p : tried) {
        if (file_exists(p)) return p;
        list += (list.empty() ? "" : ", ") + p;
    }
    throw std::runtime_error("render: kernel file ao.cl not found (tried " + list + "; set SBVH_KERNEL_DIR)");
}

struct OpenClRenderer::Impl {
    ClDeviceInfo info;
    std::string kernel_path, source;
    cl_platform_id platform = nullptr;
    cl_device_id device = nullptr;
    cl_context context = nullptr;
    cl_command_queue queue = nullptr;
    cl_program program = nullptr;
    cl_kernel kernel = nullptr;
    cl_kernel trace_kernel = nullptr;
    uint32_t program_stack = 0;  // STACK_SIZE the program was built with; 0: none yet
    cl_mem nodes = nullptr, leaves = nullptr, triangles = nullptr;
    int local_x = 8, local_y = 8;

    ~Impl() {
        release_tree();
        if (trace_kernel) clReleaseKernel(trace_kernel);
        if (kernel) clReleaseKernel(kernel);
        if (program) clReleaseProgram(program);
        if (queue) clReleaseCommandQueue(queue);
        if (context) clReleaseContext(context);
    }

    void release_tree() {
        for (cl_mem* m : {&nodes, &leaves, &triangles}) {
            if (*m) clReleaseMemObject(*m);
            *m = nullptr;
        }
    }

    void build_program(uint32_t stack_size) {
        if (trace_kernel) clReleaseKernel(trace_kernel);
        if (kernel) clReleaseKernel(kernel);
        if (program) clReleaseProgram(program);
        trace_kernel = nullptr;
        kernel = nullptr;
        program = nullptr;
        cl_int e = CL_SUCCESS;
        const char* src = source.c_str();
        const size_t len = source.size();
        program = clCreateProgramWithSource(context, 1, &src, &len, &e);
        check(e, "clCreateProgramWithSource");
        // Correctly rounded / and sqrt, as in C++: the CPU reference must see the same bits.
        const std::string options = "-cl-std=CL1.2 -cl-fp32-correctly-rounded-divide-sqrt -DSTACK_SIZE=" +
                                    std::to_string(stack_size);
        e = clBuildProgram(program, 1, &device, options.c_str(), nullptr, nullptr);
        if (e != CL_SUCCESS) {
            size_t n = 0;
            clGetProgramBuildInfo(program, device, CL_PROGRAM_BUILD_LOG, 0, nullptr, &n);
            std::string log(n, '\0');
            clGetProgramBuildInfo(program, device, CL_PROGRAM_BUILD_LOG, n, log.data(), nullptr);
            throw std::runtime_error("OpenCL: building " + kernel_path + " failed (" + cl_error_name(e) + "):\n" + log);
        }
        kernel = clCreateKernel(program, "ao", &e);
        check(e, "clCreateKernel(ao)");
        trace_kernel = clCreateKernel(program, "trace", &e);
        check(e, "clCreateKernel(trace)");
        program_stack = stack_size;
    }

    cl_mem make_buffer(const void* data, size_t bytes) {
        cl_int e = CL_SUCCESS;
        // Zero-size buffers are invalid in OpenCL; keep one dummy element instead.
        static const uint8_t dummy[64] = {};
        cl_mem m = clCreateBuffer(context, CL_MEM_READ_ONLY | CL_MEM_COPY_HOST_PTR, bytes ? bytes : sizeof(dummy),
                                  const_cast<void*>(bytes ? data : dummy), &e);
        check(e, "clCreateBuffer");
        return m;
    }
};

OpenClRenderer::OpenClRenderer(int device_index, const std::string& kernel_path) : impl_(new Impl) {
    const std::vector<FlatDevice> devices = enumerate();
    if (devices.empty()) throw std::runtime_error("OpenCL: no platform or device found (is an ICD such as PoCL installed?)");
    if (device_index < 0 || size_t(device_index) >= devices.size()) {
        std::string list;
        for (const FlatDevice& f : devices)
            list += "\n  " + std::to_string(f.info.index) + ": " + f.info.platform + " / " + f.info.device;
        throw std::runtime_error("OpenCL: no device " + std::to_string(device_index) + "; there are " +
                                 std::to_string(devices.size()) + ":" + list);
    }
    Impl& m = *impl_;
    m.kernel_path = kernel_path.empty() ? find_kernel_file() : kernel_path;
    if (!file_exists(m.kernel_path)) throw std::runtime_error("render: kernel file " + m.kernel_path + " not found");
    m.source = kernel_source(m.kernel_path);
    m.platform = devices[size_t(device_index)].platform;
    m.device = devices[size_t(device_index)].device;
    m.info = devices[size_t(device_index)].info;
    // The watertight test's exact edge functions use double (as intersect.h does).
    if (device_string(m.device, CL_DEVICE_EXTENSIONS).find("cl_khr_fp64") == std::string::npos)
        throw std::runtime_error("OpenCL: device " + m.info.device + " lacks cl_khr_fp64, which ao.cl needs");
    cl_int e = CL_SUCCESS;
    const cl_context_properties props[] = {CL_CONTEXT_PLATFORM, cl_context_properties(m.platform), 0};
    m.context = clCreateContext(props, 1, &m.device, nullptr, nullptr, &e);
    check(e, "clCreateContext");
    m.queue = clCreateCommandQueue(m.context, m.device, CL_QUEUE_PROFILING_ENABLE, &e);
    check(e, "clCreateCommandQueue");
    m.build_program(64);
}

OpenClRenderer::~OpenClRenderer() = default;

const ClDeviceInfo& OpenClRenderer::device() const { return impl_->info; }
const std::string& OpenClRenderer::kernel_path() const { return impl_->kernel_path; }

void OpenClRenderer::set_local_size(int x, int y) {
    if (x < 1 || y < 1 || x * y > 4096) throw std::runtime_error("render: bad work-group size");
    impl_->local_x = x;
    impl_->local_y = y;
}

void OpenClRenderer::upload(const GpuBvh& bvh) {
    Impl& m = *impl_;
    if (bvh.nodes.empty()) throw std::runtime_error("render: the GPU tree has no root");
    // The stack holds at most one entry per level below the root.
    const uint32_t need = bvh.depth + 2;
    if (need > m.program_stack) {
        uint32_t s = 64;
        while (s < need) s *= 2;
        m.build_program(s);
    }
    m.release_tree();
    m.nodes = m.make_buffer(bvh.nodes.data(), bvh.nodes.size() * sizeof(GpuNode));
    m.leaves = m.make_buffer(bvh.leaves.data(), bvh.leaves.size() * sizeof(GpuLeaf));
    m.triangles = m.make_buffer(bvh.triangles.data(), bvh.triangles.size() * sizeof(GpuTriangle));
}

AoImage OpenClRenderer::render(const CameraRays& cam, const AoParams& p, ClTiming* timing) {
    validate(p);
    Impl& m = *impl_;
    if (!m.nodes) throw std::runtime_error("render: upload a tree before rendering");
    const util::Stopwatch wall_clock;
    const size_t pixels = size_t(p.width) * size_t(p.height);
    cl_int e = CL_SUCCESS;
    cl_mem image = clCreateBuffer(m.context, CL_MEM_WRITE_ONLY, pixels * sizeof(float), nullptr, &e);
    check(e, "clCreateBuffer(image)");
    cl_mem hits = clCreateBuffer(m.context, CL_MEM_WRITE_ONLY, pixels, nullptr, &e);
    if (e != CL_SUCCESS) clReleaseMemObject(image);
    check(e, "clCreateBuffer(hits)");
    struct Release {
        cl_mem a, b;
        ~Release() {
            clReleaseMemObject(a);
            clReleaseMemObject(b);
        }
    } release{image, hits};

    const cl_float4 origin = {{cam.origin.x, cam.origin.y, cam.origin.z, 0.0f}};
    const cl_float4 corner = {{cam.corner.x, cam.corner.y, cam.corner.z, 0.0f}};
    const cl_float4 dx = {{cam.dx.x, cam.dx.y, cam.dx.z, 0.0f}};
    const cl_float4 dy = {{cam.dy.x, cam.dy.y, cam.dy.z, 0.0f}};
    const cl_int width = p.width, height = p.height, spp = p.spp;
    const cl_uint seed = p.seed;
    const cl_float radius = p.radius, background = p.background, eps_floor = p.eps_floor;
    cl_uint arg = 0;
    const auto set = [&](size_t size, const void* value) { check(clSetKernelArg(m.kernel, arg++, size, value), "clSetKernelArg"); };
    set(sizeof(cl_mem), &m.nodes);
    set(sizeof(cl_mem), &m.leaves);
    set(sizeof(cl_mem), &m.triangles);
    set(sizeof(cl_mem), &image);
    set(sizeof(cl_mem), &hits);
    set(sizeof(origin), &origin);
    set(sizeof(corner), &corner);
    set(sizeof(dx), &dx);
    set(sizeof(dy), &dy);
    set(sizeof(width), &width);
    set(sizeof(height), &height);
    set(sizeof(spp), &spp);
    set(sizeof(seed), &seed);
    set(sizeof(radius), &radius);
    set(sizeof(background), &background);
    set(sizeof(eps_floor), &eps_floor);

    // One work-item per block of pixels (ao_types.h).
    constexpr size_t kBlockW = kBlockWidth, kBlockH = kBlockHeight;
    const size_t blocks[2] = {(size_t(p.width) + kBlockW - 1) / kBlockW, (size_t(p.height) + kBlockH - 1) / kBlockH};
    const size_t local[2] = {size_t(m.local_x), size_t(m.local_y)};
    const size_t global[2] = {(blocks[0] + local[0] - 1) / local[0] * local[0],
                              (blocks[1] + local[1] - 1) / local[1] * local[1]};
    cl_event done = nullptr;
    check(clEnqueueNDRangeKernel(m.queue, m.kernel, 2, nullptr, global, local, 0, nullptr, &done),
          "clEnqueueNDRangeKernel(ao)");
    AoImage out;
    out.width = p.width;
    out.height = p.height;
    out.pixels.resize(pixels);
    std::vector<uint8_t> mask(pixels);
    e = clEnqueueReadBuffer(m.queue, image, CL_FALSE, 0, pixels * sizeof(float), out.pixels.data(), 0, nullptr, nullptr);
    if (e == CL_SUCCESS) e = clEnqueueReadBuffer(m.queue, hits, CL_TRUE, 0, pixels, mask.data(), 0, nullptr, nullptr);
    cl_ulong start = 0, end = 0;
    if (e == CL_SUCCESS) e = clGetEventProfilingInfo(done, CL_PROFILING_COMMAND_START, sizeof(start), &start, nullptr);
    if (e == CL_SUCCESS) e = clGetEventProfilingInfo(done, CL_PROFILING_COMMAND_END, sizeof(end), &end, nullptr);
    clReleaseEvent(done);
    check(e, "reading the image back");
    const double wall = wall_clock.ms();
    for (uint8_t h : mask) out.primary_hits += h;
    out.rays = uint64_t(pixels) + out.primary_hits * uint64_t(p.spp);
    if (timing) {
        timing->kernel_ms = double(end - start) * 1e-6;
        timing->wall_ms = wall;
    }
    return out;
}

std::vector<RayHit> OpenClRenderer::trace(const std::vector<sbvh::Ray>& rays, bool any_hit) {
    Impl& m = *impl_;
    if (!m.nodes) throw std::runtime_error("render: upload a tree before tracing");
    std::vector<RayHit> out(rays.size());
    if (rays.empty()) return out;
    std::vector<cl_float4> packed(2 * rays.size());
    for (size_t i = 0; i < rays.size(); ++i) {
        const sbvh::Ray& r = rays[i];
        if (r.tmin != 0.0f)
            throw std::invalid_argument("render: ray " + std::to_string(i) + " starts at tmin " + std::to_string(r.tmin) +
                                        "; the kernel traces rays from 0, as the renderer does");
        packed[2 * i] = {{r.org.x, r.org.y, r.org.z, r.tmin}};
        packed[2 * i + 1] = {{r.dir.x, r.dir.y, r.dir.z, r.tmax}};
    }
    cl_int e = CL_SUCCESS;
    cl_mem in = clCreateBuffer(m.context, CL_MEM_READ_ONLY | CL_MEM_COPY_HOST_PTR, packed.size() * sizeof(cl_float4),
                               packed.data(), &e);
    check(e, "clCreateBuffer(rays)");
    cl_mem t_buf = clCreateBuffer(m.context, CL_MEM_WRITE_ONLY, rays.size() * sizeof(cl_float), nullptr, &e);
    cl_mem id_buf = e == CL_SUCCESS ? clCreateBuffer(m.context, CL_MEM_WRITE_ONLY, rays.size() * sizeof(cl_int), nullptr, &e)
                                    : nullptr;
    struct Release {
        cl_mem a, b, c;
        ~Release() {
            for (cl_mem x : {a, b, c})
                if (x) clReleaseMemObject(x);
        }
    } release{in, t_buf, id_buf};
    check(e, "clCreateBuffer(trace results)");
    const cl_int count = cl_int(rays.size()), any = any_hit ? 1 : 0;
    cl_uint arg = 0;
    const auto set = [&](size_t size, const void* value) {
        check(clSetKernelArg(m.trace_kernel, arg++, size, value), "clSetKernelArg(trace)");
    };
    set(sizeof(cl_mem), &m.nodes);
    set(sizeof(cl_mem), &m.leaves);
    set(sizeof(cl_mem), &m.triangles);
    set(sizeof(cl_mem), &in);
    set(sizeof(cl_mem), &t_buf);
    set(sizeof(cl_mem), &id_buf);
    set(sizeof(count), &count);
    set(sizeof(any), &any);
    // A work-item per kPacketRays rays.
    const size_t local = 64;
    const size_t items = (rays.size() + kPacketRays - 1) / kPacketRays;
    const size_t global = (items + local - 1) / local * local;
    check(clEnqueueNDRangeKernel(m.queue, m.trace_kernel, 1, nullptr, &global, &local, 0, nullptr, nullptr),
          "clEnqueueNDRangeKernel(trace)");
    std::vector<cl_float> t(rays.size());
    std::vector<cl_int> id(rays.size());
    check(clEnqueueReadBuffer(m.queue, t_buf, CL_FALSE, 0, t.size() * sizeof(cl_float), t.data(), 0, nullptr, nullptr),
          "clEnqueueReadBuffer(t)");
    check(clEnqueueReadBuffer(m.queue, id_buf, CL_TRUE, 0, id.size() * sizeof(cl_int), id.data(), 0, nullptr, nullptr),
          "clEnqueueReadBuffer(id)");
    for (size_t i = 0; i < rays.size(); ++i) {
        out[i].hit = id[i] >= 0;
        out[i].t = t[i];
        out[i].triangle = id[i] >= 0 ? uint32_t(id[i]) : 0u;
    }
    return out;
}

}  // namespace rt
