#!/usr/bin/env bash
# Installs what RobustLab needs on a Debian machine (only what is missing),
# then configures and builds it. Idempotent; safe to run before every command.
#   scripts/bootstrap.sh [--with-browser]   (--with-browser adds the test-only tools: Debian's chromium for
#                                            the e2e tests, slurm-wlm and munge for the Slurm test)
#   scripts/bootstrap.sh --deps-only        (only the packages: docker/Dockerfile's build stage)
set -euo pipefail
cd "$(dirname "$0")/.."

packages=(build-essential cmake pkg-config python3
  libeigen3-dev libbullet-dev libbullet-extras-dev liburdfdom-dev liborocos-kdl-dev
  libboost-dev libboost-system-dev nlohmann-json3-dev libsqlite3-dev sqlite3 libzstd-dev
  libgtest-dev libgmock-dev libbenchmark-dev libcli11-dev libspdlog-dev libnlopt-cxx-dev nodejs python3)
# Test-only: the browser for the e2e tests; Slurm and MUNGE for the single-node Slurm test of studies.
if [[ "${1:-}" == "--with-browser" ]]; then packages+=(chromium munge slurm-wlm); fi

missing=()
for p in "${packages[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if ((${#missing[@]})); then
  echo "bootstrap: installing ${missing[*]}"
  SUDO=""
  if [[ $(id -u) -ne 0 ]]; then SUDO="sudo"; fi
  $SUDO apt-get update -qq
  DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -qq --no-install-recommends "${missing[@]}" >/dev/null
fi
if ! command -v npm >/dev/null; then
  SUDO=""
  if [[ $(id -u) -ne 0 ]]; then SUDO="sudo"; fi
  $SUDO apt-get update -qq && DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -qq npm >/dev/null
fi
if [[ "${1:-}" == "--deps-only" ]]; then exit 0; fi

# The dashboard (web/): npm packages from the lock file, then the static build.
if [[ -f web/package.json ]]; then
  if [[ ! -d web/node_modules ]] || [[ web/package-lock.json -nt web/node_modules/.package-lock.json ]]; then
    (cd web && npm ci --no-audit --no-fund --loglevel=error)
  fi
  (cd web && npm run --silent build)
fi

cmake -S . -B build -DCMAKE_BUILD_TYPE=Release >/dev/null
cmake --build build -j"$(nproc)"
