#!/usr/bin/env bash
# Installs every build and run dependency of Terrell on Debian 12 (bookworm) with apt-get.
# Idempotent: packages already present are left as they are. Needs root (or sudo).
# TERRELL_SETUP_TESTS=0: without what only the tests need (see below).
#
# Mesa comes from bookworm-backports (25.0.7) unless TERRELL_MESA=bookworm asks for bookworm's
# own 22.3.6, whose llvmpipe has a rare crash under concurrent load (docs/known-problems.md);
# scripts/mesa-apt.sh writes the apt source and pins. The last line says which Mesa is installed.
set -euo pipefail
cd "$(dirname "$0")"

packages=(
  # toolchain
  g++ cmake ninja-build pkg-config
  # headless OpenGL: EGL + Mesa llvmpipe, and OSMesa (optional backend, removed in Mesa 25.1)
  libegl-dev libgl-dev libopengl-dev libegl1 libegl-mesa0 libgl1-mesa-dri libosmesa6 libosmesa6-dev
  # libraries
  libglm-dev libtinygltf-dev nlohmann-json3-dev libstb-dev libopenimageio-dev
  libcivetweb-dev prometheus-cpp-dev libssl-dev libcli11-dev
  # data: the CIE 1931 colour-matching tables (built into the Doppler colour model)
  colord-data
  # the README's curl example
  curl
)
# What the tests need (TERRELL_SETUP_TESTS=0 leaves it out: the image's build stage, which
# builds no tests): GoogleTest, zlib (the PNG tests read row filters), clang and its runtime
# (the sanitized tree and the libFuzzer targets), python3 (the layering check) with venv
# (schemathesis), and the viewer's browser test: headless Chromium, its driver and Selenium for
# Debian's python3 (TERRELL_SETUP_BROWSER=0 leaves those three out alone).
if [ "${TERRELL_SETUP_TESTS:-1}" != 0 ]; then
  packages+=(libgtest-dev libgmock-dev zlib1g-dev clang libclang-rt-14-dev python3 python3-venv)
  if [ "${TERRELL_SETUP_BROWSER:-1}" != 0 ]; then
    packages+=(chromium chromium-driver python3-selenium)
  fi
fi

# Mesa's packages here, whose version must be the one the pins choose.
mesa_packages=(libegl-mesa0 libgl1-mesa-dri libosmesa6 libosmesa6-dev)

sudo=""
if [ "$(id -u)" -ne 0 ]; then
  command -v sudo >/dev/null || { echo "setup: run as root or install sudo" >&2; exit 1; }
  sudo="sudo"
fi
export DEBIAN_FRONTEND=noninteractive
mesa="${TERRELL_MESA:-backports}"
updated=""
if [ "$($sudo env TERRELL_MESA="$mesa" ./mesa-apt.sh)" = changed ]; then
  echo "setup: apt now takes Mesa from $mesa (scripts/mesa-apt.sh); updating the package lists"
  $sudo apt-get update -qq
  updated=1
fi

installed_version() { dpkg-query -W -f='${Version}' "$1" 2>/dev/null || true; }
candidate_version() { apt-cache policy "$1" 2>/dev/null | sed -n 's/^ *Candidate: *//p'; }

missing=()
for p in "${packages[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
for p in "${mesa_packages[@]}"; do
  have=$(installed_version "$p")
  if [ -n "$have" ] && [ "$have" != "$(candidate_version "$p")" ]; then missing+=("$p"); fi
done
if [ ${#missing[@]} -eq 0 ]; then
  echo "setup: all ${#packages[@]} packages present"
else
  echo "setup: installing ${missing[*]}"
  echo "setup: (on a fresh machine apt fetches and installs about 300 packages: a few minutes)"
  [ -n "$updated" ] || $sudo apt-get update -qq
  # --allow-downgrades: going back to bookworm's Mesa (TERRELL_MESA=bookworm) is a downgrade.
  install=(apt-get install -y -q --no-install-recommends --allow-downgrades "${missing[@]}")
  if [ -z "$sudo" ]; then
    # apt's machine-readable status (APT::Status-Fd, fd 3) as a line per 10 %; its usual output
    # goes to a log, shown if the install fails.
    log=$(mktemp)
    if ! "${install[@]}" -o APT::Status-Fd=3 3>&1 >"$log" 2>&1 | awk -F: '
        /^(dlstatus|pmstatus):/ {
          step = ($1 == "dlstatus") ? "downloading" : "installing"
          p = int($3 / 10) * 10
          if (!((step, p) in seen)) { seen[step, p] = 1; printf "setup: %s %d %%\n", step, p; fflush() }
        }'; then
      cat "$log" >&2
      rm -f "$log"
      exit 1
    fi
    rm -f "$log"
  else
    $sudo "${install[@]}"  # sudo closes fd 3: apt's own output is the progress
  fi
fi
echo "setup: Mesa $(installed_version libgl1-mesa-dri) installed (TERRELL_MESA=$mesa;" \
  "the other choice: TERRELL_MESA=$([ "$mesa" = bookworm ] && echo backports || echo bookworm))"
