// The SBVH build recursion (the paper's Algorithm 1) over one up-front reference pool.
//
// The places the paper's OpenMP patches touch are marked "PATCHES:" below (loops (3) and (4),
// calls (1) and (2), node allocation, and the root call that opens the parallel region);
// each names the patches of patches/ that insert pragmas there, and patches/series.<Variant>
// says which patches each variant stacks (docs/variants.md).
// Everything the parallel parts share is either read-only (triangles, parameters) or split
// into disjoint parts: each build call owns its pool range and the same range of every
// scratch array, and each axis search owns its scratch and result slot.
#include "core/build.h"
#include "object_split.h"
#include "reference.h"
#include "spatial_split.h"
#include "util/check.h"
#include "util/uninitialized_array.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <vector>

namespace sbvh {
namespace {

enum class NodeKind : uint8_t { Leaf, ObjectSplit, SpatialSplit, SlackFallback };

// One build call's work: fill `node` from the references [begin, end) of the pool, which
// may grow into [end, room_end) when a spatial split duplicates references.
struct NodeTask {
    uint32_t node = 0;
    uint32_t begin = 0, end = 0, room_end = 0;
    uint32_t depth = 0;
    Bounds bounds;
    uint32_t size() const { return end - begin; }
};

class Builder {
public:
    Builder(const TriangleSoup& triangles, const BuildParams& params);
    Tree run(BuildStats* stats);
    // The pool's size for `valid` triangles (build_memory_bytes sizes the arrays below from it).
    static uint64_t capacity_for(uint64_t valid, double slack);

private:
    void build(NodeTask task);
    bool may_become_leaf(const NodeTask& task) const;
    void make_leaf(const NodeTask& task);
    bool spatial_partition(const NodeTask& task, const SpatialSplit& split, NodeTask& left, NodeTask& right);
    void object_partition(const NodeTask& task, const ObjectSplit& split, NodeTask& left, NodeTask& right);
    void place_children(const NodeTask& task, uint32_t left_count, uint32_t right_count,
                        NodeTask& left, NodeTask& right);
    uint32_t allocate_nodes(uint32_t count);

    const TriangleSoup& triangles_;
    const BuildParams params_;
    uint64_t skipped_ = 0;
    double root_area_ = 0.0;

    // Sized up front and left uninitialised (util/uninitialized_array.h): each element is
    // written before it is read, by the build call that owns it.
    util::UninitializedArray<Reference> pool_;     // all references, with room for duplicates
    util::UninitializedArray<Reference> staging_;  // same size: children are assembled here
    AxisScratch scratch_[3];                       // one per axis, same size as the pool
    util::UninitializedArray<Node> nodes_;         // room for the largest possible tree
    util::UninitializedArray<NodeKind> kinds_;     // what each node became, for the report
    uint32_t next_node_ = 0;
};

Builder::Builder(const TriangleSoup& triangles, const BuildParams& params)
    : triangles_(triangles), params_(params) {
    uint64_t valid = 0;
    for (const Triangle& t : triangles) valid += t.is_finite() ? 1 : 0;
    skipped_ = triangles.size() - valid;
    const uint64_t capacity = capacity_for(valid, params.slack);
    // Node and reference indices are 32-bit; the tree needs up to 2 * capacity nodes.
    if (capacity >= 0x7fffffffu) throw std::length_error("sbvh::build: too many triangles for 32-bit indices");

    pool_.reset(capacity);
    staging_.reset(capacity);
    for (AxisScratch& s : scratch_) s.resize(capacity);
    // A binary tree with at most `capacity` non-empty leaves has at most 2 * capacity - 1 nodes.
    nodes_.reset(capacity > 0 ? 2 * capacity - 1 : 0);
    kinds_.reset(nodes_.size());
}

uint64_t Builder::capacity_for(uint64_t valid, double slack) {
    return valid + uint64_t(std::max(0.0, slack) * double(valid));
}

// PATCHES: critical-node-allocation makes the block a critical section, the only
// synchronisation the parallel recursion needs.
uint32_t Builder::allocate_nodes(uint32_t count) {
    uint32_t first;
    {
        first = next_node_;
        next_node_ += count;
    }
    SBVH_DCHECK(uint64_t(first) + count <= nodes_.size());
    return first;
}

void Builder::make_leaf(const NodeTask& task) {
    Node& node = nodes_[task.node];
    node.a = task.begin;  // pool index for now; run() compacts the references afterwards
    node.b = 0;
    node.count = task.size();
    kinds_[task.node] = NodeKind::Leaf;
}

// Gives the children disjoint pool ranges: left first, then right, the free room shared in
// proportion to their sizes.
void Builder::place_children(const NodeTask& task, uint32_t left_count, uint32_t right_count,
                             NodeTask& left, NodeTask& right) {
    const uint64_t used = uint64_t(left_count) + right_count;
    SBVH_DCHECK(left_count > 0 && right_count > 0 && used <= task.room_end - task.begin);
    const uint64_t free_room = (task.room_end - task.begin) - used;
    const uint32_t left_room = uint32_t(free_room * left_count / used);
    left.begin = task.begin;
    left.end = left.begin + left_count;
    left.room_end = left.end + left_room;
    right.begin = left.room_end;
    right.end = right.begin + right_count;
    right.room_end = task.room_end;
    left.depth = right.depth = task.depth + 1;
}

void Builder::object_partition(const NodeTask& task, const ObjectSplit& split, NodeTask& left, NodeTask& right) {
    const uint32_t n = task.size();
    SBVH_DCHECK(split.valid() && split.left_count > 0 && split.left_count < n);
    Reference* staged = &staging_[task.begin];
    for (uint32_t i = 0; i < n; ++i) staged[i] = pool_[task.begin + split.order[i].index];
    place_children(task, split.left_count, n - split.left_count, left, right);
    std::copy(staged, staged + split.left_count, &pool_[left.begin]);
    std::copy(staged + split.left_count, staged + n, &pool_[right.begin]);
    left.bounds = split.left;
    right.bounds = split.right;
}

// Distributes the references over the plane, keeping a straddling reference whole on one
// side when that is cheaper than duplicating it (reference unsplitting, Stich et al. 2009,
// section 4.4). Returns false, touching nothing, when the node's pool range has no room for
// the duplicates or a side would come out empty; the caller then takes the object split.
bool Builder::spatial_partition(const NodeTask& task, const SpatialSplit& split, NodeTask& left, NodeTask& right) {
    const int axis = split.axis;
    const float plane = split.position;
    const Reference* refs = &pool_[task.begin];
    const uint32_t n = task.size();

    uint64_t worst_case = 0;  // references if nothing is unsplit
    for (uint32_t i = 0; i < n; ++i)
        worst_case += (refs[i].box.hi[axis] <= plane || refs[i].box.lo[axis] >= plane) ? 1 : 2;
    if (worst_case > task.room_end - task.begin) return false;

    // Left references fill the staging range from its start, right ones from its end.
    Reference* staged = &staging_[task.begin];
    uint32_t nl = 0, nr = 0;
    const uint32_t room = task.room_end - task.begin;
    Bounds lb = split.left, rb = split.right;  // child boxes as the unsplitting sees them
    double cl = split.left_count, cr = split.right_count;
    Bounds left_box, right_box;                  // exact boxes of what each side receives
    auto put_left = [&](const Reference& r) { staged[nl++] = r; left_box.grow(r.box); };
    auto put_right = [&](const Reference& r) { staged[room - 1 - nr++] = r; right_box.grow(r.box); };

    for (uint32_t i = 0; i < n; ++i) {
        const Reference& ref = refs[i];
        if (ref.box.hi[axis] <= plane) { put_left(ref); continue; }
        if (ref.box.lo[axis] >= plane) { put_right(ref); continue; }
        Reference l = ref, r = ref;
        split_reference(triangles_[ref.triangle], ref.box, axis, plane, l.box, r.box);
        if (l.box.is_empty()) { put_right(r); continue; }
        if (r.box.is_empty()) { put_left(l); continue; }
        const double c_split = lb.area() * cl + rb.area() * cr;
        const double c_left = join(lb, ref.box).area() * cl + rb.area() * (cr - 1);
        const double c_right = lb.area() * (cl - 1) + join(rb, ref.box).area() * cr;
        if (c_left < c_split && c_left <= c_right) {
            put_left(ref);
            lb.grow(ref.box);
            cr -= 1;
        } else if (c_right < c_split) {
            put_right(ref);
            rb.grow(ref.box);
            cl -= 1;
        } else {
            put_left(l);
            put_right(r);
        }
    }
    SBVH_DCHECK(uint64_t(nl) + nr <= worst_case);  // the two ends of the staging range never met
    if (nl == 0 || nr == 0) return false;

    place_children(task, nl, nr, left, right);
    std::copy(staged, staged + nl, &pool_[left.begin]);
    for (uint32_t k = 0; k < nr; ++k) pool_[right.begin + k] = staged[room - 1 - k];
    left.bounds = left_box;
    right.bounds = right_box;
    return true;
}

// Only a node of at most max_leaf references (or at max_depth) can become a leaf, and only its
// own search decides whether it does.
bool Builder::may_become_leaf(const NodeTask& task) const {
    return task.size() <= params_.max_leaf || task.depth >= params_.max_depth;
}

void Builder::build(NodeTask task) {
    const uint32_t n = task.size();
    nodes_[task.node].box = task.bounds;
    if (n <= params_.min_leaf || task.depth >= params_.max_depth) return make_leaf(task);

    const Reference* refs = &pool_[task.begin];
    const uint32_t b = task.begin;

    // PATCHES: loop (3) of Algorithm 2. axis-tasks makes each iteration a task and waits
    // after the loop, axis-taskloop makes the loop a taskloop, axis-parallel-for a (nested)
    // parallel for. Each axis writes only its own slot of `object` and uses only its own
    // scratch.
    ObjectSplit object[3];
    for (int axis = 0; axis < 3; ++axis) {
        object[axis] = find_object_split(refs, n, axis, &scratch_[axis].keys[b],
                                         &scratch_[axis].keys_tmp[b], &scratch_[axis].sorted[b]);
    }
    ObjectSplit best_object = object[0];
    for (int axis = 1; axis < 3; ++axis)
        if (object[axis].cost < best_object.cost) best_object = object[axis];

    // PATCHES: loop (4) of Algorithm 3, parallelised by the same patches as loop (3).
    SpatialSplit spatial[3];
    const double overlap = intersect(best_object.left, best_object.right).area();
    if (overlap > params_.alpha * root_area_) {
        for (int axis = 0; axis < 3; ++axis) {
            spatial[axis] = find_spatial_split(refs, n, task.bounds, axis, params_.spatial_bins,
                                               triangles_.data());
        }
    }
    SpatialSplit best_spatial = spatial[0];
    for (int axis = 1; axis < 3; ++axis)
        if (spatial[axis].cost < best_spatial.cost) best_spatial = spatial[axis];

    const double area = task.bounds.area();
    const double leaf_cost = params_.intersection_cost * double(n) * area;
    auto split_cost = [&](double children) {
        return params_.traversal_cost * area + params_.intersection_cost * children;
    };
    if (may_become_leaf(task) && leaf_cost <= split_cost(std::min(best_object.cost, best_spatial.cost)))
        return make_leaf(task);

    NodeTask left, right;
    NodeKind kind = NodeKind::ObjectSplit;
    if (best_spatial.valid() && best_spatial.cost <= best_object.cost) {
        kind = spatial_partition(task, best_spatial, left, right) ? NodeKind::SpatialSplit
                                                                  : NodeKind::SlackFallback;
    }
    // Without room for the spatial split's duplicates the object split is the only split left,
    // and a leaf may beat it where it did not beat the spatial split.
    if (kind == NodeKind::SlackFallback && may_become_leaf(task) && leaf_cost <= split_cost(best_object.cost))
        return make_leaf(task);
    if (kind != NodeKind::SpatialSplit) object_partition(task, best_object, left, right);

    const uint32_t first = allocate_nodes(2);
    Node& node = nodes_[task.node];
    node.a = left.node = first;
    node.b = right.node = first + 1;
    node.count = 0;
    kinds_[task.node] = kind;

    // PATCHES: lines (1) and (2) of Algorithm 1. recursive-tasks makes each call a task;
    // the children share nothing but read-only input.
    build(left);
    build(right);
}

Tree Builder::run(BuildStats* stats) {
    Tree tree;
    NodeTask root;
    uint32_t valid = 0;
    for (uint32_t i = 0; i < triangles_.size(); ++i) {
        if (!triangles_[i].is_finite()) continue;
        pool_[valid] = {triangles_[i].bounds(), i};
        root.bounds.grow(pool_[valid].box);
        ++valid;
    }
    if (valid > 0) {
        root_area_ = root.bounds.area();
        root.node = allocate_nodes(1);
        root.begin = 0;
        root.end = valid;
        root.room_end = uint32_t(pool_.size());

        // PATCHES: root-parallel-region opens the parallel region here
        // (num_threads(params_.threads)) with a single construct around the root call, so
        // that the tasks created below have threads to run on.
        {
            build(root);
        }
    }

    // Compact the leaves' pool ranges into one reference array, in node order.
    tree.nodes.assign(nodes_.data(), nodes_.data() + next_node_);
    for (Node& node : tree.nodes) {
        if (!node.is_leaf()) continue;
        const uint32_t first = uint32_t(tree.references.size());
        for (uint32_t k = 0; k < node.count; ++k) tree.references.push_back(pool_[node.a + k].triangle);
        node.a = first;
    }

    if (stats) {
        *stats = BuildStats{};
        stats->triangles = triangles_.size();
        stats->skipped_triangles = skipped_;
        stats->references = tree.references.size();
        stats->reference_capacity = pool_.size();
        stats->slack_used = tree.references.size() - valid;
        for (uint32_t i = 0; i < next_node_; ++i) {
            stats->object_splits += kinds_[i] == NodeKind::ObjectSplit || kinds_[i] == NodeKind::SlackFallback;
            stats->spatial_splits += kinds_[i] == NodeKind::SpatialSplit;
            stats->slack_fallbacks += kinds_[i] == NodeKind::SlackFallback;
        }
    }
    return tree;
}

}  // namespace

Tree build(const TriangleSoup& triangles, const BuildParams& params, BuildStats* stats) {
    Builder builder(triangles, params);
    return builder.run(stats);
}

uint64_t build_memory_bytes(uint64_t triangles, const BuildParams& params) {
    const uint64_t capacity = Builder::capacity_for(triangles, params.slack);
    const uint64_t nodes = capacity > 0 ? 2 * capacity - 1 : 0;
    const uint64_t per_axis = 2 * sizeof(SortKey) + sizeof(Bounds);  // AxisScratch
    // The Builder's arrays (pool, staging, three axis scratches, nodes and their kinds), then
    // the returned tree at its largest: every node, one reference per pool slot.
    return capacity * (2 * sizeof(Reference) + 3 * per_axis) + nodes * (sizeof(Node) + sizeof(NodeKind)) +
           nodes * sizeof(Node) + capacity * sizeof(uint32_t);
}

// The paper's builder has no tunables; a patch that adds one lists it here.
const std::vector<Tunable>& builder_tunables() {
    static const std::vector<Tunable> tunables = {
    };
    return tunables;
}

}  // namespace sbvh
