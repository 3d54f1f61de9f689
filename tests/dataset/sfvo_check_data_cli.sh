#!/usr/bin/env bash
# sfvo_check_data from the shell: a rendered sequence is usable (exit 0, JSON written), a config
# whose data is missing lists every sequence and exits 2, usage errors exit 2 with one line.
# Usage: sfvo_check_data_cli.sh SFVO_CHECK_DATA SFVO_SYNTH
set -u
check="$1"; synth="$2"; tmp="$(mktemp -d)"; trap 'rm -rf "$tmp"' EXIT
fail() { echo "FAIL: $*"; exit 1; }
"$synth" --out "$tmp/data" --frames 4 --seed 3 --width 160 --height 96 --threads 2 >/dev/null || fail "sfvo_synth"

"$check" --dataset kitti --root "$tmp/data" --sequence 00 --json "$tmp/report.json" >"$tmp/out" 2>&1 ||
  fail "a rendered sequence: exit $? ($(cat "$tmp/out"))"
grep -q "^kitti/00: 4 frames of 160x96, 4 read" "$tmp/out" || fail "no summary line: $(cat "$tmp/out")"
grep -q "sfvo_check_data: 1 of 1 sequences usable" "$tmp/out" || fail "no verdict: $(cat "$tmp/out")"
python3 - "$tmp/report.json" <<'PY' || fail "report.json"
import json, sys
reports = json.load(open(sys.argv[1]))
assert len(reports) == 1 and reports[0]["ok"] and reports[0]["ground_truth_frames"] == 4, reports
assert reports[0]["stereo"]["pairs"] == 4 and reports[0]["stereo"]["median_abs_row_offset_px"] < 0.5, reports
PY

cat >"$tmp/config.json" <<JSON
{"data": {"train": [{"dataset": "kitti", "root": "$tmp/data", "sequences": ["00", "07"]}],
          "validation": [{"dataset": "euroc", "root": "$tmp/nowhere", "sequences": ["MH_02_easy"]}]}}
JSON
"$check" --config "$tmp/config.json" >"$tmp/out" 2>&1; code=$?
[ "$code" = 2 ] || fail "missing data: exit $code, expected 2"
grep -q "kitti/07: NOT USABLE" "$tmp/out" || fail "kitti/07 not named: $(cat "$tmp/out")"
grep -q "euroc/MH_02_easy: NOT USABLE" "$tmp/out" || fail "the validation set not checked: $(cat "$tmp/out")"
grep -q "1 of 3 sequences usable" "$tmp/out" || fail "no verdict: $(cat "$tmp/out")"

for args in "--dataset kitti --root $tmp/data" "--config $tmp/config.json --dataset kitti" \
            "--dataset kitti --root $tmp/data --sequence 00 --image-stride 0"; do
  # shellcheck disable=SC2086
  "$check" $args >"$tmp/stdout" 2>"$tmp/stderr"; code=$?
  [ "$code" = 2 ] || fail "$args: exit $code, expected 2"
  [ "$(wc -l <"$tmp/stderr")" = 1 ] || fail "$args: expected one line on stderr: $(cat "$tmp/stderr")"
done
echo "sfvo_check_data CLI: ok"
