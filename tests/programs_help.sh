#!/usr/bin/env bash
# Every program answers --help (and -h) on stdout with exit 0 and a usage that names its flags, and
# so does each sfvo_bench benchmark; an unknown benchmark is a usage error (exit 2, stderr).
# Usage: programs_help.sh PROGRAM...   (sfvo_bench among them by its file name)
set -u
fail() { echo "FAIL: $*"; exit 1; }
tmp="$(mktemp -d)"; trap 'rm -rf "$tmp"' EXIT
check_help() {  # check_help NAME COMMAND...
  local name="$1"; shift
  for flag in --help -h; do
    "$@" "$flag" >"$tmp/out" 2>"$tmp/err"; local code=$?
    [ "$code" = 0 ] || fail "$name $flag: exit $code ($(head -c 300 "$tmp/err"))"
    grep -q "^Usage:" "$tmp/out" && grep -q -- "-h, --help" "$tmp/out" ||
      fail "$name $flag: no usage with its flags on stdout: $(head -c 300 "$tmp/out")"
  done
}
[ $# -gt 0 ] || fail "no programs given"
for program in "$@"; do
  [ -x "$program" ] || fail "$program is not an executable"
  name="$(basename "$program")"
  if [ "$name" = sfvo_bench ]; then
    "$program" --help >"$tmp/out" 2>&1 || fail "sfvo_bench --help: exit $?"
    benchmarks="$(sed -n 's/.*benchmarks://p' "$tmp/out")"
    [ -n "$benchmarks" ] || fail "sfvo_bench --help lists no benchmarks: $(cat "$tmp/out")"
    for benchmark in $benchmarks; do check_help "sfvo_bench $benchmark" "$program" "$benchmark"; done
    "$program" no-such-benchmark >"$tmp/out" 2>"$tmp/err"; code=$?
    [ "$code" = 2 ] && [ ! -s "$tmp/out" ] && grep -q "usage" "$tmp/err" ||
      fail "sfvo_bench no-such-benchmark: exit $code, expected 2 with the usage on stderr"
  else
    check_help "$name" "$program"
  fi
done
echo "$# programs answer --help"
