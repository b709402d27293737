// Paired benchmarks: every entry of build/bench/results.json is two Google
// Benchmark runs registered here, "<entry>/ours" (camhead's way) and
// "<entry>/baseline" (the named alternative, measured in the same run).
// tools/bench_report.py pairs them by entry and computes the ratio
// baseline/ours (times: > 1 means camhead is faster). The unit is the
// benchmark's time unit (ns unless ->Unit() says otherwise). Times are wall
// time (UseRealTime): camhead's stitcher and LUT builder run on every core,
// and the main thread's CPU time would hide that work.
#pragma once

#include <benchmark/benchmark.h>

#include <string>
#include <utility>

namespace camhead::bench {

template <typename Ours, typename Baseline>
void registerPair(const std::string& entry, const std::string& baselineName, Ours ours,
                  Baseline baseline, benchmark::TimeUnit unit = benchmark::kNanosecond)
{
    benchmark::RegisterBenchmark((entry + "/ours").c_str(), std::move(ours))
        ->Unit(unit)
        ->UseRealTime();
    benchmark::RegisterBenchmark((entry + "/baseline").c_str(),
                                 [baseline = std::move(baseline),
                                  baselineName](benchmark::State& state) mutable {
                                     baseline(state);
                                     state.SetLabel(baselineName);
                                 })
        ->Unit(unit)
        ->UseRealTime();
}

} // namespace camhead::bench
