#!/usr/bin/env bash
# Installs the Debian packages stylefill needs to build and test. Idempotent:
# packages already present are skipped, and apt-get runs only when one is missing.
# --clang adds what scripts/fuzz.sh and make tsan need (clang, libFuzzer, LLVM libomp, Archer).
# Then the test clients: Node.js (Debian's nodejs and npm, unless a node and npm are
# already on PATH) and three.js from npm, pinned by tests/clients/package-lock.json
# (`npm ci`, rerun only when the lock file changed since the last install).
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
  DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -qq --no-install-recommends "${missing[@]}"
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
