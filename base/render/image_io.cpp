#include "render/image_io.h"

#include "util/atomic_file.h"

#if SBVH_WITH_IMAGES
#include <OpenImageIO/imageio.h>
#endif

#include <algorithm>
#include <cctype>
#include <cstdio>
#include <stdexcept>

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

}  // namespace

bool is_supported_image_path(const std::string& path) {
    const std::string ext = lower_extension(path);
    return ext == ".exr" || ext == ".png";
}

#if SBVH_WITH_IMAGES

bool image_files_available() { return true; }

void write_image(const std::string& path, int width, int height, const std::vector<float>& pixels) {
    const std::string ext = lower_extension(path);
    if (ext != ".exr" && ext != ".png")
        throw std::runtime_error("image: " + path + ": the extension must be .exr or .png");
    if (width <= 0 || height <= 0 || pixels.size() != size_t(width) * size_t(height))
        throw std::runtime_error("image: " + path + ": pixel count does not match the size");
    // OpenImageIO opens the file itself; the temporary keeps the extension it picks the format by.
    util::AtomicFile file(path);
    const std::string& tmp = file.temp_path();
    auto out = OIIO::ImageOutput::create(tmp);
    if (!out) throw std::runtime_error("image: no writer for " + path + ": " + OIIO::geterror());
    OIIO::ImageSpec spec(width, height, 1, ext == ".exr" ? OIIO::TypeDesc::FLOAT : OIIO::TypeDesc::UINT8);
    spec.channelnames = {"Y"};
    if (ext == ".exr") spec.attribute("compression", "zip");
    bool ok = out->open(tmp, spec);
    // For PNG, OIIO converts the floats to 8 bits, clamping to [0, 1].
    ok = ok && out->write_image(OIIO::TypeDesc::FLOAT, pixels.data());
    ok = out->close() && ok;
    if (!ok) throw std::runtime_error("image: writing " + path + " failed: " + out->geterror());
    try {
        file.commit();
    } catch (const std::exception& e) {
        throw std::runtime_error(std::string("image: ") + e.what());
    }
}

std::vector<float> read_image(const std::string& path, int& width, int& height) {
    auto in = OIIO::ImageInput::open(path);
    if (!in) throw std::runtime_error("image: cannot open " + path + ": " + OIIO::geterror());
    const OIIO::ImageSpec& spec = in->spec();
    width = spec.width;
    height = spec.height;
    std::vector<float> all(size_t(width) * size_t(height) * size_t(spec.nchannels));
    if (!in->read_image(0, 0, 0, spec.nchannels, OIIO::TypeDesc::FLOAT, all.data()))
        throw std::runtime_error("image: reading " + path + " failed: " + in->geterror());
    in->close();
    std::vector<float> first(size_t(width) * size_t(height));
    for (size_t i = 0; i < first.size(); ++i) first[i] = all[i * size_t(spec.nchannels)];
    return first;
}

#else  // the portable flavour

bool image_files_available() { return false; }

void write_image(const std::string& path, int, int, const std::vector<float>&) {
    throw std::runtime_error("image: built without OpenImageIO: " + path + " cannot be written");
}

std::vector<float> read_image(const std::string& path, int&, int&) {
    throw std::runtime_error("image: built without OpenImageIO: " + path + " cannot be read");
}

#endif

}  // namespace rt
