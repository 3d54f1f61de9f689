#!/usr/bin/env bash
# tools/results/correspondence_table.py: one row per MODEL@SEQUENCE=FILE with each figure beside the
# zero field's, and an error naming the file and key for a missing file or a non-finite figure.
# Usage: correspondence_table_cli.sh PYTHON SCRIPT
set -u
python="$1"; script="$2"; tmp="$(mktemp -d)"; trap 'rm -rf "$tmp"' EXIT
fail() { echo "FAIL: $*"; exit 1; }
field() {  # field MEAN ZERO_MEAN MEDIAN ZERO_MEDIAN OUTLIERS ZERO_OUTLIERS BEATS [GAIN WEIGHTED_GAIN]
  echo "{\"mean\": $1, \"zero_mean\": $2, \"median\": $3, \"zero_median\": $4, \"outlier_share\": $5,"
  [ $# -gt 7 ] && echo " \"gain\": $8, \"weighted_gain\": $9,"
  echo " \"zero_outlier_share\": $6, \"beats_zero_share\": $7, \"pair_errors\": [1, 2]}"
}
{
  echo "{\"sequence\": \"euroc/SYNTH_01\", \"pairs\": 60, \"width\": 512, \"height\": 320, \"fields\": {"
  echo "\"stereo_t\": $(field 0.4834 1.436 0.45 1.37 0.071 0.685 1.0),"
  echo "\"flow_fwd\": $(field 0.7442 0.2801 0.3069 0.2784 0.106 0.0053 0.4333 0.4196 0.3661),"
  echo "\"flow_bwd\": $(field 0.5178 0.2801 0.2717 0.2789 0.124 0.005 0.53 0.49 null),"
  echo "\"flow_fwd_matching\": $(field 1.2706 0.2801 1.2686 0.2784 0.497 0.0053 0.0 -0.43 -0.116)}}"
} >"$tmp/a.json"
"$python" "$script" textured@euroc_static="$tmp/a.json" >"$tmp/table.md" || fail "script failed"
[ "$(wc -l <"$tmp/table.md")" = 3 ] || fail "expected header, rule and 1 row: $(cat "$tmp/table.md")"
row='| textured | euroc_static | 60 | 0.483 (1.436) | 0.744 (0.280) | 0.307 (0.278) | 0.518 (0.280) | 0.272 (0.279) | 43 % | 10.6 % (0.5 %) | 12.4 % (0.5 %) | 0.42 (0.37) | 0.49 (n/a) | 1.271 (0.280), gain -0.43 |'
grep -qxF "$row" "$tmp/table.md" || fail "row: $(tail -1 "$tmp/table.md")"
# A file from before the gains were measured has none: n/a, not a failure.
sed -e 's/"gain": [^,]*, "weighted_gain": [^,]*,//' "$tmp/a.json" >"$tmp/old.json"
grep -q '"gain"' "$tmp/old.json" && fail "the gains were not removed from old.json"
"$python" "$script" old@s="$tmp/old.json" | tail -1 | grep -qF '| n/a (n/a) | n/a (n/a) | 1.271 (0.280), gain n/a |' || fail "old file: $("$python" "$script" old@s="$tmp/old.json")"
# A file from before the matching output was measured: n/a in its column.
"$python" - "$tmp/a.json" "$tmp/unmatched.json" <<'PY'
import json, sys
errors = json.load(open(sys.argv[1]))
del errors["fields"]["flow_fwd_matching"]
json.dump(errors, open(sys.argv[2], "w"))
PY
"$python" "$script" old@s="$tmp/unmatched.json" | tail -1 | grep -qF '| 0.49 (n/a) | n/a |' || fail "file without matching: $("$python" "$script" old@s="$tmp/unmatched.json")"
sed 's/"mean": 1.2706/"mean": NaN/' "$tmp/a.json" >"$tmp/nanmatch.json"
if "$python" "$script" m@s="$tmp/nanmatch.json" >/dev/null 2>"$tmp/err"; then fail "a NaN matching mean passed"; fi
grep -q 'nanmatch.json: fields.flow_fwd_matching.mean: expected a finite number' "$tmp/err" || fail "error: $(cat "$tmp/err")"
sed 's/"gain": 0.4196/"gain": "high"/' "$tmp/a.json" >"$tmp/text.json"
if "$python" "$script" m@s="$tmp/text.json" >/dev/null 2>"$tmp/err"; then fail "a text gain passed"; fi
grep -q 'text.json: fields.flow_fwd.gain: expected a finite number or null' "$tmp/err" || fail "error: $(cat "$tmp/err")"

sed 's/"zero_median": 0.2784/"zero_median": NaN/' "$tmp/a.json" >"$tmp/nan.json"
if "$python" "$script" m@s="$tmp/nan.json" >/dev/null 2>"$tmp/err"; then fail "a NaN figure passed"; fi
grep -q 'nan.json: fields.flow_fwd.zero_median: expected a finite number' "$tmp/err" || fail "error: $(cat "$tmp/err")"
if "$python" "$script" m@s="$tmp/none.json" >/dev/null 2>"$tmp/err"; then fail "a missing file passed"; fi
grep -q 'm@s: no file' "$tmp/err" || fail "error: $(cat "$tmp/err")"
if "$python" "$script" m="$tmp/a.json" >/dev/null 2>"$tmp/err"; then fail "a label without @SEQUENCE passed"; fi
echo '[1, 2]' >"$tmp/list.json"
if "$python" "$script" m@s="$tmp/list.json" >/dev/null 2>"$tmp/err"; then fail "a list passed"; fi
grep -q 'expected an object with "fields"' "$tmp/err" || fail "error: $(cat "$tmp/err")"
# A bad entry after a good one leaves nothing on stdout; --help prints the usage alone.
if "$python" "$script" textured@euroc_static="$tmp/a.json" m@s="$tmp/none.json" >"$tmp/partial.md" 2>/dev/null; then
  fail "a missing second file passed"
fi
[ ! -s "$tmp/partial.md" ] || fail "a half table was printed: $(cat "$tmp/partial.md")"
"$python" "$script" --help >"$tmp/help.txt" || fail "--help failed"
grep -q '^Usage: correspondence_table.py MODEL@SEQUENCE=errors.json' "$tmp/help.txt" || fail "--help: $(cat "$tmp/help.txt")"
grep -q '^| model' "$tmp/help.txt" && fail "--help printed the table header"
echo "correspondence_table: ok"
