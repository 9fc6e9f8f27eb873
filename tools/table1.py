#!/usr/bin/env python3
"""Reproduce the paper's Table 1 layout with quadlod: for each mesh, the tri-to-quad input
and simplified levels, measured by `quadlod stats --reference ORIG --json`.

Usage: tools/table1.py [--bin target/release/quadlod] [--out out/table1] [--simplify-args "ARGS"]
                      [MESH[:N1,N2..]] ...
Default meshes: the shared set (../shared/data/meshes), levels 1/3 and 1/7 of the input
quads, and the paper's bunny levels 11000, 5000, 3000. Times are wall-clock seconds of the
`simplify` command (load + tri-to-quad + simplification + write). --simplify-args passes
options to every `simplify` (e.g. "--no-creases" for the simplifier without automatic creases).
"""
import argparse, json, os, subprocess, sys, time

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(HERE)
DATA = os.path.join(ROOT, "..", "shared", "data", "meshes")
DEFAULT = ["bunny.obj:11000,5000,3000", "fertility.off", "fandisk.obj", "fandisk_quad.off", "moai.obj",
           "demosthenes.obj", "spot_quad.obj", "amo.ply", "knight.off", "woody.obj", "beetle.obj", "spot_control.obj"]


def stats(binary, mesh, ref):
    out = subprocess.run([binary, "-q", "stats", mesh, "--reference", ref, "--json"], capture_output=True, text=True, check=True)
    return json.loads(out.stdout)


def row(label, s, t=None):
    h = s["homeometry"]["all"] or {}
    v = s["valence"]
    rc = s.get("reference_comparison") or {}
    r = rc.get("hausdorff") or {}
    flipped = (rc.get("flipped") or {}).get("flipped_faces", 0)
    return "| %s | %d | %s | %.1f | %.2f | %.2f | %.3f | %.3f | %.3f | %.2f | %d | %s |" % (
        label, s["counts"]["quads"], v["max"], v["regular_interior_pct"] or 0, h.get("min", 0), h.get("max", 0),
        h.get("std", 0), h.get("var", 0), r.get("mean", 0) * 1e3, r.get("max", 0) * 1e3, flipped,
        "%.2f" % t if t is not None else "")


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--bin", default=os.path.join(ROOT, "target", "release", "quadlod"))
    ap.add_argument("--out", default=os.path.join(ROOT, "out", "table1"))
    ap.add_argument("--simplify-args", default="", help="extra options of every simplify command")
    ap.add_argument("meshes", nargs="*")
    a = ap.parse_args()
    os.makedirs(a.out, exist_ok=True)
    print("| model | quads | val max | reg % | h. min | h. max | h. std | h. var | dist mean e-3 | dist max e-3 | flipped | time s |")
    print("|---|---|---|---|---|---|---|---|---|---|---|---|")
    for spec in a.meshes or DEFAULT:
        name, _, levels = spec.partition(":")
        src = name if os.path.exists(name) else os.path.join(DATA, name)
        if not os.path.exists(src):
            print("| %s | missing |" % name)
            continue
        base = os.path.splitext(os.path.basename(src))[0]
        m0 = os.path.join(a.out, base + ".m0.obj")
        # the input row: the tri-to-quad conversion of a triangle mesh, or a quad mesh as read
        if subprocess.run([a.bin, "-q", "quadrangulate", src, m0], capture_output=True).returncode != 0:
            subprocess.run([a.bin, "-q", "convert", src, m0], check=True, capture_output=True)
        s0 = stats(a.bin, m0, src)
        n0 = s0["counts"]["quads"]
        print(row(base + " (input)", s0))
        targets = [int(x) for x in levels.split(",")] if levels else [round(n0 / 3), round(n0 / 7)]
        for n in targets:
            out = os.path.join(a.out, "%s.%d.obj" % (base, n))
            t0 = time.time()
            extra = a.simplify_args.split()
            subprocess.run([a.bin, "-q", "simplify", src, "--quads", str(n), "-o", out] + extra, check=True, capture_output=True)
            t = time.time() - t0
            print(row("", stats(a.bin, out, src), t))
        sys.stdout.flush()


if __name__ == "__main__":
    main()
