#include "locality/cache_model.h"

#include <algorithm>
#include <cstdlib>
#include <sstream>
#include <stdexcept>

namespace locality {
namespace {

bool is_power_of_two(uint64_t v) { return v != 0 && (v & (v - 1)) == 0; }

uint32_t log2_of(uint64_t v) {
    uint32_t s = 0;
    while ((uint64_t(1) << s) < v) ++s;
    return s;
}

}  // namespace

LruCache::LruCache(uint64_t size_bytes, uint32_t ways, uint32_t line_bytes) : ways_(ways), sets_(0) {
    if (!is_power_of_two(line_bytes)) throw std::invalid_argument("cache: line size must be a power of two");
    if (ways == 0 || size_bytes % (uint64_t(ways) * line_bytes) != 0)
        throw std::invalid_argument("cache: size " + std::to_string(size_bytes) + " is no multiple of " +
                                    std::to_string(ways) + " ways x " + std::to_string(line_bytes) + "-byte lines");
    sets_ = uint32_t(size_bytes / (uint64_t(ways) * line_bytes));
    tags_.assign(uint64_t(sets_) * ways_, 0);
    filled_.assign(sets_, 0);
}

bool LruCache::access(uint64_t line) {
    ++accesses_;
    const uint32_t set = uint32_t(line % sets_);
    uint64_t* tags = tags_.data() + uint64_t(set) * ways_;
    uint32_t& filled = filled_[set];
    for (uint32_t i = 0; i < filled; ++i) {
        if (tags[i] == line) {
            std::rotate(tags, tags + i, tags + i + 1);  // move to front: most recently used
            return true;
        }
    }
    ++misses_;
    if (filled < ways_) ++filled;
    // Shift right by one (dropping the least recent when full) and insert at the front.
    std::copy_backward(tags, tags + filled - 1, tags + filled);
    tags[0] = line;
    return false;
}

CacheConfig parse_cache_config(const std::string& text) {
    std::vector<std::string> f;
    std::stringstream ss(text);
    std::string item;
    while (std::getline(ss, item, ':')) f.push_back(item);
    const auto fail = [&](const std::string& why) -> void {
        throw std::invalid_argument("cache config '" + text + "': " + why +
                                    " (expected NAME:LINE:L1:L1WAYS:L2:L2WAYS[:UNITS], e.g. gpu:128:128K:8:3M:16:16)");
    };
    if (f.size() != 6 && f.size() != 7) fail("expected 6 or 7 fields, got " + std::to_string(f.size()));
    const auto number = [&](const std::string& s, const char* field) -> uint64_t {
        uint64_t scale = 1;
        std::string digits = s;
        if (!digits.empty() && (digits.back() == 'K' || digits.back() == 'k')) scale = 1 << 10, digits.pop_back();
        else if (!digits.empty() && (digits.back() == 'M' || digits.back() == 'm')) scale = 1 << 20, digits.pop_back();
        if (digits.empty() || digits.size() > 9 || digits.find_first_not_of("0123456789") != std::string::npos)
            fail(std::string(field) + " '" + s + "' is not a positive whole number");
        const uint64_t v = std::strtoull(digits.c_str(), nullptr, 10) * scale;
        if (v == 0) fail(std::string(field) + " must be positive");
        return v;
    };
    CacheConfig c;
    if (f[0].empty()) fail("the name is empty");
    c.name = f[0];
    c.line_bytes = uint32_t(number(f[1], "LINE"));
    c.l1_bytes = number(f[2], "L1");
    c.l1_ways = uint32_t(number(f[3], "L1WAYS"));
    c.l2_bytes = number(f[4], "L2");
    c.l2_ways = uint32_t(number(f[5], "L2WAYS"));
    if (f.size() == 7) c.l1_units = uint32_t(number(f[6], "UNITS"));
    if (c.l1_units > 4096) fail("UNITS must be at most 4096");
    try {
        LruCache(c.l1_bytes, c.l1_ways, c.line_bytes);
        LruCache(c.l2_bytes, c.l2_ways, c.line_bytes);
    } catch (const std::invalid_argument& e) {
        fail(e.what());
    }
    return c;
}

std::string to_string(const CacheConfig& c) {
    const auto size = [](uint64_t b) {
        if (b % (1 << 20) == 0) return std::to_string(b >> 20) + "M";
        if (b % (1 << 10) == 0) return std::to_string(b >> 10) + "K";
        return std::to_string(b);
    };
    return c.name + ":" + std::to_string(c.line_bytes) + ":" + size(c.l1_bytes) + ":" + std::to_string(c.l1_ways) + ":" +
           size(c.l2_bytes) + ":" + std::to_string(c.l2_ways) + ":" + std::to_string(c.l1_units);
}

std::vector<CacheConfig> default_cache_configs() {
    return {parse_cache_config("gpu:128:128K:8:3M:16:16"), parse_cache_config("cpu:64:32K:8:1M:16:1")};
}

CacheHierarchy::CacheHierarchy(const CacheConfig& config)
    : config_(config), line_shift_(log2_of(config.line_bytes)),
      l2_(config.l2_bytes, config.l2_ways, config.line_bytes) {
    l1_.reserve(config.l1_units);
    for (uint32_t u = 0; u < config.l1_units; ++u) l1_.emplace_back(config.l1_bytes, config.l1_ways, config.line_bytes);
}

void CacheHierarchy::read(uint32_t unit, uint64_t address, uint32_t bytes, std::vector<uint64_t>* lines_read) {
    LruCache& l1 = l1_[unit % l1_.size()];
    const uint64_t first = address >> line_shift_, last = (address + bytes - 1) >> line_shift_;
    for (uint64_t line = first; line <= last; ++line) {
        if (!l1.access(line)) l2_.access(line);
        if (lines_read) lines_read->push_back(line);
    }
}

uint64_t CacheHierarchy::l1_accesses() const {
    uint64_t n = 0;
    for (const LruCache& c : l1_) n += c.accesses();
    return n;
}

uint64_t CacheHierarchy::l1_misses() const {
    uint64_t n = 0;
    for (const LruCache& c : l1_) n += c.misses();
    return n;
}

}  // namespace locality
