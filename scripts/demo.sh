#!/usr/bin/env bash
# The main job: set-up, build, then cull a generated city and write a visualisation PNG.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/setup.sh
bash scripts/build.sh build/release
./build/release/bin/cullkit demo --out demo.png "$@"
