#!/usr/bin/env python3
"""Tri-to-quad comparison table: `quadlod quadrangulate` against one Catmull-Clark step and
MeshLab's smart triangle pairing, on every mesh of the shared set (issue 3).

    tools/tri2quad_compare.py [--eval DIR] [--bin PATH] [--out DIR] [MESH ...]

* ours:    target/release/quadlod quadrangulate IN OUT --json (quad inputs with
           --triangulate-quads); its own Table 1 numbers, cross-checked by running the
           evaluator's qmetrics.py on the written OBJ (the "check" column: max difference).
* cc1:     the evaluator's baselines.py --methods cc1 (pymeshlab Catmull-Clark, 1 step).
* pairing: baselines.py --methods pairing (MeshLab "tri to quad by smart triangle pairing").

The evaluator (../shared/eval, copied somewhere writable and set up with its setup.sh) is
optional: without --eval only our rows are printed. It is never a dependency of the crate.
Regularity is % of interior vertices with valence 4; homeometry pools edges/mu and
diagonals/(sqrt2 mu) (std is what the paper's Table 1 calls "variance"). Times: ours is the
conversion call alone (no I/O); the baselines' is pymeshlab's filter time.
"""
import argparse
import json
import os
import subprocess
import sys

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(HERE)


def run(cmd):
    p = subprocess.run(cmd, capture_output=True, text=True)
    if p.returncode != 0:
        raise RuntimeError(f"{' '.join(cmd)}: exit {p.returncode}\n{p.stderr}")
    return p.stdout


def qmetrics(evaldir, path):
    py = os.path.join(evaldir, ".venv/bin/python")
    d = json.loads(run([py, os.path.join(evaldir, "qmetrics.py"), path, "--json", "--no-flip"]))
    h, v, c = d["homeometry"], d["valence"], d["counts"]
    return {"quads": c["quads"], "tris": c["triangles"], "reg": v["regular_interior_pct"], "maxv": v["max"],
            "hmin": h["min"], "hmax": h["max"], "hstd": h["std"], "hvar": h["var"]}


def ours(binary, mesh, out):
    cmd = [binary, "quadrangulate", mesh, out, "--json", "-q"]
    try:
        d = json.loads(run(cmd))
    except RuntimeError as e:
        if "already a pure quad mesh" not in str(e):
            raise
        d = json.loads(run(cmd + ["--triangulate-quads"]))
    q, r = d["quality"], d["report"]
    return {"tris_in": r["triangles_in"], "quads": q["quads"], "tris": 0, "reg": q["regular_pct"],
            "maxv": q["max_valence"], "hmin": q["homeometry_min"], "hmax": q["homeometry_max"],
            "hstd": q["homeometry_std"], "hvar": q["homeometry_var"], "s": d["seconds"],
            "note": f"{r['border_splits']} split, {r['crawled_triangles']} crawled"}


def baselines(evaldir, mesh, outdir):
    py = os.path.join(evaldir, ".venv/bin/python")
    d = json.loads(run([py, os.path.join(evaldir, "baselines.py"), mesh, "--out", outdir, "--methods",
                        "cc1,pairing", "--json", "--no-pymeshlab-save-check"]))
    rows = {}
    for rec in d["results"]:
        if "file" not in rec:
            rows[rec["method"]] = {"error": rec.get("error", rec.get("skipped", "?"))}
            continue
        m = qmetrics(evaldir, rec["file"])
        m["s"] = rec["filter_s"]
        m["tris_in"] = d["input_triangles"]
        rows[rec["method"]] = m
    return rows


def fmt(row, name):
    if "error" in row:
        return f"| {name} | error: {row['error'][:60]} |" + " |" * 9
    faces = f"{row['quads']:,}" + (f" + {row['tris']:,} tris" if row.get("tris") else "")
    return (f"| {name} | {row['tris_in']:,} | {faces} | {row['reg']:.1f} | {row['maxv']} | {row['hmin']:.3f} | "
            f"{row['hmax']:.2f} | {row['hstd']:.3f} | {row['hvar']:.3f} | {row['s']:.3f} | {row.get('note', '')} |")


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("meshes", nargs="*")
    ap.add_argument("--eval", help="a set-up copy of ../shared/eval (with .venv)")
    ap.add_argument("--bin", default=os.path.join(ROOT, "target/release/quadlod"))
    ap.add_argument("--out", default="/tmp/tri2quad_compare")
    a = ap.parse_args()
    meshes = a.meshes or sorted(
        os.path.join(ROOT, "../shared/data/meshes", f) for f in os.listdir(os.path.join(ROOT, "../shared/data/meshes"))
        if f.rsplit(".", 1)[-1] in ("obj", "off", "ply"))
    os.makedirs(a.out, exist_ok=True)
    print("| mesh / method | tris in | faces out | % regular | max val | h min | h max | h std | h var | time s | notes |")
    print("|---|---|---|---|---|---|---|---|---|---|---|")
    for mesh in meshes:
        stem = os.path.splitext(os.path.basename(mesh))[0]
        out = os.path.join(a.out, f"{stem}.quadlod.obj")
        mine = ours(a.bin, mesh, out)
        if a.eval:
            chk = qmetrics(a.eval, out)
            diff = max(abs(chk[k] - mine[k]) for k in ("reg", "hmin", "hmax", "hstd", "hvar"))
            mine["note"] += f"; qmetrics diff {diff:.1e}"
        print(f"| **{os.path.basename(mesh)}** | | | | | | | | | | |")
        print(fmt(mine, "quadlod"))
        if a.eval:
            b = baselines(a.eval, mesh, os.path.join(a.out, "baselines"))
            for name in ("cc1", "pairing"):
                print(fmt(b.get(name, {"error": "missing"}), {"cc1": "Catmull-Clark x1", "pairing": "MeshLab pairing"}[name]))
        sys.stdout.flush()


if __name__ == "__main__":
    main()
