#include "locality/replay.h"

#include "render/traversal.h"

#include <algorithm>
#include <stdexcept>

namespace locality {
namespace {

uint64_t align_up(uint64_t v, uint64_t a) { return (v + a - 1) / a * a; }

// The traversal's watch: every read goes to each hierarchy through the current unit, and the
// lines it touches are collected per packet (per hierarchy, since their line sizes differ).
struct CacheWatch {
    const uint64_t leaves_base, triangles_base;
    std::vector<CacheHierarchy> caches;
    std::vector<std::vector<uint64_t>> packet_lines;  // parallel to caches
    uint32_t unit = 0;
    uint64_t nodes = 0, leaves = 0, triangles = 0;

    void read(uint64_t address, uint32_t bytes) {
        for (size_t c = 0; c < caches.size(); ++c) caches[c].read(unit, address, bytes, &packet_lines[c]);
    }
    void node(uint32_t i) {
        ++nodes;
        read(uint64_t(i) * sizeof(rt::GpuNode), sizeof(rt::GpuNode));
    }
    void leaf(uint32_t i) {
        ++leaves;
        read(leaves_base + uint64_t(i) * sizeof(rt::GpuLeaf), sizeof(rt::GpuLeaf));
    }
    void triangle(uint32_t i) {
        ++triangles;
        read(triangles_base + uint64_t(i) * sizeof(rt::GpuTriangle), sizeof(rt::GpuTriangle));
    }
};

}  // namespace

LocalityReport replay_locality(const rt::GpuBvh& bvh, const rt::CameraRays& cam, const rt::AoParams& p, int local_x,
                               int local_y, const std::vector<CacheConfig>& configs) {
    rt::validate(p);
    if (local_x < 1 || local_y < 1) throw std::invalid_argument("locality: the work-group size must be positive");
    if (configs.empty()) throw std::invalid_argument("locality: no cache configuration");

    LocalityReport report;
    report.layout = measure_layout(bvh);
    std::vector<double> distinct_lines(configs.size(), 0.0);

    const uint64_t leaves_base = align_up(bvh.nodes.size() * sizeof(rt::GpuNode), kBufferAlignment);
    const uint64_t triangles_base = align_up(leaves_base + bvh.leaves.size() * sizeof(rt::GpuLeaf), kBufferAlignment);
    CacheWatch watch{leaves_base, triangles_base, {}, std::vector<std::vector<uint64_t>>(configs.size())};
    for (const CacheConfig& c : configs) watch.caches.emplace_back(c);

    const auto end_packet = [&] {
        ++report.packets;
        for (size_t c = 0; c < configs.size(); ++c) {
            std::vector<uint64_t>& lines = watch.packet_lines[c];
            std::sort(lines.begin(), lines.end());
            distinct_lines[c] += double(std::unique(lines.begin(), lines.end()) - lines.begin());
            lines.clear();
        }
    };

    // The kernel's NDRange: one work-item per block, rounded up to whole work-groups.
    const int blocks_x = (p.width + rt::kBlockWidth - 1) / rt::kBlockWidth;
    const int blocks_y = (p.height + rt::kBlockHeight - 1) / rt::kBlockHeight;
    const int groups_x = (blocks_x + local_x - 1) / local_x, groups_y = (blocks_y + local_y - 1) / local_y;
    std::vector<rt::PrimaryHit> primary(rt::kPacketRays);
    std::vector<uint32_t> lane_pixel(rt::kPacketRays);
    for (int gy = 0; gy < groups_y; ++gy)
        for (int gx = 0; gx < groups_x; ++gx) {
            watch.unit = uint32_t(uint64_t(gy) * uint64_t(groups_x) + uint64_t(gx));
            for (int ly = 0; ly < local_y; ++ly)
                for (int lx = 0; lx < local_x; ++lx) {
                    const int x0 = (gx * local_x + lx) * rt::kBlockWidth, y0 = (gy * local_y + ly) * rt::kBlockHeight;
                    if (x0 >= p.width || y0 >= p.height) continue;
                    // The block's primary packet: its pixels inside the image, lane order.
                    int lanes = 0;
                    for (int lane = 0; lane < rt::kPacketRays; ++lane) {
                        const int x = x0 + lane % rt::kBlockWidth, y = y0 + lane / rt::kBlockWidth;
                        if (x >= p.width || y >= p.height) continue;
                        lane_pixel[size_t(lanes)] = uint32_t(y) * uint32_t(p.width) + uint32_t(x);
                        primary[size_t(lanes)] = rt::trace_primary(bvh, cam, p, x, y, watch);
                        ++lanes;
                        ++report.rays;
                    }
                    end_packet();
                    // Each hit pixel's AO rays, kPacketRays at a time.
                    for (int lane = 0; lane < lanes; ++lane) {
                        if (!primary[size_t(lane)].hit) continue;
                        ++report.primary_hits;
                        for (int base = 0; base < p.spp; base += rt::kPacketRays) {
                            const int count = std::min(rt::kPacketRays, p.spp - base);
                            for (int s = base; s < base + count; ++s)
                                rt::trace_ao_sample(bvh, primary[size_t(lane)], p, lane_pixel[size_t(lane)], s, watch);
                            report.rays += uint64_t(count);
                            end_packet();
                        }
                    }
                }
        }

    report.node_fetches = watch.nodes;
    report.leaf_fetches = watch.leaves;
    report.triangle_fetches = watch.triangles;
    for (size_t c = 0; c < configs.size(); ++c) {
        const CacheHierarchy& h = watch.caches[c];
        CacheResult r;
        r.config = h.config();
        r.l1_accesses = h.l1_accesses();
        r.l1_misses = h.l1_misses();
        r.l2_accesses = h.l2_accesses();
        r.l2_misses = h.l2_misses();
        r.lines_per_packet = report.packets ? distinct_lines[c] / double(report.packets) : 0.0;
        report.caches.push_back(r);
    }
    return report;
}

}  // namespace locality
