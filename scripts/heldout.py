#!/usr/bin/env python3
"""Issue 4's ratio measured on fresh data: the defaults against the tuned parameters, on new
noise draws of the shared cases.

`recurve bench tune` tunes ⟨d, τ, ξ, n⟩ (and the polish) on the very points it scores, so its
optimum is partly fitted to that one draw of the noise, and the ratio default / tuned is
optimistic for the tuned side. This script keeps the tuned parameters of a `bench tune` table
and scores both sides on new draws: for every shared case with a truth and uniform or
non-uniform sampling, `recurve synth` makes SEEDS new cases from the same truth with the same
number of curve samples, noise, outliers and sampling; the default run and the run with the
tuned parameters are scored with the reference scorer; per case the ratio is mean default H /
mean tuned H over the seeds.

With --own-optimum, `recurve bench tune` also tunes every case on the draws of the first seed
themselves, and a second table compares with that draw's own optimum both the defaults (the
figure of issue 4 on a fresh draw) and the parameters tuned on the shared draw of the same
case: how far even parameters chosen for the case, with its truth, are from the optimum of a
new draw of it (about 15 minutes more on 2 cores).

usage: scripts/heldout.py --recurve BIN --tuned TABLE.md [--seeds 101,102,103]
           [--data ../shared/data] [--scorer ../shared/eval/score.py] [--work DIR] [--jobs 2]
           [--own-optimum] [--uniform-twins]

TABLE.md is the Markdown output of `recurve bench tune` (or BENCHMARKS.md): the rows with a
"tuned ⟨d, τ, ξ, n⟩" column. Cases with raw sampling (no generator to redraw them) are skipped.
Run it with a Python that has the scorer's dependencies (numpy, scipy, shapely): the scorer
runs under the same interpreter.
"""
import argparse, json, math, os, statistics, subprocess, sys
from concurrent.futures import ThreadPoolExecutor

here = os.path.dirname(os.path.abspath(__file__))
ap = argparse.ArgumentParser()
ap.add_argument("--recurve", required=True, help="the recurve binary")
ap.add_argument("--tuned", required=True, help="Markdown table of `recurve bench tune`")
ap.add_argument("--seeds", default="101,102,103")
ap.add_argument("--data", default=os.path.join(here, "../../shared/data"))
ap.add_argument("--scorer", default=os.path.join(here, "../../shared/eval/score.py"))
ap.add_argument("--work", default="heldout-work")
ap.add_argument("--jobs", type=int, default=2)
ap.add_argument("--own-optimum", action="store_true",
                help="also tune each case on the first seed's draw and compare with that optimum")
ap.add_argument("--uniform-twins", action="store_true",
                help="also draw each non-uniform case with uniform sampling and compare")
a = ap.parse_args()
seeds = [int(s) for s in a.seeds.split(",")]


def table_cells(path, pick):
    """(case, cell) for the rows of every Markdown table in `path` that has a "case" column
    and a column whose header satisfies `pick`: that column's text."""
    col, width = None, 0
    for line in open(path, encoding="utf-8"):
        cells = [c.strip() for c in line.strip().strip("|").split("|")]
        if "case" in cells:
            col = next((i for i, c in enumerate(cells) if pick(c)), None)
            width = len(cells)
            continue
        if col is not None and len(cells) == width and not cells[0].startswith("---"):
            yield cells[0], cells[col]


def tuned_rows(path):
    """case -> reconstruct flags, from the table's "tuned ⟨d, τ, ξ, n⟩" column."""
    rows = {}
    for case, cell in table_cells(path, lambda c: c.startswith("tuned ⟨")):
        parts = [p.strip() for p in cell.split(",")]
        try:
            d, tau, xi, n = int(parts[0]), float(parts[1]), float(parts[2]), int(parts[3])
        except (ValueError, IndexError):
            continue
        flags = ["--depth", str(d), "--tau", str(tau), "--xi", str(xi), "--iterations", str(n)]
        if any("no polish" in p for p in parts[4:]):
            flags.append("--no-polish")
        rows[case] = flags
    return rows


def ratio(h0, h1):
    """h0 / h1, 1 where both are zero."""
    return 1.0 if max(h0, h1) < 1e-9 else h0 / h1 if h1 > 0 else math.inf


def summary(label, ratios):
    finite = [r for r in ratios if math.isfinite(r)]
    return (f"{label}: ratio ≤ 1.25 on {sum(r <= 1.25 for r in ratios)} of {len(ratios)}, "
            f"median ratio {statistics.median(ratios):.3f}, geometric mean "
            f"{math.exp(statistics.mean(math.log(max(r, 1e-9)) for r in finite)):.3f}")


def table_column(path, column):
    """case -> float value of `column`, from the first Markdown table with a "case" column
    and that column that names the case."""
    rows = {}
    for case, cell in table_cells(path, lambda c: c == column):
        try:
            rows.setdefault(case, float(cell))
        except ValueError:
            continue
    return rows


def score(case_dir, rec):
    out = subprocess.run([sys.executable, a.scorer, "--json", case_dir, rec],
                         capture_output=True, text=True)
    try:
        s = json.loads(out.stdout)
    except ValueError:
        # The scorer itself failed (a missing dependency, say): nothing to measure.
        sys.exit(f"{a.scorer} failed on {rec}:\n{out.stderr}")
    h = s.get("hausdorff")
    # A failed reconstruction (no output) scores as the scorer says, infinitely far.
    return (h if h is not None else math.inf), bool(s.get("topology_ok"))


def run(job, sampling=None, sides=("default", "tuned")):
    """Draws `job`'s case (with `sampling` in place of the case's own, if given) and scores
    the runs of `sides`."""
    name, meta, flags, seed = job
    sampling = sampling or meta["sampling"]
    tag = "" if sampling == meta["sampling"] else f"_{sampling}"
    case = os.path.join(a.work, "cases", f"{name}{tag}_s{seed}")
    if not os.path.exists(os.path.join(case, "points.xy")):
        n = meta["n_points"] - meta.get("n_outliers", 0)
        subprocess.run([a.recurve, "synth", os.path.join(a.data, name), "-o", case, "-n", str(n),
                        "--noise", str(meta["noise_sigma_frac_diag"]),
                        "--outliers", str(meta.get("n_outliers", 0)),
                        "--sampling", sampling, "--seed", str(seed), "-q"],
                       check=True, capture_output=True)
    out = {}
    for side, extra in (("default", []), ("tuned", flags)):
        if side not in sides:
            continue
        rec = os.path.join(a.work, "out", f"{name}{tag}_s{seed}_{side}.json")
        subprocess.run([a.recurve, "reconstruct", os.path.join(case, "points.xy"), "-o", rec, "-q"]
                       + extra, capture_output=True)
        out[side] = score(case, rec)
    return name, seed, out


tuned = tuned_rows(a.tuned)
if not tuned:
    sys.exit(f"{a.tuned}: no row with a 'tuned ⟨d, τ, ξ, n⟩' column")
os.makedirs(os.path.join(a.work, "out"), exist_ok=True)
jobs = []
for name in sorted(tuned):
    mp = os.path.join(a.data, name, "meta.json")
    if not os.path.exists(mp):
        continue
    meta = json.load(open(mp))
    if meta.get("sampling") not in ("uniform", "nonuniform"):
        continue
    jobs += [(name, meta, tuned[name], s) for s in seeds]
with ThreadPoolExecutor(a.jobs) as ex:
    results = list(ex.map(run, jobs))

by = {}
for name, seed, out in results:
    by.setdefault(name, []).append(out)
print(f"| case | default H (mean of {len(seeds)}) | tuned H | ratio | topology wrong, default / tuned |")
print("|---|---|---|---|---|")
ratios = []
for name, outs in sorted(by.items()):
    h0 = statistics.mean(o["default"][0] for o in outs)
    h1 = statistics.mean(o["tuned"][0] for o in outs)
    r = ratio(h0, h1)
    ratios.append(r)
    bad0 = sum(not o["default"][1] for o in outs)
    bad1 = sum(not o["tuned"][1] for o in outs)
    print(f"| {name} | {h0:.4f} | {h1:.4f} | {r:.3f} | {bad0} / {bad1} |")
print()
print(summary(f"cases {len(ratios)}, seeds {a.seeds}", ratios))

if a.own_optimum:
    # The first seed's draws under their case names, for `bench tune`.
    seed = seeds[0]
    own = os.path.join(a.work, f"own_s{seed}")
    os.makedirs(own, exist_ok=True)
    for name in by:
        link = os.path.join(own, name)
        if not os.path.lexists(link):
            os.symlink(os.path.abspath(os.path.join(a.work, "cases", f"{name}_s{seed}")), link)
    table = os.path.join(a.work, f"tune_s{seed}.md")
    with open(table, "w", encoding="utf-8") as f:
        subprocess.run([a.recurve, "bench", "tune", "--cases", own, "-q"], stdout=f, check=True)
    # The table rounds H to 4 decimals; its ratio column (default / tuned, unrounded) gives
    # the optimum from the default run's H, which is the same run as ours.
    tune_ratio = table_column(table, "ratio")
    first = {name: out for name, s_, out in results if s_ == seed}
    print()
    print(f"Seed {seed}: each draw's own tune optimum (`bench tune` on the draws, {table}) against "
          "the defaults and against the parameters tuned on the shared draw of the case")
    print()
    print("| case | default H | shared draw's tuned parameters H | own optimum H | "
          "default / own | shared-tuned / own |")
    print("|---|---|---|---|---|---|")
    r_def, r_tuned = [], []
    for name in sorted(first):
        if not tune_ratio.get(name, 0.0) > 0.0:
            continue
        h0, h1 = first[name]["default"][0], first[name]["tuned"][0]
        h2 = h0 / tune_ratio[name]
        r_def.append(ratio(h0, h2))
        r_tuned.append(ratio(h1, h2))
        print(f"| {name} | {h0:.4f} | {h1:.4f} | {h2:.4f} | {r_def[-1]:.3f} | {r_tuned[-1]:.3f} |")
    print()
    print(summary("defaults against the draw's own optimum", r_def))
    print(summary("the shared draw's tuned parameters against the draw's own optimum", r_tuned))

if a.uniform_twins:
    nu_jobs = [j for j in jobs if j[1]["sampling"] == "nonuniform"]
    with ThreadPoolExecutor(a.jobs) as ex:
        twins = list(ex.map(lambda j: run(j, "uniform", ("default",)), nu_jobs))
    twin_by = {}
    for name, seed, out in twins:
        twin_by.setdefault(name, []).append(out["default"])
    print()
    print(f"Non-uniform draws against their uniform twins (defaults; mean H over seeds {a.seeds})")
    print()
    print("| case | non-uniform H | uniform twin H | ratio | topology wrong, non-uniform / uniform |")
    print("|---|---|---|---|---|")
    r_twin = []
    for name, outs in sorted(twin_by.items()):
        h0 = statistics.mean(o["default"][0] for o in by[name])
        h1 = statistics.mean(o[0] for o in outs)
        r_twin.append(ratio(h0, h1))
        bad0 = sum(not o["default"][1] for o in by[name])
        bad1 = sum(not o[1] for o in outs)
        print(f"| {name} | {h0:.4f} | {h1:.4f} | {r_twin[-1]:.3f} | {bad0} / {bad1} |")
    print()
    print(f"within 1.3x of the uniform twin on {sum(r <= 1.3 for r in r_twin)} of {len(r_twin)}")
