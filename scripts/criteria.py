#!/usr/bin/env python3
"""Summarize a suite.py result folder against the figures of issue 2 and the anchors.

usage: scripts/criteria.py RESULTS/METHOD/scores.csv [--data ../shared/data] [--anchors ../shared/anchors.md]
"""
import csv, json, os, re, statistics, sys, argparse

ap = argparse.ArgumentParser()
ap.add_argument("scores")
ap.add_argument("--data", default=os.path.join(os.path.dirname(__file__), "../../shared/data"))
ap.add_argument("--anchors", default=os.path.join(os.path.dirname(__file__), "../../shared/anchors.md"))
ap.add_argument("--cases", action="store_true", help="print the per-case table")
a = ap.parse_args()

rows = list(csv.DictReader(open(a.scores)))
def f(x):
    try:
        return float(x)
    except (TypeError, ValueError):
        return None

anchors = {}
if os.path.exists(a.anchors):
    for line in open(a.anchors):
        m = re.match(r"\| (\S+) \|.*\| ([0-9.]+) \|$", line.strip())
        if m:
            anchors[m.group(1)] = float(m.group(2))

meta = {}
for r in rows:
    mp = os.path.join(a.data, r["case"], "meta.json")
    meta[r["case"]] = json.load(open(mp)) if os.path.exists(mp) else {}

def crossing(name):
    return name.startswith("hershey-") or name.startswith("crossing")

groups = {"A: noise<=1%, no outliers, >=200 pts": [], "B: noise 2%": [], "C: outliers, noise<=2%": [], "D: corners, noise<=1%": []}
fails = 0
beat = []
for r in rows:
    m = meta[r["case"]]
    if r["failed"] == "True":
        fails += 1
    if m.get("has_truth") is False or f(r["hausdorff"]) is None:
        continue
    noise = 100 * (m.get("noise_sigma_frac_diag") or 0)
    outl = m.get("n_outliers") or 0
    n = m.get("n_points") or 0
    if noise <= 1 and outl == 0 and n >= 200:
        groups["A: noise<=1%, no outliers, >=200 pts"].append(r)
    if abs(noise - 2) < 1e-9:
        groups["B: noise 2%"].append(r)
    if outl > 0 and noise <= 2:
        groups["C: outliers, noise<=2%"].append(r)
    if re.match(r"(glyph|rectangle|star|gear|hexnut)", r["case"]) and noise <= 1 and f(r["corner_recall"]) is not None:
        groups["D: corners, noise<=1%"].append(r)
    if r["case"] in anchors:
        beat.append((r["case"], f(r["hausdorff"]), anchors[r["case"]]))

print(f"cases: {len(rows)}, failures: {fails}")
for g, rs in groups.items():
    hs = [f(r["hausdorff"]) for r in rs]
    line = f"{g}: n={len(rs)} median H={statistics.median(hs):.4f}" if hs else g
    if g.startswith("A"):
        topo = [r for r in rs if not crossing(r["case"])]
        ok = sum(r["topology_ok"] == "True" for r in topo)
        line += f", topology_ok {ok}/{len(topo)} (non-crossing)"
    if g.startswith("D"):
        cr = [f(r["corner_recall"]) for r in rs]
        line += f", mean corner recall={statistics.mean(cr):.3f}"
    print(line)
nb = sum(h <= b for _, h, b in beat)
print(f"beats best anchor on {nb}/{len(beat)} cases")
if a.cases:
    print("| case | H | topo | corners | best other | beats |")
    print("|---|---|---|---|---|---|")
    for c, h, b in beat:
        r = next(r for r in rows if r["case"] == c)
        print(f"| {c} | {h:.4f} | {'T' if r['topology_ok']=='True' else '-'} | {r['corner_recall'] or '-'} | {b:.4f} | {'yes' if h <= b else 'no'} |")
