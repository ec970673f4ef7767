#!/usr/bin/env python3
"""Where the reconstructed open ends lie against the true ones: the signed error along the
curve at every free end of the truth, in noise widths (positive: the curve runs past the end).

Draws a fixed set of cases with `recurve synth` (sine, crossing, spiral and the shared Hershey
T and X; noise 0.5, 1 and 2 %; no outliers and 50 %; seeds 1 and 2: 60 cases, 178 ends),
reconstructs them with each binary given and prints, per binary and group (without outliers,
with), the ends matched, the mean, RMS and 90th percentile of the error. A truth end within 1 %
of the diagonal of another truth curve (a T's stem on its bar) is a junction, not a free end,
and is left out; a truth end with no reconstructed end within 6 noise widths plus 2 % of the
diagonal counts as missed.

usage: scripts/ends.py BIN [BIN ...] [--data ../shared/data] [--work ends-work] [--jobs 2]

Run it with a Python that has numpy. The cases are drawn once per --work folder, with the
first binary.
"""
import argparse, json, os, subprocess
from concurrent.futures import ThreadPoolExecutor

import numpy as np

here = os.path.dirname(os.path.abspath(__file__))
ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
ap.add_argument("binaries", nargs="+")
ap.add_argument("--data", default=os.path.join(here, "../../shared/data"))
ap.add_argument("--work", default="ends-work")
ap.add_argument("--jobs", type=int, default=2)
a = ap.parse_args()

SHAPES = [("sine", 2000), ("crossing", 3000), ("spiral", 4000),
          ("hershey-futural-T_n1_o0", 2000), ("hershey-futural-X_n2_o50", 3000)]


def cases():
    out = []
    for shape, n in SHAPES:
        truth = shape if "_" not in shape else os.path.join(a.data, shape)
        for noise in (0.005, 0.01, 0.02):
            for outliers in ("0", "50%"):
                for seed in (1, 2):
                    name = f"{shape.split('_')[0]}_n{noise * 100:g}_o{outliers.rstrip('%')}_s{seed}"
                    out.append((name, truth, n, noise, outliers, seed))
    return out


def seg_dist(x, p):
    a_, b_ = p[:-1], p[1:]
    ab = b_ - a_
    t = np.clip(((x - a_) * ab).sum(1) / np.maximum((ab * ab).sum(1), 1e-30), 0, 1)
    return np.min(np.linalg.norm(a_ + ab * t[:, None] - x, axis=1))


def end_errors(case, rec, noise):
    """Signed along-curve errors (noise widths) of the truth's free ends; None where missed."""
    truth = json.load(open(os.path.join(case, "truth.json")))["curves"]
    curves = json.load(open(rec))["curves"] if os.path.exists(rec) else []
    pts = np.vstack([np.array(c["points"], float) for c in truth])
    diag = np.linalg.norm(pts.max(0) - pts.min(0))
    sigma = noise * diag
    ends = [np.array(c["points"][k], float) for c in curves if not c.get("closed")
            for k in (0, -1)]
    out = []
    for ci, c in enumerate(truth):
        if c.get("closed"):
            continue
        p = np.array(c["points"], float)
        for e, inner in ((p[0], p[min(8, len(p) - 1)]), (p[-1], p[max(-9, -len(p))])):
            others = [seg_dist(e, np.array(o["points"], float))
                      for k, o in enumerate(truth) if k != ci]
            if others and min(others) < 0.01 * diag:
                continue
            t = (e - inner) / np.linalg.norm(e - inner)
            d = [np.linalg.norm(r - e) for r in ends]
            if not d or min(d) > 6 * sigma + 0.02 * diag:
                out.append(None)
                continue
            r = ends[int(np.argmin(d))]
            out.append(float(np.dot(r - e, t) / sigma))
    return out


def run(job, binary, tag):
    name, truth, n, noise, outliers, seed = job
    case = os.path.join(a.work, "cases", name)
    rec = os.path.join(a.work, "out", tag, name + ".json")
    subprocess.run([binary, "reconstruct", os.path.join(case, "points.xy"), "-o", rec, "-q"],
                   capture_output=True)
    return name, outliers, end_errors(case, rec, noise)


def main():
    jobs = cases()
    for name, truth, n, noise, outliers, seed in jobs:
        case = os.path.join(a.work, "cases", name)
        if not os.path.exists(os.path.join(case, "points.xy")):
            subprocess.run([a.binaries[0], "synth", truth, "-o", case, "-n", str(n), "--noise",
                            str(noise), "--outliers", outliers, "--seed", str(seed), "-q"],
                           check=True, capture_output=True)
    print("| binary | group | ends | missed | mean | RMS | 90th percentile of the error |")
    print("|---|---|---|---|---|---|---|")
    for i, binary in enumerate(a.binaries):
        tag = f"b{i}"
        os.makedirs(os.path.join(a.work, "out", tag), exist_ok=True)
        with ThreadPoolExecutor(a.jobs) as ex:
            res = list(ex.map(lambda j: run(j, binary, tag), jobs))
        for group, pick in (("no outliers", "0"), ("50 % outliers", "50%")):
            errs = [x for _, o, r in res if o == pick for x in r]
            v = np.array([x for x in errs if x is not None])
            missed = sum(1 for x in errs if x is None)
            print(f"| {binary} | {group} | {len(v)} | {missed} | {v.mean():+.2f} | "
                  f"{np.sqrt((v ** 2).mean()):.2f} | {np.percentile(np.abs(v), 90):.2f} |")


if __name__ == "__main__":
    main()
