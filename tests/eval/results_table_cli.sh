#!/usr/bin/env bash
# tools/results/results_table.py: one row per method and sequence, metrics rounded, missing ones n/a.
# Usage: results_table_cli.sh PYTHON SCRIPT
set -u
python="$1"; script="$2"; tmp="$(mktemp -d)"; trap 'rm -rf "$tmp"' EXIT
fail() { echo "FAIL: $*"; exit 1; }
mkdir -p "$tmp/classic" "$tmp/sfvo" "$tmp/data"
echo '{"ate_rmse": 0.22249, "rpe_trans_rmse": 0.00921, "rpe_trans_median": 0.00712, "rpe_trans_scale_median": 0.9861, "rpe_rot_deg_rmse": 0.0171, "kitti_t_err_percent": 0.7512, "kitti_r_err_deg_per_100m": 1.28, "matched_poses": 200}' >"$tmp/classic/seq_a.json"
echo '{"ate_rmse": 1.5, "rpe_trans_rmse": 0.1, "rpe_rot_deg_rmse": 0.2, "kitti_t_err_percent": null, "kitti_r_err_deg_per_100m": null, "matched_poses": 60}' >"$tmp/sfvo/seq_b.json"
echo '{"ate_rmse": 9}' >"$tmp/data/ignored.json"
"$python" "$script" "$tmp" >"$tmp/table.md" || fail "script failed"
[ "$(wc -l <"$tmp/table.md")" = 4 ] || fail "expected header, rule and 2 rows: $(cat "$tmp/table.md")"
grep -qx '| classic | seq_a | 0.222 | 0.0092 | 0.0071 | 0.99 | 0.017 | 0.75 | 1.28 | 200 |' "$tmp/table.md" || fail "classic row: $(cat "$tmp/table.md")"
grep -qx '| sfvo | seq_b | 1.500 | 0.1000 | n/a | n/a | 0.200 | n/a | n/a | 60 |' "$tmp/table.md" || fail "sfvo row: $(cat "$tmp/table.md")"
# --axes: the per-axis RPE, with a missing rpe_axes (an old JSON) and an undefined correlation as n/a.
echo '{"rpe_axes": {"rotation_deg_rmse": [0.6048, 1.6652, 0.3981], "rotation_deg_mean": [0.1439, -0.235, 0.0737], "translation_m_rmse": [0.1439, 0.1416, 0.3978], "translation_m_mean": [0.0243, 0.0557, -0.1727], "correlation_rotation_translation": [[0.1, 0.894, null], [-0.823, 0.2, 0.3], [0, 0, 0]]}}' >"$tmp/classic/seq_a.json"
"$python" "$script" --axes "$tmp" >"$tmp/axes.md" || fail "--axes failed"
grep -qx '| classic | seq_a | 0.605 / 1.665 / 0.398 | 0.144 / -0.235 / 0.074 | 0.144 / 0.142 / 0.398 | 0.024 / 0.056 / -0.173 | -0.82 | 0.89 |' "$tmp/axes.md" || fail "axes row: $(cat "$tmp/axes.md")"
grep -qx '| sfvo | seq_b | n/a | n/a | n/a | n/a | n/a | n/a |' "$tmp/axes.md" || fail "axes row without rpe_axes: $(cat "$tmp/axes.md")"
"$python" "$script" --bogus "$tmp" >/dev/null 2>&1 && fail "an unknown option was accepted"
echo "results_table: ok"
