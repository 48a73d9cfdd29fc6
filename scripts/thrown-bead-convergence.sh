#!/usr/bin/env bash
# Error against time step for the thrown bead (the project's first run-time-against-error figure):
# position error at t = 0.3 s for dt = 4e-3, 2e-3, 1e-3, 5e-4 in the default mode and in the v1912
# compatibility mode, with run times. Writes a table to stdout and a plot (PNG) to $1 (default
# thrown-bead-convergence.png). Needs /usr/bin/python3 with matplotlib (Debian python3-matplotlib,
# pulled in by paraview) for the plot.
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
out=${1:-thrown-bead-convergence.png}
cargo build --release --manifest-path "$root/Cargo.toml" >/dev/null 2>&1
cf="$root/target/release/coarsefoam"
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
cp -r "$root/foam-cases/thrown-bead" "$work/base"
"$cf" mesh "$work/base" >/dev/null
table="$work/table.txt"
printf '%-8s %-8s %-14s %-10s\n' mode dt error_m seconds | tee "$table"
for mode in default v1912; do
    for dt in 4e-3 2e-3 1e-3 5e-4; do
        c="$work/$mode-$dt"
        cp -r "$work/base" "$c"
        sed -i "s/^deltaT .*/deltaT          $dt;/; s/^endTime .*/endTime         0.3;/; s/^writeInterval .*/writeInterval   0.3;/" "$c/system/controlDict"
        args=()
        [ "$mode" = v1912 ] && args=(--compat v1912)
        s=$(date +%s.%N)
        "$cf" run "${args[@]}" --quiet "$c"
        e=$(date +%s.%N)
        err=$(/usr/bin/python3 - "$c/0.3" <<'PY'
import sys, re, math
d = sys.argv[1]
t = float(re.search(r"\nvalue\s+([^;]+);", open(d + "/uniform/time").read()).group(1))
txt = open(d + "/lagrangian/kinematicCloud/positions").read()
x = [float(v) for v in re.search(r"\(\s*\(([^)]*)\)", txt.split("// * *")[-1]).group(1).split()]
gp = 9.81 * (1 - 1.2 / 2600)
xa = [0.05 + 0.5 * t, 0.15, 0.5 - 0.5 * gp * t * t]
print("%.3e" % math.sqrt(sum((a - b) ** 2 for a, b in zip(x, xa))))
PY
)
        printf '%-8s %-8s %-14s %-10.3f\n' "$mode" "$dt" "$err" "$(echo "$e - $s" | bc)" | tee -a "$table"
    done
done
/usr/bin/python3 - "$table" "$out" <<'PY'
import sys
import matplotlib
matplotlib.use("Agg")
import matplotlib.pyplot as plt
rows = [l.split() for l in open(sys.argv[1]).read().splitlines()[1:]]
fig, ax = plt.subplots(figsize=(5, 4))
for mode in ("default", "v1912"):
    r = [x for x in rows if x[0] == mode]
    ax.loglog([float(x[1]) for x in r], [max(float(x[2]), 1e-17) for x in r], "o-", label=mode)
ax.set_xlabel("time step (s)")
ax.set_ylabel("position error at t = 0.3 s (m)")
ax.set_title("Thrown bead: error against time step")
ax.grid(True, which="both", alpha=0.3)
ax.legend()
fig.tight_layout()
fig.savefig(sys.argv[2], dpi=100)
print("plot written to", sys.argv[2])
PY
