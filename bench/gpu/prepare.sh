#!/usr/bin/env bash
# Packs what bench/gpu/run.sh needs on the GPU machine into .device/bundle.tar.xz (built
# binaries with their libraries, scenes, the FEM bench meshes and the placement scene), so that
# one device call (carry [".device", "launch/meshes"]) runs the whole GPU check.
# usage: bench/gpu/prepare.sh [BUILD_DIR (default build/release, CUDA on)]
#   BEFORE=DIR: also packs DIR/bin's bench_sph and bench_sph_contact (another build, e.g. of a
#   tag) as bundle/before/, for a before-and-after comparison in one call (run.sh's before-after)
set -euo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")/../.."
build=${1:-build/release}
[ -f "$build/CMakeCache.txt" ] || { echo "prepare.sh: $build is not configured: ./tools/build release first" >&2; exit 2; }
grep -q '^CMAKE_CUDA_FLAGS_RELEASE' "$build/CMakeCache.txt" || { echo "prepare.sh: $build was configured without CUDA" >&2; exit 2; }
cmake --build "$build" -j2 >/dev/null
grep -qx '/bundle/' .git/info/exclude 2>/dev/null || echo '/bundle/' >> .git/info/exclude
python3 launch/make_meshes.py >/dev/null
python3 bench/placement/placement.py --prepare-only >/dev/null 2>&1
rm -rf bundle .device/bundle.tar.xz && mkdir -p .device
../shared/tools/device-bundle "$build" bundle launch/scenes >/dev/null
cp -r runs/placement-scenes bundle/
# The kernel tracer (run.sh's trace section) and the CUPTI it needs.
if [ -f "$build/lib/libcosim_kernel_trace.so" ]; then
  cp "$build/lib/libcosim_kernel_trace.so" bundle/lib/
  cp -L "$(ldd "$build/lib/libcosim_kernel_trace.so" | awk '/libcupti/ {print $3}')" bundle/lib/
fi
"$build/bin/fem_bench" --generate-only --mesh-cache bundle/m --refinements 1 >/dev/null
# The cutting scene's tool mesh (fem_solver --check meshes it into the cache; no gmsh there).
COSIM_MESH_CACHE=bundle/m "$build/bin/fem_solver" --scene launch/scenes/cutting_ti6al4v.toml --check >/dev/null
# Left out to stay under the 64 MiB a call carries (CPU-only or host-side programs).
(cd bundle/bin && rm -f fenicsx_partner coupling_keygen protocol_fuzz_decoder bench_primitives \
   protocol_tests fem_partner_tests bench_contact && strip --strip-unneeded ./*)
if [ -n "${BEFORE:-}" ]; then
  mkdir -p bundle/before
  cp "$BEFORE/bin/bench_sph" "$BEFORE/bin/bench_sph_contact" bundle/before/
  strip --strip-unneeded bundle/before/*
fi
cp bench/gpu/run.sh .device/run.sh
tar -cf - bundle | xz -T0 -6 > .device/bundle.tar.xz
du -h .device/bundle.tar.xz | awk '{print "prepare.sh: .device/bundle.tar.xz is " $1}'
