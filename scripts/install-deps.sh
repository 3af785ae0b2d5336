#!/usr/bin/env bash
# Installs everything Stippler needs on a fresh Debian 12 machine (idempotent).
# Usage: scripts/install-deps.sh [--browser] [--bench]   (--browser adds Chromium for the browser
#        tests, --bench adds wrk for tests/bench/server_load.sh)
set -euo pipefail
SUDO=""
[ "$(id -u)" -eq 0 ] || SUDO="sudo"
pkgs=(build-essential cmake ninja-build pkg-config git
      libopenmesh-dev libdraco-dev draco
      libcpp-httplib-dev nlohmann-json3-dev libsqlite3-dev libssl-dev zlib1g-dev
      libpq-dev postgresql-15
      libosmesa6-dev libpng-dev
      libjpeg62-turbo-dev libzip-dev  # textures and .zip uploads (issue 11)
      libcairo2-dev librsvg2-bin poppler-utils
      libtinygltf-dev
      libgtest-dev libgmock-dev libbenchmark-dev
      clang-14 libclang-rt-14-dev lld  # lld: the sanitizer build links with it (scripts/test.sh)
      curl
      libcli11-dev  # the argument parser of stipple, stipple-server, stipple-worker
      clang-tidy)  # the lint stage: ctest clang_tidy (scripts/clang-tidy.sh)
# Node.js: keep a preinstalled one (it ships npm); otherwise Debian's.
command -v npm >/dev/null 2>&1 || pkgs+=(nodejs npm)
for a in "$@"; do
  case "$a" in
    --browser) pkgs+=(chromium) ;;
    --bench) pkgs+=(wrk) ;;  # tests/bench/server_load.sh only
  esac
done
missing=()
for p in "${pkgs[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if [ ${#missing[@]} -gt 0 ]; then
  export DEBIAN_FRONTEND=noninteractive
  $SUDO apt-get update -qq
  $SUDO apt-get install -y -qq --no-install-recommends "${missing[@]}"
fi
