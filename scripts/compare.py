#!/usr/bin/env python3
"""Two builds (or two sets of flags) of `recurve reconstruct` on the same cases, scored with
the reference scorer: the harness a change to the pipeline is measured on before it lands.

The cases, drawn once into WORK/cases and reused (so both sides and later comparisons read the
same points):

- `shared`: every case of the data folder that has a truth, as it is;
- `redraw`: each of those with generated sampling (uniform or non-uniform) drawn again from
  its truth with its own count, noise, outliers and sampling, at each seed of --seeds
  (101,102,103 by default, as `scripts/heldout.py`);
- `random`: seeds --random (e.g. 400-479): for each, a shape (a built-in of `recurve synth` or
  a shared truth), curve samples, noise, outliers and sampling chosen by a generator seeded
  with it (so the same seed is always the same case).

Prints every run whose Hausdorff distance changed by more than --threshold (relative, and
more than 1e-4 of the diagonal), then per set: runs, better / worse, topology right on each
side, and the geometric mean of H. Exit status 0 either way: the numbers are for a person.

usage: scripts/compare.py --old BIN --new BIN [--old-flags "..."] [--new-flags "..."]
           [--sets shared,redraw,random] [--seeds 101,102,103] [--random 400-479]
           [--data ../shared/data] [--scorer ../shared/eval/score.py] [--work DIR]
           [--jobs 2] [--threshold 0.1] [--synth BIN]

The same binary with different flags is a comparison too (`--new-flags=--no-polish`; the `=`
keeps a value that starts with a dash). Run
it with a Python that has the scorer's dependencies (numpy, scipy, shapely).
"""
import argparse, json, math, os, random, re, shlex, subprocess, sys
from concurrent.futures import ProcessPoolExecutor

here = os.path.dirname(os.path.abspath(__file__))
ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
ap.add_argument("--old", required=True, help="the recurve binary before the change")
ap.add_argument("--new", required=True, help="the recurve binary after it")
ap.add_argument("--old-flags", default="", help="extra reconstruct flags for the old side")
ap.add_argument("--new-flags", default="", help="extra reconstruct flags for the new side")
ap.add_argument("--sets", default="shared,redraw,random")
ap.add_argument("--seeds", default="101,102,103", help="seeds of the redrawn shared cases")
ap.add_argument("--random", default="400-479", help="seed range of the random cases, A-B")
ap.add_argument("--data", default=os.path.join(here, "../../shared/data"))
ap.add_argument("--scorer", default=os.path.join(here, "../../shared/eval/score.py"))
ap.add_argument("--work", default="compare-work")
ap.add_argument("--jobs", type=int, default=2)
ap.add_argument("--threshold", type=float, default=0.1)
ap.add_argument("--synth", help="binary that draws the cases (default: --old)")
a = ap.parse_args()

BUILTIN = ["ellipse", "rectangle", "star", "gear", "spiral", "sine", "concentric", "crossing"]
NOISE = [0.0, 0.005, 0.01, 0.02, 0.03, 0.05]
OUTLIERS = ["0", "0", "10%", "50%", "130%"]


def shared_cases():
    """Names of the data folder's cases that have a truth, sorted."""
    return sorted(c for c in os.listdir(a.data)
                  if os.path.exists(os.path.join(a.data, c, "truth.json")))


def points_file(case):
    return next(os.path.join(case, f) for f in sorted(os.listdir(case))
                if f.startswith("points"))


def synth(truth, case, n, noise, outliers, sampling, seed):
    if os.path.exists(os.path.join(case, "points.xy")):
        return
    subprocess.run([a.synth or a.old, "synth", truth, "-o", case, "-n", str(n),
                    "--noise", str(noise), "--outliers", str(outliers),
                    "--sampling", sampling, "--seed", str(seed), "-q"],
                   check=True, capture_output=True)


def jobs():
    """(set, label, case folder, how to draw it or None) for every case of the chosen sets."""
    sets = a.sets.split(",")
    work = os.path.join(a.work, "cases")
    out = []
    for name in shared_cases():
        folder = os.path.join(a.data, name)
        if "shared" in sets:
            out.append(("shared", name, folder, None))
        meta = json.load(open(os.path.join(folder, "meta.json")))
        if "redraw" in sets and meta.get("sampling") in ("uniform", "nonuniform"):
            n = meta["n_points"] - meta.get("n_outliers", 0)
            for s in (int(x) for x in a.seeds.split(",")):
                draw = (folder, n, meta["noise_sigma_frac_diag"], meta.get("n_outliers", 0),
                        meta["sampling"], s)
                out.append(("redraw", f"{name}_s{s}", os.path.join(work, f"{name}_s{s}"), draw))
    if "random" in sets:
        lo, hi = (int(x) for x in a.random.split("-"))
        shapes = BUILTIN + [os.path.join(a.data, c) for c in shared_cases()
                            if not c.startswith(("ellipse", "rectangle", "star", "gear",
                                                 "spiral", "sine", "crossing"))]
        for s in range(lo, hi + 1):
            g = random.Random(s)
            shape = g.choice(shapes)
            noise, outl = g.choice(NOISE), g.choice(OUTLIERS)
            sampling = g.choice(["uniform", "uniform", "nonuniform"])
            n = g.choice([500, 1000, 2000, 3000, 5000, 8000])
            base = re.sub(r"_n[\d.]+_o\d+.*$", "", os.path.basename(shape))
            label = (f"{base}_n{noise * 100:g}_o{outl.rstrip('%')}"
                     f"{'_nu' if sampling == 'nonuniform' else ''}_{n}_r{s}")
            out.append(("random", label, os.path.join(work, label),
                        (shape, n, noise, outl, sampling, s)))
    return out


_scorer = None


def score(case, rec):
    """(H, topology right) by the reference scorer; H infinite where the run failed."""
    global _scorer
    if _scorer is None:
        sys.path.insert(0, os.path.dirname(os.path.abspath(a.scorer)))
        import score as _s  # noqa: E402  (the scorer's own module)
        _scorer = _s
    if not os.path.exists(rec):
        return math.inf, False
    try:
        r = _scorer.score_case(case, rec)
    except Exception:  # a malformed output scores as a failure, it does not stop the run
        return math.inf, False
    h = r.get("hausdorff")
    return (h if h is not None else math.inf), bool(r.get("topology_ok"))


def run(job):
    kind, label, case, draw = job
    if draw is not None:
        synth(*draw[:1], case, *draw[1:])
    res = []
    for side, binary, flags in (("old", a.old, a.old_flags), ("new", a.new, a.new_flags)):
        rec = os.path.join(a.work, "out", side, f"{label}.json")
        if os.path.exists(rec):
            os.remove(rec)
        subprocess.run([binary, "reconstruct", points_file(case), "-o", rec, "-q"]
                       + shlex.split(flags), capture_output=True)
        res.append(score(case, rec))
    return kind, label, res


def main():
    for side in ("old", "new"):
        os.makedirs(os.path.join(a.work, "out", side), exist_ok=True)
    todo = jobs()
    with ProcessPoolExecutor(a.jobs) as ex:
        results = list(ex.map(run, todo))
    print(f"| set | case | H old | H new | topology old / new |")
    print("|---|---|---|---|---|")
    for kind, label, ((h0, t0), (h1, t1)) in results:
        if abs(h1 - h0) > 1e-4 and (not math.isfinite(h0 + h1)
                                    or abs(h1 - h0) > a.threshold * min(h0, h1)):
            yn = lambda t: "yes" if t else "no"  # noqa: E731
            print(f"| {kind} | {label} | {h0:.4f} | {h1:.4f} | {yn(t0)} / {yn(t1)} |")
    print()
    print("| set | runs | better | worse | topology right old → new | geometric mean H old → new |")
    print("|---|---|---|---|---|---|")
    for kind in a.sets.split(","):
        rows = [r for k, _, r in results if k == kind]
        if not rows:
            continue
        better = sum(1 for (h0, _), (h1, _) in rows
                     if h0 - h1 > 1e-4 and h0 - h1 > a.threshold * h1)
        worse = sum(1 for (h0, _), (h1, _) in rows
                    if h1 - h0 > 1e-4 and h1 - h0 > a.threshold * h0)
        topo = [sum(r[i][1] for r in rows) for i in (0, 1)]

        def gmean(i):
            hs = [max(r[i][0], 1e-5) for r in rows]
            return math.exp(sum(math.log(min(h, 10.0)) for h in hs) / len(hs))
        print(f"| {kind} | {len(rows)} | {better} | {worse} | {topo[0]} → {topo[1]} | "
              f"{gmean(0):.4f} → {gmean(1):.4f} |")


if __name__ == "__main__":
    main()
