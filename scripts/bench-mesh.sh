#!/usr/bin/env bash
# Benchmark: a 100^3 = 1e6-cell blockMesh cube, generated and written, then read, geometry and
# checks computed, by Debian's OpenFOAM (blockMesh, checkMesh) and by coarsefoam (mesh, check), in
# the same run on the same machine. Prints wall times and ratios. Usage: scripts/bench-mesh.sh [N]
set -euo pipefail
n=${1:-100}
root=$(cd "$(dirname "$0")/.." && pwd)
cargo build --release --manifest-path "$root/Cargo.toml" >/dev/null 2>&1
cf="$root/target/release/coarsefoam"
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
mk() {
    mkdir -p "$1/system"
    cat > "$1/system/controlDict" <<CD
FoamFile { version 2.0; format ascii; class dictionary; object controlDict; }
application blockMesh; startFrom startTime; startTime 0; stopAt endTime; endTime 1; deltaT 1;
writeControl timeStep; writeInterval 1; writeFormat ascii; writePrecision 6; timeFormat general;
CD
    cat > "$1/system/blockMeshDict" <<BM
FoamFile { version 2.0; format ascii; class dictionary; object blockMeshDict; }
scale 1;
vertices ((0 0 0) (1 0 0) (1 1 0) (0 1 0) (0 0 1) (1 0 1) (1 1 1) (0 1 1));
blocks (hex (0 1 2 3 4 5 6 7) ($n $n $n) simpleGrading (1 2 0.5));
edges ();
boundary ( walls { type wall; faces ((0 4 7 3) (2 6 5 1) (1 5 4 0) (3 7 6 2) (0 3 2 1) (4 5 6 7)); } );
BM
}
mk "$work/of"; mk "$work/cf"
set +eu; source /usr/share/openfoam/etc/bashrc >/dev/null 2>&1; set -eu
t() { local s=$(date +%s.%N); "$@" >/dev/null 2>&1; local e=$(date +%s.%N); echo "$e - $s" | bc; }
of_mesh=$(cd "$work/of" && t blockMesh)
of_check=$(cd "$work/of" && t checkMesh)
cf_mesh=$(t "$cf" mesh "$work/cf")
cf_check=$(t "$cf" check "$work/cf")
cells=$((n*n*n))
printf 'mesh: %d cells (%d^3, graded), ASCII files\n' "$cells" "$n"
printf '%-28s %10s %10s %8s\n' step OpenFOAM coarsefoam ratio
printf '%-28s %9.2fs %9.2fs %7.1fx\n' "generate + write" "$of_mesh" "$cf_mesh" "$(echo "$of_mesh / $cf_mesh" | bc -l)"
printf '%-28s %9.2fs %9.2fs %7.1fx\n' "read + geometry + check" "$of_check" "$cf_check" "$(echo "$of_check / $cf_check" | bc -l)"
body() { "$cf" parse "$1" | sed '1,/^\/\/ \* \*/d'; }
for f in points faces owner neighbour boundary; do
    if cmp -s <(body "$work/of/constant/polyMesh/$f") <(body "$work/cf/constant/polyMesh/$f"); then
        echo "$f: identical to blockMesh's (parsed and re-written)"
    else
        echo "$f: DIFFERS from blockMesh's"
    fi
done
