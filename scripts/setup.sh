#!/usr/bin/env bash
# Installs every build and run dependency of Terrell on Debian 12 (bookworm) with apt-get.
# Idempotent: packages already present are left as they are. Needs root (or sudo).
set -euo pipefail

packages=(
  # toolchain (clang + its runtime only for the libFuzzer targets, scripts/fuzz.sh)
  g++ cmake ninja-build pkg-config clang libclang-rt-14-dev
  # headless OpenGL: EGL + Mesa llvmpipe, and OSMesa (optional backend, removed in Mesa 25.1)
  libegl-dev libgl-dev libopengl-dev libegl1 libegl-mesa0 libgl1-mesa-dri libosmesa6 libosmesa6-dev
  # libraries
  libglm-dev libtinygltf-dev nlohmann-json3-dev libstb-dev libopenimageio-dev
  libcivetweb-dev prometheus-cpp-dev libssl-dev libcli11-dev
  # the README's curl example; tests (python3: the layering check, scripts/check_layers.py)
  curl python3
  libgtest-dev libgmock-dev zlib1g-dev
)

missing=()
for p in "${packages[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if [ ${#missing[@]} -eq 0 ]; then
  echo "setup: all ${#packages[@]} packages present"
  exit 0
fi

sudo=""
if [ "$(id -u)" -ne 0 ]; then
  command -v sudo >/dev/null || { echo "setup: run as root or install sudo" >&2; exit 1; }
  sudo="sudo"
fi
echo "setup: installing ${missing[*]}"
export DEBIAN_FRONTEND=noninteractive
$sudo apt-get update -qq
$sudo apt-get install -y -qq --no-install-recommends "${missing[@]}"
