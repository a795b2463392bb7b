// FutureParallelTop's split searches over several chunks of a node's references
// (patches/future-parallel-top.patch: sbvh/chunks.h, compiled here from that variant's patched
// copy) against its one-chunk search: the same split, boxes, costs and sorted order, bit for bit,
// for every chunk count, including one reference per chunk and empty chunks. The inputs mix
// signed zeros (min and max must keep whichever zero the one-chunk growth keeps), exact ties,
// all-equal centroids and sizes on both sides of the radix sort's switch at 512 references.
#include "sbvh/chunks.h"
#include "sbvh/object_split.h"
#include "sbvh/reference.h"
#include "sbvh/spatial_split.h"

#include <gtest/gtest.h>

#include <cstring>
#include <random>
#include <string>
#include <vector>

using namespace sbvh;

namespace {

template <typename T>
bool same_bits(const T& a, const T& b) {
    return std::memcmp(&a, &b, sizeof(T)) == 0;
}

// Chunk counts to compare with one chunk; for small nodes also one reference per chunk and
// more chunks than references (empty chunks).
std::vector<uint32_t> chunk_counts(uint32_t n) {
    std::vector<uint32_t> counts = {2, 3, 4, 7, 16, 64};
    if (n <= 600) counts.insert(counts.end(), {n / 2 + 1, n, n + 3, 2 * n + 5});
    return counts;
}

// Coordinates with many exact ties, both zeros and a few extreme magnitudes.
float coordinate(std::mt19937& rng, bool ties) {
    static const float pool[] = {-0.0f, 0.0f, 1.0f, -1.0f, 1e-40f, -1e-40f, 3e38f, -3e38f, 0.5f, 2.0f};
    if (ties || rng() % 3 == 0) return pool[rng() % std::size(pool)];
    return float(int(rng() % 2001) - 1000) * 0.125f;
}

struct ObjectResult {
    ObjectSplit split;
    std::vector<SortKey> order;
};

ObjectResult object_split(const std::vector<Reference>& refs, int axis, uint32_t chunks) {
    const uint32_t n = uint32_t(refs.size());
    // Scratch filled with garbage: no chunk may rely on what it held before.
    std::vector<SortKey> keys(n, SortKey{0xdeadbeefu, 0xdeadbeefu}), tmp(keys);
    std::vector<Bounds> sorted(n, Bounds{Vec3(-7.0f), Vec3(7.0f)});
    ObjectResult r;
    r.split = find_object_split(refs.data(), n, axis, keys.data(), tmp.data(), sorted.data(), chunks);
    if (r.split.valid()) r.order.assign(r.split.order, r.split.order + n);
    return r;
}

void expect_same_object_split(const std::vector<Reference>& refs, const std::string& what) {
    const uint32_t n = uint32_t(refs.size());
    for (int axis = 0; axis < 3; ++axis) {
        const ObjectResult one = object_split(refs, axis, 1);
        ASSERT_TRUE(one.split.valid() || n < 2) << what;
        for (uint32_t chunks : chunk_counts(n)) {
            const ObjectResult got = object_split(refs, axis, chunks);
            const std::string where = what + ", n " + std::to_string(n) + ", axis " + std::to_string(axis) +
                                      ", " + std::to_string(chunks) + " chunks";
            ASSERT_EQ(got.split.valid(), one.split.valid()) << where;
            EXPECT_TRUE(same_bits(got.split.cost, one.split.cost)) << where << ": " << got.split.cost << " vs " << one.split.cost;
            EXPECT_EQ(got.split.axis, one.split.axis) << where;
            EXPECT_EQ(got.split.left_count, one.split.left_count) << where;
            EXPECT_TRUE(same_bits(got.split.left, one.split.left)) << where;
            EXPECT_TRUE(same_bits(got.split.right, one.split.right)) << where;
            ASSERT_EQ(got.order.size(), one.order.size()) << where;
            for (size_t i = 0; i < got.order.size(); ++i) {
                ASSERT_EQ(got.order[i].index, one.order[i].index) << where << ", position " << i;
                ASSERT_EQ(got.order[i].key, one.order[i].key) << where << ", position " << i;
            }
        }
    }
}

std::vector<Reference> random_boxes(std::mt19937& rng, uint32_t n, bool ties) {
    std::vector<Reference> refs(n);
    for (uint32_t i = 0; i < n; ++i) {
        Vec3 a, b;
        for (int k = 0; k < 3; ++k) {
            a[k] = coordinate(rng, ties);
            b[k] = rng() % 4 == 0 ? a[k] : coordinate(rng, ties);
        }
        refs[i].box = Bounds{glm::min(a, b), glm::max(a, b)};
        refs[i].triangle = i;
    }
    return refs;
}

}  // namespace

TEST(ChunkedSearch, ChunksCoverTheRangeInOrder) {
    for (uint32_t n : {0u, 1u, 5u, 512u, 871000u})
        for (uint32_t chunks : {1u, 2u, 3u, 7u, 1000u}) {
            EXPECT_EQ(chunk_begin(n, chunks, 0), 0u);
            EXPECT_EQ(chunk_begin(n, chunks, chunks), n);
            for (uint32_t c = 0; c < chunks; ++c) EXPECT_LE(chunk_begin(n, chunks, c), chunk_begin(n, chunks, c + 1));
        }
    std::vector<uint32_t> seen;
    for_each_chunk(5, [&](uint32_t c) { seen.push_back(c); });
    EXPECT_EQ(seen, (std::vector<uint32_t>{0, 1, 2, 3, 4}));
}

TEST(ChunkedSearch, ObjectSplitEqualsOneChunk) {
    std::mt19937 rng(11);
    // Around the comparison/radix switch, and sizes at which every radix pass runs.
    for (uint32_t n : {2u, 3u, 9u, 100u, 511u, 512u, 513u, 1000u, 4099u, 20000u})
        expect_same_object_split(random_boxes(rng, n, false), "random boxes");
    for (uint32_t n : {2u, 50u, 600u, 3000u}) expect_same_object_split(random_boxes(rng, n, true), "pool coordinates");
}

// Every reference at the same place (every radix pass skipped, every cost tied) and piles of
// references whose boxes differ only in the sign of their zeros.
TEST(ChunkedSearch, ObjectSplitDegenerateInputs) {
    for (uint32_t n : {2u, 7u, 600u, 2048u}) {
        std::vector<Reference> same(n);
        for (uint32_t i = 0; i < n; ++i) same[i] = {Bounds{Vec3(1.0f, 2.0f, 3.0f), Vec3(1.0f, 2.0f, 3.0f)}, i};
        expect_same_object_split(same, "all-equal boxes");

        std::mt19937 rng(n);
        std::vector<Reference> zeros(n);
        for (uint32_t i = 0; i < n; ++i) {
            Vec3 lo, hi;
            for (int k = 0; k < 3; ++k) {
                lo[k] = rng() % 2 ? -0.0f : 0.0f;
                hi[k] = rng() % 3 ? lo[k] : (rng() % 2 ? -0.0f : 0.0f);
            }
            if (rng() % 5 == 0) hi.x = 1.0f;
            zeros[i] = {Bounds{lo, hi}, i};
        }
        expect_same_object_split(zeros, "signed zeros");
    }
}

namespace {

Triangle random_triangle(std::mt19937& rng, float extent, bool zeros) {
    Triangle t;
    for (Vec3& v : t.v)
        for (int k = 0; k < 3; ++k) {
            const float x = float(int(rng() % 20001) - 10000) / 10000.0f * extent;
            v[k] = zeros && rng() % 3 == 0 ? (rng() % 2 ? -0.0f : 0.0f) : x;
        }
    return t;
}

SpatialSplit spatial_split(const std::vector<Triangle>& tris, const std::vector<Reference>& refs,
                           const Bounds& bounds, int axis, int bins, uint32_t chunks) {
    return find_spatial_split(refs.data(), uint32_t(refs.size()), bounds, axis, bins, tris.data(), chunks);
}

void expect_same_spatial_split(const std::vector<Triangle>& tris, const std::string& what) {
    std::vector<Reference> refs(tris.size());
    Bounds bounds;
    for (uint32_t i = 0; i < tris.size(); ++i) {
        refs[i] = {tris[i].bounds(), i};
        bounds.grow(refs[i].box);
    }
    const uint32_t n = uint32_t(refs.size());
    for (int bins : {2, 32, 256})
        for (int axis = 0; axis < 3; ++axis) {
            const SpatialSplit one = spatial_split(tris, refs, bounds, axis, bins, 1);
            for (uint32_t chunks : chunk_counts(n)) {
                const SpatialSplit got = spatial_split(tris, refs, bounds, axis, bins, chunks);
                const std::string where = what + ", n " + std::to_string(n) + ", " + std::to_string(bins) +
                                          " bins, axis " + std::to_string(axis) + ", " + std::to_string(chunks) + " chunks";
                ASSERT_EQ(got.valid(), one.valid()) << where;
                EXPECT_TRUE(same_bits(got.cost, one.cost)) << where << ": " << got.cost << " vs " << one.cost;
                EXPECT_EQ(got.axis, one.axis) << where;
                EXPECT_TRUE(same_bits(got.position, one.position)) << where;
                EXPECT_EQ(got.left_count, one.left_count) << where;
                EXPECT_EQ(got.right_count, one.right_count) << where;
                EXPECT_TRUE(same_bits(got.left, one.left)) << where;
                EXPECT_TRUE(same_bits(got.right, one.right)) << where;
            }
        }
}

}  // namespace

TEST(ChunkedSearch, SpatialSplitEqualsOneChunk) {
    std::mt19937 rng(5);
    for (uint32_t n : {2u, 3u, 40u, 700u, 5000u}) {
        std::vector<Triangle> tris;
        // Mostly small triangles, some spanning many bins (chopped), some with signed zeros.
        for (uint32_t i = 0; i < n; ++i) {
            Triangle t = random_triangle(rng, rng() % 4 == 0 ? 1.0f : 0.05f, rng() % 2 == 0);
            const Vec3 offset(float(int(rng() % 21) - 10) * 0.1f, float(int(rng() % 21) - 10) * 0.1f, 0.0f);
            for (Vec3& v : t.v) v += offset;
            tris.push_back(t);
        }
        expect_same_spatial_split(tris, "random triangles");
    }
}

TEST(ChunkedSearch, SpatialSplitDegenerateInputs) {
    std::mt19937 rng(3);
    for (uint32_t n : {2u, 9u, 300u}) {
        // One triangle many times: every reference in the same bins.
        const Triangle t = random_triangle(rng, 1.0f, true);
        expect_same_spatial_split(std::vector<Triangle>(n, t), "identical triangles");
        // Triangles in the planes x = -0 and x = +0, plus one far away to give the node extent.
        std::vector<Triangle> flat;
        for (uint32_t i = 0; i + 1 < n; ++i) {
            Triangle f = random_triangle(rng, 1.0f, true);
            for (Vec3& v : f.v) v.x = rng() % 2 ? -0.0f : 0.0f;
            flat.push_back(f);
        }
        flat.push_back(random_triangle(rng, 4.0f, false));
        expect_same_spatial_split(flat, "zero-width triangles");
    }
}
