#include "object_split.h"

#include <algorithm>
#include <cstring>

namespace sbvh {
namespace {

// Maps a float to an unsigned integer with the same order (negative values flipped).
uint32_t order_key(float f) {
    uint32_t u;
    std::memcpy(&u, &f, sizeof u);
    return (u & 0x80000000u) ? ~u : (u | 0x80000000u);
}

// The radix sort's digits: three passes of 11, 11 and 10 bits.
constexpr int kPasses = 3;
constexpr int kShift[kPasses] = {0, 11, 22};
constexpr uint32_t kBuckets = 2048;
constexpr uint32_t kHistogram = kPasses * kBuckets;  // the counts, pass by pass
static_assert(kBuckets == 1u << 11, "11-bit digits");

uint32_t digit(uint32_t key, int pass) { return (key >> kShift[pass]) & (kBuckets - 1); }

// Stable LSD radix sort on 32-bit keys; passes in which every key falls into one bucket are
// skipped. Returns the buffer holding the result. Stability keeps equal keys in index order,
// which is exactly what the comparison sort of small nodes produces, so the order never
// depends on the node size threshold. A pass's counts do not change as earlier passes
// reorder the keys, so one counting loop serves all three.
SortKey* radix_sort(SortKey* keys, SortKey* tmp, uint32_t n) {
    uint32_t histogram[kHistogram];
    std::fill(histogram, histogram + kHistogram, 0u);
    for (uint32_t i = 0; i < n; ++i)
        for (int p = 0; p < kPasses; ++p) ++histogram[p * kBuckets + digit(keys[i].key, p)];
    SortKey* src = keys;
    SortKey* dst = tmp;
    for (int p = 0; p < kPasses; ++p) {
        uint32_t* row = histogram + p * kBuckets;
        if (row[digit(src[0].key, p)] == n) continue;  // one bucket: order unchanged
        uint32_t sum = 0;
        for (uint32_t b = 0; b < kBuckets; ++b) {
            const uint32_t c = row[b];
            row[b] = sum;
            sum += c;
        }
        for (uint32_t i = 0; i < n; ++i) dst[row[digit(src[i].key, p)]++] = src[i];
        std::swap(src, dst);
    }
    return src;
}

// The same sort with four passes of 8-bit digits, whose counts are quicker to clear and sum
// for the few hundred keys of a small node.
SortKey* radix_sort_bytes(SortKey* keys, SortKey* tmp, uint32_t n) {
    uint32_t histogram[4][256] = {};
    for (uint32_t i = 0; i < n; ++i)
        for (int p = 0; p < 4; ++p) ++histogram[p][(keys[i].key >> (8 * p)) & 255];
    SortKey* src = keys;
    SortKey* dst = tmp;
    for (int p = 0; p < 4; ++p) {
        uint32_t* row = histogram[p];
        if (row[(src[0].key >> (8 * p)) & 255] == n) continue;  // one bucket: order unchanged
        uint32_t sum = 0;
        for (uint32_t b = 0; b < 256; ++b) {
            const uint32_t c = row[b];
            row[b] = sum;
            sum += c;
        }
        for (uint32_t i = 0; i < n; ++i) dst[row[(src[i].key >> (8 * p)) & 255]++] = src[i];
        std::swap(src, dst);
    }
    return src;
}

// The node's keys in order, by a sort that suits its size (from 48 keys the 8-bit radix sort
// made bunny's whole build 2.7% quicker than std::sort, median of 20 paired runs): all give the
// one order of (key, index).
SortKey* sort_keys(SortKey* keys, SortKey* tmp, uint32_t n) {
    constexpr uint32_t kRadixThreshold = 512;
    if (n >= kRadixThreshold) return radix_sort(keys, tmp, n);
    if (n >= 48) return radix_sort_bytes(keys, tmp, n);
    std::sort(keys, keys + n, [](const SortKey& a, const SortKey& b) {
        return a.key != b.key ? a.key < b.key : a.index < b.index;
    });
    return keys;
}

// Doubles kept in a buffer of sort keys the sort no longer needs (8 bytes a slot, copied in
// and out, so no aliasing): the sweep's suffix areas need no memory of their own.
struct SpareSlots {
    SortKey* slots;
    void set(uint32_t i, double x) const { std::memcpy(&slots[i], &x, sizeof x); }
    double get(uint32_t i) const {
        double x;
        std::memcpy(&x, &slots[i], sizeof x);
        return x;
    }
};
static_assert(sizeof(SortKey) == sizeof(double), "a spare sort key holds one double");

uint32_t imbalance(uint32_t left, uint32_t n) { return left * 2 > n ? left * 2 - n : n - left * 2; }

// Whether splitting the n references after `left` at `cost` beats splitting after `than_left`
// at `than_cost`: a lower cost, or an equal one that is more balanced.
bool better(double cost, uint32_t left, double than_cost, uint32_t than_left, uint32_t n) {
    return cost < than_cost || (cost == than_cost && imbalance(left, n) < imbalance(than_left, n));
}

}  // namespace

ObjectSplit find_object_split(const Reference* refs, uint32_t n, int axis,
                              SortKey* keys, SortKey* keys_tmp, Bounds* sorted) {
    ObjectSplit best;
    if (n < 2) return best;
    for (uint32_t i = 0; i < n; ++i) {
        const Bounds& b = refs[i].box;
        // Halve before adding so that coordinates near FLT_MAX cannot overflow.
        keys[i] = {order_key(b.lo[axis] * 0.5f + b.hi[axis] * 0.5f), i};
    }
    const SortKey* order = sort_keys(keys, keys_tmp, n);
    const SpareSlots suffix_area{order == keys ? keys_tmp : keys};

    // Right to left: every box gathered once into sorted order (the gather is the sweep's cost
    // in a large node; prefetched, since the indices are known ahead), and the area of every
    // suffix [i, n). Left to right: every split position i (the first i references go left),
    // the best kept in locals. Then the best position's right box, grown in the same order as
    // the first sweep grew it, so the same bits.
    auto box = [&](uint32_t i) -> const Bounds& { return refs[order[i].index].box; };
    constexpr uint32_t kPrefetch = 64;
    Bounds right;
    for (uint32_t i = n - 1; i > 0; --i) {
        if (i >= kPrefetch) __builtin_prefetch(&box(i - kPrefetch));
        sorted[i] = box(i);
        right.grow(sorted[i]);
        suffix_area.set(i, right.area());
    }
    double best_cost = best.cost;
    uint32_t best_left = 0;
    Bounds best_box, left;
    left.grow(box(0));
    for (uint32_t i = 1; i < n; ++i) {
        const double cost = left.area() * double(i) + suffix_area.get(i) * double(n - i);
        if (better(cost, i, best_cost, best_left, n)) {
            best_cost = cost;
            best_left = i;
            best_box = left;
        }
        left.grow(sorted[i]);
    }
    best.cost = best_cost;
    best.left_count = best_left;
    best.left = best_box;
    if (best.left_count == 0) return best;  // unreachable for finite boxes; keeps the split valid
    best.axis = axis;
    for (uint32_t i = n - 1; i >= best.left_count; --i) best.right.grow(sorted[i]);
    best.order = order;
    return best;
}

}  // namespace sbvh
