// Binary tree dumps: the triangles and the finished tree in one little-endian file, for the
// verifier, the renderer and offline analysis. The layout is specified in docs/tree-format.md.
#pragma once

#include "core/tree.h"
#include "core/triangle.h"

#include <cstdint>
#include <string>

namespace app {

inline constexpr char kDumpMagic[8] = {'S', 'B', 'V', 'H', 'D', 'U', 'M', 'P'};
inline constexpr uint32_t kDumpVersion = 1;
inline constexpr uint64_t kDumpHeaderBytes = 8 + 4 * 4;
inline constexpr uint64_t kDumpTriangleBytes = 9 * 4;
inline constexpr uint64_t kDumpNodeBytes = 6 * 4 + 3 * 4;
inline constexpr uint64_t kDumpReferenceBytes = 4;

// Writes the dump atomically (util::write_file_atomically), so it is either complete or
// absent. Throws std::runtime_error naming the file on failure.
void write_dump(const std::string& path, const sbvh::TriangleSoup& triangles, const sbvh::Tree& tree);

struct Dump {
    sbvh::TriangleSoup triangles;
    sbvh::Tree tree;
};

// Reads a dump written by write_dump, bit for bit. Checks the magic, the version and that
// the file length matches the counts in the header; throws std::runtime_error naming the
// file otherwise. The tree itself is not checked: that is sbvh::verify_tree's job.
Dump read_dump(const std::string& path);

}  // namespace app
