#!/usr/bin/env python3
"""The validation study of `rotorsweep identify` (docs/IDENTIFY.md): held-out crack
configurations on the default rig, each measured by the FULL-ORDER model (`rotorsweep simulate`,
never the reduced model that identify fits), noise drawn in (seeded), identified from the AMB
channels alone; the true configuration is refined too (`--hypotheses`), so a wrong answer is told
apart as a search failure (the truth fits better) or an ambiguity of the data (it does not).

Usage: scripts/identify_study.py [--bin target/release/rotorsweep] [--speed 18.1[,60,...]]
       [--noise fraction:0.01] [--record-revs 4] [--budget 384] [--channels amb]
       [--gains per-record|shared] [--exhaustive] [--gain-scales P,D] [--out DIR]
       [--cases 0,3,...]
       scripts/identify_study.py --coverage N [--case I] ...
Writes DIR/study.md (the table) and DIR/NN-*.json (every identify report). With --coverage, case I
(default 6) is measured once and identified with N noise draws, its elements given (the truth
refined as a hypothesis, no search): how often the 95 % intervals (±1.96 σ) of a/D and angle hold
the truth, into DIR/coverage.md. With --gain-scales P,D the measured rig's AMB controllers run
P x its P gain and D x its D gain, and identify's prior opens both scales ([0.8, 1.2]); the
coverage then counts the fitted scales' intervals too.
"""

import argparse
import json
import math
import os
import subprocess
import sys
import time

HERE = os.path.dirname(os.path.abspath(__file__))
RIG = os.path.join(HERE, "..", "sweeps", "default_rig.json")

# (name, cracks [(element, a/D, angle deg)], unbalance [(disc, eccentricity m, angle deg)]).
# Elements: MB1 at node 6, MB2 at node 34, discs at 48 and 54; "near" a bearing is within four
# elements of it, "far" mid-span or on the overhang.
CASES = [
    ("healthy", [], []),
    ("healthy, other unbalance", [], [(0, 1.2e-5, 120.0)]),
    ("one deep, near MB1", [(9, 0.30, 45.0)], []),
    ("one deep, near MB2", [(31, 0.25, 200.0)], []),
    ("one shallow, mid-span", [(16, 0.12, 90.0)], []),
    ("one deep, overhang", [(44, 0.30, 300.0)], []),
    ("one medium, mid-span", [(22, 0.20, 0.0)], []),
    ("two deep, far apart", [(12, 0.30, 0.0), (27, 0.25, 90.0)], []),
    ("two, span and overhang", [(15, 0.20, 30.0), (40, 0.30, 210.0)], []),
    ("two, shallow beside deep", [(20, 0.12, 0.0), (24, 0.30, 0.0)], []),
]


def model(cracks, unbalance, speed, scales=(1.0, 1.0)):
    rig = json.load(open(RIG))
    rig["speed"] = speed
    for amb in rig["ambs"]:
        amb["p_gain"] *= scales[0]
        amb["d_gain"] *= scales[1]
    d = {}
    for s in rig["shaft"]:
        for _ in range(s["elements"]):
            d[len(d) + 1] = s["diameter"]
    rig["cracks"] = [
        {"name": f"CR{i + 1}", "element": e, "position": 0.01, "depth": a * d[e], "angle": math.radians(g)}
        for i, (e, a, g) in enumerate(cracks)
    ]
    for disc, ecc, ang in unbalance:
        rig["discs"][disc]["eccentricity"] = ecc
        rig["discs"][disc]["eccentricity_angle"] = math.radians(ang)
    return rig, d


def measure(a, i):
    """Models, full-order measurements (one per speed) and truth hypothesis of case i; returns
    the measurements' `--measured` arguments and the hypothesis' path."""
    name, cracks, unbalance = CASES[i]
    args = []
    for speed in a.speeds:
        rig, _ = model(cracks, unbalance, speed, a.scales)
        tag = f"{i:02d}" + (f"-{speed:g}" if len(a.speeds) > 1 else "")
        mpath = os.path.join(a.out, f"{tag}-model.json")
        json.dump(rig, open(mpath, "w"), indent=1)
        full = os.path.join(a.out, f"{tag}-full.json")
        sim = subprocess.run([a.bin, "simulate", "--model", mpath, "--record-revs", str(a.record_revs), "--json"],
                             capture_output=True, text=True)
        if sim.returncode != 0:
            sys.exit(f"case {i}: simulate failed at {speed} rad/s: {sim.stderr}")
        open(full, "w").write(sim.stdout)
        args += ["--measured", full]
    hyp = os.path.join(a.out, f"{i:02d}-truth.json")
    json.dump([{"cracks": [{"element": e, "a_over_d": g, "angle_deg": ang} for e, g, ang in cracks]}], open(hyp, "w"))
    return args, hyp


def scale_prior(a):
    """The prior's open gain scales where the measured rig's gains differ from the model's."""
    if a.scales == (1.0, 1.0):
        return {}
    return {"p_scale": [0.8, 1.2], "d_scale": [0.8, 1.2]}


def coverage(a):
    i = a.case
    _, cracks, _ = CASES[i]
    full, hyp = measure(a, i)
    prior = os.path.join(a.out, "prior-none.json")
    json.dump({"cracks": [0], **scale_prior(a)}, open(prior, "w"))
    hits = {"a_over_d": 0, "angle": 0}
    n = 0
    lines = []
    scale_hits, scale_fits = {"p_scale": 0, "d_scale": 0}, {"p_scale": [], "d_scale": []}
    for seed in range(a.coverage):
        rep = os.path.join(a.out, f"coverage-{seed:03d}.json")
        r = subprocess.run([a.bin, "identify", *full, "--noise", a.noise, "--add-noise", str(1000 + seed),
                            "--prior", prior, "--budget", "8", "--hypotheses", hyp, "--json", "--out", rep],
                           capture_output=True, text=True)
        if r.returncode != 0:
            sys.exit(f"seed {seed}: {r.stderr}")
        h = json.load(open(rep))["hypotheses"][0]
        for (e, g, ang), c in zip(sorted(cracks), h["cracks"]):
            n += 1
            da = abs(c["a_over_d"] - g)
            sa = c["a_over_d_sigma"] if c["a_over_d_sigma"] is not None else float("inf")
            dg = abs((c["angle_deg"] - ang + 180) % 360 - 180)
            sg = c["angle_sigma_deg"] or float("inf")
            hits["a_over_d"] += da <= 1.96 * sa
            hits["angle"] += dg <= 1.96 * sg
            lines.append(f"| {seed} | e{e} | {c['a_over_d']:.4f} ± {sa:.4f} (truth {g}) | {c['angle_deg']:.2f} ± {sg:.2f} (truth {ang}) | {h['chi2_per_dof']:.2f} |")
        if not cracks:
            lines.append(f"| {seed} | healthy | - | - | {h['chi2_per_dof']:.2f} |")
        print(lines[-1], flush=True)
        if scale_prior(a):
            for k, truth in zip(("p_scale", "d_scale"), a.scales):
                x, sx = h[k], h[k + "_sigma"] if h[k + "_sigma"] is not None else float("inf")
                scale_hits[k] += abs(x - truth) <= 1.96 * sx
                scale_fits[k].append((x, sx))
            print("  " + ", ".join(f"{k} {x:.4f} ± {sx:.4f}" for k, fits in scale_fits.items() for x, sx in fits[-1:]), flush=True)
    with open(os.path.join(a.out, "coverage.md"), "w") as f:
        f.write(f"Case {i} ({CASES[i][0]}), speed {a.speed} rad/s, noise {a.noise}, {a.coverage} draws, elements given.\n\n")
        f.write("| draw | element | a/D ± σ | angle ± σ [deg] | χ²/dof |\n|---|---|---|---|---|\n")
        f.write("\n".join(lines) + "\n\n")
        f.write(f"95 % intervals holding the truth: a/D {hits['a_over_d']} of {n}, angle {hits['angle']} of {n}.\n")
        for k, truth in zip(("p_scale", "d_scale"), a.scales):
            if not scale_fits[k]:
                continue
            xs = [x for x, _ in scale_fits[k]]
            mean = sum(xs) / len(xs)
            spread = math.sqrt(sum((x - mean) ** 2 for x in xs) / max(len(xs) - 1, 1))
            sigma = sum(sx for _, sx in scale_fits[k]) / len(xs)
            f.write(f"{k} (truth {truth}): intervals holding it {scale_hits[k]} of {len(xs)}; mean {mean:.4f}, "
                    f"spread of the draws {spread:.4f}, mean σ {sigma:.4f}.\n")
    print(open(os.path.join(a.out, "coverage.md")).read())


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--bin", default=os.path.join(HERE, "..", "target", "release", "rotorsweep"))
    ap.add_argument("--speed", default="18.1",
                    help="speed [rad/s], or comma-separated speeds measured together (each its own record)")
    ap.add_argument("--noise", default="fraction:0.01")
    ap.add_argument("--record-revs", type=int, default=4,
                    help="recorded revolutions of the measurement (N = 512 x this for --noise sensors)")
    ap.add_argument("--budget", type=int, default=384)
    ap.add_argument("--channels", default="amb", help="identify's --channels (amb: the AMB probes and currents; all: the disc probes too)")
    ap.add_argument("--gains", default="per-record",
                    help="identify's --gains (shared: one gain error per channel over the speeds, drawn and fitted)")
    ap.add_argument("--exhaustive", action="store_true",
                    help="identify's --exhaustive (the two-crack class's half turns and scans always run)")
    ap.add_argument("--gain-scales", default="1,1",
                    help="P,D: the measured rig's AMB gains times these; identify then fits both scales in [0.8, 1.2]")
    ap.add_argument("--out", default="identify-study")
    ap.add_argument("--cases", default="", help="comma-separated case indices (default all)")
    ap.add_argument("--coverage", type=int, default=0)
    ap.add_argument("--case", type=int, default=6)
    a = ap.parse_args()
    a.scales = tuple(float(x) for x in a.gain_scales.split(","))
    if len(a.scales) != 2 or not all(0.5 <= x <= 2.0 for x in a.scales):
        ap.error("--gain-scales: two factors P,D in [0.5, 2]")
    a.speeds = [float(x) for x in a.speed.split(",")]
    os.makedirs(a.out, exist_ok=True)
    if a.coverage:
        return coverage(a)
    picks = [int(x) for x in a.cases.split(",")] if a.cases else range(len(CASES))
    rows = []
    for i in picks:
        name, cracks, unbalance = CASES[i]
        t0 = time.time()
        full, hyp = measure(a, i)
        t_full = time.time() - t0
        rep = os.path.join(a.out, f"{i:02d}-identify.json")
        extra = []
        if scale_prior(a):
            prior = os.path.join(a.out, "prior-scales.json")
            json.dump(scale_prior(a), open(prior, "w"))
            extra = ["--prior", prior]
        t0 = time.time()
        idf = subprocess.run(
            [a.bin, "identify", *full, "--noise", a.noise, "--add-noise", str(100 + i), "--budget", str(a.budget),
             "--channels", a.channels, "--gains", a.gains, "--hypotheses", hyp, "--json", "--out", rep]
            + extra + (["--exhaustive"] if a.exhaustive else []),
            capture_output=True, text=True)
        if idf.returncode != 0:
            sys.exit(f"case {i}: identify failed: {idf.stderr}")
        t_id = time.time() - t0
        r = json.load(open(rep))
        best = r["candidates"][0]
        truth = r["hypotheses"][0]
        count_ok = best["n_cracks"] == len(cracks)
        elem_err, depth_err = [], []
        if count_ok:
            for (e, g, _), c in zip(sorted(cracks), best["cracks"]):
                elem_err.append(c["element"] - e)
                depth_err.append((c["a_over_d"] - g) / g)
        rows.append({
            "case": i, "name": name, "truth": cracks, "found": [(c["element"], round(c["a_over_d"], 3), round(c["angle_deg"])) for c in best["cracks"]],
            "count_ok": count_ok, "element_error": elem_err, "depth_error": depth_err,
            "chi2_per_dof": best["chi2_per_dof"], "truth_chi2_per_dof": truth["chi2_per_dof"] if truth else None,
            "truth_delta_bic": truth["delta_bic"] if truth else None, "full_s": t_full, "identify_s": t_id,
            "trajectories": r["trajectories"],
        })
        print(json.dumps(rows[-1]), flush=True)
    with open(os.path.join(a.out, "study.md"), "w") as f:
        f.write(f"Speed {a.speed} rad/s, noise {a.noise}, {a.record_revs} recorded revolutions, budget {a.budget}, "
                f"channels {a.channels}, gains {a.gains}{', exhaustive' if a.exhaustive else ''}; full-order measurements.\n\n")
        f.write("| # | case | truth (element, a/D, angle°) | found | count | element error | a/D error | χ²/dof found | χ²/dof truth | ΔBIC truth | trajectories | identify s |\n")
        f.write("|---|---|---|---|---|---|---|---|---|---|---|---|\n")
        for r in rows:
            de = ", ".join(f"{x:+.0%}" for x in r["depth_error"]) or "-"
            ee = ", ".join(f"{x:+d}" for x in r["element_error"]) or "-"
            tr = "; ".join(f"e{e} {g} {ang:.0f}" for e, g, ang in r["truth"]) or "healthy"
            fo = "; ".join(f"e{e} {g} {ang}" for e, g, ang in r["found"]) or "healthy"
            tc = f"{r['truth_chi2_per_dof']:.2f}" if r["truth_chi2_per_dof"] is not None else "-"
            tb = f"{r['truth_delta_bic']:+.1f}" if r["truth_delta_bic"] is not None else "-"
            f.write(f"| {r['case']} | {r['name']} | {tr} | {fo} | {'yes' if r['count_ok'] else 'NO'} | {ee} | {de} | {r['chi2_per_dof']:.2f} | {tc} | {tb} | {r['trajectories']} | {r['identify_s']:.0f} |\n")
        ok = sum(r["count_ok"] for r in rows)
        f.write(f"\nCount right in {ok} of {len(rows)}.\n")
    print(open(os.path.join(a.out, "study.md")).read())


if __name__ == "__main__":
    main()
