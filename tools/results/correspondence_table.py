"""Markdown table of sfvo_correspondence_error --json files: one row per model and sequence.

Usage: correspondence_table.py MODEL@SEQUENCE=errors.json ...

Each cell is a figure of the model's correspondences with the zero field's in brackets: the mean
and the median over the pairs of each pair's mean end-point error at 1/8 (pixels of the 1/8 grid),
and the share of outlier cells (off by more than 1 px at 1/8). The mean and the median both matter: a few pairs off by tens of pixels
move the mean of 60 pairs above a zero field's while the median stays below it.

The gain columns are each flow's gain, plain and (in brackets) weighted by the head's translation
weights: how much of the true field the flow carries along it (1: none of it shrunk toward zero).
A shrunk flow gives too short a translation even where its end-point error is low. Files written
before sfvo_correspondence_error measured gains (or a gain with no motion or weight: null) show n/a.

The last column is the forward flow of UniMatch's global matching, before its propagation: the mean
error with its zero field's, and its plain gain. Nothing trained the matching before
loss.correspondence_matching_weight (session 38), and the propagation only averages it. Files
written before the study measured it show n/a.
"""
import json
import math
import pathlib
import sys

FIELDS = ("stereo_t", "flow_fwd", "flow_bwd")


def read_errors(label, path):
    try:
        errors = json.loads(pathlib.Path(path).read_text())
    except FileNotFoundError:
        raise SystemExit(f"correspondence_table.py: {label}: no file {path}")
    except json.JSONDecodeError as error:
        raise SystemExit(f"correspondence_table.py: {path}: not JSON ({error.msg})")
    fields = errors.get("fields") if isinstance(errors, dict) else None
    if not isinstance(fields, dict):
        raise SystemExit(f"correspondence_table.py: {path}: expected an object with \"fields\"")
    for name in FIELDS:
        for key in ("mean", "zero_mean", "median", "zero_median", "outlier_share", "zero_outlier_share",
                    "beats_zero_share"):
            finite(fields.get(name, {}), path, name, key)
    return errors


def finite(field, path, name, key):
    value = field.get(key)
    if not isinstance(value, (int, float)) or not math.isfinite(value):
        raise SystemExit(f"correspondence_table.py: {path}: fields.{name}.{key}: expected a finite number")
    return value


def gain_text(field, path, name, key):
    value = field.get(key)
    if value is None:
        return "n/a"
    if isinstance(value, (int, float)) and math.isfinite(value):
        return f"{value:.2f}"
    raise SystemExit(f"correspondence_table.py: {path}: fields.{name}.{key}: expected a finite number or null")


def gain_cell(field, path, name):
    return f"{gain_text(field, path, name, 'gain')} ({gain_text(field, path, name, 'weighted_gain')})"


def matching_cell(fields, path):
    name = "flow_fwd_matching"
    field = fields.get(name)
    if field is None:
        return "n/a"
    mean, zero = finite(field, path, name, "mean"), finite(field, path, name, "zero_mean")
    return f"{mean:.3f} ({zero:.3f}), gain {gain_text(field, path, name, 'gain')}"


def cell(field, key, zero_key, percent=False):
    if percent:
        return f"{100 * field[key]:.1f} % ({100 * field[zero_key]:.1f} %)"
    return f"{field[key]:.3f} ({field[zero_key]:.3f})"


def main(argv):
    if argv in (["-h"], ["--help"]):
        print(__doc__.strip())
        return
    if not argv:
        raise SystemExit(__doc__.strip().splitlines()[2])
    # Every file is read and checked before the table starts: a bad entry leaves no half table.
    rows = []
    for entry in argv:
        label, sep, path = entry.partition("=")
        model, at, sequence = label.partition("@")
        if not sep or not at or not model or not sequence:
            raise SystemExit(f"correspondence_table.py: expected MODEL@SEQUENCE=FILE, got {entry!r}")
        errors = read_errors(label, path)
        f = errors["fields"]
        rows.append([model, sequence, str(errors.get("pairs", "?")), cell(f["stereo_t"], "mean", "zero_mean"),
                     cell(f["flow_fwd"], "mean", "zero_mean"), cell(f["flow_fwd"], "median", "zero_median"),
                     cell(f["flow_bwd"], "mean", "zero_mean"), cell(f["flow_bwd"], "median", "zero_median"),
                     f"{100 * f['flow_fwd']['beats_zero_share']:.0f} %",
                     cell(f["flow_fwd"], "outlier_share", "zero_outlier_share", percent=True),
                     cell(f["flow_bwd"], "outlier_share", "zero_outlier_share", percent=True),
                     gain_cell(f["flow_fwd"], path, "flow_fwd"), gain_cell(f["flow_bwd"], path, "flow_bwd"),
                     matching_cell(f, path)])
    header = ["model", "sequence", "pairs", "stereo_t mean", "flow_fwd mean", "flow_fwd median", "flow_bwd mean",
              "flow_bwd median", "flow_fwd pairs below zero", "flow_fwd outliers", "flow_bwd outliers",
              "flow_fwd gain (weighted)", "flow_bwd gain (weighted)", "flow_fwd before propagation"]
    print("| " + " | ".join(header) + " |")
    print("|" + " --- |" * len(header))
    for cells in rows:
        print("| " + " | ".join(cells) + " |")


if __name__ == "__main__":
    main(sys.argv[1:])
