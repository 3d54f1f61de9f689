#!/usr/bin/env bash
# tools/results/train_log_medians.py: medians per step window, skipped and non-train records left
# out, a window with no steps a dash, a malformed line an error naming the file and line.
# Usage: train_log_medians_cli.sh PYTHON SCRIPT
set -u
python="$1"; script="$2"; tmp="$(mktemp -d)"; trap 'rm -rf "$tmp"' EXIT
fail() { echo "FAIL: $*"; exit 1; }
{
  echo '{"type":"train","step":1,"total":5.0,"terms":{"trans":0.9,"epe/flow_fwd":1.0}}'
  echo '{"type":"train","step":21,"total":4.0,"terms":{"trans":0.5,"epe/flow_fwd":2.0}}'
  echo '{"type":"train","step":41,"total":3.0,"terms":{"trans":0.7,"epe/flow_fwd":4.0}}'
  echo '{"type":"train","step":61,"total":99.0,"skipped":true,"terms":{"trans":50.0,"epe/flow_fwd":50.0}}'
  echo '{"type":"validation","step":61,"terms":{"trans":70.0}}'
  echo '{"type":"train","step":81,"total":2.0,"terms":{"trans":0.1,"epe/flow_fwd":0.5}}'
} >"$tmp/a.jsonl"
"$python" "$script" --windows 0-60,60-100,100-200 --terms trans,epe/flow_fwd,total a="$tmp/a.jsonl" >"$tmp/table.md" \
  || fail "script failed"
[ "$(wc -l <"$tmp/table.md")" = 3 ] || fail "expected header, rule and 1 row: $(cat "$tmp/table.md")"
grep -qx '| a | 0.700 / 0.100 / - | 2.000 / 0.500 / - | 4.000 / 2.000 / - |' "$tmp/table.md" || fail "row: $(cat "$tmp/table.md")"
echo 'not json' >>"$tmp/a.jsonl"
if "$python" "$script" --windows 0-10 --terms trans a="$tmp/a.jsonl" >/dev/null 2>"$tmp/err"; then fail "a bad line passed"; fi
grep -q 'a.jsonl:7: not JSON' "$tmp/err" || fail "error does not name the line: $(cat "$tmp/err")"
if "$python" "$script" --windows 10-5 --terms trans a="$tmp/a.jsonl" >/dev/null 2>&1; then fail "window 10-5 passed"; fi
echo "train_log_medians: ok"
