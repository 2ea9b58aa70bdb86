#!/usr/bin/env bash
# Installs the Debian packages stylefill needs to build and test. Idempotent:
# packages already present are skipped, and apt-get runs only when one is missing.
# --clang adds what scripts/fuzz.sh and make tsan need (clang, libFuzzer, LLVM libomp, Archer).
set -euo pipefail
PKGS=(
  build-essential cmake pkg-config
  libfftw3-dev libeigen3-dev libsqlite3-dev sqlite3
  nlohmann-json3-dev doctest-dev libcli11-dev libssl-dev
  python3 python3-jsonschema zlib1g-dev
  chromium chromium-driver
)
if [ "${1:-}" = "--clang" ]; then
  PKGS+=(clang libclang-rt-14-dev libomp-14-dev)
fi
missing=()
for p in "${PKGS[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if [ ${#missing[@]} -eq 0 ]; then
  echo "install-deps: all ${#PKGS[@]} packages present"
  exit 0
fi
SUDO=""
[ "$(id -u)" -ne 0 ] && SUDO="sudo"
echo "install-deps: installing ${missing[*]}"
$SUDO apt-get update -qq
DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -qq --no-install-recommends "${missing[@]}"
