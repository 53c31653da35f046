#!/bin/bash
# Distributed solve scaling (README, "Distributed solve (MPI)"): seconds per Gauss–Newton
# iteration of ivory_solve in one process (all cores as threads) and under mpirun with 1 process
# per core, on a synthetic incisor capture; and the bytes the first process receives per
# iteration against the parameter count (incisor and 14-tooth jaw); and one large photo, whole
# and in chunks of tiles shared out over the processes.
# Usage: bench/mpi_scaling.sh [BUILD_DIR] (default: build). Prints one line per measurement.
set -euo pipefail
build="${1:-build}"
cores="$(nproc)"
if [ "$(id -u)" -eq 0 ]; then
  export OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1
fi
work="$(mktemp -d)"
trap 'rm -rf "$work"' EXIT
synth() {
  "$build/data/ivory_synth" --out="$work/$1" "${@:2}" > "$work/$1.log" 2>&1 ||
    { cat "$work/$1.log" >&2; exit 1; }
}
# seconds per iteration from convergence.csv: the step rows after the first (whose time also
# holds the Gauss–Newton matrix), the final evaluation row left out.
per_iteration() {
  awk -F, 'NR > 1 { t[n++] = $2 } END { printf "%.3f", (t[n - 2] - t[0]) / (n - 2) }' "$1"
}
solve_args=(--optimizer=gauss_newton --spp=4 --hessian_spp=4 --max_depth=8
  --checkpoint_every=1000 --progress=false --compare=false --report=false)

# ---- Time per iteration: 8 photos of 64x48 (2 cameras x 4 lights), 15 iterations (shorter runs
# of ~0.3 s iterations gave unstable figures), 1 process x cores threads vs cores processes.
synth incisor --cameras=2 --lights=4 --width=64 --height=48 --spp=4 --max_depth=8
iterations=15
"$build/solver/ivory_solve" --scene="$work/incisor/scene.json" --out="$work/one" \
  --iterations=$iterations --threads="$cores" "${solve_args[@]}" > "$work/one.log" 2>&1
one="$(per_iteration "$work/one/convergence.csv")"
# The scaling of the processes themselves (issue 20's goal: 2 processes >= 1.8x one), against
# one process of one thread.
"$build/solver/ivory_solve" --scene="$work/incisor/scene.json" --out="$work/single" \
  --iterations=$iterations --threads=1 "${solve_args[@]}" > "$work/single.log" 2>&1
single="$(per_iteration "$work/single/convergence.csv")"
mpirun --oversubscribe -np "$cores" "$build/solver/ivory_solve" \
  --scene="$work/incisor/scene.json" --out="$work/many" --iterations=$iterations \
  "${solve_args[@]}" > "$work/many.log" 2>&1
many="$(per_iteration "$work/many/convergence.csv")"
cmp -s "$work/one/fit.json" "$work/many/fit.json" && same=yes || same=NO
echo "incisor, 8 photos 64x48, spp 4, max_depth 8: 1 process x $cores threads $one s/it;" \
  "$cores processes x 1 thread $many s/it; speed-up $(awk "BEGIN{printf \"%.2f\", $one/$many}");" \
  "fit.json identical: $same"
echo "incisor: 1 process x 1 thread $single s/it; $cores processes x 1 thread: speed-up" \
  "$(awk "BEGIN{printf \"%.2f\", $single/$many}") over one process of one thread"
grep -o "received .*" "$work/many.log" | sed 's/^/incisor: /'

# ---- Fewer photos than processes: one photo of 256x192 (192 tiles). Whole photos
# (--chunk_tiles=0) keep one process busy; chunks of 16 tiles (12 items) share it out.
synth large --cameras=1 --lights=1 --width=256 --height=192 --spp=4 --max_depth=8
large_args=(--scene="$work/large/scene.json" --iterations=6 --threads=1 "${solve_args[@]}")
for chunks in 0 16; do
  "$build/solver/ivory_solve" "${large_args[@]}" --out="$work/large1_$chunks" \
    --chunk_tiles=$chunks > "$work/large1_$chunks.log" 2>&1
  mpirun --oversubscribe -np "$cores" "$build/solver/ivory_solve" "${large_args[@]}" \
    --out="$work/largeN_$chunks" --chunk_tiles=$chunks > "$work/largeN_$chunks.log" 2>&1
  a="$(per_iteration "$work/large1_$chunks/convergence.csv")"
  b="$(per_iteration "$work/largeN_$chunks/convergence.csv")"
  cmp -s "$work/large1_$chunks/fit.json" "$work/largeN_$chunks/fit.json" && same=yes || same=NO
  echo "one photo 256x192, --chunk_tiles=$chunks: 1 process x 1 thread $a s/it; $cores" \
    "processes x 1 thread $b s/it; speed-up $(awk "BEGIN{printf \"%.2f\", $a/$b}");" \
    "fit.json identical: $same"
done

# ---- Communication against the parameter count: the 14-tooth jaw, small photos.
synth jaw --teeth=14 --cameras=1 --lights=4 --width=32 --height=24 --spp=1 --max_depth=4 \
  --tooth_rings=12 --tooth_segments=16
mpirun --oversubscribe -np "$cores" "$build/solver/ivory_solve" --scene="$work/jaw/scene.json" \
  --out="$work/jaw_fit" --iterations=2 --spp=1 --hessian_spp=1 --max_depth=4 \
  --checkpoint_every=1000 \
  --progress=false --compare=false --report=false > "$work/jaw.log" 2>&1
grep -o "received .*" "$work/jaw.log" | sed 's/^/jaw, 4 photos: /'
