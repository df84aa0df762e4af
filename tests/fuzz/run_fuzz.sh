#!/usr/bin/env bash
# Runs one libFuzzer target for a bounded time on a copy of its committed corpus.
#   run_fuzz.sh --target BIN --corpus DIR --work DIR [--seconds S] [--jobs N] [-- LIBFUZZER_ARGS]
# New inputs go to WORK/corpus (the committed corpus is never modified: merge by hand with
# `BIN -merge=1 tests/fuzz/corpus/NAME WORK/corpus`); crashes, leaks and timeouts go to
# WORK/artifacts and fail the run (exit 1) with the reproducer's path. The last line printed
# is "fuzz NAME: RUNS execs in SECS s (EXEC_S/s), CPU C s, corpus N files" (CPU = user + system
# time of the fuzzer, the figure the 10-CPU-minute target counts). Readers that take a path get
# their input file in $TMPDIR, /dev/shm by default: on disk, I/O waits cost half the CPU share.
set -euo pipefail
target='' corpus='' work='' seconds=4 extra=()
while (($#)); do
  case "$1" in
    --target) target="$2"; shift 2 ;;
    --corpus) corpus="$2"; shift 2 ;;
    --work) work="$2"; shift 2 ;;
    --seconds) seconds="$2"; shift 2 ;;
    --) shift; extra=("$@"); break ;;
    *) echo "run_fuzz.sh: unknown argument '$1'" >&2; exit 2 ;;
  esac
done
[ -x "$target" ] || { echo "run_fuzz.sh: no target '$target'" >&2; exit 2; }
[ -d "$corpus" ] || { echo "run_fuzz.sh: no corpus folder '$corpus'" >&2; exit 2; }
name="$(basename "$target")"
mkdir -p "$work/corpus" "$work/artifacts"
cp -n "$corpus"/* "$work/corpus/" 2>/dev/null || true
log="$work/last.log"
export ASAN_OPTIONS="${ASAN_OPTIONS:-detect_leaks=1:allocator_may_return_null=1}"
export UBSAN_OPTIONS="${UBSAN_OPTIONS:-print_stacktrace=1:halt_on_error=1}"
if [ -z "${TMPDIR:-}" ] && [ -d /dev/shm ] && [ -w /dev/shm ]; then export TMPDIR=/dev/shm; fi
cpu_file="$work/cpu_seconds"
start=$(date +%s.%N)
set +e
/usr/bin/time -f '%U %S' -o "$cpu_file" \
  "$target" -max_total_time="$seconds" -timeout=10 -rss_limit_mb=2048 -print_final_stats=1 \
  -artifact_prefix="$work/artifacts/" "${extra[@]}" "$work/corpus" >"$log" 2>&1
rc=$?
set -e
end=$(date +%s.%N)
runs=$(sed -n 's/^stat::number_of_executed_units: *//p' "$log" | tail -1)
files=$(ls "$work/corpus" | wc -l)
cpu=$(tail -1 "$cpu_file" 2>/dev/null | awk '{ printf "%.0f", $1 + $2 }')
secs=$(awk -v a="$start" -v b="$end" 'BEGIN { printf "%.1f", b - a }')
rate=$(awk -v r="${runs:-0}" -v s="$secs" 'BEGIN { printf "%.0f", (s > 0 ? r / s : 0) }')
if [ "$rc" -ne 0 ]; then
  grep -E "ERROR|runtime error|FUZZ CONTRACT|Test unit written|SUMMARY" "$log" | head -20 >&2
  echo "fuzz $name: FAILED (exit $rc), log $log" >&2
  exit 1
fi
echo "fuzz $name: ${runs:-0} execs in $secs s ($rate/s), CPU $cpu s, corpus $files files"
