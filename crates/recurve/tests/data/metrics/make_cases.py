"""Build metric-agreement cases for tests/metrics_agreement.rs.

    python3 make_cases.py SCORE_PY DATA_DIR OUT_DIR [CASE ...]

For every CASE (default: all cases of DATA_DIR) a folder OUT_DIR/<name> is written with
points.xy, meta.json, truth.json (if any), recon.json (a deterministic perturbation of the
truth, or without truth a polyline through the input points) and expected.json
(`score.py --json` on it).  A CASE may carry a suffix: "NAME:notruth" drops the truth
(and keeps meta's n_outliers), "NAME:notruth-median" drops the truth and meta's n_outliers
(so the 3x-median 8-NN rule is used).

The perturbations (chosen by flags from a hash of the case name, or forced by the
"@flags" suffix, e.g. "rectangle_n0_o0@cs") are:
  s  keep every 7th vertex (always), plus a smooth sinusoidal offset of 0.2% D
  c  cut every other corner (vertices within 2% D of it are removed)
  p  split the longest curve into two open pieces (away from corners)
  d  drop the last curve (multi-curve truths only)
  f  flip the closed flag of curve 0
  t  add a tiny curve (0.5% D long)
  o  add a stray open curve 10% D outside the bounding box
"""

import json
import os
import shutil
import subprocess
import sys
import zlib

import numpy as np


def load_truth(path):
    with open(path) as f:
        tj = json.load(f)
    curves = [(np.asarray(c["points"], float).reshape(-1, 2), bool(c.get("closed", False)))
              for c in tj["curves"]]
    corners = np.asarray(tj.get("corners") or [], float).reshape(-1, 2)
    return curves, corners


def perturb(curves, corners, D, flags):
    out = []
    for ci, (P, closed) in enumerate(curves):
        if "c" in flags and len(corners):
            keep = np.ones(len(P), bool)
            for k, c in enumerate(corners):
                if k % 2 == 1:
                    keep &= np.hypot(*(P - c).T) > 0.02 * D
            if keep.sum() >= 2:
                P = P[keep]
        idx = list(range(0, len(P), 7))
        if not closed and idx[-1] != len(P) - 1:
            idx.append(len(P) - 1)
        Q = P[idx].copy()
        u = np.arange(len(Q)) / max(len(Q), 1)
        Q[:, 0] += 0.002 * D * np.sin(2 * np.pi * 3 * u + ci)
        Q[:, 1] += 0.002 * D * np.cos(2 * np.pi * 5 * u + 0.5 * ci)
        out.append([Q, closed])
    if "p" in flags and out:
        li = max(range(len(out)), key=lambda i: len(out[i][0]))
        Q, closed = out[li]
        n = len(Q)
        cands = list(range(n // 3, n)) + list(range(0, n // 3))
        far = lambda i: (not len(corners)) or np.min(np.hypot(*(corners - Q[i]).T)) > 0.03 * D
        cut = next((i for i in cands if 2 < i < n - 3 and far(i)), n // 2)
        if closed:
            R = np.vstack([Q[cut:], Q[:1]])
            out[li] = [Q[:cut + 1], False]
            out.append([R, False])
        else:
            out[li] = [Q[:cut + 1], False]
            out.append([Q[cut:], False])
    if "d" in flags and len(out) > 1:
        out.pop()
    if "f" in flags and out:
        out[0][1] = not out[0][1]
    V = np.vstack([P for P, _ in curves])
    lo, hi = V.min(0), V.max(0)
    if "t" in flags:
        out.append([np.array([lo, lo + [0.003 * D, 0.0], lo + [0.003 * D, 0.002 * D]]), False])
    if "o" in flags:
        y = hi[1] + 0.1 * D
        out.append([np.array([[lo[0], y], [0.5 * (lo[0] + hi[0]), y + 0.02 * D], [hi[0], y]]), False])
    return out


def recon_from_points(P):
    """Without truth: a polyline through the input points in file order, split in two."""
    Q = P[::3]
    h = len(Q) // 2
    return [[Q[:h + 1], False], [Q[h:], False]]


def flags_for(name):
    x = zlib.crc32(name.encode())
    f = "s"
    for bit, c in enumerate("cpdfto"):
        if (x >> (3 * bit)) & 1:
            f += c
    return f


def main():
    score_py, data_dir, out_dir = sys.argv[1:4]
    names = sys.argv[4:] or sorted(d for d in os.listdir(data_dir)
                                  if os.path.isdir(os.path.join(data_dir, d)))
    sys.path.insert(0, os.path.dirname(os.path.abspath(score_py)))
    import score  # noqa: E402

    for spec in names:
        name, _, forced = spec.partition("@")
        name, _, mode = name.partition(":")
        src = os.path.join(data_dir, name)
        dst = os.path.join(out_dir, name + (f"-{mode}" if mode else ""))
        os.makedirs(dst, exist_ok=True)
        shutil.copy(os.path.join(src, "points.xy"), dst)
        with open(os.path.join(src, "meta.json")) as f:
            meta = json.load(f)
        tp = os.path.join(src, "truth.json")
        has_truth = os.path.exists(tp) and meta.get("has_truth", True) is not False
        if mode.startswith("notruth"):
            has_truth = False
            meta["has_truth"] = False
            if mode == "notruth-median":
                meta.pop("n_outliers", None)
        with open(os.path.join(dst, "meta.json"), "w") as f:
            json.dump(meta, f, indent=1)
        case = score.load_case(src)
        if has_truth:
            shutil.copy(tp, dst)
            curves, corners = load_truth(tp)
            flags = forced or flags_for(name)
            rec = perturb(curves, corners, case.diag, flags)
        else:
            flags = "points"
            if os.path.exists(os.path.join(dst, "truth.json")):
                os.remove(os.path.join(dst, "truth.json"))
            rec = recon_from_points(case.points)
        doc = {"flags": flags, "curves": [
            {"closed": bool(c), "points": [[round(float(x), 9), round(float(y), 9)] for x, y in P]}
            for P, c in rec]}
        with open(os.path.join(dst, "recon.json"), "w") as f:
            json.dump(doc, f, separators=(",", ":"))
        res = subprocess.run([sys.executable, score_py, dst, os.path.join(dst, "recon.json"),
                              "--json"], capture_output=True, text=True, check=True)
        with open(os.path.join(dst, "expected.json"), "w") as f:
            f.write(res.stdout)
        r = json.loads(res.stdout)
        print(f"{os.path.basename(dst):45s} {flags:8s} topo={r['topology_ok']} "
              f"recall={r['corner_recall']} h={r['hausdorff']}")


if __name__ == "__main__":
    main()
