#!/usr/bin/env python3
"""Sums a profiler trace of `sfvo_bench e2e --profile` (Chrome trace JSON) by name: GPU kernel
time per frame by kernel and by the operator that launched it, so that a stage's time can be
traced to the kernels that spend it.

    python3 tools/gpu/summarise_trace.py TRACE.json --frames 5 [--top 25]
"""
import argparse
import collections
import json
import sys


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("trace")
    parser.add_argument("--frames", type=int, default=1, help="frames the trace holds (for per-frame figures)")
    parser.add_argument("--top", type=int, default=25)
    args = parser.parse_args()
    try:
        with open(args.trace) as f:
            events = json.load(f).get("traceEvents", [])
    except (OSError, ValueError) as e:
        sys.exit(f"summarise_trace: cannot read {args.trace}: {e}")
    gpu_categories = {"kernel", "gpu_memcpy", "gpu_memset"}
    # The innermost operator of each correlation: the one whose launch the kernel carries.
    op_of = {}
    for e in events:
        if e.get("cat") == "cpu_op" and "External id" in e.get("args", {}):
            op_of[e["args"]["External id"]] = e.get("name", "?")
    by_kernel = collections.defaultdict(lambda: [0.0, 0])
    by_op = collections.defaultdict(lambda: [0.0, 0])
    total = 0.0
    for e in events:
        if e.get("cat") not in gpu_categories or e.get("ph") != "X":
            continue
        dur = float(e.get("dur", 0.0))
        total += dur
        name = e.get("name", "?")
        by_kernel[name][0] += dur
        by_kernel[name][1] += 1
        op = op_of.get(e.get("args", {}).get("External id"), "(no operator)")
        by_op[op][0] += dur
        by_op[op][1] += 1
    frames = max(args.frames, 1)
    print(f"{args.trace}: GPU busy {total / 1e3 / frames:.2f} ms per frame, "
          f"{sum(c for _, c in by_kernel.values()) / frames:.0f} kernels per frame")
    for title, table in (("by operator", by_op), ("by kernel", by_kernel)):
        print(f"-- {title}: ms per frame, share, launches per frame")
        for name, (dur, count) in sorted(table.items(), key=lambda item: -item[1][0])[: args.top]:
            share = 100.0 * dur / total if total else 0.0
            print(f"{dur / 1e3 / frames:8.3f} {share:5.1f}% {count / frames:7.1f}  {name[:110]}")


if __name__ == "__main__":
    main()
