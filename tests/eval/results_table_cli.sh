#!/usr/bin/env bash
# tools/results/results_table.py: one row per method and sequence, metrics rounded, missing ones n/a.
# Usage: results_table_cli.sh PYTHON SCRIPT
set -u
python="$1"; script="$2"; tmp="$(mktemp -d)"; trap 'rm -rf "$tmp"' EXIT
fail() { echo "FAIL: $*"; exit 1; }
mkdir -p "$tmp/classic" "$tmp/sfvo" "$tmp/data"
echo '{"ate_rmse": 0.22249, "rpe_trans_rmse": 0.00921, "rpe_trans_median": 0.00712, "rpe_rot_deg_rmse": 0.0171, "kitti_t_err_percent": 0.7512, "kitti_r_err_deg_per_100m": 1.28, "matched_poses": 200}' >"$tmp/classic/seq_a.json"
echo '{"ate_rmse": 1.5, "rpe_trans_rmse": 0.1, "rpe_rot_deg_rmse": 0.2, "kitti_t_err_percent": null, "kitti_r_err_deg_per_100m": null, "matched_poses": 60}' >"$tmp/sfvo/seq_b.json"
echo '{"ate_rmse": 9}' >"$tmp/data/ignored.json"
"$python" "$script" "$tmp" >"$tmp/table.md" || fail "script failed"
[ "$(wc -l <"$tmp/table.md")" = 4 ] || fail "expected header, rule and 2 rows: $(cat "$tmp/table.md")"
grep -qx '| classic | seq_a | 0.222 | 0.0092 | 0.0071 | 0.017 | 0.75 | 1.28 | 200 |' "$tmp/table.md" || fail "classic row: $(cat "$tmp/table.md")"
grep -qx '| sfvo | seq_b | 1.500 | 0.1000 | n/a | 0.200 | n/a | n/a | 60 |' "$tmp/table.md" || fail "sfvo row: $(cat "$tmp/table.md")"
echo "results_table: ok"
