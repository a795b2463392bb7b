// Work and span of a task graph (Cilkview's measures): W, the time on one worker; S, the time on
// unboundedly many with no scheduling cost, i.e. the critical path; W/S, the parallelism; the
// burdened span, with a cost on every spawn edge; and where the critical path spends its time,
// by the BVH depth of the task it runs in.
#pragma once

#include "model/task_graph.h"

#include <vector>

namespace model {

struct Burden {
    double spawn_ns = 0;  // the creator's cost of making a task (on the continuation)
    double steal_ns = 0;  // the delay before another worker starts it (on the child)
};

struct SpanResult {
    double work_ns = 0;
    double span_ns = 0;
    double burdened_span_ns = 0;
    std::vector<double> span_by_depth_ns;  // the critical path's time in tasks of each BVH depth
    size_t critical_tasks = 0;             // tasks the critical path passes through
};

// A Fork of n iterations counts its whole 1-thread time in W and one iteration's share in S
// (one thread per iteration).
SpanResult analyze(const TaskGraph& g, const Burden& burden);

}  // namespace model
