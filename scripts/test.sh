#!/usr/bin/env bash
# The whole test suite: set-up, then build and ctest normally, then again under
# AddressSanitizer + UndefinedBehaviorSanitizer, then the glTF loader fuzzers (JSON documents and
# GLB containers) for about 60 s in all.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/setup.sh
jobs=$(nproc)

echo "== release build and tests"
bash scripts/build.sh build/release -DCULLKIT_BUILD_BENCH=ON
ctest --test-dir build/release --output-on-failure -j "$jobs"

echo "== sanitizer build and tests (address, undefined)"
bash scripts/build.sh build/sanitize -DCULLKIT_SANITIZE=ON -DCULLKIT_BUILD_BENCH=OFF
ctest --test-dir build/sanitize --output-on-failure -j "$jobs"

echo "== fuzzing the glTF loader (libFuzzer, bounded time)"
CXX=clang++-14 CC=clang-14 cmake -S . -B build/fuzz -DCMAKE_BUILD_TYPE=RelWithDebInfo \
  -DCULLKIT_BUILD_FUZZERS=ON -DCULLKIT_BUILD_TESTS=ON -DCULLKIT_BUILD_BENCH=OFF \
  -DCULLKIT_BUILD_TOOLS=OFF -DCULLKIT_WITH_EMBREE=OFF >/dev/null
cmake --build build/fuzz -j "$jobs" --target fuzz_gltf_loader fuzz_glb_container
ctest --test-dir build/fuzz --output-on-failure -R '^fuzz_'
