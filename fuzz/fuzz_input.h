// A fuzzer's bytes as the builder's input: a triangle soup and the parameters to build it
// with. The first byte picks how coordinates are read: as raw float bits (every NaN, infinity
// and denormal reachable), or as one byte each on a small grid with a few special values, so
// that mutations readily make the stiff cases that random bits almost never do (duplicated,
// degenerate, coplanar and scene-spanning triangles, far from the origin or at any scale).
#pragma once

#include "core/build.h"

#include <cmath>
#include <cstdint>
#include <cstring>
#include <limits>

namespace fuzz {

class Bytes {
public:
    Bytes(const uint8_t* data, size_t size) : data_(data), size_(size) {}
    size_t left() const { return size_; }
    uint8_t byte() {  // 0 once the input is used up
        if (size_ == 0) return 0;
        --size_;
        return *data_++;
    }
    float raw_float() {
        uint8_t b[4] = {byte(), byte(), byte(), byte()};
        float f;
        std::memcpy(&f, b, 4);
        return f;
    }

private:
    const uint8_t* data_;
    size_t size_;
};

struct SoupInput {
    sbvh::TriangleSoup soup;
    sbvh::BuildParams params;
};

// A grid coordinate: 240 steps around `offset`, 2^scale_exp apart, or one of 16 special values.
inline float grid_float(uint8_t code, int scale_exp, double offset) {
    constexpr float inf = std::numeric_limits<float>::infinity();
    static const float special[16] = {0.0f, -0.0f, std::numeric_limits<float>::quiet_NaN(), inf, -inf,
                                      std::numeric_limits<float>::max(), -std::numeric_limits<float>::max(),
                                      std::numeric_limits<float>::min(), std::numeric_limits<float>::denorm_min(),
                                      -std::numeric_limits<float>::denorm_min(), 1e37f, -1e37f, 1.0f, -1.0f,
                                      0x1p24f, 1e-38f};  // 2^24: float's spacing is 2 from here
    if (code >= 240) return special[code - 240];
    return float(offset + std::ldexp(double(int(code) - 120), scale_exp));
}

// Header (6 bytes): mode, scale, offset, spatial bins, leaf sizes, slack and alpha; then 9
// coordinates a triangle. At most max_triangles are read.
inline SoupInput soup_from_bytes(const uint8_t* data, size_t size, size_t max_triangles) {
    Bytes in(data, size);
    SoupInput out;
    const bool raw = in.byte() & 1;
    const int scale_exp = int(in.byte() % 200) - 150;  // 2^-150 (below denormals) .. 2^49
    const uint8_t off = in.byte();
    const double offset = off < 128 ? 0.0 : std::ldexp(off & 1 ? -1.0 : 1.0, int(off % 128) - 1);  // up to 2^126
    sbvh::BuildParams& p = out.params;
    p.spatial_bins = sbvh::kMinSpatialBins + in.byte() % (sbvh::kMaxSpatialBins - sbvh::kMinSpatialBins + 1);
    const uint8_t leaf = in.byte();
    p.max_leaf = 1 + leaf % 16;
    p.min_leaf = 1 + (leaf / 16) % p.max_leaf;
    const uint8_t knobs = in.byte();
    static const double slack[4] = {0.0, 0.01, 0.5, 2.0};
    static const double alpha[4] = {1e-5, 0.0, 1.0, 1e-12};
    p.slack = slack[knobs % 4];
    p.alpha = alpha[(knobs / 4) % 4];
    p.max_depth = (knobs & 0x80) ? 4 : 64;  // shallow trees force big leaves

    const size_t per_triangle = raw ? 36 : 9;
    while (in.left() >= per_triangle && out.soup.size() < max_triangles) {
        sbvh::Triangle t;
        for (int v = 0; v < 3; ++v)
            for (int k = 0; k < 3; ++k) t.v[v][k] = raw ? in.raw_float() : grid_float(in.byte(), scale_exp, offset);
        out.soup.push_back(t);
    }
    return out;
}

}  // namespace fuzz
