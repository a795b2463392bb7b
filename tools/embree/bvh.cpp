#include "tools/embree/bvh.h"

#include "sbvh/reference.h"
#include "util/stopwatch.h"

#include <embree3/rtcore_builder.h>

#include <algorithm>
#include <atomic>
#include <new>
#include <stdexcept>
#include <string>

namespace embree_tool {
namespace {

// Embree-side nodes, written by the callbacks into Embree's thread-local allocator. Both kinds
// start with their kind, so that the conversion can tell them apart.
constexpr uint32_t kInner = 0x494e4e52u, kLeaf = 0x4c454146u;

struct InnerNode {
    uint32_t kind = kInner;
    const void* child[2] = {nullptr, nullptr};
    RTCBounds box[2];
};

struct LeafHeader {  // followed by `count` triangle ids
    uint32_t kind = kLeaf;
    uint32_t count = 0;
    uint32_t* ids() { return reinterpret_cast<uint32_t*>(this + 1); }
    const uint32_t* ids() const { return reinterpret_cast<const uint32_t*>(this + 1); }
};

// What the callbacks share; they run on Embree's threads at once, so they only read it, apart
// from the flag that a node came with other than two children (maxBranchingFactor is 2).
struct Context {
    const sbvh::TriangleSoup* triangles = nullptr;
    std::atomic<bool> not_binary{false};
};

void* create_node(RTCThreadLocalAllocator alloc, unsigned int child_count, void* user) {
    if (child_count != 2) static_cast<Context*>(user)->not_binary = true;
    return new (rtcThreadLocalAlloc(alloc, sizeof(InnerNode), alignof(InnerNode))) InnerNode;
}

void set_children(void* node, void** children, unsigned int count, void*) {
    for (unsigned int i = 0; i < std::min(count, 2u); ++i) static_cast<InnerNode*>(node)->child[i] = children[i];
}

void set_bounds(void* node, const RTCBounds** bounds, unsigned int count, void*) {
    for (unsigned int i = 0; i < std::min(count, 2u); ++i) static_cast<InnerNode*>(node)->box[i] = *bounds[i];
}

void* create_leaf(RTCThreadLocalAllocator alloc, const RTCBuildPrimitive* prims, size_t count, void*) {
    void* mem = rtcThreadLocalAlloc(alloc, sizeof(LeafHeader) + count * sizeof(uint32_t), alignof(LeafHeader));
    LeafHeader* leaf = new (mem) LeafHeader;
    leaf->count = uint32_t(count);
    for (size_t i = 0; i < count; ++i) leaf->ids()[i] = prims[i].primID;
    return leaf;
}

// The triangle clipped to the primitive's box, cut at the plane: our builder's clipping.
void split_primitive(const RTCBuildPrimitive* prim, unsigned int dim, float pos, RTCBounds* left, RTCBounds* right,
                     void* user) {
    const sbvh::Triangle& tri = (*static_cast<Context*>(user)->triangles)[prim->primID];
    sbvh::Bounds box;
    box.lo = {prim->lower_x, prim->lower_y, prim->lower_z};
    box.hi = {prim->upper_x, prim->upper_y, prim->upper_z};
    sbvh::Bounds l, r;
    sbvh::split_reference(tri, box, int(dim), pos, l, r);
    // An empty side stays empty (lower > upper), which Embree takes as "no split here".
    *left = RTCBounds{l.lo.x, l.lo.y, l.lo.z, 0.0f, l.hi.x, l.hi.y, l.hi.z, 0.0f};
    *right = RTCBounds{r.lo.x, r.lo.y, r.lo.z, 0.0f, r.hi.x, r.hi.y, r.hi.z, 0.0f};
}

sbvh::Bounds bounds_of(const RTCBounds& b) {
    sbvh::Bounds out;
    out.lo = {b.lower_x, b.lower_y, b.lower_z};
    out.hi = {b.upper_x, b.upper_y, b.upper_z};
    return out;
}

}  // namespace

BvhBuilder::BvhBuilder(const Device& device, const sbvh::TriangleSoup& triangles, const sbvh::BuildParams& params)
    : device_(device), triangles_(triangles), params_(params) {
    if (params.max_leaf > RTC_BUILD_MAX_PRIMITIVES_PER_LEAF)
        throw std::runtime_error("embree: --max-leaf " + std::to_string(params.max_leaf) + " is above Embree's " +
                                 std::to_string(int(RTC_BUILD_MAX_PRIMITIVES_PER_LEAF)));
    for (const sbvh::Triangle& t : triangles) valid_ += t.is_finite() ? 1 : 0;
    // The same room for duplicates as our builder's reference pool (core/build.h: slack).
    capacity_ = valid_ + uint64_t(std::max(0.0, params.slack) * double(valid_));
    if (capacity_ >= 0x7fffffffu) throw std::length_error("embree: too many triangles for 32-bit indices");
}

BvhBuilder::~BvhBuilder() {
    if (bvh_) rtcReleaseBVH(bvh_);
}

sbvh::Tree BvhBuilder::build(BuildTimes& times) {
    // The previous build's nodes are freed before the clock starts, as a fresh process would
    // have none; the new build then allocates its own, like our builder's pool.
    if (bvh_) rtcReleaseBVH(bvh_);
    bvh_ = rtcNewBVH(device_.get());
    device_.check("rtcNewBVH");
    Context ctx;
    ctx.triangles = &triangles_;

    const util::UsageSnapshot before = util::usage_now();
    const util::Stopwatch clock;
    // Embree rewrites the array (split primitives go into its spare room), so every build
    // makes it afresh from the triangles, as our builder makes its pool.
    std::vector<RTCBuildPrimitive> prims(capacity_);
    size_t count = 0;
    for (uint32_t i = 0; i < triangles_.size(); ++i) {
        const sbvh::Triangle& t = triangles_[i];
        if (!t.is_finite()) continue;  // as our builder: non-finite triangles are left out
        const sbvh::Bounds b = t.bounds();
        prims[count++] = RTCBuildPrimitive{b.lo.x, b.lo.y, b.lo.z, 0u, b.hi.x, b.hi.y, b.hi.z, i};
    }
    times.prims_ms = clock.ms();
    const void* root = nullptr;
    if (count > 0) {
        RTCBuildArguments a = rtcDefaultBuildArguments();
        a.byteSize = sizeof(a);
        a.buildQuality = RTC_BUILD_QUALITY_HIGH;  // spatial splits, given a split callback and spare room
        a.buildFlags = RTC_BUILD_FLAG_NONE;
        a.maxBranchingFactor = 2;
        a.maxDepth = params_.max_depth;
        a.sahBlockSize = 1;
        a.minLeafSize = params_.min_leaf;
        a.maxLeafSize = params_.max_leaf;
        a.traversalCost = float(params_.traversal_cost);
        a.intersectionCost = float(params_.intersection_cost);
        a.bvh = bvh_;
        a.primitives = prims.data();
        a.primitiveCount = count;
        a.primitiveArrayCapacity = capacity_;
        a.createNode = create_node;
        a.setNodeChildren = set_children;
        a.setNodeBounds = set_bounds;
        a.createLeaf = create_leaf;
        a.splitPrimitive = split_primitive;
        a.userPtr = &ctx;
        root = rtcBuildBVH(&a);
    }
    times.build_ms = clock.ms();
    times.usage = util::usage_between(before, util::usage_now());
    device_.check("rtcBuildBVH");
    if (count > 0 && !root) throw std::runtime_error("embree: rtcBuildBVH returned no tree");
    if (ctx.not_binary) throw std::runtime_error("embree: rtcBuildBVH made a node without exactly 2 children");

    const util::Stopwatch convert_clock;
    sbvh::Tree tree = convert(root);
    times.convert_ms = convert_clock.ms();
    return tree;
}

sbvh::Tree BvhBuilder::convert(const void* root) {
    sbvh::Tree tree;
    merged_ = 0;
    if (!root) return tree;
    tree.nodes.emplace_back();
    struct Item {
        const void* node;
        uint32_t index;
    };
    std::vector<Item> stack{{root, 0}};
    std::vector<uint32_t> ids;
    while (!stack.empty()) {
        const Item item = stack.back();
        stack.pop_back();
        const uint32_t kind = *static_cast<const uint32_t*>(item.node);
        if (kind == kLeaf) {
            const LeafHeader* leaf = static_cast<const LeafHeader*>(item.node);
            ids.assign(leaf->ids(), leaf->ids() + leaf->count);
            std::sort(ids.begin(), ids.end());
            ids.erase(std::unique(ids.begin(), ids.end()), ids.end());
            if (ids.empty()) throw std::runtime_error("embree: rtcBuildBVH made an empty leaf");
            merged_ += leaf->count - ids.size();
            sbvh::Node& node = tree.nodes[item.index];
            node.a = uint32_t(tree.references.size());
            node.count = uint32_t(ids.size());
            tree.references.insert(tree.references.end(), ids.begin(), ids.end());
            if (item.index == 0)  // a root leaf has no parent to give its box
                for (uint32_t id : ids) node.box.grow(triangles_[id].bounds());
        } else if (kind == kInner) {
            const InnerNode* inner = static_cast<const InnerNode*>(item.node);
            const uint32_t first = uint32_t(tree.nodes.size());
            for (int side = 0; side < 2; ++side) {
                if (!inner->child[side]) throw std::runtime_error("embree: rtcBuildBVH left a child unset");
                tree.nodes.emplace_back();
                tree.nodes.back().box = bounds_of(inner->box[side]);
            }
            sbvh::Node& node = tree.nodes[item.index];
            node.a = first;
            node.b = first + 1;
            node.count = 0;
            if (item.index == 0) node.box = sbvh::join(tree.nodes[first].box, tree.nodes[first + 1].box);
            stack.push_back({inner->child[1], first + 1});
            stack.push_back({inner->child[0], first});
        } else {
            throw std::runtime_error("embree: rtcBuildBVH returned a node our callbacks did not make");
        }
    }
    return tree;
}

nlohmann::json BvhBuilder::describe() const {
    return {{"function", "rtcBuildBVH"},
            {"quality", "RTC_BUILD_QUALITY_HIGH"},
            {"spatial_splits", capacity_ > valid_},  // Embree falls back to binned SAH without spare room
            {"split_callback", "sbvh::split_reference (base/sbvh/reference.h)"},
            {"max_branching_factor", 2},
            {"sah_block_size", 1},
            {"min_leaf_size", params_.min_leaf},
            {"max_leaf_size", params_.max_leaf},
            {"max_depth", params_.max_depth},
            {"traversal_cost", params_.traversal_cost},
            {"intersection_cost", params_.intersection_cost},
            {"primitive_count", valid_},
            {"primitive_array_capacity", capacity_}};
}

sbvh::BuildStats tree_stats(const sbvh::Tree& tree, const BvhBuilder& builder, const sbvh::BuildParams& params) {
    sbvh::BuildStats s;
    s.triangles = builder.triangles();
    s.skipped_triangles = builder.skipped();
    s.references = tree.references.size();
    s.reference_capacity = builder.capacity();
    const uint64_t valid = s.triangles - s.skipped_triangles;
    s.slack_used = s.references > valid ? s.references - valid : 0;
    sbvh::measure_tree(tree, params, s);
    return s;
}

}  // namespace embree_tool
