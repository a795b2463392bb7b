// sbvh-model: the task graph of a 1-thread trace, its work and span, and the simulator's
// predicted time at each thread count, as JSON (scripts/predict.py drives it).
#include "model/simulate.h"
#include "model/span.h"
#include "model/task_graph.h"
#include "util/atomic_file.h"

#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>

#include <iostream>

int main(int argc, char** argv) {
    CLI::App app{"Task graph, work/span and scheduling simulation of a 1-thread task trace"};
    std::string trace, json_out;
    model::TraceOptions topt;
    std::vector<double> spawn{0}, steal{0}, fork{0}, nested_fork{0};
    double work_scale = 1;
    std::string fork_law = "log2";
    std::vector<int> threads{1, 2};
    uint64_t seed = 1;
    app.add_option("trace", trace, "Task trace (omp/trace/task_trace.cpp) of a 1-thread run")->required();
    app.add_option("--builds", topt.builds, "Builds in the traced process (warm-ups + reps); the last is read")
        ->check(CLI::PositiveNumber);
    app.add_option("--event-overhead", topt.event_overhead_ns, "The trace tool's cost per event, ns")->check(CLI::NonNegativeNumber);
    // Lists give a grid: every combination is simulated (calibration); the first is the result.
    app.add_option("--spawn", spawn, "Cost of creating a deferred task, ns (a list: a grid)")
        ->delimiter(',')->check(CLI::NonNegativeNumber);
    app.add_option("--steal", steal, "Delay before a stolen task starts, ns (a list: a grid)")
        ->delimiter(',')->check(CLI::NonNegativeNumber);
    app.add_option("--fork", fork, "Cost per extra thread of a nested team, ns (a list: a grid)")
        ->delimiter(',')->check(CLI::NonNegativeNumber);
    app.add_option("--nested-fork", nested_fork, "The same for a region inside another, ns (a list: a grid)")
        ->delimiter(',')->check(CLI::NonNegativeNumber);
    app.add_option("--fork-law", fork_law, "How a team's fork cost grows with its threads: log2 (libomp) or linear (libgomp)")
        ->check(CLI::IsMember({"log2", "linear"}));
    app.add_option("--work-scale", work_scale, "Multiply every duration (another compiler's code on this graph)")
        ->check(CLI::PositiveNumber);
    app.add_option("--threads", threads, "Worker counts to simulate")->delimiter(',')->check(CLI::Range(1, 4096));
    app.add_option("--seed", seed, "Seed of the victim order");
    app.add_option("--json", json_out, "Write the result here (default: stdout)");
    CLI11_PARSE(app, argc, argv);

    try {
        model::TaskGraph g = model::read_trace(trace, topt);
        if (work_scale != 1)
            for (model::Task& t : g.tasks)
                for (model::Op& op : t.ops) op.ns *= work_scale;
        const bool linear = fork_law == "linear";
        const model::Costs costs{spawn[0], steal[0], fork[0], nested_fork[0], linear};
        const model::SpanResult span = model::analyze(g, {costs.spawn_ns, costs.steal_ns});
        nlohmann::json j;
        j["trace"] = trace;
        j["builds"] = topt.builds;
        j["event_overhead_ns"] = topt.event_overhead_ns;
        j["work_scale"] = work_scale;
        j["costs"] = {{"spawn_ns", costs.spawn_ns}, {"steal_ns", costs.steal_ns}, {"fork_ns", costs.fork_ns},
                      {"nested_fork_ns", costs.nested_fork_ns}, {"fork_law", fork_law}};
        j["window_ms"] = g.window_ns * 1e-6;
        j["events"] = g.events;
        j["tasks"] = g.tasks.size() - 1;
        j["forks"] = g.forks;
        j["team_region"] = g.has_team_region;
        nlohmann::json sites = nlohmann::json::array();
        std::vector<size_t> per_site(g.sites.size(), 0);
        for (size_t i = 1; i < g.tasks.size(); ++i) ++per_site[g.tasks[i].site];
        for (size_t s = 1; s < g.sites.size(); ++s)
            if (per_site[s]) sites.push_back({{"site", g.sites[s]}, {"tasks", per_site[s]}, {"recursion", bool(g.recursive_site[s])}});
        j["task_sites"] = sites;
        j["work_ms"] = span.work_ns * 1e-6;
        j["span_ms"] = span.span_ns * 1e-6;
        j["parallelism"] = span.span_ns > 0 ? span.work_ns / span.span_ns : 0.0;
        j["burdened_span_ms"] = span.burdened_span_ns * 1e-6;
        j["burdened_parallelism"] = span.burdened_span_ns > 0 ? span.work_ns / span.burdened_span_ns : 0.0;
        nlohmann::json by_depth = nlohmann::json::array();
        for (double ns : span.span_by_depth_ns) by_depth.push_back(ns * 1e-6);
        j["span_by_depth_ms"] = by_depth;
        j["critical_tasks"] = span.critical_tasks;
        nlohmann::json predicted = nlohmann::json::object(), steals = nlohmann::json::object();
        for (int p : threads) {
            const model::SimResult r = model::simulate(g, p, costs, seed);
            predicted[std::to_string(p)] = r.makespan_ns * 1e-6;
            steals[std::to_string(p)] = r.steals;
        }
        j["region_ms"] = predicted;
        j["steals"] = steals;
        if (spawn.size() * steal.size() * fork.size() * nested_fork.size() > 1) {
            nlohmann::json grid = nlohmann::json::array();
            for (double sp : spawn)
                for (double st : steal)
                    for (double fk : fork)
                        for (double nf : nested_fork) {
                            nlohmann::json row{{"spawn_ns", sp}, {"steal_ns", st}, {"fork_ns", fk}, {"nested_fork_ns", nf}};
                            for (int p : threads)
                                row["region_ms"][std::to_string(p)] =
                                    model::simulate(g, p, {sp, st, fk, nf, linear}, seed).makespan_ns * 1e-6;
                            grid.push_back(row);
                        }
            j["grid"] = grid;
        }
        const std::string text = j.dump(1) + "\n";
        if (json_out.empty()) {
            std::cout << text;
        } else {
            util::write_file_atomically(json_out, text);
        }
    } catch (const std::exception& e) {
        std::cerr << "sbvh-model: " << e.what() << "\n";
        return 1;
    }
    return 0;
}
