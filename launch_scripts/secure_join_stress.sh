#!/usr/bin/env bash
# Secured late joiners, many times (issue 13: the Fast DDS 2.9 discovery race under
# DDS-Security, components/component_base/include/p3/dds/spdp_serial.h). In one network
# namespace (traffic over lo, multicast discovery): p3_lidar_slam_node, p3_gnss_node,
# p3_fusion_node and --extra N p3_record, all secured (qos/secure/, participant_udp); then
# --joins times a new secured p3_wait that must have the three nodes' status within 8 s. A join
# discovers every participant at once, which is when the race strikes. Needs root (exit 77
# without namespaces).
#
# Usage: secure_join_stress.sh --out DIR [--joins N] [--extra N] [--domain D] [--pki DIR]
#   DIR/joins.txt: one line per join (exit code, seconds, what p3_wait missed), then
#   "joins=N failures=F". P3_SPDP_SERIAL=0 in the environment measures without the workaround.
set -uo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
bin="${P3_BIN:-${P3_BUILD_DIR:-$root/build}/bin}"
out="" joins=100 extra=0 domain=196 pki=/tmp/p3_pki_stress
while (($#)); do
  case "$1" in
    --out) out="$2"; shift 2 ;;
    --joins) joins="$2"; shift 2 ;;
    --extra) extra="$2"; shift 2 ;;
    --domain) domain="$2"; shift 2 ;;
    --pki) pki="$2"; shift 2 ;;
    -h | --help) sed -n '2,/^set -uo/p' "${BASH_SOURCE[0]}" | sed '$d; s/^# \{0,1\}//'; exit 0 ;;
    *) echo "secure_join_stress: unknown argument $1" >&2; exit 2 ;;
  esac
done
[ -n "$out" ] || { echo "secure_join_stress: --out DIR is required" >&2; exit 2; }
for exe in p3_lidar_slam_node p3_gnss_node p3_fusion_node p3_record p3_wait; do
  [ -x "$bin/$exe" ] || { echo "secure_join_stress: $bin/$exe not built" >&2; exit 2; }
done
ns="p3-join-$$"
ip netns add "$ns" 2>/dev/null || { echo "secure_join_stress: cannot create a namespace" >&2; exit 77; }
pids=()
cleanup() {
  local p
  for p in "${pids[@]}"; do kill -INT "$p" 2>/dev/null; done
  sleep 1
  ip netns pids "$ns" 2>/dev/null | xargs -r kill -9 2>/dev/null
  ip netns del "$ns"
}
trap cleanup EXIT
ip -n "$ns" link set lo multicast on
ip -n "$ns" link set lo up
ip -n "$ns" route add 224.0.0.0/4 dev lo
[ -f "$pki/ca.pem" ] || "$root/launch_scripts/make_pki.sh" "$pki" >/dev/null || exit 1
mkdir -p "$out"
rm -f "$out/joins.txt"
export P3_SECURITY_DIR="$pki"
dds=(--domain "$domain" --qos "$root/qos/secure/fastdds_profiles.xml" --profile participant_udp
  --log-level info)
nodes=p3_lidar_slam_node,p3_gnss_node,p3_fusion_node
for exe in p3_lidar_slam_node p3_gnss_node p3_fusion_node; do
  ip netns exec "$ns" "$bin/$exe" "${dds[@]}" >"$out/$exe.log" 2>&1 &
  pids+=($!)
done
for ((k = 0; k < extra; ++k)); do
  ip netns exec "$ns" "$bin/p3_record" "${dds[@]}" --output "$out/record$k.mcap" \
    >"$out/record$k.log" 2>&1 &
  pids+=($!)
done
sleep 3
fails=0
for ((j = 0; j <= joins; ++j)); do  # join 0: the nodes are up (longer timeout), not counted
  t0=$(date +%s.%N)
  rc=0
  ip netns exec "$ns" "$bin/p3_wait" "${dds[@]}" --ready "$nodes" --timeout $((j ? 8 : 20)) \
    >"$out/wait.log" 2>&1 || rc=$?
  t1=$(date +%s.%N)
  ((rc != 0 && j > 0)) && fails=$((fails + 1))
  awk -v j="$j" -v rc="$rc" -v a="$t0" -v b="$t1" -v w="$( ((rc == 0)) || tail -1 "$out/wait.log")" \
    'BEGIN {printf "join %d rc=%d %.2f s %s\n", j, rc, b - a, w}' >>"$out/joins.txt"
done
echo "joins=$joins failures=$fails" | tee -a "$out/joins.txt"
