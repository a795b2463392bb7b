// The scaling model on hand-made task graphs whose answers are known: work, span, the critical
// path by depth, Brent's bounds and exact times of the simulator (model/).
#include "model/simulate.h"
#include "model/span.h"

#include <gtest/gtest.h>

#include <cmath>
#include <functional>

namespace {

using model::Op;
using model::OpKind;
using model::TaskGraph;

// A graph under construction: tasks[0] is the root; add() returns a new task spawned by `parent`
// (the Spawn op is appended to the parent's ops at the point of the call).
struct GraphMaker {
    TaskGraph g;
    GraphMaker() {
        g.tasks.emplace_back();
        g.sites = {"0", "recursion", "leaf"};
        g.recursive_site = {false, true, false};
    }
    uint32_t add(uint32_t parent, uint32_t site = 1) {
        const uint32_t id = uint32_t(g.tasks.size());
        model::Task t;
        t.parent = int32_t(parent);
        t.site = site;
        t.level = g.tasks[parent].level + 1;
        t.depth = g.tasks[parent].depth + (g.recursive_site[site] ? 1 : 0);
        g.tasks.push_back(t);
        g.tasks[parent].ops.push_back({OpKind::Spawn, 0, id});
        return id;
    }
    void work(uint32_t task, double ns) { g.tasks[task].ops.push_back({OpKind::Work, ns}); }
    void op(uint32_t task, OpKind kind) { g.tasks[task].ops.push_back({kind}); }
};

double sim(const TaskGraph& g, int p, model::Costs c = {}) { return model::simulate(g, p, c).makespan_ns; }

// Brent: no schedule beats max(W/P, S); a greedy one takes at most W/P + S.
void expect_brent(const TaskGraph& g, int p) {
    const model::SpanResult s = model::analyze(g, {});
    const double t = sim(g, p);
    EXPECT_GE(t + 1e-9, std::max(s.work_ns / p, s.span_ns)) << "P=" << p;
    EXPECT_LE(t, s.work_ns / p + s.span_ns + 1e-9) << "P=" << p;
}

TEST(Model, ChainIsSerialAtAnyWorkerCount) {
    GraphMaker m;
    uint32_t t = 0;
    for (int i = 0; i < 10; ++i) {
        m.work(t, 100);
        t = m.add(t);
    }
    m.work(t, 100);
    m.op(0, OpKind::Barrier);
    const model::SpanResult s = model::analyze(m.g, {});
    EXPECT_DOUBLE_EQ(s.work_ns, 1100);
    EXPECT_DOUBLE_EQ(s.span_ns, 1100);
    for (int p : {1, 2, 4, 64}) EXPECT_DOUBLE_EQ(sim(m.g, p), 1100) << p;
    ASSERT_EQ(s.span_by_depth_ns.size(), 11u);
    for (double d : s.span_by_depth_ns) EXPECT_DOUBLE_EQ(d, 100);
}

// Each node does unit work, then spawns both children (Algorithm 1 with recursive tasks).
GraphMaker balanced_tree(int depth, double unit) {
    GraphMaker m;
    std::function<void(uint32_t, int)> grow = [&](uint32_t t, int d) {
        m.work(t, unit);
        if (d == depth) return;
        const uint32_t l = m.add(t);
        grow(l, d + 1);
        const uint32_t r = m.add(t);
        grow(r, d + 1);
    };
    grow(0, 0);
    m.op(0, OpKind::Barrier);
    return m;
}

TEST(Model, BalancedBinaryTree) {
    const int d = 8;
    GraphMaker m = balanced_tree(d, 10);
    const model::SpanResult s = model::analyze(m.g, {});
    EXPECT_DOUBLE_EQ(s.work_ns, 10.0 * ((1 << (d + 1)) - 1));
    EXPECT_DOUBLE_EQ(s.span_ns, 10.0 * (d + 1));
    ASSERT_EQ(s.span_by_depth_ns.size(), size_t(d + 1));
    for (double x : s.span_by_depth_ns) EXPECT_DOUBLE_EQ(x, 10);
    EXPECT_DOUBLE_EQ(sim(m.g, 1), s.work_ns);
    // Two workers are never idle after the root: (W + 1 unit) / 2 = 2^d units.
    EXPECT_DOUBLE_EQ(sim(m.g, 2), 10.0 * (1 << d));
    for (int p : {3, 4, 7, 16, 128}) expect_brent(m.g, p);
    // With unboundedly many workers the tree takes its span.
    EXPECT_DOUBLE_EQ(sim(m.g, 1 << (d + 1)), s.span_ns);
}

TEST(Model, LongSerialRootThenIndependentTasks) {
    GraphMaker m;
    m.work(0, 5000);
    for (int i = 0; i < 10; ++i) m.work(m.add(0, 2), 100);
    m.op(0, OpKind::Barrier);
    const model::SpanResult s = model::analyze(m.g, {});
    EXPECT_DOUBLE_EQ(s.work_ns, 6000);
    EXPECT_DOUBLE_EQ(s.span_ns, 5100);
    // T(P) = serial part + ceil(10 / P) rounds of 100.
    for (int p : {1, 2, 3, 4, 10, 32}) EXPECT_DOUBLE_EQ(sim(m.g, p), 5000 + 100 * std::ceil(10.0 / p)) << p;
}

TEST(Model, TaskwaitHeavyGraph) {
    // Algorithm 1 with axis tasks: a task runs 4 phases of 3 axis searches joined by a taskwait.
    GraphMaker m;
    const uint32_t t = m.add(0);
    for (int phase = 0; phase < 4; ++phase) {
        for (int axis = 0; axis < 3; ++axis) m.work(m.add(t, 2), 300);
        m.op(t, OpKind::Wait);
        m.work(t, 50);
    }
    m.op(0, OpKind::Barrier);
    const model::SpanResult s = model::analyze(m.g, {});
    EXPECT_DOUBLE_EQ(s.work_ns, 4 * (900 + 50));
    EXPECT_DOUBLE_EQ(s.span_ns, 4 * (300 + 50));
    for (int p : {1, 2, 3, 8}) EXPECT_DOUBLE_EQ(sim(m.g, p), 4 * (300 * std::ceil(3.0 / p) + 50)) << p;
    // The axis tasks share their creator's depth (1); the root has none of the path.
    ASSERT_EQ(s.span_by_depth_ns.size(), 2u);
    EXPECT_DOUBLE_EQ(s.span_by_depth_ns[0], 0);
    EXPECT_DOUBLE_EQ(s.span_by_depth_ns[1], s.span_ns);
}

TEST(Model, SerialRootWithManyAxisTaskWaits) {
    // The axis-only variants: the root itself runs the recursion and spawns 3 axis tasks per
    // node, joined by a taskwait; tens of thousands of waits on one task.
    GraphMaker m;
    const int nodes = 20000;
    for (int n = 0; n < nodes; ++n) {
        m.work(0, 10);
        for (int axis = 0; axis < 3; ++axis) m.work(m.add(0, 2), 100.0 * (axis + 1));
        m.op(0, OpKind::Wait);
    }
    m.op(0, OpKind::Barrier);
    const model::SpanResult s = model::analyze(m.g, {});
    EXPECT_DOUBLE_EQ(s.work_ns, nodes * 610.0);
    EXPECT_DOUBLE_EQ(s.span_ns, nodes * 310.0);
    EXPECT_DOUBLE_EQ(sim(m.g, 3), nodes * 310.0);
    // Two workers: the thief takes the oldest (100) then the next (200) while the root runs the
    // newest (300) in its wait, so each node still takes 10 + 300; one worker takes them all.
    EXPECT_DOUBLE_EQ(sim(m.g, 2), nodes * 310.0);
    EXPECT_DOUBLE_EQ(sim(m.g, 1), nodes * 610.0);
}

TEST(Model, TaskgroupWaitsForDescendants) {
    // A taskloop-like group whose one task spawns a grandchild: the group's end waits for it,
    // a taskwait would not.
    for (OpKind wait : {OpKind::GroupEnd, OpKind::Wait}) {
        GraphMaker m;
        const uint32_t t = m.add(0);
        if (wait == OpKind::GroupEnd) m.op(t, OpKind::GroupBegin);
        const uint32_t c = m.add(t, 2);
        m.work(c, 10);
        m.work(m.add(c, 2), 1000);
        m.op(t, wait);
        m.work(t, 10);
        m.op(0, OpKind::Barrier);
        const double expect = wait == OpKind::GroupEnd ? 1020 : 1010;  // the grandchild overlaps t's tail
        EXPECT_DOUBLE_EQ(model::analyze(m.g, {}).span_ns, expect);
        EXPECT_DOUBLE_EQ(sim(m.g, 4), expect);
    }
}

TEST(Model, ForkSplitsItsIterationsOverTheTeam) {
    GraphMaker m;
    m.g.tasks[0].ops.push_back({OpKind::Fork, 3000, 0, 3});
    EXPECT_DOUBLE_EQ(model::analyze(m.g, {}).work_ns, 3000);
    EXPECT_DOUBLE_EQ(model::analyze(m.g, {}).span_ns, 1000);
    model::Costs c;
    c.fork_ns = 7;
    EXPECT_DOUBLE_EQ(sim(m.g, 1, c), 3000);
    EXPECT_DOUBLE_EQ(sim(m.g, 2, c), 2000 + 7);
    EXPECT_DOUBLE_EQ(sim(m.g, 3, c), 1000 + 7 * std::log2(3.0));  // a tree barrier (libomp)
    EXPECT_DOUBLE_EQ(sim(m.g, 8, c), 1000 + 21);
    c.fork_linear = true;  // a central barrier (libgomp)
    EXPECT_DOUBLE_EQ(sim(m.g, 3, c), 1000 + 14);
    EXPECT_DOUBLE_EQ(sim(m.g, 8, c), 1000 + 49);
    c.fork_linear = false;
    m.g.tasks[0].ops[0].nested = true;  // a region inside another pays the nested cost instead
    c.nested_fork_ns = 100;
    EXPECT_DOUBLE_EQ(sim(m.g, 2, c), 2000 + 100);
}

TEST(Model, CostsSlowTheScheduleAndBurdenTheSpan) {
    GraphMaker m = balanced_tree(6, 1000);
    const model::SpanResult plain = model::analyze(m.g, {});
    const model::SpanResult burdened = model::analyze(m.g, {50, 200});
    // Each level of the path pays at most one spawn (the second child) and one steal.
    EXPECT_GT(burdened.burdened_span_ns, plain.span_ns);
    EXPECT_LE(burdened.burdened_span_ns, plain.span_ns + 6 * (2 * 50 + 200));
    EXPECT_DOUBLE_EQ(burdened.span_ns, plain.span_ns);
    model::Costs c{50, 200, 0, 0, false};
    const double t_free = sim(m.g, 4), t_costly = sim(m.g, 4, c);
    EXPECT_GT(t_costly, t_free);
    EXPECT_DOUBLE_EQ(sim(m.g, 1, c), plain.work_ns);  // at one worker tasks run at once: no cost
    EXPECT_GT(model::simulate(m.g, 4, c).steals, 0u);
}

TEST(Model, TiedTaskAtTaskwaitMayStartOnlyItsDescendants) {
    // root -> a -> {a1 -> a11, a2}, root -> b: a waiting task may start its own subtree only.
    GraphMaker m;
    const uint32_t a = m.add(0), a1 = m.add(a), a11 = m.add(a1), a2 = m.add(a), b = m.add(0);
    for (uint32_t d : {a1, a11, a2}) EXPECT_TRUE(model::may_start_during_wait(m.g, a, d)) << d;
    for (uint32_t x : {b, a, uint32_t(0)}) EXPECT_FALSE(model::may_start_during_wait(m.g, a, x)) << x;
    EXPECT_TRUE(model::may_start_during_wait(m.g, a1, a11));
    EXPECT_FALSE(model::may_start_during_wait(m.g, a1, a2));
    EXPECT_TRUE(model::may_start_during_wait(m.g, 0, b));
}

TEST(Model, CriticalPathByDepthAddsUpToTheSpan) {
    GraphMaker m;
    std::function<void(uint32_t, int)> grow = [&](uint32_t t, int d) {
        for (int axis = 0; axis < 3; ++axis) m.work(m.add(t, 2), 100.0 * (d + 1) * (axis + 1));
        m.op(t, OpKind::Wait);
        m.work(t, 7);
        if (d == 4) return;
        grow(m.add(t), d + 1);
        grow(m.add(t), d + 1);
    };
    grow(0, 0);
    m.op(0, OpKind::Barrier);
    const model::SpanResult s = model::analyze(m.g, {});
    double sum = 0;
    for (double x : s.span_by_depth_ns) sum += x;
    EXPECT_NEAR(sum, s.span_ns, 1e-6);
    for (int d = 0; d <= 4; ++d) EXPECT_DOUBLE_EQ(s.span_by_depth_ns[size_t(d)], 300.0 * (d + 1) + 7) << d;
    for (int p : {2, 3, 5, 16}) expect_brent(m.g, p);
}

}  // namespace
