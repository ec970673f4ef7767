"""Reads files written by `recurve` with third-party libraries and checks every curve.

Usage: check_outputs.py MANIFEST.json

MANIFEST is a list of {"kind": "dxf" | "geojson" | "wkt", "file": PATH, "expected": PATH};
each expected file is {"curves": [{"closed": bool, "coords": [[x, y(, z)], ...]}]} (a closed
curve does not repeat its first vertex). DXF is read with ezdxf (and audited), GeoJSON and WKT
with shapely. Each file must hold the expected curves in order, with their closed flags and
coordinates within 1e-9 relative to the largest coordinate magnitude.

Exit status: 0 all good, 1 a check failed, 3 ezdxf or shapely is not installed.
"""

import json
import sys

REL_TOL = 1e-9

try:
    import ezdxf
    import shapely
    import shapely.geometry
    import shapely.wkt
except ImportError as e:  # the Rust test turns this into a skip (or a failure in CI)
    print(f"missing third-party reader: {e}", file=sys.stderr)
    sys.exit(3)


def read_dxf(path):
    doc = ezdxf.readfile(path)
    auditor = doc.audit()
    if auditor.has_errors:
        raise ValueError(f"ezdxf audit found {len(auditor.errors)} errors")
    out = []
    for e in doc.modelspace():
        kind = e.dxftype()
        if kind == "LWPOLYLINE":
            out.append((bool(e.closed), [list(p) for p in e.get_points("xy")]))
        elif kind == "POLYLINE":
            pts = [list(v.dxf.location) for v in e.vertices]
            out.append((bool(e.is_closed), pts))
        else:
            raise ValueError(f"unexpected entity {kind}")
    return out


def ring(coords):
    pts = [list(c) for c in coords]
    if len(pts) >= 2 and pts[0] == pts[-1]:
        pts = pts[:-1]
    return pts


def from_shapely(g, flag=None):
    if g.geom_type == "Polygon":
        closed, pts = True, ring(g.exterior.coords)
    elif g.geom_type == "LineString":
        closed, pts = False, [list(c) for c in g.coords]
    else:
        raise ValueError(f"unexpected geometry {g.geom_type}")
    if not g.is_valid and g.geom_type == "LineString":
        raise ValueError("invalid LineString")
    if flag is not None and flag != closed:
        raise ValueError(f"properties.closed={flag} but geometry is {g.geom_type}")
    return closed, pts


def read_geojson(path):
    with open(path) as f:
        doc = json.load(f)
    if doc.get("type") != "FeatureCollection":
        raise ValueError("not a FeatureCollection")
    return [
        from_shapely(shapely.geometry.shape(ft["geometry"]), ft["properties"]["closed"])
        for ft in doc["features"]
    ]


def read_wkt(path):
    with open(path) as f:
        g = shapely.wkt.loads(f.read())
    if g.geom_type != "GeometryCollection":
        raise ValueError(f"not a GeometryCollection: {g.geom_type}")
    return [from_shapely(c) for c in g.geoms]


READERS = {"dxf": read_dxf, "geojson": read_geojson, "wkt": read_wkt}


def compare(got, expected):
    want = [(c["closed"], c["coords"]) for c in expected["curves"]]
    if len(got) != len(want):
        return f"{len(got)} curves, expected {len(want)}"
    scale = max([1e-300] + [abs(v) for _, cs in want for p in cs for v in p])
    tol = REL_TOL * scale
    for k, ((gc, gp), (wc, wp)) in enumerate(zip(got, want)):
        if gc != wc:
            return f"curve {k}: closed={gc}, expected {wc}"
        if len(gp) != len(wp):
            return f"curve {k}: {len(gp)} vertices, expected {len(wp)}"
        for i, (a, b) in enumerate(zip(gp, wp)):
            if len(a) < len(b):
                return f"curve {k} vertex {i}: {len(a)} coordinates, expected {len(b)}"
            if any(abs(x - y) > tol for x, y in zip(a, b)):
                return f"curve {k} vertex {i}: {a} != {b} (tolerance {tol:g})"
    return None


def main():
    with open(sys.argv[1]) as f:
        manifest = json.load(f)
    failures = []
    for item in manifest:
        try:
            got = READERS[item["kind"]](item["file"])
            with open(item["expected"]) as f:
                problem = compare(got, json.load(f))
        except Exception as e:  # any reader failure is a failed check
            problem = f"{type(e).__name__}: {e}"
        if problem:
            failures.append(f"{item['file']}: {problem}")
    for line in failures:
        print(line)
    print(f"checked {len(manifest)} files, {len(failures)} failed "
          f"(ezdxf {ezdxf.__version__}, shapely {shapely.__version__})")
    sys.exit(1 if failures else 0)


if __name__ == "__main__":
    main()
