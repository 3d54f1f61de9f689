"""Markdown table of sfvo_eval JSON files: OUT/<method>/<sequence>.json -> one row each.

Usage: results_table.py [--axes] OUT_DIR

--axes: the RPE by camera axis instead (sfvo_eval's rpe_axes): where rotation error lies, its bias,
and how much of it trades against translation.
"""
import json
import pathlib
import sys

# The RPE median beside its rmse: one bad frame makes the rmse alone look like a uniform error. The
# step scale (the estimate's step along the true one, as a share of it) tells steps too short from
# steps in a wrong direction; JSON files from before sfvo_eval measured it show n/a.
COLUMNS = [("ate_rmse", "ATE rmse (m)", 3), ("rpe_trans_rmse", "RPE_t rmse (m)", 4),
           ("rpe_trans_median", "RPE_t median (m)", 4), ("rpe_trans_scale_median", "step scale median", 2),
           ("rpe_rot_deg_rmse", "RPE_r rmse (deg)", 3), ("kitti_t_err_percent", "KITTI t_err (%)", 2),
           ("kitti_r_err_deg_per_100m", "KITTI r_err (deg/100 m)", 2), ("matched_poses", "poses", 0)]

# Camera axes x right, y down, z forward: pitch is about x, yaw about y.
AXIS_COLUMNS = [(("rotation_deg_rmse",), "RPE_r rmse x / y / z (deg)", 3),
                (("rotation_deg_mean",), "RPE_r mean x / y / z (deg)", 3),
                (("translation_m_rmse",), "RPE_t rmse x / y / z (m)", 3),
                (("translation_m_mean",), "RPE_t mean x / y / z (m)", 3),
                (("correlation_rotation_translation", 1, 0), "corr(yaw, t_x)", 2),
                (("correlation_rotation_translation", 0, 1), "corr(pitch, t_y)", 2)]


def cell(value, digits):
    if value is None:
        return "n/a"
    if isinstance(value, list):
        return " / ".join(cell(v, digits) for v in value)
    return f"{value:.{digits}f}" if digits else str(value)


def axis_value(metrics, path):
    value = metrics.get("rpe_axes")
    for key in path:
        if value is None:
            return None
        value = value[key]
    return value


def main(args):
    axes = args[:1] == ["--axes"]
    root = pathlib.Path(args[-1])
    columns = AXIS_COLUMNS if axes else COLUMNS
    rows = []
    for path in sorted(root.glob("*/*.json")):
        if path.parent.name == "data":
            continue
        metrics = json.loads(path.read_text())
        values = [axis_value(metrics, key) if axes else metrics.get(key) for key, _, _ in columns]
        rows.append([path.parent.name, path.stem] + [cell(v, digits) for v, (_, _, digits) in zip(values, columns)])
    print("| method | sequence | " + " | ".join(title for _, title, _ in columns) + " |")
    print("| --- | --- |" + " --- |" * len(columns))
    for row in rows:
        print("| " + " | ".join(row) + " |")


if __name__ == "__main__":
    if len(sys.argv) not in (2, 3) or (len(sys.argv) == 3 and sys.argv[1] != "--axes"):
        sys.exit(__doc__)
    main(sys.argv[1:])
