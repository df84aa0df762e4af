#!/usr/bin/env bash
# Installs exactly the Debian 12 packages P3-LOAM needs. Idempotent: quiet and fast (one
# dpkg query) when everything is present. Also installs the npm packages of the MCAP check.
set -euo pipefail
here="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
root="$(cd "$here/.." && pwd)"

packages=(
  build-essential cmake ninja-build ccache pkg-config git
  libfastrtps-dev fastddsgen fastdds-tools        # Fast DDS 2.9, its IDL generator, tools
  cyclonedds-dev cyclonedds-tools                 # Cyclone DDS 0.10 and idlc (interop peer)
  libeigen3-dev libceres-dev libpcl-dev           # algebra, LM solver, point clouds
  libnanoflann-dev                                # KD-tree of the LiDAR local map
  libgtest-dev libgmock-dev libbenchmark-dev      # tests and benchmarks
  libyaml-cpp-dev nlohmann-json3-dev              # scenario and config files
  libtinyxml2-dev                                 # QoS XML value checks (also a Fast DDS dep)
  rtklib                                          # reference SPP/PPP (compared, not linked)
  gnuplot-nox                                     # evaluation plots
  zlib1g-dev                                      # PNG checks of eval plots (p3_eval)
  librosbag-storage-dev libroscpp-core-dev        # ROS 1 bag reader of p3_bag_import (no ROS runtime)
  python3-rosbag python3-sensor-msgs python3-std-msgs  # the bag writer of its test
  libzstd-dev liblz4-dev                          # MCAP chunk compression (p3_mcap)
  clang libclang-rt-14-dev                        # libFuzzer + ASan/UBSan runtimes (tests/fuzz)
  time                                            # CPU seconds of a fuzz run (run_fuzz.sh)
  openssl libssl-dev                              # DDS-Security PKI (make_pki.sh) and its check
)

missing=()
for p in "${packages[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
# Node.js and npm (for the @mcap/core reader test) may come from outside Debian's archive.
command -v node >/dev/null 2>&1 || missing+=(nodejs)
command -v npm >/dev/null 2>&1 || missing+=(npm)
if ((${#missing[@]})); then
  echo "[install] installing: ${missing[*]}"
  if [ "$(id -u)" -ne 0 ]; then SUDO=sudo; else SUDO=; fi
  export DEBIAN_FRONTEND=noninteractive
  $SUDO apt-get update -qq
  $SUDO apt-get install -y -qq --no-install-recommends "${missing[@]}" >/dev/null
fi

# npm packages for the independent MCAP reader test (tools/mcap_check).
# (again when package.json gained a dependency that node_modules lacks).
npm_missing() {
  (cd "$root/tools/mcap_check" && node -e 'const fs = require("fs"); for (const d of Object.keys(require("./package.json").dependencies)) if (!fs.existsSync("node_modules/" + d + "/package.json")) process.exit(1)' 2>/dev/null) && return 1
  return 0
}
if [ -f "$root/tools/mcap_check/package.json" ] && npm_missing; then
  echo "[install] npm packages for tools/mcap_check"
  (cd "$root/tools/mcap_check" && npm install --no-audit --no-fund --silent)
fi
