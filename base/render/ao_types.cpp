#include "render/ao_types.h"

#include <cmath>
#include <stdexcept>
#include <string>

namespace rt {

void validate(const AoParams& p) {
    constexpr int kMaxSide = 16384;
    if (p.width <= 0 || p.height <= 0 || p.width > kMaxSide || p.height > kMaxSide)
        throw std::runtime_error("render: image size " + std::to_string(p.width) + "x" + std::to_string(p.height) +
                                 " must be between 1x1 and 16384x16384");
    if (p.spp < 1 || p.spp > (1 << 20))
        throw std::runtime_error("render: samples per pixel " + std::to_string(p.spp) + " must be in [1, 1048576]");
    if (!(std::isfinite(p.radius) && p.radius > 0.0f))
        throw std::runtime_error("render: AO radius " + std::to_string(p.radius) + " must be finite and positive");
    if (!(std::isfinite(p.eps_floor) && p.eps_floor >= 0.0f))
        throw std::runtime_error("render: offset floor must be finite and non-negative");
    if (!std::isfinite(p.background)) throw std::runtime_error("render: background must be finite");
}

}  // namespace rt
