// The project's two hash functions and their hexadecimal spelling. FNV-1a fingerprints byte
// streams (image pixels, cache keys); splitmix64's mixer combines structured values (tree
// hashes) and drives the verifier's random numbers. Both are fixed by their definitions, so a
// value printed on one machine or compiler names the same content on every other.
#pragma once

#include <cstddef>
#include <cstdint>
#include <string>

namespace util {

// 64-bit FNV-1a (Fowler, Noll and Vo).
class Fnv1a {
public:
    void add(const void* data, size_t bytes) {
        const auto* p = static_cast<const unsigned char*>(data);
        for (size_t i = 0; i < bytes; ++i) h_ = (h_ ^ p[i]) * 1099511628211ull;
    }
    // The four bytes of v, least significant first, whatever the host's byte order.
    void add_u32_le(uint32_t v) {
        for (int b = 0; b < 4; ++b) h_ = (h_ ^ ((v >> (8 * b)) & 0xffu)) * 1099511628211ull;
    }
    uint64_t value() const { return h_; }

private:
    uint64_t h_ = 14695981039346656037ull;
};

// The output function of splitmix64 (Steele, Lea and Flood 2014): a bijection of 64-bit
// words in which every input bit affects every output bit.
inline uint64_t splitmix64_mix(uint64_t z) {
    z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ull;
    z = (z ^ (z >> 27)) * 0x94d049bb133111ebull;
    return z ^ (z >> 31);
}

// The splitmix64 generator: a Weyl sequence through the mixer. Tiny, and unlike <random>'s
// distributions it gives the same numbers with every standard library.
struct SplitMix64 {
    uint64_t state;
    uint64_t next() { return splitmix64_mix(state += 0x9e3779b97f4a7c15ull); }
    double uniform() { return double(next() >> 11) * 0x1p-53; }  // [0, 1)
};

// 16 lower-case hex digits, zero-padded.
std::string hex64(uint64_t value);

}  // namespace util
