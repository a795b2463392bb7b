// Image files through OpenImageIO: one-channel float EXR (the values as rendered) and
// 8-bit PNG (clamped to [0, 1], linear, for looking at). OpenImageIO is loaded on the first
// read or write, from the plugin render/image_files.cpp (SBVH_IMAGE_PLUGIN overrides its
// path), not at every start. The portable flavour (SBVH_WITH_IMAGES=OFF) has no OpenImageIO:
// there every read and write throws.
#pragma once

#include <string>
#include <vector>

namespace rt {

// Writes a width x height single-channel image; the format follows the extension (.exr or
// .png, any case). The file appears complete or not at all: it is written under a temporary
// name beside `path` and renamed. Throws std::runtime_error naming the file.
void write_image(const std::string& path, int width, int height, const std::vector<float>& pixels);

// Reads the first channel of any image OpenImageIO reads as float. Throws on failure.
std::vector<float> read_image(const std::string& path, int& width, int& height);

// True when `path` ends in .exr or .png (any case).
bool is_supported_image_path(const std::string& path);

// False in the portable flavour, which can neither write nor read image files, and where
// the plugin does not load; image_files_unavailable() then says why (empty when available).
bool image_files_available();
std::string image_files_unavailable();

}  // namespace rt
