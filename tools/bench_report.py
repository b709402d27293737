#!/usr/bin/env python3
"""Turn Google Benchmark JSON output into build/bench/results.json and a table.

usage: bench_report.py RESULTS_JSON BENCH_OUTPUT.json [...]

Every entry is a pair of benchmarks "<entry>/ours" and "<entry>/baseline"
(tests/bench/bench_pair.hpp); the baseline's label names the alternative.
With repetitions the median is used, else the single run. Times are wall time
per iteration in the benchmark's own unit; ratio = baseline_value / ours, so
> 1 means camhead is faster. Standard library only.
"""

import json
import re
import sys


def runs(doc):
    """(run_name, row) of the representative row of every benchmark."""
    chosen = {}
    for row in doc.get("benchmarks", []):
        if row.get("error_occurred"):
            raise SystemExit(f"bench_report: {row.get('name')}: {row.get('error_message')}")
        name = row.get("run_name", row["name"])
        if row.get("run_type") == "aggregate":
            if row.get("aggregate_name") == "median":
                chosen[name] = row
        elif name not in chosen or chosen[name].get("run_type") != "aggregate":
            chosen[name] = row  # a single iteration row (no repetitions)
    return chosen


def main(argv):
    if len(argv) < 3:
        print(__doc__.strip(), file=sys.stderr)
        return 2
    out_path, inputs = argv[1], argv[2:]
    ours, baselines, order = {}, {}, []
    for path in inputs:
        with open(path, encoding="utf-8") as f:
            try:
                doc = json.load(f)
            except json.JSONDecodeError as e:
                raise SystemExit(f"bench_report: {path}: not benchmark JSON output ({e})")
        for name, row in runs(doc).items():
            # UseRealTime() and UseManualTime() append "/real_time" or "/manual_time",
            # Iterations(N) "/iterations:N".
            name = re.sub(r"(/iterations:\d+)?(/real_time|/manual_time)?$", "", name)
            entry, _, side = name.rpartition("/")
            if side not in ("ours", "baseline") or not entry:
                continue  # a benchmark outside the pairing convention
            if entry not in order:
                order.append(entry)
            (ours if side == "ours" else baselines)[entry] = row

    results = []
    for entry in order:
        if entry not in ours or entry not in baselines:
            missing = "ours" if entry not in ours else "baseline"
            raise SystemExit(f"bench_report: {entry}: no {entry}/{missing} benchmark")
        o, b = ours[entry], baselines[entry]
        unit = o.get("time_unit", "ns")
        if b.get("time_unit", "ns") != unit:
            raise SystemExit(f"bench_report: {entry}: ours in {unit}, baseline in {b.get('time_unit')}")
        ours_value, base_value = float(o["real_time"]), float(b["real_time"])
        ratio = base_value / ours_value if ours_value > 0 else float("inf")
        results.append({
            "name": entry,
            "ours": round(ours_value, 4),
            "baseline": b.get("label") or "baseline",
            "baseline_value": round(base_value, 4),
            "unit": unit,
            "ratio": round(ratio, 4),
        })

    with open(out_path, "w", encoding="utf-8") as f:
        json.dump(results, f, indent=2)
        f.write("\n")

    header = ("name", "ours", "baseline", "baseline_value", "unit", "ratio")
    rows = [header] + [
        (r["name"], f"{r['ours']:.3f}", r["baseline"], f"{r['baseline_value']:.3f}", r["unit"],
         f"{r['ratio']:.3f}")
        for r in results
    ]
    widths = [max(len(row[i]) for row in rows) for i in range(len(header))]
    numeric = {1, 3, 5}
    for n, row in enumerate(rows):
        cells = [c.rjust(w) if i in numeric and n else c.ljust(w) for i, (c, w) in enumerate(zip(row, widths))]
        print("  ".join(cells).rstrip())
        if n == 0:
            print("  ".join("-" * w for w in widths))
    print("ratio = baseline_value / ours (> 1: camhead is faster)")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
