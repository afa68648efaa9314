#!/usr/bin/env bash
# Installs jointrecon's build dependencies from Debian packages, idempotently:
# apt-get runs only when a package is missing. Usage: scripts/setup-deps.sh [--extra]
#   --extra also installs what the browser test of the report needs (chromium).
set -euo pipefail
pkgs=(build-essential cmake ninja-build pkg-config ccache git
      libopencv-dev libeigen3-dev libceres-dev libosmesa6-dev mesa-common-dev
      libbenchmark-dev libgtest-dev libgmock-dev nlohmann-json3-dev python3-matplotlib
      libopencv-contrib-dev libopen3d-dev libbenchmark-tools python3-scipy)
if [[ "${1:-}" == "--extra" ]]; then
  pkgs+=(chromium)
fi
missing=()
for p in "${pkgs[@]}"; do
  if ! dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed"; then
    missing+=("$p")
  fi
done
if ((${#missing[@]} == 0)); then
  echo "setup-deps: all ${#pkgs[@]} packages present" >&2
  exit 0
fi
echo "setup-deps: installing ${missing[*]}" >&2
SUDO=""
if [[ $(id -u) -ne 0 ]]; then SUDO=sudo; fi
export DEBIAN_FRONTEND=noninteractive
$SUDO apt-get update -q
$SUDO apt-get install -y -q --no-install-recommends "${missing[@]}"
