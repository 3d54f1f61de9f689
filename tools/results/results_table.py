"""Markdown table of sfvo_eval JSON files: OUT/<method>/<sequence>.json -> one row each.

Usage: results_table.py OUT_DIR
"""
import json
import pathlib
import sys

# The RPE median beside its rmse: one bad frame makes the rmse alone look like a uniform error.
COLUMNS = [("ate_rmse", "ATE rmse (m)", 3), ("rpe_trans_rmse", "RPE_t rmse (m)", 4),
           ("rpe_trans_median", "RPE_t median (m)", 4), ("rpe_rot_deg_rmse", "RPE_r rmse (deg)", 3), ("kitti_t_err_percent", "KITTI t_err (%)", 2),
           ("kitti_r_err_deg_per_100m", "KITTI r_err (deg/100 m)", 2), ("matched_poses", "poses", 0)]


def cell(value, digits):
    if value is None:
        return "n/a"
    return f"{value:.{digits}f}" if digits else str(value)


def main(out):
    root = pathlib.Path(out)
    rows = []
    for path in sorted(root.glob("*/*.json")):
        if path.parent.name == "data":
            continue
        metrics = json.loads(path.read_text())
        rows.append([path.parent.name, path.stem] + [cell(metrics.get(key), digits) for key, _, digits in COLUMNS])
    print("| method | sequence | " + " | ".join(title for _, title, _ in COLUMNS) + " |")
    print("| --- | --- |" + " --- |" * len(COLUMNS))
    for row in rows:
        print("| " + " | ".join(row) + " |")


if __name__ == "__main__":
    main(sys.argv[1])
