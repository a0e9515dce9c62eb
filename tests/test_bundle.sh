#!/usr/bin/env bash
# scripts/device-bundle: the bundle, copied into an empty folder, runs `devices` and a
# small run on lavapipe with an empty environment, and every library its binaries and the
# validation layer resolve through the launcher's environment is in the bundle, except glibc,
# libstdc++, libm and libgcc.   test_bundle.sh ROOT
set -euo pipefail
root=$1
scratch=$(mktemp -d)
trap 'rm -rf "$scratch"' EXIT
"$root/scripts/device-bundle" "$scratch/made" >/dev/null
mkdir "$scratch/empty"
cp -a "$scratch/made" "$scratch/empty/bundle"
rm -rf "$scratch/made"  # nothing may point back to where it was made
b=$scratch/empty/bundle
size=$(du -sm "$b" | cut -f1)
((size <= 60)) || { echo "bundle: $size MiB > 60" >&2; exit 1; }
env -i "$b/slcbench" devices | grep -q llvmpipe || { echo "bundle: devices does not list lavapipe" >&2; exit 1; }
env -i "$b/slcbench" run --scene cornell-box --backend tiled --resolution 32x24 --rsm 8 --frames 1 \
  --out "$scratch/r.json" >/dev/null
grep -q '"status": "ok"' "$scratch/r.json" || { echo "bundle: the small run failed" >&2; exit 1; }
outside=$(for f in "$b"/bin/* "$b"/lib/* "$b"/layers/*.so; do env -i "$b/run" ldd "$f"; done |
  awk '/=>/ {print $3}' | grep -v "^$b/" | grep -Ev '/(libc|libm|libstdc\+\+|libgcc_s)\.so' | sort -u || true)
[ -z "$outside" ] || { echo "bundle: resolved outside the bundle: $outside" >&2; exit 1; }
echo "bundle: ${size} MiB, devices and a run under env -i, no library from outside"
