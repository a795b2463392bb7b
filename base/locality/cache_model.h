// A model of a read-only cache hierarchy for the locality replay: set-associative caches
// with least-recently-used replacement, one or more first-level caches (one per compute
// unit) in front of one shared second level. Reads only, so no write-backs; the second level
// sees exactly the first level's misses (non-inclusive). Deterministic: the same sequence of
// reads gives the same counts.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

namespace locality {

// One set-associative LRU cache of `size_bytes` in lines of `line_bytes`, `ways` lines a set
// (ways == size / line: fully associative; ways == 1: direct-mapped). A line address is a byte
// address divided by the line size; its set is line % sets.
class LruCache {
public:
    // Throws std::invalid_argument unless the line is a power of two, ways >= 1 and the
    // size is a multiple of ways x line (the set count need not be a power of two).
    LruCache(uint64_t size_bytes, uint32_t ways, uint32_t line_bytes);

    // Reads line `line`; true on a hit. A miss brings the line in, evicting the set's least
    // recently used line when the set is full.
    bool access(uint64_t line);

    uint64_t accesses() const { return accesses_; }
    uint64_t misses() const { return misses_; }
    uint32_t sets() const { return sets_; }
    uint32_t ways() const { return ways_; }

private:
    uint32_t ways_, sets_;
    std::vector<uint64_t> tags_;   // sets_ x ways_, each set most recent first
    std::vector<uint32_t> filled_; // lines held per set
    uint64_t accesses_ = 0, misses_ = 0;
};

// The shape of a hierarchy, e.g. "gpu:128:128K:8:3M:16:16".
struct CacheConfig {
    std::string name;
    uint32_t line_bytes = 64;
    uint64_t l1_bytes = 32 << 10;
    uint32_t l1_ways = 8;
    uint64_t l2_bytes = 1 << 20;
    uint32_t l2_ways = 16;
    uint32_t l1_units = 1;  // first-level caches; work-group g uses unit g % l1_units
};

// NAME:LINE:L1:L1WAYS:L2:L2WAYS[:UNITS], sizes in bytes with an optional K or M suffix.
// Throws std::invalid_argument naming the text and the field for anything else.
CacheConfig parse_cache_config(const std::string& text);
std::string to_string(const CacheConfig& c);

// The two default configurations: "gpu" (128-byte lines, 16 units of 128 KiB 8-way L1,
// 3 MiB 16-way L2) and "cpu" (64-byte lines, one 32 KiB 8-way L1, 1 MiB 16-way L2).
std::vector<CacheConfig> default_cache_configs();

class CacheHierarchy {
public:
    explicit CacheHierarchy(const CacheConfig& config);

    // Reads bytes [address, address + bytes) through L1 unit `unit`: every line they touch,
    // each appended to `lines_read` when given.
    void read(uint32_t unit, uint64_t address, uint32_t bytes, std::vector<uint64_t>* lines_read = nullptr);

    const CacheConfig& config() const { return config_; }
    uint64_t l1_accesses() const;
    uint64_t l1_misses() const;
    uint64_t l2_accesses() const { return l2_.accesses(); }
    uint64_t l2_misses() const { return l2_.misses(); }

private:
    CacheConfig config_;
    uint32_t line_shift_;
    std::vector<LruCache> l1_;
    LruCache l2_;
};

}  // namespace locality
