#!/usr/bin/env bash
# Installs the benchmark peers and the plotting library from Debian (idempotent). Not part of the
# main set-up (scripts/install-deps.sh): only tests/bench/run needs them.
#   python3-open3d      Open3D's Poisson-disk sampling
#   meshlab + xvfb      MeshLab's Poisson-disk filter through meshlabserver (needs a display)
#   python3-matplotlib  the spacing plot
# A package that cannot be installed is reported and skipped; the benchmark skips that peer.
set -uo pipefail
SUDO=""
[ "$(id -u)" -eq 0 ] || SUDO="sudo"
pkgs=(python3-numpy python3-matplotlib python3-open3d meshlab xvfb xauth)
missing=()
for p in "${pkgs[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
[ ${#missing[@]} -eq 0 ] && exit 0
export DEBIAN_FRONTEND=noninteractive
$SUDO apt-get update -qq || echo "install-peers: apt-get update failed" >&2
if ! $SUDO apt-get install -y -qq --no-install-recommends "${missing[@]}"; then
  # One at a time, so one unavailable package does not keep the others out.
  for p in "${missing[@]}"; do
    $SUDO apt-get install -y -qq --no-install-recommends "$p" ||
      echo "install-peers: could not install $p; its contestant will be skipped" >&2
  done
fi
exit 0
