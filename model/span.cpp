#include "model/span.h"

#include <algorithm>
#include <cstdint>
#include <stdexcept>

namespace model {
namespace {

// Earliest times with unboundedly many workers. end[t]: when task t's last op is done;
// subtree_end[t] (and who) when t and all its descendants are. For the critical path, each op's
// start time and, for the ops that wait, the task whose end they waited for.
struct Timeline {
    const TaskGraph& g;
    Burden burden;
    std::vector<double> end, subtree_end, start;
    std::vector<uint32_t> subtree_last;                 // descendant whose end is subtree_end
    std::vector<std::vector<double>> op_start;           // per task, per op
    std::vector<std::vector<int64_t>> waited_for;        // per task, per op: -1, or the task waited for
    std::vector<uint32_t> spawn_op;                      // index of the Spawn op in the parent

    explicit Timeline(const TaskGraph& graph, Burden b)
        : g(graph), burden(b), end(graph.tasks.size()), subtree_end(graph.tasks.size()),
          start(graph.tasks.size()), subtree_last(graph.tasks.size()), op_start(graph.tasks.size()),
          waited_for(graph.tasks.size()), spawn_op(graph.tasks.size()) {}

    double op_ns(const Op& op) const {
        if (op.kind == OpKind::Work) return op.ns;
        if (op.kind == OpKind::Fork) return op.ns / double(std::max(1u, op.iterations));
        return 0;
    }

    // Tasks are visited in creation order: a child is timed when its parent reaches the Spawn.
    void run(uint32_t root) {
        // The latest end among children not yet waited for, kept as they are spawned, so a
        // wait costs nothing however many children came before it (the axis-only variants'
        // root spawns every axis task of the build).
        struct Latest {
            double t = -1;
            int64_t who = -1;
            void add(double at, int64_t task) {
                if (at > t) t = at, who = task;
            }
        };
        struct Frame {
            uint32_t task;
            size_t pc;
            double t;
            Latest since_wait;               // children's ends since the last taskwait
            std::vector<Latest> groups;      // descendants' ends in each open taskgroup
            Latest all;                      // descendants' ends (the barrier's)
            uint32_t last_child = UINT32_MAX;  // spawned, to be accounted when it is done
        };
        std::vector<Frame> stack;
        start[root] = 0;
        stack.push_back({root, 0, 0, {}, {}, {}, {}});
        while (!stack.empty()) {
            Frame& f = stack.back();
            const Task& task = g.tasks[f.task];
            if (f.last_child != UINT32_MAX) {  // the child spawned last is timed now
                const uint32_t c = f.last_child;
                f.since_wait.add(end[c], c);
                for (Latest& gr : f.groups) gr.add(subtree_end[c], subtree_last[c]);
                f.all.add(subtree_end[c], subtree_last[c]);
                f.last_child = UINT32_MAX;
            }
            if (f.pc == 0) {
                op_start[f.task].assign(task.ops.size(), 0);
                waited_for[f.task].assign(task.ops.size(), -1);
            }
            if (f.pc == task.ops.size()) {
                const uint32_t t = f.task;
                end[t] = f.t;
                subtree_end[t] = f.t;
                subtree_last[t] = t;
                if (f.all.t > f.t) subtree_end[t] = f.all.t, subtree_last[t] = uint32_t(f.all.who);
                stack.pop_back();
                continue;
            }
            const size_t i = f.pc++;
            const Op& op = task.ops[i];
            op_start[f.task][i] = f.t;
            auto wait_until = [&](double until, int64_t who) {
                if (until > f.t) {
                    f.t = until;
                    waited_for[f.task][i] = who;
                }
            };
            switch (op.kind) {
                case OpKind::Work:
                case OpKind::Fork: f.t += op_ns(op); break;
                case OpKind::Spawn: {
                    const uint32_t c = op.child;
                    f.last_child = c;
                    spawn_op[c] = uint32_t(i);
                    start[c] = f.t + burden.steal_ns;
                    f.t += burden.spawn_ns;
                    const double child_t = start[c];
                    stack.push_back({c, 0, child_t, {}, {}, {}, {}});  // f is not used after this push
                    break;
                }
                case OpKind::Wait:
                    // Children spawned before an earlier wait ended before it.
                    wait_until(f.since_wait.t, f.since_wait.who);
                    f.since_wait = {};
                    break;
                case OpKind::GroupBegin: f.groups.emplace_back(); break;
                case OpKind::GroupEnd: {
                    if (f.groups.empty()) throw std::runtime_error("task graph: taskgroup end without its begin");
                    const Latest gr = f.groups.back();
                    f.groups.pop_back();
                    for (Latest& outer : f.groups) outer.add(gr.t, gr.who);
                    wait_until(gr.t, gr.who);
                    break;
                }
                case OpKind::Barrier: wait_until(f.all.t, f.all.who); break;
            }
        }
    }
};

}  // namespace

SpanResult analyze(const TaskGraph& g, const Burden& burden) {
    SpanResult r;
    if (g.tasks.empty()) return r;
    r.work_ns = total_work_ns(g);

    Timeline plain(g, Burden{});
    plain.run(0);
    r.span_ns = plain.subtree_end[0];
    Timeline burdened(g, burden);
    burdened.run(0);
    r.burdened_span_ns = burdened.subtree_end[0];

    // Walk the critical path back from the task that ends last: through a task's ops from its
    // end, into the task a wait waited for, and out to the parent at a task's start.
    uint32_t t = plain.subtree_last[0];
    size_t pc = g.tasks[t].ops.size();
    std::vector<bool> seen(g.tasks.size(), false);
    while (true) {
        if (!seen[t]) seen[t] = true, ++r.critical_tasks;
        if (pc == 0) {
            if (g.tasks[t].parent < 0) break;
            const uint32_t child = t;
            t = uint32_t(g.tasks[t].parent);
            pc = plain.spawn_op[child];
            continue;
        }
        const size_t i = --pc;
        const Op& op = g.tasks[t].ops[i];
        const size_t d = size_t(std::max(0, g.tasks[t].depth));
        if (r.span_by_depth_ns.size() <= d) r.span_by_depth_ns.resize(d + 1, 0);
        r.span_by_depth_ns[d] += plain.op_ns(op);
        if (plain.waited_for[t][i] >= 0) {
            t = uint32_t(plain.waited_for[t][i]);
            pc = g.tasks[t].ops.size();
        }
    }
    return r;
}

}  // namespace model
