"""Markdown table of training-log medians: per run, the median of each term over step windows.

Usage: train_log_medians.py --windows 0-300,800-1200 --terms trans,epe/flow_fwd NAME=train_log.jsonl ...

Reads sfvo_train's train_log.jsonl (one JSON object per line; the "train" records). A window A-B
takes the logged steps with A <= step < B. A term is a key of a record's "terms", or "total", "lr"
or "grad_norm". Skipped steps (non-finite gradients) are left out, since their terms did not train.
The medians of the training batches, not one step's value: a single batch is noisy.
"""
import argparse
import json
import math
import pathlib
import statistics
import sys


def parse_windows(text):
    windows = []
    for part in text.split(","):
        lo, sep, hi = part.partition("-")
        if not sep or not lo.isdigit() or not hi.isdigit() or int(lo) >= int(hi):
            raise SystemExit(f"train_log_medians.py: --windows: expected A-B with A < B, got {part!r}")
        windows.append((int(lo), int(hi)))
    return windows


def read_records(path):
    records = []
    for number, line in enumerate(pathlib.Path(path).read_text().splitlines(), 1):
        if not line.strip():
            continue
        try:
            record = json.loads(line)
        except json.JSONDecodeError as error:
            raise SystemExit(f"train_log_medians.py: {path}:{number}: not JSON ({error.msg})")
        if record.get("type") == "train" and not record.get("skipped", False):
            records.append(record)
    return records


TOP_LEVEL_TERMS = ("total", "lr", "grad_norm")


def term_value(record, term):
    value = record.get(term) if term in TOP_LEVEL_TERMS else record.get("terms", {}).get(term)
    return value if isinstance(value, (int, float)) and math.isfinite(value) else None


def window_median(records, window, term):
    lo, hi = window
    in_window = (term_value(r, term) for r in records if lo <= r.get("step", -1) < hi)
    values = [v for v in in_window if v is not None]
    return statistics.median(values) if values else None


def main(argv):
    parser = argparse.ArgumentParser()
    parser.add_argument("--windows", required=True)
    parser.add_argument("--terms", required=True)
    parser.add_argument("--digits", type=int, default=3)
    parser.add_argument("runs", nargs="+", metavar="NAME=LOG")
    args = parser.parse_args(argv)
    windows = parse_windows(args.windows)
    terms = args.terms.split(",")
    steps = " / ".join(f"{lo}-{hi}" for lo, hi in windows)
    header = [f"run (medians over steps {steps})"] + terms
    print("| " + " | ".join(header) + " |")
    print("| --- |" + " --- |" * len(terms))
    for run in args.runs:
        name, sep, path = run.partition("=")
        if not sep:
            raise SystemExit(f"train_log_medians.py: expected NAME=LOG, got {run!r}")
        if not pathlib.Path(path).is_file():
            raise SystemExit(f"train_log_medians.py: {name}: no log {path}")
        records = read_records(path)
        cells = [name]
        for term in terms:
            medians = [window_median(records, window, term) for window in windows]
            cells.append(" / ".join("-" if m is None else f"{m:.{args.digits}f}" for m in medians))
        print("| " + " | ".join(cells) + " |")


if __name__ == "__main__":
    main(sys.argv[1:])
