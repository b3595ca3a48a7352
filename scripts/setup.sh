#!/usr/bin/env bash
# Installs cullkit's build dependencies from Debian when any is missing (idempotent; run as root).
set -euo pipefail
# libwebp-dev: animated WebP flythroughs (`--video`, the HTML report); chromium: the headless
# browser that tests the HTML report (about 30 s to install from Debian's mirror).
packages=(cmake g++ make pkg-config libembree-dev libglm-dev libtinygltf-dev nlohmann-json3-dev
  libstb-dev libtbb-dev libgtest-dev googletest libbenchmark-dev libcli11-dev libmeshoptimizer-dev
  libnanoflann-dev clang-14 libclang-rt-14-dev libdraco-dev libwebp-dev
  # Test-time tools: compressed copies of the shared scenes (tests skip without them); chromium
  # loads the HTML report in the tests.
  gltfpack draco chromium)
missing=()
for p in "${packages[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if ((${#missing[@]})); then
  echo "setup: installing ${missing[*]}" >&2
  export DEBIAN_FRONTEND=noninteractive
  apt-get update -q
  apt-get install -y -q --no-install-recommends "${missing[@]}"
fi
