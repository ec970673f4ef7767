"""Edge-case reconstructions for tests/metrics_agreement.rs.

    python3 make_edge_cases.py SCORE_PY DATA_DIR OUT_DIR [--thin N]

Writes OUT_DIR/edge-*/ folders (points.xy thinned to every N-th line, default 5; meta.json;
truth.json; recon.json; expected.json = score.py --json):
  edge-copy-rectangle   the truth itself (exact ties between adjacent segments everywhere)
  edge-center-ellipse   a small circle at the centre of a closed truth (equidistant queries)
  edge-far-star         the truth moved 5 units away (all queries far, no overlap, no match)
  edge-odd-hexnut       subsampled truth plus a 1-point closed, a 2-point closed and a 1-point
                        open curve
  edge-text-B           plain-text reconstruction (blocks, closed by a repeated first point)
"""
import json
import os
import shutil
import subprocess
import sys

import numpy as np

score_py, S, OUT = sys.argv[1:4]
thin = int(sys.argv[sys.argv.index("--thin") + 1]) if "--thin" in sys.argv else 5


def mk(name, src, recon_text):
    d = os.path.join(OUT, name)
    os.makedirs(d, exist_ok=True)
    for f in ["meta.json", "truth.json"]:
        shutil.copy(os.path.join(S, src, f), d)
    with open(os.path.join(S, src, "points.xy")) as f:
        lines = f.readlines()
    with open(os.path.join(d, "points.xy"), "w") as f:
        f.writelines(lines[::thin])
    with open(os.path.join(d, "recon.json"), "w") as f:
        f.write(recon_text)
    r = subprocess.run([sys.executable, score_py, d, os.path.join(d, "recon.json"), "--json"],
                       capture_output=True, text=True, check=True)
    with open(os.path.join(d, "expected.json"), "w") as f:
        f.write(r.stdout)
    e = json.loads(r.stdout)
    print(name, e["failed"], e["topology_ok"], e["n_matched"], e["hausdorff"], e["corner_recall"])


def truth(src):
    with open(os.path.join(S, src, "truth.json")) as f:
        return json.load(f)


with open(os.path.join(S, "rectangle_n0_o0", "truth.json")) as f:
    mk("edge-copy-rectangle", "rectangle_n0_o0", f.read())

P = np.array(truth("ellipse-sparse-114")["curves"][0]["points"])
c = P.mean(0)
circ = [[float(c[0] + 0.01 * np.cos(a)), float(c[1] + 0.01 * np.sin(a))]
        for a in np.linspace(0, 6.28, 50)]
mk("edge-center-ellipse", "ellipse-sparse-114",
   json.dumps({"curves": [{"closed": True, "points": circ}]}))

P = np.array(truth("star5_n0.5_o0")["curves"][0]["points"])
mk("edge-far-star", "star5_n0.5_o0",
   json.dumps({"curves": [{"closed": True, "points": (P[::5] + [5, 5]).tolist()}]}))

t = truth("hexnut_n0_o0")
cur = [{"closed": c["closed"], "points": c["points"][::3]} for c in t["curves"]]
cur += [{"closed": True, "points": [[0.1, 0.1]]},
        {"closed": True, "points": [[0.2, 0.2], [0.3, 0.25]]},
        {"closed": False, "points": [[0.5, 0.5]]}]
mk("edge-odd-hexnut", "hexnut_n0_o0", json.dumps({"curves": cur}))

t = truth("glyph-dejavusans-B_n0.5_o0_nu")
txt = "# text recon\n" + "\n\n".join(
    "\n".join(f"{x} {y}" for x, y in (c["points"][::4] + ([c["points"][0]] if c["closed"] else [])))
    for c in t["curves"])
mk("edge-text-B", "glyph-dejavusans-B_n0.5_o0_nu", txt)
