#!/usr/bin/env bash
# Installs the Debian packages stylefill needs to build and test. Idempotent:
# packages already present are skipped, and apt-get runs only when one is missing.
# --clang adds what scripts/fuzz.sh and make tsan need (clang, libFuzzer, LLVM libomp, Archer).
# --slurm adds a single-node Slurm cluster for the Slurm tests (slurmctld, slurmd, the
# client commands, munge); scripts/slurm/cluster-start runs it without systemd. The
# packages' own services are not started (policy-rc.d refuses them during the install).
# Then the test clients: Node.js (Debian's nodejs and npm, unless a node and npm are
# already on PATH) and three.js from npm, pinned by tests/clients/package-lock.json
# (`npm ci`, rerun only when the lock file changed since the last install).
set -euo pipefail
PKGS=(
  build-essential cmake pkg-config
  libsleef-dev libeigen3-dev libsqlite3-dev sqlite3
  nlohmann-json3-dev doctest-dev libcli11-dev libssl-dev
  python3 python3-jsonschema python3-numpy python3-dev pybind11-dev zlib1g-dev
  qemu-user help2man
  chromium chromium-driver
)
slurm=""
for flag in "$@"; do
  case "$flag" in
    --clang) PKGS+=(clang libclang-rt-14-dev libomp-14-dev) ;;
    --slurm) PKGS+=(slurmctld slurmd slurm-client munge); slurm=1 ;;
    *) echo "install-deps: unknown option $flag (--clang, --slurm)" >&2; exit 2 ;;
  esac
done
missing=()
for p in "${PKGS[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
# Node may come from another repository (NodeSource's nodejs bundles npm, and Debian's
# npm package would conflict with it): ask for Debian's only when the command is missing.
command -v node > /dev/null || missing+=(nodejs)
command -v npm > /dev/null || missing+=(npm)
if [ ${#missing[@]} -eq 0 ]; then
  echo "install-deps: all ${#PKGS[@]} packages present, and node and npm"
else
  SUDO=""
  [ "$(id -u)" -ne 0 ] && SUDO="sudo"
  echo "install-deps: installing ${missing[*]}"
  $SUDO apt-get update -qq
  # Package scripts must not start daemons (munge, slurmd) on the build machine: the
  # tests start their own. policy-rc.d exit 101 = "not allowed"; removed afterwards.
  policy=""
  if [ -n "$slurm" ] && [ ! -e /usr/sbin/policy-rc.d ]; then
    printf '#!/bin/sh\nexit 101\n' | $SUDO tee /usr/sbin/policy-rc.d > /dev/null
    $SUDO chmod +x /usr/sbin/policy-rc.d
    policy=1
  fi
  rc=0
  DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -qq --no-install-recommends "${missing[@]}" || rc=$?
  [ -n "$policy" ] && $SUDO rm -f /usr/sbin/policy-rc.d
  [ $rc -eq 0 ] || exit $rc
fi

clients=$(cd "$(dirname "$0")/../tests/clients" && pwd)
stamp=$clients/node_modules/.stylefill-lock
if [ -f "$stamp" ] && cmp -s "$stamp" "$clients/package-lock.json"; then
  echo "install-deps: test clients present ($(node -p "require('$clients/node_modules/three/package.json').version" 2>/dev/null || echo '?') of three)"
else
  echo "install-deps: npm ci in tests/clients"
  (cd "$clients" && npm ci --no-audit --no-fund --loglevel=error)
  cp "$clients/package-lock.json" "$stamp"
fi
