#include "app/render_locality.h"

namespace app {
namespace {

double per(uint64_t count, uint64_t rays) { return rays ? double(count) / double(rays) : 0.0; }
double share(uint64_t part, uint64_t whole) { return whole ? double(part) / double(whole) : 0.0; }

}  // namespace

nlohmann::json locality_json(const locality::LocalityReport& r) {
    nlohmann::json j;
    j["rays"] = r.rays;
    j["packets"] = r.packets;
    j["primary_hits"] = r.primary_hits;
    j["node_fetches_per_ray"] = per(r.node_fetches, r.rays);
    j["leaf_fetches_per_ray"] = per(r.leaf_fetches, r.rays);
    j["triangle_fetches_per_ray"] = per(r.triangle_fetches, r.rays);
    j["layout"] = {{"inner_nodes", r.layout.inner_nodes},
                   {"inner_children", r.layout.inner_children},
                   {"mean_child_distance", r.layout.mean_child_distance},
                   {"inner_sibling_pairs", r.layout.inner_sibling_pairs},
                   {"adjacent_siblings_share", r.layout.adjacent_siblings_share},
                   {"parents_of_inner", r.layout.parents_of_inner},
                   {"next_is_child_share", r.layout.next_is_child_share}};
    nlohmann::json misses = nlohmann::json::object(), caches = nlohmann::json::array();
    for (const locality::CacheResult& c : r.caches) {
        const locality::CacheConfig& k = c.config;
        misses[k.name] = {{"l1", per(c.l1_misses, r.rays)}, {"l2", per(c.l2_misses, r.rays)}};
        caches.push_back({{"name", k.name},
                          {"spec", locality::to_string(k)},
                          {"line_bytes", k.line_bytes},
                          {"l1", {{"bytes", k.l1_bytes}, {"ways", k.l1_ways}, {"units", k.l1_units},
                                  {"accesses", c.l1_accesses}, {"misses", c.l1_misses},
                                  {"hit_rate", 1.0 - share(c.l1_misses, c.l1_accesses)}}},
                          {"l2", {{"bytes", k.l2_bytes}, {"ways", k.l2_ways}, {"accesses", c.l2_accesses},
                                  {"misses", c.l2_misses}, {"hit_rate", 1.0 - share(c.l2_misses, c.l2_accesses)}}},
                          {"lines_per_packet", c.lines_per_packet},
                          {"bytes_from_l2_per_ray", per(c.l1_misses * k.line_bytes, r.rays)},
                          {"bytes_from_memory_per_ray", per(c.l2_misses * k.line_bytes, r.rays)}});
    }
    j["misses_per_ray"] = misses;
    j["caches"] = caches;
    j["model"] = "CPU reference traversal in the kernel's ray order; nodes at byte 0, leaves and triangles at the next "
                 "multiples of 4096; set-associative LRU, reads only, L2 sees L1 misses; work-group g uses L1 unit "
                 "g % units";
    return j;
}

}  // namespace app
