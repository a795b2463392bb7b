#include "model/simulate.h"

#include <algorithm>
#include <cmath>
#include <deque>
#include <queue>
#include <random>
#include <stdexcept>
#include <tuple>
#include <vector>

namespace model {
namespace {

constexpr int32_t kNone = -1;

struct Group {
    int32_t parent;     // enclosing group, or kNone
    int64_t pending;    // members (and their descendants) not yet complete
};

struct TaskState {
    size_t pc = 0;
    int64_t pending_children = 0;
    int32_t group = kNone;               // the innermost group this task belongs to
    std::vector<int32_t> open_groups;    // groups this task opened and has not ended
    bool waiting = false;                // at a Wait / GroupEnd / Barrier op
};

struct Worker {
    std::vector<uint32_t> stack;  // tasks it is running; all but the top are waiting
    std::deque<uint32_t> deque;
    bool idle = false;
    bool scheduled = false;
};

class Simulator {
public:
    Simulator(const TaskGraph& g, int p, const Costs& c, uint64_t seed)
        : g_(g), p_(p), costs_(c), state_(g.tasks.size()), workers_(size_t(p)), rng_(seed) {}

    SimResult run() {
        workers_[0].stack.push_back(0);
        outstanding_ = 1;
        for (int w = 0; w < p_; ++w) schedule(w, 0);
        while (!events_.empty()) {
            const auto [t, seq, w] = events_.top();
            events_.pop();
            workers_[size_t(w)].scheduled = false;
            step(w, t);
        }
        if (!root_done_) throw std::runtime_error("simulate: the schedule stalled before the root finished");
        return result_;
    }

private:
    using Event = std::tuple<double, uint64_t, int>;

    void schedule(int w, double t) {
        Worker& wk = workers_[size_t(w)];
        if (wk.scheduled) return;
        wk.scheduled = true;
        wk.idle = false;
        events_.push({t, seq_++, w});
        // earliest time first, then first scheduled (std::priority_queue is a max-heap)
    }

    // The task a worker's waiting top constrains it to, or kNone (free, or the root at a barrier).
    int32_t constraint(const Worker& wk) const {
        if (wk.stack.empty()) return kNone;
        const uint32_t top = wk.stack.back();
        if (top == 0) return kNone;
        return int32_t(top);
    }

    bool allowed(int32_t c, uint32_t task) const { return c == kNone || may_start_during_wait(g_, uint32_t(c), task); }

    // A task for worker w: its own newest, else another's oldest. Returns -1 if none.
    int64_t find_work(int w, bool& stolen) {
        Worker& wk = workers_[size_t(w)];
        const int32_t c = constraint(wk);
        stolen = false;
        if (!wk.deque.empty() && allowed(c, wk.deque.back())) {
            const uint32_t t = wk.deque.back();
            wk.deque.pop_back();
            return t;
        }
        if (p_ == 1) return -1;
        const int first = int(rng_() % uint64_t(p_));
        for (int k = 0; k < p_; ++k) {
            const int v = (first + k) % p_;
            if (v == w) continue;
            Worker& victim = workers_[size_t(v)];
            if (!victim.deque.empty() && allowed(c, victim.deque.front())) {
                const uint32_t t = victim.deque.front();
                victim.deque.pop_front();
                stolen = true;
                ++result_.steals;
                return t;
            }
        }
        return -1;
    }

    bool satisfied(uint32_t task) const {
        const TaskState& s = state_[task];
        const Op& op = g_.tasks[task].ops[s.pc];
        switch (op.kind) {
            case OpKind::Wait: return s.pending_children == 0;
            case OpKind::GroupEnd: return groups_[size_t(s.open_groups.back())].pending == 0;
            case OpKind::Barrier: return outstanding_ == 1;  // only the root itself is left
            default: return true;
        }
    }

    void wake_for(uint32_t task, double t) {
        for (int w = 0; w < p_; ++w) {
            Worker& wk = workers_[size_t(w)];
            if (wk.idle && wk.stack.empty()) return schedule(w, t);
        }
        for (int w = 0; w < p_; ++w) {
            Worker& wk = workers_[size_t(w)];
            if (wk.idle && allowed(constraint(wk), task)) return schedule(w, t);
        }
    }

    void complete(uint32_t task, double t) {
        --outstanding_;
        const Task& tk = g_.tasks[task];
        if (tk.parent >= 0) --state_[size_t(tk.parent)].pending_children;
        for (int32_t gr = state_[task].group; gr != kNone; gr = groups_[size_t(gr)].parent) --groups_[size_t(gr)].pending;
        if (task == 0) {
            root_done_ = true;
            result_.makespan_ns = t;
        }
        // Waiting workers whose wait this may end look again.
        for (int w = 0; w < p_; ++w) {
            Worker& wk = workers_[size_t(w)];
            if (wk.idle && !wk.stack.empty() && satisfied(wk.stack.back())) schedule(w, t);
        }
    }

    void spawn(uint32_t parent, uint32_t child, int w, double t) {
        TaskState& ps = state_[parent];
        TaskState& cs = state_[child];
        ++ps.pending_children;
        ++outstanding_;
        cs.group = ps.open_groups.empty() ? ps.group : ps.open_groups.back();
        for (int32_t gr = cs.group; gr != kNone; gr = groups_[size_t(gr)].parent) ++groups_[size_t(gr)].pending;
        workers_[size_t(w)].deque.push_back(child);
        wake_for(child, t);
    }

    // Worker w starts another task (within its constraint) on top of its stack. True: go on
    // stepping now; false: it went idle, or waits out a steal's delay (scheduled).
    bool take_work(int w, double t) {
        Worker& wk = workers_[size_t(w)];
        bool stolen = false;
        const int64_t task = find_work(w, stolen);
        if (task < 0) {
            wk.idle = true;
            return false;
        }
        wk.stack.push_back(uint32_t(task));
        if (stolen && costs_.steal_ns > 0) {
            schedule(w, t + costs_.steal_ns);
            return false;
        }
        return true;
    }

    void step(int w, double t) {
        Worker& wk = workers_[size_t(w)];
        while (true) {
            if (wk.stack.empty()) {
                if (take_work(w, t)) continue;
                return;
            }
            const uint32_t cur = wk.stack.back();
            TaskState& s = state_[cur];
            const Task& task = g_.tasks[cur];
            if (s.pc == task.ops.size()) {
                wk.stack.pop_back();
                complete(cur, t);
                continue;
            }
            if (s.waiting) {
                if (satisfied(cur)) {
                    s.waiting = false;
                    if (task.ops[s.pc].kind == OpKind::GroupEnd) s.open_groups.pop_back();
                    ++s.pc;
                    continue;
                }
                if (take_work(w, t)) continue;
                return;
            }
            const Op& op = task.ops[s.pc];
            switch (op.kind) {
                case OpKind::Work:
                    ++s.pc;
                    result_.busy_ns += op.ns;
                    return schedule(w, t + op.ns);
                case OpKind::Fork: {
                    ++s.pc;
                    const double n = double(std::max(1u, op.iterations));
                    double d = op.ns;
                    if (p_ > 1)
                        d = op.ns * std::ceil(n / double(p_)) / n +
                            (op.nested ? costs_.nested_fork_ns : costs_.fork_ns) *
                                (costs_.fork_linear ? double(p_ - 1) : std::log2(double(p_)));
                    result_.busy_ns += d;
                    return schedule(w, t + d);
                }
                case OpKind::Spawn:
                    ++s.pc;
                    spawn(cur, op.child, w, t);
                    if (p_ > 1 && costs_.spawn_ns > 0) {
                        result_.busy_ns += costs_.spawn_ns;
                        return schedule(w, t + costs_.spawn_ns);
                    }
                    break;
                case OpKind::GroupBegin:
                    ++s.pc;
                    s.open_groups.push_back(int32_t(groups_.size()));
                    groups_.push_back({s.open_groups.size() > 1 ? s.open_groups[s.open_groups.size() - 2] : s.group, 0});
                    break;
                case OpKind::GroupEnd:
                    if (s.open_groups.empty()) throw std::runtime_error("simulate: taskgroup end without its begin");
                    s.waiting = true;
                    break;
                case OpKind::Wait:
                case OpKind::Barrier:
                    s.waiting = true;
                    break;
            }
        }
    }

    const TaskGraph& g_;
    const int p_;
    const Costs costs_;
    std::vector<TaskState> state_;
    std::vector<Worker> workers_;
    std::vector<Group> groups_;
    std::priority_queue<Event, std::vector<Event>, std::greater<Event>> events_;
    std::mt19937_64 rng_;
    uint64_t seq_ = 0;
    int64_t outstanding_ = 0;
    bool root_done_ = false;
    SimResult result_;
};

}  // namespace

bool may_start_during_wait(const TaskGraph& g, uint32_t waiting, uint32_t candidate) {
    int32_t t = int32_t(candidate);
    const int32_t level = g.tasks[waiting].level;
    while (t >= 0 && g.tasks[size_t(t)].level > level) t = g.tasks[size_t(t)].parent;
    return t == int32_t(waiting) && candidate != waiting;
}

SimResult simulate(const TaskGraph& g, int workers, const Costs& costs, uint64_t seed) {
    if (workers < 1) throw std::invalid_argument("simulate: at least one worker");
    if (g.tasks.empty()) return {};
    return Simulator(g, workers, costs, seed).run();
}

}  // namespace model
