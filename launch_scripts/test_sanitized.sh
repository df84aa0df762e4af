#!/usr/bin/env bash
# The test suite under AddressSanitizer + UndefinedBehaviorSanitizer (issue 13, item 2): builds
# the whole project with -DP3_SANITIZE=ON into build-asan/ (gcc; every UB report aborts) and
# runs the unit tests without DDS, or more with --dds / ctest arguments:
#   ./launch_scripts/test_sanitized.sh              # ctest -L unit -LE "dds|fuzz"
#   ./launch_scripts/test_sanitized.sh --dds        # ctest -L unit (DDS unit tests too)
#   ./launch_scripts/test_sanitized.sh --all        # every test but the fuzz label
#   ./launch_scripts/test_sanitized.sh -L gnss      # any ctest selection
# Not part of CI (it doubles the build time). Leaks inside system libraries (Fast DDS, glog,
# yaml-cpp) are suppressed by launch_scripts/sanitizer/lsan.supp; nothing in project code is.
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
"$root/launch_scripts/install_deps.sh"
build="${P3_ASAN_BUILD_DIR:-$root/build-asan}"
jobs="${P3_JOBS:-$(nproc)}"
export CCACHE_DIR="${CCACHE_DIR:-$HOME/.cache/ccache}"
if [ ! -f "$build/build.ninja" ]; then
  cmake -S "$root" -B "$build" -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo -DP3_SANITIZE=ON \
    >/dev/null
fi
cmake --build "$build" -j "$jobs"

supp="$root/launch_scripts/sanitizer"
export ASAN_OPTIONS="detect_leaks=1:abort_on_error=1:strict_string_checks=1:detect_stack_use_after_return=1${ASAN_OPTIONS:+:$ASAN_OPTIONS}"
export LSAN_OPTIONS="suppressions=$supp/lsan.supp:print_suppressions=0${LSAN_OPTIONS:+:$LSAN_OPTIONS}"
export UBSAN_OPTIONS="print_stacktrace=1:halt_on_error=1${UBSAN_OPTIONS:+:$UBSAN_OPTIONS}"
# Sanitized binaries are 2-5x slower: P3_SANITIZE triples every test's TIMEOUT (P3Helpers).
run_ctest() { ctest --test-dir "$build" --output-on-failure -j "${P3_TEST_JOBS:-2}" "$@"; }
# Debian's libfastrtps 2.9 frees its StatisticsReaderImpl with the size of its base
# (new-delete-type-mismatch, 64 vs 56 bytes, in RTPSReader::~RTPSReader when any DataReader is
# deleted): a defect of the uninstrumented library that ASan cannot suppress by library, so
# only the tests that create DDS endpoints run without that one check.
dds_asan="$ASAN_OPTIONS:new_delete_type_mismatch=0"
case "${1:-}" in
  "") run_ctest -L unit -LE 'dds|fuzz' ;;
  --dds)
    run_ctest -L unit -LE 'dds|fuzz'
    ASAN_OPTIONS="$dds_asan" run_ctest -L 'unit' -L dds -LE fuzz ;;
  --all)  # every ctest of the main build (the fuzz label is its own clang build)
    rc=0
    run_ctest -LE 'dds|fuzz' || rc=1
    ASAN_OPTIONS="$dds_asan" run_ctest -L dds -LE fuzz || rc=1
    exit "$rc" ;;
  *) run_ctest "$@" ;;
esac
