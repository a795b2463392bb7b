#include "render/image_io.h"

#include "util/atomic_file.h"

#include <algorithm>
#include <cctype>
#include <cstdio>
#include <cstdlib>
#include <stdexcept>

#if SBVH_WITH_IMAGES
#include <dlfcn.h>
#endif

namespace rt {
namespace {

std::string lower_extension(const std::string& path) {
    const size_t slash = path.find_last_of('/');
    const size_t dot = path.find_last_of('.');
    if (dot == std::string::npos || (slash != std::string::npos && dot < slash)) return "";
    std::string ext = path.substr(dot);
    std::transform(ext.begin(), ext.end(), ext.begin(), [](unsigned char c) { return char(std::tolower(c)); });
    return ext;
}

#if SBVH_WITH_IMAGES
// OpenImageIO lives in a plugin (render/image_files.cpp), loaded once, on first use.
using WriteFn = bool (*)(const std::string&, bool, int, int, const float*, std::string&);
using ReadFn = bool (*)(const std::string&, int&, int&, std::vector<float>&, std::string&);

struct ImagePlugin {
    WriteFn write = nullptr;
    ReadFn read = nullptr;
    std::string why_not;  // empty when loaded
};

ImagePlugin load_plugin() {
    ImagePlugin p;
    const char* env = std::getenv("SBVH_IMAGE_PLUGIN");  // for a relocated build
    const std::string path = env && *env ? env : SBVH_IMAGE_PLUGIN;
    void* lib = dlopen(path.c_str(), RTLD_NOW | RTLD_LOCAL);
    if (!lib) {
        p.why_not = "cannot load the OpenImageIO plugin " + path + ": " + dlerror();
        return p;
    }
    p.write = reinterpret_cast<WriteFn>(dlsym(lib, "sbvh_image_write"));
    p.read = reinterpret_cast<ReadFn>(dlsym(lib, "sbvh_image_read"));
    if (!p.write || !p.read) p.why_not = "the OpenImageIO plugin " + path + " lacks its functions";
    return p;
}

const ImagePlugin& plugin() {
    static const ImagePlugin p = load_plugin();  // thread-safe, once
    return p;
}
#endif

}  // namespace

bool is_supported_image_path(const std::string& path) {
    const std::string ext = lower_extension(path);
    return ext == ".exr" || ext == ".png";
}

#if SBVH_WITH_IMAGES

std::string image_files_unavailable() { return plugin().why_not; }

void write_image(const std::string& path, int width, int height, const std::vector<float>& pixels) {
    const std::string ext = lower_extension(path);
    if (ext != ".exr" && ext != ".png")
        throw std::runtime_error("image: " + path + ": the extension must be .exr or .png");
    if (width <= 0 || height <= 0 || pixels.size() != size_t(width) * size_t(height))
        throw std::runtime_error("image: " + path + ": pixel count does not match the size");
    const ImagePlugin& p = plugin();
    if (!p.why_not.empty()) throw std::runtime_error("image: " + path + " cannot be written: " + p.why_not);
    // OpenImageIO opens the file itself; the temporary keeps the extension it picks the format by.
    util::AtomicFile file(path);
    std::string error;
    if (!p.write(file.temp_path(), ext == ".exr", width, height, pixels.data(), error))
        throw std::runtime_error("image: writing " + path + " failed: " + error);
    try {
        file.commit();
    } catch (const std::exception& e) {
        throw std::runtime_error(std::string("image: ") + e.what());
    }
}

std::vector<float> read_image(const std::string& path, int& width, int& height) {
    const ImagePlugin& p = plugin();
    if (!p.why_not.empty()) throw std::runtime_error("image: " + path + " cannot be read: " + p.why_not);
    std::vector<float> first;
    std::string error;
    if (!p.read(path, width, height, first, error)) throw std::runtime_error("image: " + path + ": " + error);
    return first;
}

#else  // the portable flavour

std::string image_files_unavailable() { return "built without OpenImageIO"; }

void write_image(const std::string& path, int, int, const std::vector<float>&) {
    throw std::runtime_error("image: built without OpenImageIO: " + path + " cannot be written");
}

std::vector<float> read_image(const std::string& path, int&, int&) {
    throw std::runtime_error("image: built without OpenImageIO: " + path + " cannot be read");
}

#endif

bool image_files_available() { return image_files_unavailable().empty(); }

}  // namespace rt
