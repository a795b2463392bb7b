// The OpenImageIO half of image_io: a plugin (libsbvh_image_files.so) that image_io.cpp loads
// on the first image read or write, so that a process which never touches an image file
// never loads OpenImageIO's ~260 shared libraries (about 0.2 s at every start, measured).
// Both halves come from one build folder and compiler, so C++ types cross the boundary.
#include <OpenImageIO/imageio.h>

#include <string>
#include <vector>

extern "C" {

// Writes width x height floats to `tmp` (EXR as float, PNG clamped to 8 bits); false and
// `error` on failure. The caller checks the size and extension and renames `tmp` into place.
bool sbvh_image_write(const std::string& tmp, bool exr, int width, int height, const float* pixels,
                      std::string& error) {
    auto out = OIIO::ImageOutput::create(tmp);
    if (!out) {
        error = "no writer: " + OIIO::geterror();
        return false;
    }
    OIIO::ImageSpec spec(width, height, 1, exr ? OIIO::TypeDesc::FLOAT : OIIO::TypeDesc::UINT8);
    spec.channelnames = {"Y"};
    if (exr) spec.attribute("compression", "zip");
    bool ok = out->open(tmp, spec);
    // For PNG, OIIO converts the floats to 8 bits, clamping to [0, 1].
    ok = ok && out->write_image(OIIO::TypeDesc::FLOAT, pixels);
    ok = out->close() && ok;
    if (!ok) error = out->geterror();
    return ok;
}

// Reads the first channel of `path` as float; false and `error` on failure.
bool sbvh_image_read(const std::string& path, int& width, int& height, std::vector<float>& first,
                     std::string& error) {
    auto in = OIIO::ImageInput::open(path);
    if (!in) {
        error = "cannot open: " + OIIO::geterror();
        return false;
    }
    const OIIO::ImageSpec& spec = in->spec();
    width = spec.width;
    height = spec.height;
    std::vector<float> all(size_t(width) * size_t(height) * size_t(spec.nchannels));
    if (!in->read_image(0, 0, 0, spec.nchannels, OIIO::TypeDesc::FLOAT, all.data())) {
        error = "reading failed: " + in->geterror();
        return false;
    }
    in->close();
    first.resize(size_t(width) * size_t(height));
    for (size_t i = 0; i < first.size(); ++i) first[i] = all[i * size_t(spec.nchannels)];
    return true;
}

}  // extern "C"
