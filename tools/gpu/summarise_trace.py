#!/usr/bin/env python3
"""Sums a profiler trace of `sfvo_bench e2e --profile` (Chrome trace JSON) by name: GPU kernel
time per frame by kernel and by the operator that launched it, so that a stage's time can be
traced to the kernels that spend it.

    python3 tools/gpu/summarise_trace.py TRACE.json [TRACE.json ...] --frames 5 [--top 25] [--out-dir DIR]

With --out-dir, each trace's summary goes to DIR/profile_<name>.txt (name: the part of the file
name between the first and the last dot, e2e.fp32.json -> profile_fp32.txt) and its first lines
are printed; missing traces are skipped (a run whose profiler was left out of the build).
"""
import argparse
import collections
import json
import os
import sys


def summarise(trace, frames, top):
    """The summary of one trace as lines of text."""
    try:
        with open(trace) as f:
            events = json.load(f).get("traceEvents", [])
    except (OSError, ValueError) as e:
        sys.exit(f"summarise_trace: cannot read {trace}: {e}")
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
    frames = max(frames, 1)
    lines = [f"{trace}: GPU busy {total / 1e3 / frames:.2f} ms per frame, "
             f"{sum(c for _, c in by_kernel.values()) / frames:.0f} kernels per frame"]
    for title, table in (("by operator", by_op), ("by kernel", by_kernel)):
        lines.append(f"-- {title}: ms per frame, share, launches per frame")
        for name, (dur, count) in sorted(table.items(), key=lambda item: -item[1][0])[:top]:
            share = 100.0 * dur / total if total else 0.0
            lines.append(f"{dur / 1e3 / frames:8.3f} {share:5.1f}% {count / frames:7.1f}  {name[:110]}")
    return lines


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("traces", nargs="+")
    parser.add_argument("--frames", type=int, default=1, help="frames each trace holds (for per-frame figures)")
    parser.add_argument("--top", type=int, default=25)
    parser.add_argument("--out-dir", help="write DIR/profile_<name>.txt per trace and print its first lines")
    args = parser.parse_args()
    for trace in args.traces:
        if args.out_dir is None:
            print("\n".join(summarise(trace, args.frames, args.top)))
            continue
        if not os.path.isfile(trace):
            continue
        lines = summarise(trace, args.frames, args.top)
        name = os.path.basename(trace).split(".")
        path = os.path.join(args.out_dir, f"profile_{'.'.join(name[1:-1]) or name[0]}.txt")
        with open(path, "w") as f:
            f.write("\n".join(lines) + "\n")
        print("\n".join(lines[:45]))


if __name__ == "__main__":
    main()
