#!/usr/bin/env bash
# Issue 13 item 8: the graph on three network namespaces ("hosts") made by
# launch_scripts/netns_graph.sh (sensors + recorder, SLAM, GNSS + fusion; veth pairs to a
# bridge; UDP only), urban-canyon-small (azimuth step 0.17 deg: 1.47 MB sweeps) for
# P3_NETNS_DURATION s (default 12) in real time (10 Hz, reliable keep-all clouds), once with
# multicast discovery, once through a Fast DDS Discovery Server on hosts that cannot
# multicast, and once with multicast and DDS-Security (every participant authenticated and
# encrypted, a PKI made for the run: the Fast DDS 2.9.1 discovery race of spdp_serial.h).
# Asserts per run: every process exited cleanly; every cloud the source published was
# recorded on its host and received by the SLAM node on the other one (0 lost, 0 sequence
# gaps, 0 dropped in every ComponentStatus, 0 failed writes), one pose per cloud; every GNSS
# epoch reached the recorder; the fusion host's states and every node's status reached the
# recorder (discovery crossed the namespaces); no process mapped a Fast DDS shared-memory
# segment; multicast went out in the multicast run and none at all in the server run; no
# namespace is left behind. Exit 77 (ctest SKIP) when namespaces cannot be made here (not
# root, no `ip netns`).
set -euo pipefail
src="${P3_SOURCE_DIR:?}" bin="${P3_BIN_DIR:?}"
script="$src/launch_scripts/netns_graph.sh"
why=$("$script" --check 2>&1) || {
  rc=$?
  echo "skip: $why"
  exit "$rc"
}
command -v fast-discovery-server >/dev/null ||
  { echo "skip: fast-discovery-server not installed (Debian package fastdds-tools)"; exit 77; }
out="$(mktemp -d "${TMPDIR:-/tmp}/p3_netns_test.XXXXXX")"
trap 'rm -rf "$out"' EXIT
failed=0
fail() { echo "FAIL [$mode]: $*" >&2; failed=1; }
get() { awk -F= -v k="$1" '$1 == k {print $2}' "$out/$mode/summary.txt"; }
eq() {  # eq KEY VALUE_OR_KEY: summary value of KEY equals the number or another key's value
  local a b
  a=$(get "$1")
  [[ "$2" =~ ^[0-9]+$ ]] && b="$2" || b=$(get "$2")
  [ -n "$a" ] && [ "$a" = "$b" ] || fail "$1 = '${a}', expected ${2} = '${b}'"
}
gt() {
  local a
  a=$(get "$1")
  [[ "$a" =~ ^[0-9]+$ ]] && ((a > $2)) || fail "$1 = '$a', expected > $2"
}

duration="${P3_NETNS_DURATION:-12}"
# urban-canyon-small with 0.17 deg azimuth steps instead of 0.2: 2118 x 32 rays, sweeps of
# ~1.47 MB serialized (the issue's 1.4 MB clouds; the shipped 0.2 deg gives ~1.25 MB).
scenario="$out/urban-canyon-small-1.4MB.yaml"
sed 's/^\( *azimuth_resolution_deg:\) 0\.2\b.*/\1 0.17/' \
  "$src/tools/sim/scenarios/urban-canyon-small.yaml" >"$scenario"
grep -q 'azimuth_resolution_deg: 0.17$' "$scenario" ||
  { echo "FAIL: urban-canyon-small.yaml has no 'azimuth_resolution_deg: 0.2' line to change" >&2
    exit 1; }
domain=196
run=0
for mode in multicast server secure; do
  t0=$(date +%s.%N)
  run=$((run + 1))
  discovery=$mode extra=()
  [ "$mode" = secure ] && discovery=multicast extra=(--secure "$out/pki")
  if ! P3_BIN="$bin" "$script" --out "$out/$mode" --discovery "$discovery" "${extra[@]}" \
    --scenario "$scenario" \
    --duration "$duration" --domain "$domain" --tag "t$$$run" --timeout 80 >"$out/$mode.log" 2>&1; then
    cat "$out/$mode.log" >&2
    for f in "$out/$mode"/logs/*.log; do
      echo "--- $f" >&2
      tail -n 15 "$f" >&2
    done
    fail "netns_graph.sh failed"
    domain=$((domain + 1))
    continue
  fi
  domain=$((domain + 1))
  echo "[$mode] $(awk -v a="$t0" -v b="$(date +%s.%N)" 'BEGIN {printf "%.1f", b - a}') s:" \
    "$(tr '\n' ' ' <"$out/$mode/summary.txt")"
  gt scans_published $((duration * 10 - 2))
  eq clouds_recorded scans_published
  eq slam_received scans_published
  eq poses_recorded scans_published
  eq slam_dropped 0
  eq write_failures 0
  gt epochs_published $((duration - 2))
  eq raw_recorded epochs_published
  eq truth_recorded truth_published
  eq gnss_dropped 0
  eq fusion_dropped 0
  eq recorder_lost 0
  eq recorder_seq_gaps 0
  eq dropped_total 0
  gt ppp_recorded 0
  gt fusion_states_recorded 0
  eq shm_maps 0
  eq exit_ok 1
  for c in p3_sim_source p3_lidar_slam_node p3_gnss_node p3_fusion_node; do
    [[ ";$(get status_components);" == *";$c;"* ]] || fail "no ComponentStatus of $c recorded"
  done
  awk -v m="$(get cloud_mb_mean)" 'BEGIN {exit !(m >= 1.4)}' ||
    fail "clouds of $(get cloud_mb_mean) MB, expected >= 1.4 MB"
  if [ "$mode" = server ]; then eq multicast_out 0; else gt multicast_out 0; fi
  [ "$mode" != secure ] || [ "$(get secure)" = yes ] || fail "secure = '$(get secure)', expected yes"
done
for ns in $(ip netns list | awk '{print $1}'); do
  [[ "$ns" == p3-t$$* ]] && { mode=cleanup; fail "namespace $ns left behind"; }
done
((failed == 0)) || exit 1
echo "OK: both discovery modes and DDS-Security, nothing lost across the namespaces"
