#!/usr/bin/env python3
"""Figures of scripts/statistical-parity: compares one coarsefoam run with MPPICFoam's run of the same
tutorial through layer-averaged profiles (`coarsefoam profile`) and prints table rows.

Usage: statistical-parity-metrics.py COARSEFOAM CASE MODE OPENFOAM_DIR COARSEFOAM_DIR T_END WINDOW [--settled-bed | --pressure]
       statistical-parity-metrics.py --spread COARSEFOAM CASE MODE OPENFOAM_DIR T_END WINDOW DIR1 DIR2 ... [--pressure]

--spread: the same figures for several coarsefoam samples (one per seed, DIR1 DIR2 ...) of one mode:
their mean, sample standard deviation (n - 1) and range, and the noise floor of the L1 figure, the mean
over sample pairs (i, j) of the L1 of sample j against sample i. An L1 against MPPICFoam near that floor
means MPPICFoam's run is as close as another coarsefoam sample is.

Figures (reference = MPPICFoam's run):
* L1 of the carrier fraction profile alpha.<phase>: sum |a_cf - a_of| dz / sum |a_of| dz over the slabs
  (one per cell layer along the gravity axis), at T_END and for the profiles averaged over the written
  times in (T_END - WINDOW, T_END].
* The same for the particle fraction 1 - alpha (stricter: no clear fluid above the bed in the norm).
* Bed height (a verdict with --settled-bed, else information): upper bound of the highest slab whose particle fraction is at least half the largest
  (the rule of src/post.rs `bed_height`); bound one cell layer.
* With --settled-bed (the column) or --pressure (information only): the pressure drop that the particles load on the fluid,
  dp = rho_c [(p_1 - p_N) - |g| (z_N - z_1)] between the centres of the lowest and highest layers (p is
  kinematic in DPMFoam; gravity enters the pressure equation as rAUcf (g . S_f) with no alpha factor, so
  a clear fluid at rest has dp/dz = g exactly and the hydrostatic part is removed by the |g| term), beside
  the buoyant weight per unit area of the particles between those centres,
  W = (rho_p - rho_c) |g| sum_k w_k (1 - alpha_k) dz_k, w_k = 1/2 for the two end layers (their halves
  outside the span), 1 otherwise. A bed carried by the fluid (drag) has dp = W; a bed resting on its
  packing stress has dp < W.
"""

import math
import os
import re
import subprocess
import sys


def profile(cf, case, time, field):
    """(centres, values) of `coarsefoam profile CASE --time T --field F` along the gravity axis."""
    out = subprocess.run(
        [cf, "profile", case, "--time", time, "--field", field, "--axis", "z"],
        check=True,
        capture_output=True,
        text=True,
    ).stdout
    zs, vs = [], []
    for line in out.splitlines():
        if line.startswith("#") or not line.strip():
            continue
        z, v = line.split()[:2]
        zs.append(float(z))
        vs.append(float(v))
    return zs, vs


def bounds_of(zs):
    """Slab bounds: halfway between centres, the end ones half a layer beyond (as src/post.rs)."""
    b = [zs[0] - 0.5 * (zs[1] - zs[0])]
    b += [0.5 * (p + q) for p, q in zip(zs, zs[1:])]
    b.append(zs[-1] + 0.5 * (zs[-1] - zs[-2]))
    return b


def l1_rel(ref, other, dz):
    num = sum(abs(a - b) * w for a, b, w in zip(ref, other, dz))
    den = sum(abs(a) * w for a, w in zip(ref, dz))
    return num / den if den > 0 else num


def bed_height(alpha, bounds):
    theta = [1.0 - a for a in alpha]
    top = max(theta)
    if top <= 0:
        return float("nan")
    k = max(i for i, t in enumerate(theta) if t >= 0.5 * top)
    return bounds[k + 1]


def read_word(path, key):
    """The first value of `key` in an OpenFOAM dictionary file (plain or .gz)."""
    import gzip

    for p in (path, path + ".gz"):
        if os.path.exists(p):
            opener = gzip.open if p.endswith(".gz") else open
            with opener(p, "rt") as f:
                text = f.read()
            text = re.sub(r"//.*", "", text)
            m = re.search(r"(?m)^\s*" + re.escape(key) + r"\s+([^;]+);", text)
            if m:
                return m.group(1).strip()
    raise SystemExit(f"{path}: no '{key}'")


def dp_and_weight(p, alpha, zs, dz, rho_c, rho_p, gmag):
    """(dp, W) of the module doc (Pa): the pressure drop the particles load on the fluid between the end
    layers' centres, and the buoyant weight per unit area of the particles between those centres."""
    dp = rho_c * ((p[0] - p[-1]) - gmag * (zs[-1] - zs[0]))
    n = len(alpha)
    w = [0.5 if k in (0, n - 1) else 1.0 for k in range(n)]
    wt = (rho_p - rho_c) * gmag * sum(wk * (1 - ak) * d for wk, ak, d in zip(w, alpha, dz))
    return dp, wt


def self_test():
    """Hand-computed cases of the arithmetic (run: statistical-parity-metrics.py --self-test)."""
    zs = [0.5, 1.5, 2.5, 3.5]
    b = bounds_of(zs)
    assert b == [0.0, 1.0, 2.0, 3.0, 4.0], b
    dz = [1.0] * 4
    alpha = [0.5, 0.5, 1.0, 1.0]
    # Particle fraction 0.5 in the two lowest layers: weights 1/2, 1 -> 0.75 m; (3 - 1) * 1 * 0.75 = 1.5.
    # A fluid carrying them: p_1 - p_4 = |g| * 3 + W / rho_c = 4.5.
    dp, wt = dp_and_weight([4.5, 3.0, 1.0, 0.0], alpha, zs, dz, 1.0, 3.0, 1.0)
    assert abs(dp - 1.5) < 1e-15 and abs(wt - 1.5) < 1e-15, (dp, wt)
    # Clear fluid at rest: hydrostatic only, dp = 0.
    dp, _ = dp_and_weight([3.0, 2.0, 1.0, 0.0], [1.0] * 4, zs, dz, 1.0, 3.0, 1.0)
    assert abs(dp) < 1e-15, dp
    assert bed_height(alpha, b) == 2.0
    assert bed_height([0.4, 0.7, 0.85, 1.0], b) == 2.0  # 0.3 >= 0.6/2 counts, 0.15 does not
    assert abs(l1_rel([1.0, 0.5], [0.5, 0.5], [1.0, 1.0]) - 0.5 / 1.5) < 1e-15
    assert mean([[1.0, 2.0], [3.0, 4.0]]) == [2.0, 3.0]
    # 1, 2, 3, 6: mean 3, squares 4 + 1 + 0 + 9 = 14 over 3.
    m, sd, lo, hi = spread([1.0, 2.0, 3.0, 6.0])
    assert m == 3.0 and abs(sd - math.sqrt(14.0 / 3.0)) < 1e-15 and (lo, hi) == (1.0, 6.0), (m, sd)
    assert math.isnan(spread([2.0])[1])
    # Pairs (0,1): 0.5/1.5; (0,2): 0; (1,2): |1-0.5| over 0.5 + 0.5 = 0.5.
    ps = [[1.0, 0.5], [0.5, 0.5], [1.0, 0.5]]
    assert abs(pair_l1(ps, [1.0, 1.0]) - (0.5 / 1.5 + 0.0 + 0.5) / 3) < 1e-15
    print("self-test passed")


def times_in(case, lo, hi):
    ts = []
    for d in os.listdir(case):
        try:
            t = float(d)
        except ValueError:
            continue
        if lo < t <= hi + 1e-12 and os.path.isdir(os.path.join(case, d)):
            ts.append((t, d))
    return [d for _, d in sorted(ts)]


def mean(profiles):
    n = len(profiles)
    return [sum(p[k] for p in profiles) / n for k in range(len(profiles[0]))]


def row(case, mode, metric, cf, of, diff, bound, ok):
    verdict = "info" if ok is None else ("pass" if ok else "FAIL")
    print(
        f"{case:<12} {mode:<8} {metric:<34} {cf:>12} {of:>12} {diff:>12} {bound:>10}  {verdict}"
    )


def g(x):
    return f"{x:.5g}"


def spread(xs):
    """(mean, sample standard deviation with n - 1, min, max) of a list (std NaN for one value)."""
    n = len(xs)
    m = sum(xs) / n
    sd = math.sqrt(sum((x - m) ** 2 for x in xs) / (n - 1)) if n > 1 else float("nan")
    return m, sd, min(xs), max(xs)


def pair_l1(profiles, dz):
    """Mean over ordered pairs i < j of the L1 of profile j against profile i (NaN for one)."""
    ls = [l1_rel(profiles[i], profiles[j], dz) for i in range(len(profiles)) for j in range(i + 1, len(profiles))]
    return sum(ls) / len(ls) if ls else float("nan")


def phase_of(of_dir):
    return read_word(os.path.join(of_dir, "constant", "transportProperties"), "continuousPhase")


def load(cf, of_dir, cf_dirs, t_end, window, pressure):
    """Profiles of MPPICFoam's run and of each coarsefoam run over the window: (prof, win, last, zs, b, dz)."""
    field = f"alpha.{phase_of(of_dir)}"
    last = times_in(of_dir, t_end - 1e-9, t_end)
    if not last:
        raise SystemExit(f"{of_dir}: no time {t_end}")
    win = times_in(of_dir, t_end - window, t_end)
    prof = {}
    for who, d in [("of", of_dir)] + [(k, d) for k, d in enumerate(cf_dirs)]:
        missing = [t for t in win if not os.path.isdir(os.path.join(d, t))]
        if missing:
            raise SystemExit(f"{d}: times {missing} missing")
        for t in win:
            prof[who, t, field] = profile(cf, d, t, field)
            if pressure:
                prof[who, t, "p"] = profile(cf, d, t, "p")
    zs = prof["of", win[-1], field][0]
    b = bounds_of(zs)
    dz = [q - p for p, q in zip(b, b[1:])]
    return prof, field, win, last[-1], zs, b, dz


def physics(of_dir):
    """(rho_c, rho_p, |g|) of the case."""
    phase = phase_of(of_dir)
    rho_c = float(read_word(os.path.join(of_dir, "constant", "transportProperties"), f"rho.{phase}").split()[-1])
    rho_p = float(read_word(os.path.join(of_dir, "constant", "kinematicCloudProperties"), "rho0"))
    gv = read_word(os.path.join(of_dir, "constant", "g"), "value")
    return rho_c, rho_p, math.sqrt(sum(float(x) ** 2 for x in gv.strip("()").split()))


def main_spread(argv):
    pressure = "--pressure" in argv or "--settled-bed" in argv
    args = [a for a in argv if not a.startswith("--")]
    cf, case, mode, of_dir, t_end, window = args[:6]
    dirs = args[6:]
    prof, field, win, t_last, zs, b, dz = load(cf, of_dir, dirs, float(t_end), float(window), pressure)
    if pressure:
        rho_c, rho_p, gmag = physics(of_dir)
    avg = f"avg {len(win)} times {win[0]}-{win[-1]}"
    n = len(dirs)
    print(f"{case:<12} {mode:<8} {n} samples ({' '.join(os.path.basename(d) for d in dirs)}): mean / sd / min - max")
    for label, ts in ((f"t={t_last}", [t_last]), (avg, win)):
        a_of = mean([prof["of", t, field][1] for t in ts])
        a_cf = [mean([prof[k, t, field][1] for t in ts]) for k in range(n)]
        figs = {
            f"L1 {field} vs MPPICFoam": [l1_rel(a_of, a, dz) for a in a_cf],
            "bed height [m]": [bed_height(a, b) for a in a_cf],
        }
        if pressure:
            p_cf = [mean([prof[k, t, "p"][1] for t in ts]) for k in range(n)]
            r = []
            for a, p in zip(a_cf, p_cf):
                dp, w = dp_and_weight(p, a, zs, dz, rho_c, rho_p, gmag)
                r.append(dp / w - 1)
            figs["dp/W - 1"] = r
        for name, xs in figs.items():
            m, sd, lo, hi = spread(xs)
            print(f"{case:<12} {mode:<8} {name + ' ' + label:<44} {m:>10.4g} {sd:>10.3g} {lo:>10.4g} - {hi:<10.4g}")
        print(f"{case:<12} {mode:<8} {'L1 noise floor (sample pairs) ' + label:<44} {pair_l1(a_cf, dz):>10.4g}")
    if pressure:
        for label, ts in ((f"t={t_last}", [t_last]), (avg, win)):
            a_of = mean([prof["of", t, field][1] for t in ts])
            p_of = mean([prof["of", t, "p"][1] for t in ts])
            dp, w = dp_and_weight(p_of, a_of, zs, dz, rho_c, rho_p, gmag)
            print(f"{case:<12} {'MPPICFoam':<8} {'dp/W - 1 ' + label:<44} {dp / w - 1:>10.4g}")
    a_of = mean([prof["of", t, field][1] for t in win])
    print(f"{case:<12} {'MPPICFoam':<8} {'bed height [m] ' + avg:<44} {bed_height(a_of, b):>10.4g}")


def main():
    if "--self-test" in sys.argv:
        self_test()
        return
    if "--spread" in sys.argv:
        main_spread([a for a in sys.argv[1:] if a != "--spread"])
        return
    args = [a for a in sys.argv[1:] if not a.startswith("--")]
    settled = "--settled-bed" in sys.argv
    pressure = settled or "--pressure" in sys.argv
    cf, case, mode, of_dir, cf_dir, t_end, window = args
    t_end, window = float(t_end), float(window)
    phase = read_word(os.path.join(of_dir, "constant", "transportProperties"), "continuousPhase")
    field = f"alpha.{phase}"
    last = times_in(of_dir, t_end - 1e-9, t_end)
    if not last:
        raise SystemExit(f"{of_dir}: no time {t_end}")
    win = times_in(of_dir, t_end - window, t_end)
    missing = [t for t in win if not os.path.isdir(os.path.join(cf_dir, t))]
    if missing:
        raise SystemExit(f"{cf_dir}: times {missing} missing")
    prof = {}
    for who, d in (("of", of_dir), ("cf", cf_dir)):
        for t in win:
            prof[who, t, field] = profile(cf, d, t, field)
            if pressure:
                prof[who, t, "p"] = profile(cf, d, t, "p")
    zs = prof["of", win[-1], field][0]
    b = bounds_of(zs)
    dz = [q - p for p, q in zip(b, b[1:])]
    t_last = last[-1]
    avg = f"avg {len(win)} times {win[0]}-{win[-1]}"

    def pair(ts, f):
        return (
            mean([prof["cf", t, f][1] for t in ts]),
            mean([prof["of", t, f][1] for t in ts]),
        )

    for label, ts in ((f"t={t_last}", [t_last]), (avg, win)):
        a_cf, a_of = pair(ts, field)
        l1 = l1_rel(a_of, a_cf, dz)
        bound = float(os.environ.get("SP_L1_BOUND", "0.02"))
        row(case, mode, f"L1 {field} {label}", "", "", f"{l1:.4f}", f"{bound}", l1 <= bound)
        th_cf = [1 - a for a in a_cf]
        th_of = [1 - a for a in a_of]
        l1t = l1_rel(th_of, th_cf, dz)
        row(case, mode, f"L1 1-{field} {label}", "", "", f"{l1t:.4f}", "", None)
        h_cf, h_of = bed_height(a_cf, b), bed_height(a_of, b)
        cell = max(dz)
        row(
            case,
            mode,
            f"bed height [m] {label}",
            g(h_cf),
            g(h_of),
            g(h_cf - h_of),
            g(cell),
            abs(h_cf - h_of) <= cell * (1 + 1e-9) if settled else None,
        )
        if pressure:
            rho_c = float(read_word(os.path.join(of_dir, "constant", "transportProperties"), f"rho.{phase}").split()[-1])
            props = os.path.join(of_dir, "constant", "kinematicCloudProperties")
            rho_p = float(read_word(props, "rho0"))
            gv = read_word(os.path.join(of_dir, "constant", "g"), "value")
            gmag = math.sqrt(sum(float(x) ** 2 for x in gv.strip("()").split()))
            p_cf, p_of = pair(ts, "p")
            dp_cf, w_cf = dp_and_weight(p_cf, a_cf, zs, dz, rho_c, rho_p, gmag)
            dp_of, w_of = dp_and_weight(p_of, a_of, zs, dz, rho_c, rho_p, gmag)
            row(case, mode, f"dp bed [Pa] {label}", g(dp_cf), g(dp_of), g(dp_cf - dp_of), "", None)
            row(case, mode, f"W buoyant [Pa] {label}", g(w_cf), g(w_of), g(w_cf - w_of), "", None)
            r_cf, r_of = dp_cf / w_cf - 1, dp_of / w_of - 1
            row(case, mode, f"dp/W - 1 {label}", g(r_cf), g(r_of), g(r_cf - r_of), "0.01",
                abs(r_cf) <= 0.01 if settled else None)


if __name__ == "__main__":
    main()
