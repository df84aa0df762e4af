# The DDS pipeline: every component its own process on one domain, with the QoS profiles of
# qos/, fed by one kind of source, recorded by p3_record. Sourced by run_pipeline.sh (its
# command line), run_main.sh and bench_pipeline.sh. Needs launcher.sh and $P3_BIN (build/bin).
#
# Modes: --batch (default): sources --max, the clouds on sensor_cloud_lossless (the SLAM node
#   and the recorder read with it, write() waits for them), GNSS epochs held until the SLAM
#   node published the pose of their time (--follow p3/lidar/pose), so nothing is dropped and
#   the RAIM loop sees LiDAR and GNSS in data-time order. --live [--rate R]: sources paced by
#   the wall clock (several sources in step with --start-at/--data-start), the keep-last
#   sensor_cloud profile; what a busy reader drops is counted (ComponentStatus.dropped).
# Stop: the sources end by themselves; then p3_wait --idle (outputs quiet), SIGINT to every
# node (bounded wait, then SIGTERM/SIGKILL), the recorder last; exit codes and CPU reported.

P3P_DIR="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
source "$P3P_DIR/launcher.sh"

p3p_usage() {
  cat <<'EOF'
run_pipeline.sh --out DIR SOURCE... [options]
sources (one kind, or scans + rinex together):
  --sim SCENARIO.yaml      p3_sim_source (simulates live: ray casting competes for the cores)
  --play RUN.mcap          p3_play of the inputs of a recording (points, raw, ephemeris)
  --scans DIR              p3_scan_source: DIR/*.pcd|*.bin + DIR/times.txt (GPST)
  --rinex OBS,NAV[,NAV]    p3_rinex_source
  --files SIMDIR           p3_sim output: --scans SIMDIR/lidar --rinex SIMDIR/gnss/sim.obs,
                           SIMDIR/gnss/sim.nav, products SIMDIR/gnss/sim.sp3, sim.clk
options:
  --batch | --live         batch (default): --max, lossless clouds, GNSS follows the LiDAR;
                           live: real time (--rate R), sensor profile, drops counted
  --rate R                 live: data seconds per wall second [1]
  --start T --end T        source window (WEEK:TOW, GPST)
  --sp3 F --clk F          precise products for p3_gnss_node (else PPP on broadcast)
  --nav-params F[,F]       navigation files whose headers give the ionosphere coefficients
  --spp-profile P          auto|urban|open for p3_gnss_node [auto]
  --raim R                 p3_gnss_node RAIM: aided (default; falls back to classic without
                           X_F) | classic | off
  --lever-arm X,Y,Z        GNSS antenna in the LiDAR frame [m], prior for p3_fusion_node
environment: P3_LIDAR_COV (hessian = Censi | svd = Algorithm 1), P3_SYS, P3_ELMASK,
  P3_FOLLOW_LAG (batch: GNSS epoch t waits for the pose stamped t - LAG; default one sweep
  period), P3_SCAN_AHEAD (batch: sweeps at most this far ahead of the poses [0.4 s]),
  P3_PARTICIPANT (participant profile; batch default participant_shm; participant_udp where a
  SIGKILLed reader must cost the others nothing, qos/fastdds_profiles.xml), P3_PIPELINE_QUIET
  (idle seconds before the stop [3]), P3_GNSS_EXTRA_ARGS / P3_FUSION_EXTRA_ARGS (more
  p3_gnss_node / p3_fusion_node options)
  --secure DIR             DDS-Security: every component with its identity of the PKI folder
                           DIR (made by make_pki.sh when DIR has no ca.pem; checked with
                           p3_security_check first) and the profiles of qos/secure/
                           (environment: P3_SECURE_DIR)
  --domain N               DDS domain [random 200..229]
  --no-record              no p3_record
  --no-record-clouds       record every topic but p3/lidar/points (the sweeps are files)
  --without NAME[,NAME]    leave components out (lidar_slam_node, gnss_node, fusion_node)
EOF
}

# The processing components: one line each (log name, executable, arguments). A component
# whose executable is not built is skipped with a note. The fusion node (issue 10) is the
# third line: it subscribes p3/gnss/spp, p3/gnss/ppp, p3/lidar/relative_pose, p3/lidar/pose
# and publishes p3/fusion/state, p3/fusion/T_map_enu and p3/gnss/aiding (X_F).
p3p_components() {
  p3p_component lidar_slam_node p3_lidar_slam_node --covariance "${P3_LIDAR_COV:-hessian}" \
    --points-profile "$P3P_CLOUD_PROFILE"
  p3p_component gnss_node p3_gnss_node "${P3P_GNSS_ARGS[@]}" ${P3_GNSS_EXTRA_ARGS:-}
  p3p_component fusion_node p3_fusion_node "${P3P_FUSION_ARGS[@]}" ${P3_FUSION_EXTRA_ARGS:-}
}

p3p_component() {
  local name="$1" exe="$2"
  shift 2
  if [ ! -x "$P3_BIN/$exe" ]; then
    echo "  $exe: not built, skipped"
    return 0
  fi
  if [[ ",$P3P_WITHOUT," == *",$name,"* ]]; then
    echo "  $name: left out (--without)"
    return 0
  fi
  p3l_spawn "$name" "$P3P_LOGS/$name.log" "$P3_BIN/$exe" "${P3P_DDS[@]}" "$@"
  P3P_STARTED+=("$exe")
}

# DDS-Security for every process of the pipeline: the PKI folder (made when absent), checked
# for each identity the pipeline may start, exported as P3_SECURITY_DIR (p3::dds::Participant
# reads it).
p3p_secure() {
  local dir="$1"
  if [ ! -f "$dir/ca.pem" ]; then
    "$P3P_DIR/../make_pki.sh" "$dir" >/dev/null || return 1
  fi
  dir="$(cd "$dir" && pwd)"
  local ids=(p3_record p3_wait p3_sim_source p3_play p3_scan_source p3_rinex_source
    p3_lidar_slam_node p3_gnss_node p3_fusion_node)
  if ! "$P3_BIN/p3_security_check" "$dir" "${ids[@]}" >"$P3P_LOGS/security_check.log" 2>&1; then
    echo "run_pipeline: DDS-Security files in $dir are not usable:" >&2
    grep -v ': ok$' "$P3P_LOGS/security_check.log" >&2
    return 1
  fi
  export P3_SECURITY_DIR="$dir"
  echo "  DDS-Security: identities of $dir, profiles of qos/secure/"
}

# First sweep time (GPST seconds) of a scan folder, from its times.txt.
p3p_first_sweep() { awk '!/^#/ && NF >= 2 {print $2; exit}' "$1/times.txt" 2>/dev/null; }

# Mean sweep period [s] of a scan folder (times.txt), 0.1 when it has fewer than two sweeps.
p3p_sweep_period() {
  awk '!/^#/ && NF >= 2 {if (!n++) a = $2; b = $2} END {printf "%.3f", (n > 1 ? (b - a) / (n - 1) : 0.1)}' \
    "$1/times.txt" 2>/dev/null || echo 0.1
}

# GPST seconds -> WEEK:TOW.
p3p_week_tow() { awk -v s="$1" 'BEGIN {w = int(s / 604800); printf "%d:%.3f", w, s - w * 604800}'; }

p3_pipeline() {
  local out="" domain="" mode=batch rate=1 sim="" play="" scans="" rinex="" start="" end=""
  local sp3="" clk="" nav_params="" spp_profile=auto raim=aided lever="" record=1
  local quiet="${P3_PIPELINE_QUIET:-3}" record_exclude=() secure="${P3_SECURE_DIR:-}"
  P3P_WITHOUT=""

  while (($#)); do
    case "$1" in
      --out) out="$2"; shift 2 ;;
      --sim) sim="$2"; shift 2 ;;
      --play) play="$2"; shift 2 ;;
      --scans) scans="$2"; shift 2 ;;
      --rinex) rinex="$2"; shift 2 ;;
      --files)
        scans="$2/lidar"; rinex="$2/gnss/sim.obs,$2/gnss/sim.nav"; nav_params="$2/gnss/sim.nav"
        [ -f "$2/gnss/sim.sp3" ] && sp3="$2/gnss/sim.sp3"
        [ -f "$2/gnss/sim.clk" ] && clk="$2/gnss/sim.clk"
        shift 2 ;;
      --batch) mode=batch; shift ;;
      --live) mode=live; shift ;;
      --rate) rate="$2"; shift 2 ;;
      --start) start="$2"; shift 2 ;;
      --end) end="$2"; shift 2 ;;
      --sp3) sp3="$2"; shift 2 ;;
      --clk) clk="$2"; shift 2 ;;
      --nav-params) nav_params="$2"; shift 2 ;;
      --spp-profile) spp_profile="$2"; shift 2 ;;
      --raim) raim="$2"; shift 2 ;;
      --lever-arm) lever="$2"; shift 2 ;;
      --domain) domain="$2"; shift 2 ;;
      --secure) secure="$2"; shift 2 ;;
      --no-record) record=0; shift ;;
      --no-record-clouds) record_exclude=(--exclude p3/lidar/points); shift ;;
      --without) P3P_WITHOUT="$2"; shift 2 ;;
      -h | --help) p3p_usage; return 0 ;;
      *) echo "run_pipeline: unknown argument $1" >&2; p3p_usage >&2; return 2 ;;
    esac
  done
  if [ -z "$out" ] || [ -z "$sim$play$scans$rinex" ]; then
    p3p_usage >&2
    return 2
  fi
  if [ -n "$sim" ] && [ -n "$play$scans$rinex" ] || [ -n "$play" ] && [ -n "$scans$rinex" ]; then
    echo "run_pipeline: --sim, --play and --scans/--rinex are exclusive" >&2
    return 2
  fi
  mkdir -p "$out/logs"
  P3P_LOGS="$out/logs"
  domain="${domain:-$(((RANDOM % 30) + 200))}"
  # Batch: every process on this host, shared memory only with whole (unfragmented) 1.4 MB
  # clouds (participant_shm); live: shared memory + UDP (remote viewers, the Cyclone peer).
  # DDS-Security: UDP only (secured participants drop shared memory, the workaround of the
  # Fast DDS 2.9 discovery race in components/component_base/include/p3/dds/spdp_serial.h).
  local participant="${P3_PARTICIPANT:-}"
  if [ -z "$participant" ] && [ "$mode" = batch ]; then
    participant=participant_shm
    [ -n "$secure" ] && participant=participant_udp
  fi
  P3P_DDS=(--domain "$domain" --log-level info)
  [ -n "$participant" ] && P3P_DDS+=(--profile "$participant")
  if [ -n "$secure" ]; then
    p3p_secure "$secure" || return 1
    P3P_DDS+=(--qos "$P3P_DIR/../../qos/secure/fastdds_profiles.xml")
  fi
  P3P_STARTED=()
  local lidar_in=0 gnss_in=0 rec_n=$record
  [ -n "$sim$play$scans" ] && lidar_in=1
  [ -n "$sim$play$rinex" ] && gnss_in=1
  local src_mode=(--max) follow=() scan_follow=()
  P3P_CLOUD_PROFILE=sensor_cloud_lossless
  if [ "$mode" = live ]; then
    src_mode=(--rate "$rate")
    P3P_CLOUD_PROFILE=sensor_cloud
  elif ((lidar_in)); then
    # A GNSS epoch t goes out once the pose of the sweep covering t (stamped at its start, one
    # period earlier at most) is out: what a live system has at t, plus its latency.
    local lag="${P3_FOLLOW_LAG:-}"
    [ -z "$lag" ] && [ -n "$scans" ] && lag=$(p3p_sweep_period "$scans")
    follow=(--follow "p3/lidar/pose:${lag:-0.1}")
    # The scan source stays at most 0.4 s (4 sweeps) of data ahead of the SLAM node's poses,
    # so its lossless history (8 clouds) never fills: no refused and re-sent clouds.
    scan_follow=(--follow "p3/lidar/pose:${P3_SCAN_AHEAD:-0.4}")
  fi
  P3P_GNSS_ARGS=(--mode ppp-kinematic --raim "$raim" --sys "${P3_SYS:-G,C}"
    --elmask "${P3_ELMASK:-10}" --spp-profile "$spp_profile"
    --timing "$P3P_LOGS/gnss_node_timing.csv")
  [ -n "$sp3" ] && P3P_GNSS_ARGS+=(--sp3 "$sp3")
  [ -n "$clk" ] && P3P_GNSS_ARGS+=(--clk "$clk")
  [ -n "$nav_params" ] && P3P_GNSS_ARGS+=(--nav-params "$nav_params")
  P3P_FUSION_ARGS=()
  [ -n "$lever" ] && P3P_FUSION_ARGS+=(--lever-arm "$lever")

  trap p3l_stop_all EXIT
  echo "  domain $domain, $mode mode, clouds on $P3P_CLOUD_PROFILE, logs in $P3P_LOGS"
  if ((record)); then
    p3l_spawn record "$P3P_LOGS/record.log" "$P3_BIN/p3_record" "${P3P_DDS[@]}" \
      --output "$out/run.mcap" --profile-override "p3/lidar/points=$P3P_CLOUD_PROFILE" \
      "${record_exclude[@]}"
  fi
  p3p_components
  # Every node up (its first ComponentStatus seen) before any source starts.
  local ready
  ready=$(IFS=,; echo "${P3P_STARTED[*]}")
  if ! "$P3_BIN/p3_wait" "${P3P_DDS[@]}" --ready "$ready" --timeout 60 >"$P3P_LOGS/wait_ready.log" 2>&1; then
    cat "$P3P_LOGS/wait_ready.log" >&2
    p3l_report
    return 1
  fi
  sed 's/^/  /' "$P3P_LOGS/wait_ready.log"

  # Sources. Readers to wait for: the node of the topic plus the recorder.
  local readers=$((1 + rec_n)) t_data0="" sources=()
  local cloud_readers=$readers  # the SLAM node (+ the recorder unless it skips the clouds)
  ((${#record_exclude[@]})) && cloud_readers=1
  local window=()
  [ -n "$start" ] && window+=(--start "$start")
  [ -n "$end" ] && window+=(--end "$end")
  local sync=()
  if [ "$mode" = live ]; then  # several sources on one wall clock
    t_data0="${start:-}"
    [ -z "$t_data0" ] && [ -n "$scans" ] && t_data0=$(p3p_week_tow "$(p3p_first_sweep "$scans")")
    [ -n "$t_data0" ] && sync=(--start-at "$(awk -v n="$(p3l_now)" 'BEGIN {printf "%.3f", n + 3}')" \
      --data-start "$t_data0")
  fi
  # The participants the sources wait for by name (a timeout names the missing one): the
  # started nodes that read a source topic, and the recorder.
  local names=() exe
  ((record)) && names+=(p3_record)
  for exe in "${P3P_STARTED[@]}"; do
    case "$exe" in p3_lidar_slam_node | p3_gnss_node) names+=("$exe") ;; esac
  done
  local by_name=()
  ((${#names[@]})) && by_name=(--wait-participants "$(IFS=,; echo "${names[*]}")")
  P3P_T_SOURCES=$(p3l_now)
  if [ -n "$sim" ]; then
    p3l_spawn sim_source "$P3P_LOGS/sim_source.log" "$P3_BIN/p3_sim_source" "${P3P_DDS[@]}" \
      "$sim" "${src_mode[@]}" --cloud-profile "$P3P_CLOUD_PROFILE" "${follow[@]}" \
      --wait-readers "$rec_n" --wait-topic-readers \
      "p3/lidar/points=$cloud_readers,p3/gnss/raw=$readers,p3/gnss/ephemeris=$readers" \
      "${by_name[@]}" --data-dir "${P3_SHARED_DATA_DIR:-}" --no-progress
    sources+=(sim_source)
  fi
  if [ -n "$play" ]; then
    p3l_spawn play "$P3P_LOGS/play.log" "$P3_BIN/p3_play" "${P3P_DDS[@]}" "$play" \
      "${src_mode[@]}" --topics p3/lidar/points,p3/gnss/raw,p3/gnss/ephemeris \
      --profile-override "p3/lidar/points=$P3P_CLOUD_PROFILE" "${follow[@]}" \
      --readers "$cloud_readers" --wait-readers 30 "${by_name[@]}" --no-progress
    sources+=(play)
  fi
  if [ -n "$scans" ]; then
    p3l_spawn scan_source "$P3P_LOGS/scan_source.log" "$P3_BIN/p3_scan_source" \
      "${P3P_DDS[@]}" "$scans" "${src_mode[@]}" --cloud-profile "$P3P_CLOUD_PROFILE" \
      "${scan_follow[@]}" \
      --wait-readers "$cloud_readers" "${window[@]}" "${sync[@]}" --no-progress
    sources+=(scan_source)
  fi
  if [ -n "$rinex" ]; then
    local rinex_files
    IFS=, read -r -a rinex_files <<<"$rinex"
    p3l_spawn rinex_source "$P3P_LOGS/rinex_source.log" "$P3_BIN/p3_rinex_source" \
      "${P3P_DDS[@]}" "${rinex_files[@]}" "${src_mode[@]}" "${follow[@]}" \
      --wait-readers "$readers" "${window[@]}" "${sync[@]}" --no-progress
    sources+=(rinex_source)
  fi
  p3l_wait_exit "${sources[@]}"
  P3P_T_SOURCES_DONE=$(p3l_now)
  "$P3_BIN/p3_wait" "${P3P_DDS[@]}" --idle "$quiet" --timeout 600 >"$P3P_LOGS/wait_idle.log" 2>&1 ||
    echo "  the outputs did not go quiet within 600 s: stopping anyway" >&2
  sed "s/^/  /" "$P3P_LOGS/wait_idle.log"
  # The last output came `quiet` seconds before the idle verdict.
  P3P_T_LAST_OUTPUT=$(awk -v n="$(p3l_now)" -v q="$quiet" 'BEGIN {printf "%.3f", n - q}')
  local n
  for n in lidar_slam_node gnss_node fusion_node; do p3l_stop "$n" 20; done
  p3l_stop record 20
  trap - EXIT
  p3l_report
  if p3l_failed; then
    echo "  a component failed (exit codes above; see its log)" >&2
    return 1
  fi
  return 0
}
