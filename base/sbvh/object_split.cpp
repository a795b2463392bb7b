#include "object_split.h"

#include "chunks.h"

#include <algorithm>
#include <cstring>
#include <vector>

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
constexpr uint32_t kHistogram = kPasses * kBuckets;  // one chunk's counts, pass by pass
static_assert(kBuckets == 1u << 11, "11-bit digits");

uint32_t digit(uint32_t key, int pass) { return (key >> kShift[pass]) & (kBuckets - 1); }

// Counts the digits of every pass of keys [begin, end) into `histogram`.
void count_digits(const SortKey* keys, uint32_t begin, uint32_t end, uint32_t* histogram) {
    std::fill(histogram, histogram + kHistogram, 0u);
    for (uint32_t i = begin; i < end; ++i) {
        const uint32_t key = keys[i].key;
        for (int p = 0; p < kPasses; ++p) ++histogram[p * kBuckets + digit(key, p)];
    }
}

// Counts the digits of one pass of keys [begin, end) into that pass's row of counts.
void count_pass_digits(const SortKey* keys, uint32_t begin, uint32_t end, int pass, uint32_t* row) {
    std::fill(row, row + kBuckets, 0u);
    for (uint32_t i = begin; i < end; ++i) ++row[digit(keys[i].key, pass)];
}

// Turns the counts of one pass into first destinations: bucket by bucket and, within a
// bucket, chunk by chunk, so that keys with equal digits keep their order.
void digit_offsets(uint32_t* histograms, uint32_t chunks, int pass) {
    uint32_t* row = histograms + pass * kBuckets;
    uint32_t sum = 0;
    if (chunks == 1) {
        for (uint32_t b = 0; b < kBuckets; ++b) {
            const uint32_t c = row[b];
            row[b] = sum;
            sum += c;
        }
        return;
    }
    for (uint32_t b = 0; b < kBuckets; ++b)
        for (uint32_t c = 0; c < chunks; ++c) {
            uint32_t& h = row[c * kHistogram + b];
            const uint32_t count = h;
            h = sum;
            sum += count;
        }
}

// Moves keys [begin, end) of src to the next free destination of their bucket in dst.
void scatter_digits(const SortKey* src, uint32_t begin, uint32_t end, int pass, uint32_t* offsets,
                    SortKey* dst) {
    for (uint32_t i = begin; i < end; ++i) dst[offsets[digit(src[i].key, pass)]++] = src[i];
}

// Stable LSD radix sort on 32-bit keys; passes in which every key falls into one bucket are
// skipped. Returns the buffer holding the result. Stability keeps equal keys in index order,
// which is exactly what the comparison sort of small nodes produces, so the order never
// depends on the node size threshold. Each chunk counts and moves its own keys; the chunks'
// destinations interleave bucket by bucket, so every chunk count gives the same order.
SortKey* radix_sort(SortKey* keys, SortKey* tmp, uint32_t n, uint32_t chunks) {
    uint32_t one[kHistogram];
    std::vector<uint32_t> several;
    uint32_t* histograms = one;  // chunk c's counts at histograms + c * kHistogram
    if (chunks > 1) {
        several.resize(size_t(chunks) * kHistogram);
        histograms = several.data();
    }
    auto begin = [&](uint32_t c) { return chunk_begin(n, chunks, c); };
    SortKey* src = keys;
    SortKey* dst = tmp;
    for (int p = 0; p < kPasses; ++p) {
        // A pass's counts over the whole range do not change as earlier passes reorder the
        // keys, so one chunk counts once for every pass; several chunks count their new keys
        // pass by pass.
        if (chunks == 1 && p == 0) count_digits(src, 0, n, histograms);
        if (chunks > 1)
            for_each_chunk(chunks, [&](uint32_t c) {
                count_pass_digits(src, begin(c), begin(c + 1), p, histograms + c * kHistogram + p * kBuckets);
            });
        const uint32_t first = p * kBuckets + digit(src[0].key, p);
        uint32_t in_first = 0;
        for (uint32_t c = 0; c < chunks; ++c) in_first += histograms[c * kHistogram + first];
        if (in_first == n) continue;  // one bucket: order unchanged
        digit_offsets(histograms, chunks, p);
        for_each_chunk(chunks, [&](uint32_t c) {
            scatter_digits(src, begin(c), begin(c + 1), p, histograms + c * kHistogram + p * kBuckets, dst);
        });
        std::swap(src, dst);
    }
    return src;
}

SortKey* sort_keys(SortKey* keys, SortKey* tmp, uint32_t n, uint32_t chunks) {
    constexpr uint32_t kRadixThreshold = 512;
    if (n >= kRadixThreshold) return radix_sort(keys, tmp, n, chunks);
    std::sort(keys, keys + n, [](const SortKey& a, const SortKey& b) {
        return a.key != b.key ? a.key < b.key : a.index < b.index;
    });
    return keys;
}

// The sort keys of references [begin, end) along `axis`, each with its index.
void compute_keys(const Reference* refs, uint32_t begin, uint32_t end, int axis, SortKey* keys) {
    for (uint32_t i = begin; i < end; ++i) {
        const Bounds& b = refs[i].box;
        // Halve before adding so that coordinates near FLT_MAX cannot overflow.
        keys[i] = {order_key(b.lo[axis] * 0.5f + b.hi[axis] * 0.5f), i};
    }
}

// The box of the sorted references [begin, end), grown first to last (forward) and last to
// first (backward): min and max keep the first of equal values, so the two may differ in the
// sign of a zero, and each direction of the sweep needs its own.
void chunk_boxes(const Reference* refs, const SortKey* order, uint32_t begin, uint32_t end, Bounds& forward,
                 Bounds& backward) {
    Bounds f, b;
    for (uint32_t i = begin; i < end; ++i) f.grow(refs[order[i].index].box);
    for (uint32_t i = end; i > begin; --i) b.grow(refs[order[i - 1].index].box);
    forward = f;
    backward = b;
}

uint32_t imbalance(uint32_t left, uint32_t n) { return left * 2 > n ? left * 2 - n : n - left * 2; }

// Whether splitting the n references after `left` at `cost` beats splitting after `than_left`
// at `than_cost`: a lower cost, or an equal one that is more balanced.
bool better(double cost, uint32_t left, double than_cost, uint32_t than_left, uint32_t n) {
    return cost < than_cost || (cost == than_cost && imbalance(left, n) < imbalance(than_left, n));
}

// The sweep over the chunk [begin, end) of the sorted references: right to left, the boxes of
// every suffix [i, n) with i in the chunk; left to right, every split position i of the chunk
// (the first i references go left), kept in best's cost, left_count and left when better.
// `before` and `after` are the boxes of the references before and after the chunk, where the
// one-chunk sweep is at the chunk's edges, so every box and cost is the one-chunk sweep's.
inline void sweep_chunk(const Reference* refs, const SortKey* order, uint32_t n, uint32_t begin, uint32_t end,
                 const Bounds& before, const Bounds& after, Bounds* suffix, ObjectSplit& best) {
    if (begin == end) return;
    auto box = [&](uint32_t i) -> const Bounds& { return refs[order[i].index].box; };
    Bounds right = after;
    for (uint32_t i = end - 1; i >= std::max(begin, 1u); --i) {
        right.grow(box(i));
        suffix[i] = right;
    }
    double best_cost = best.cost;
    uint32_t best_left = best.left_count;
    Bounds best_box = best.left;
    Bounds left = before;
    uint32_t i = begin;
    if (i == 0) left.grow(box(i++));  // no split with nothing on the left
    for (; i < end; ++i) {
        const double cost = left.area() * double(i) + suffix[i].area() * double(n - i);
        if (better(cost, i, best_cost, best_left, n)) {
            best_cost = cost;
            best_left = i;
            best_box = left;
        }
        left.grow(box(i));
    }
    best.cost = best_cost;
    best.left_count = best_left;
    best.left = best_box;
}

}  // namespace

ObjectSplit find_object_split(const Reference* refs, uint32_t n, int axis,
                              SortKey* keys, SortKey* keys_tmp, Bounds* suffix, uint32_t chunks) {
    ObjectSplit best;
    if (n < 2) return best;
    auto begin = [&](uint32_t c) { return chunk_begin(n, chunks, c); };
    for_each_chunk(chunks, [&](uint32_t c) { compute_keys(refs, begin(c), begin(c + 1), axis, keys); });
    const SortKey* order = sort_keys(keys, keys_tmp, n, chunks);

    if (chunks == 1) {
        sweep_chunk(refs, order, n, 0, n, Bounds(), Bounds(), suffix, best);
    } else {
        // Where the one-chunk sweep is at each chunk's edges: from each chunk's box, grown in
        // the direction of the sweep that continues from it.
        std::vector<Bounds> forward(chunks), backward(chunks), before(chunks), after(chunks);
        for_each_chunk(chunks, [&](uint32_t c) {
            chunk_boxes(refs, order, begin(c), begin(c + 1), forward[c], backward[c]);
        });
        for (uint32_t c = 1; c < chunks; ++c) before[c] = join(before[c - 1], forward[c - 1]);
        for (uint32_t c = chunks - 1; c > 0; --c) after[c - 1] = join(after[c], backward[c]);
        // Each chunk's best position, then the chunks' in order by the same rule.
        std::vector<ObjectSplit> found(chunks);
        for_each_chunk(chunks, [&](uint32_t c) {
            sweep_chunk(refs, order, n, begin(c), begin(c + 1), before[c], after[c], suffix, found[c]);
        });
        for (const ObjectSplit& f : found)
            if (f.left_count != 0 && better(f.cost, f.left_count, best.cost, best.left_count, n)) best = f;
    }
    if (best.left_count == 0) return best;  // unreachable for finite boxes; keeps the split valid
    best.axis = axis;
    best.right = suffix[best.left_count];
    best.order = order;
    return best;
}

}  // namespace sbvh
