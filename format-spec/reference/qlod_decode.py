#!/usr/bin/env python3
"""An independent `.qlod` decoder, written from `format-spec/qlod.md` alone (not from the
Rust code), to check that the specification is complete and exact.

    python3 format-spec/reference/qlod_decode.py            # check every test vector
    python3 format-spec/reference/qlod_decode.py FILE N     # print level N as raw.txt

It needs only Python 3 and the `zstd` command-line tool (for the zstd frames, §3.7). It
decodes the container (§4, §5, §10, §11), the base mesh (§7) and the records (§8), moves
between levels by refining and coarsening (§9), and checks every vector of
`format-spec/vectors/`: the integer positions and faces of each listed level, reached both
ways, against `*.raw.txt`, and the single-precision model-unit positions (§6) against the
values in `*.obj`. It checks what it needs to decode correctly; it is not a validating
reader (§12).
"""

import math
import struct
import subprocess
import sys
import zlib
from pathlib import Path

VECTORS = Path(__file__).resolve().parent.parent / "vectors"


class Bad(Exception):
    pass


def u32(b, at):
    return struct.unpack_from("<I", b, at)[0]


def crc32(b):
    # §3.5: CRC-32/ISO-HDLC is zlib's crc32
    return zlib.crc32(b) & 0xFFFFFFFF


def unzstd(frame, n):
    out = subprocess.run(["zstd", "-d", "-c", "-q"], input=frame, capture_output=True, check=True).stdout
    if len(out) != n:
        raise Bad("zstd frame is not %d bytes" % n)
    return out


class Reader:
    """Varints (§3.2), zig-zag (§3.3), ids (§3.4) over one byte string."""

    def __init__(self, b):
        self.b, self.at = b, 0

    def left(self):
        return len(self.b) - self.at

    def u8(self):
        x = self.b[self.at]
        self.at += 1
        return x

    def varint(self):
        v = 0
        for i in range(10):
            x = self.u8()
            v |= (x & 0x7F) << (7 * i)
            if x & 0x80 == 0:
                if i > 0 and x == 0:
                    raise Bad("over-long varint")
                return v
        raise Bad("varint too long")

    def svarint(self):
        u = self.varint()
        s = (u >> 1) ^ -(u & 1)
        if not -(2**31) <= s < 2**31:
            raise Bad("svarint out of range")
        return s

    def id(self, count):
        w = 1 if count <= 1 << 8 else 2 if count <= 1 << 16 else 3 if count <= 1 << 24 else 4
        v = int.from_bytes(self.b[self.at : self.at + w], "little")
        self.at += w
        if v >= count:
            raise Bad("id %d >= %d" % (v, count))
        return v


def step(c, j):
    return 4 * (c // 4) + (c + j) % 4


class Mesh:
    """The mesh model of §7.1: corners `C` (4 per face) and grid positions."""

    def __init__(self, bits):
        self.C, self.pos, self.max = [], [], (1 << bits) - 1

    def corners_of(self, v):
        return [c for c, x in enumerate(self.C) if x == v]

    def out(self, c):
        return self.C[step(c, 1)]

    def inn(self, c):
        return self.C[step(c, 3)]

    def next_around(self, c):
        for x in self.corners_of(self.C[c]):
            if self.out(x) == self.inn(c):
                return x
        return None

    def prev_around(self, c):
        for x in self.corners_of(self.C[c]):
            if self.inn(x) == self.out(c):
                return x
        return None

    def p(self, v):
        return self.pos[v]

    def on_grid(self, p):
        if any(x < 0 or x > self.max for x in p):
            raise Bad("off the grid")
        return list(p)


def add(a, b):
    return [x + y for x, y in zip(a, b)]


def sub(a, b):
    return [x - y for x, y in zip(a, b)]


def scale(a, s):
    return [x * s for x in a]


def half(a):
    return [x // 2 for x in a]  # floor, §1


class File:
    def __init__(self, b):
        # §5
        self.major = struct.unpack_from("<H", b, 4)[0]
        if b[:4] != b"QLOD" or self.major not in (1, 2):
            raise Bad("not a version 1 or 2 qlod file")
        hl = u32(b, 8)
        if u32(b, 80) != crc32(b[:80]) or u32(b, 12) != 0:
            raise Bad("header")
        self.bits = b[16]
        self.qb, self.vb, self.qf, self.vf, self.nchunks, self.step_full = struct.unpack_from("<6I", b, 20)
        self.origin = struct.unpack_from("<3d", b, 48)
        self.cell = struct.unpack_from("<d", b, 72)[0]
        # §4
        at, secs = hl, {}
        while at < len(b):
            kind, flags, length, crc, _ = struct.unpack_from("<IIQII", b, at)
            payload = b[at + 24 : at + 24 + length]
            if kind in (1, 2, 3):
                if crc32(payload) != crc:
                    raise Bad("section %d crc" % kind)
            if kind in (1, 2, 3, 4):
                secs[kind] = payload
            elif not flags & 1:
                raise Bad("unknown required section")
            at += 24 + length
        # §10
        self.index = [struct.unpack_from("<QIIIIIfI", secs[1], 36 * i) for i in range(self.nchunks)]
        # §11
        n = u32(secs[2], 0)
        self.levels = [struct.unpack_from("<If", secs[2], 4 + 8 * i) for i in range(n)]
        # §7.2
        base = secs[3]
        self.base_raw = unzstd(base[4:], u32(base, 0))
        # §10, §8.1: every chunk parsed into transitions
        self.transitions = []
        v, f = self.vb, self.qb
        for off, clen, dlen, records, qend, vend, _err, crc in self.index:
            z = secs[4][off : off + clen]
            if crc32(z) != crc:
                raise Bad("chunk crc")
            if self.major == 1:
                recs, v, f = parse_chunk(unzstd(z, dlen), v, f)
            else:
                recs, v, f = parse_chunk_v2(streams_of(z, dlen), v, f)
            if len(recs) != records or (v, f) != (vend, qend):
                raise Bad("chunk counts")
            # group into transitions: a move batch or a split that does not follow a move
            # batch starts one
            for r in recs:
                if r[0] == "moves" or (r[0] == "split" and not (self.transitions and self.transitions[-1][-1][0] == "moves")):
                    self.transitions.append([])
                self.transitions[-1].append(r)
        if len(self.transitions) != self.qf - self.qb:
            raise Bad("transitions")

    def base_mesh(self):
        m = Mesh(self.bits)
        r = Reader(self.base_raw)
        last = [0, 0, 0]
        for _ in range(self.qb):
            q = []
            for i in range(4):
                code = r.varint()
                nxt = len(m.pos)
                if code > nxt:
                    raise Bad("base corner")
                if code == 0:
                    if i == 0:
                        pred = last
                    elif i < 3:
                        pred = m.p(q[i - 1])
                    else:
                        pred = sub(add(m.p(q[0]), m.p(q[2])), m.p(q[1]))
                    p = m.on_grid(add(pred, [r.svarint() for _ in range(3)]))
                    m.pos.append(p)
                    last = p
                    q.append(nxt)
                else:
                    q.append(nxt - code)
            m.C.extend(q)
        if len(m.pos) != self.vb or r.left():
            raise Bad("base counts")
        return m

    def s(self, n):
        # §8.4
        return max(1, math.isqrt(self.step_full**2 * self.qf // n))


def parse_chunk(b, v, f):
    """§8.1: the records of one decompressed chunk, as tuples."""
    r, out = Reader(b), []
    while r.left():
        op = r.u8()
        kind = op & 3
        if kind == 0:
            n = r.varint()
            moves, prev = [], -1
            for _ in range(n):
                prev = prev + 1 + r.varint()
                moves.append((prev, [r.svarint() for _ in range(3)]))
            out.append(("moves", moves))
        elif kind == 1:
            mode, form = (op >> 2) & 3, (op >> 4) & 3
            flags = r.u8()
            k = r.id(v)
            sel = r.varint() if form != 3 else 0
            rr = [r.svarint() for _ in range(3)]
            e = [r.svarint() for _ in range(3)]
            dangling = form in (1, 2) and not op & 0x80
            g = [r.svarint() for _ in range(3)] if dangling else None
            out.append(("split", dict(k=k, mode=mode, form=form, rotate=bool(op & 0x40), side=bool(op & 0x80),
                                      rot=flags & 3, parity=(flags >> 2) & 7, sel=sel, r=rr, e=e, g=g)))
            v += 2 if dangling else 1
            f += 1
        elif kind == 2:
            out.append(("vrot", r.id(v)))
        else:
            out.append(("erot", r.id(f), (op >> 2) & 3, (op >> 4) & 1))
    return out, v, f


STREAMS = 14  # §8.7, in this order:
OPS, FLAGS, ID_LO, ID_HI, SEL, COARSE, RES_LO, RES_HI, DANGLING, COUNTS, NEAR_GAPS, FAR_GAPS, NEAR_D, FAR_D = range(STREAMS)


def streams_of(z, dlen):
    """§10, version 2: the stream table, then each stream (a zstd frame, or stored)."""
    r = Reader(z)
    lens = [(r.varint(), r.varint()) for _ in range(STREAMS)]
    if sum(n for n, _ in lens) != dlen:
        raise Bad("stream lengths")
    out, at = [], r.at
    for n, zl in lens:
        if zl > n:
            raise Bad("stream frame longer than its stream")
        part = z[at : at + zl]
        out.append(Reader(part if zl == n else unzstd(part, n)))
        at += zl
    if at != len(z):
        raise Bad("chunk length")
    return out


def parse_chunk_v2(s, v, f):
    """§8.7: the records of one version 2 chunk, from its streams, as parse_chunk's."""
    out = []

    def id_(count):
        w = 1 if count <= 1 << 8 else 2 if count <= 1 << 16 else 3 if count <= 1 << 24 else 4
        x = s[ID_LO].u8() | int.from_bytes(bytes(s[ID_HI].u8() for _ in range(w - 1)), "little") << 8
        if x >= count:
            raise Bad("id %d >= %d" % (x, count))
        return x

    while s[OPS].left():
        op = s[OPS].u8()
        kind = op & 3
        if kind == 0:
            n, m = s[COUNTS].varint(), s[COUNTS].varint()
            if not 1 <= n <= v or m > n:
                raise Bad("move counts")
            moves, prev = [], -1
            for _ in range(m):
                prev = prev + 1 + s[NEAR_GAPS].varint()
                if prev >= 256:
                    raise Bad("near index")
                moves.append((("near", prev), [s[NEAR_D].svarint() for _ in range(3)]))
            prev = -1
            for _ in range(n - m):
                prev = prev + 1 + s[FAR_GAPS].varint()
                if prev >= v:
                    raise Bad("move id")
                moves.append((("far", prev), [s[FAR_D].svarint() for _ in range(3)]))
            out.append(("moves", moves))
        elif kind == 1:
            mode, form = (op >> 2) & 3, (op >> 4) & 3
            flags = s[FLAGS].u8()
            k = id_(v)
            sel = s[SEL].varint() if form != 3 else 0
            rr = [s[COARSE].svarint() for _ in range(3)]
            e = []
            for _ in range(3):
                u = s[RES_LO].u8() | s[RES_HI].varint() << 8
                e.append((u >> 1) ^ -(u & 1))
            dangling = form in (1, 2) and not op & 0x80
            g = [s[DANGLING].svarint() for _ in range(3)] if dangling else None
            out.append(("split", dict(k=k, mode=mode, form=form, rotate=bool(op & 0x40), side=bool(op & 0x80),
                                      rot=flags & 3, parity=(flags >> 2) & 7, sel=sel, r=rr, e=e, g=g)))
            v += 2 if dangling else 1
            f += 1
        elif kind == 2:
            out.append(("vrot", id_(v)))
        else:
            out.append(("erot", id_(f), (op >> 2) & 3, (op >> 4) & 1))
    if any(x.left() for x in s):
        raise Bad("stream bytes left over")
    return out, v, f


def near(m, k):
    """§8.2: the vertices near k that a version 2 move batch names by index."""
    out, seen = [], {k}

    def ring(u, budget):
        for c in m.corners_of(u):
            if budget == 0:
                break
            budget -= 1
            for j in (1, 2, 3):
                w = m.C[step(c, j)]
                if w not in seen and len(out) < 256:
                    seen.add(w)
                    out.append(w)
        return budget

    ring(k, -1)
    budget = 1024
    for u in out[: len(out)]:
        if len(out) >= 256 or budget == 0:
            break
        budget = ring(u, budget)
    return out


def rotate_vertex(m, v, refine):
    """§8.5"""
    new = {}
    for c in m.corners_of(v):
        a = [m.C[step(c, i)] for i in range(4)]
        h = m.next_around(c) if refine else m.prev_around(c)
        if h is None:
            raise Bad("vertex rotation on the border")
        far = m.C[step(h, 2)]
        new[c] = (a[2], a[3], far) if refine else (far, a[1], a[2])
    for c, n in new.items():
        for i in range(3):
            m.C[step(c, i + 1)] = n[i]


def rotate_edge(m, face, corner, cw):
    """§8.6, refining direction of a record."""
    c0 = 4 * face + corner
    a, b = m.C[c0], m.out(c0)
    cb = next((x for x in m.corners_of(b) if m.out(x) == a), None)
    if cb is None:
        raise Bad("border edge")
    c, d = m.C[step(c0, 2)], m.C[step(c0, 3)]
    e, h = m.C[step(cb, 2)], m.C[step(cb, 3)]
    if not cw:
        m.C[step(c0, 1)], m.C[step(cb, 1)] = e, c
    else:
        m.C[c0], m.C[cb] = h, d


def split(m, sp, s):
    """§8.3 and §8.4, refining."""
    k, form = sp["k"], sp["form"]
    cs = m.corners_of(k)
    val = len(cs)
    border_out = next((c for c in cs if m.prev_around(c) is None), None)
    border_in = next((c for c in cs if m.next_around(c) is None), None)
    if form == 0:
        j, count = sp["sel"] // (val + 1), sp["sel"] % (val + 1)
        if j >= val or count == 0:
            raise Bad("fan")
        first = cs[j]
    elif form == 1:
        if sp["sel"] > val or (sp["sel"] == 0 and sp["side"]) or border_out is None:
            raise Bad("fan")
        first, count = border_out, sp["sel"]
    elif form == 2:
        if sp["sel"] > val or (sp["sel"] == val and (sp["side"] or border_in is None)):
            raise Bad("fan")
        first, count = (cs[sp["sel"]] if sp["sel"] < val else None), None
    # a dangling split with sel 0 (BorderCount) or val (FaceBorder) moves no face
    empty = form == 3 or (form == 1 and sp["sel"] == 0) or (form == 2 and sp["sel"] == val)
    walk = []
    if not empty:
        walk = [first]
        wrapped = False
        while count is None or len(walk) < count:
            c = m.next_around(walk[-1])
            if c is None:
                if count is None:
                    break
                # a FaceCount walk wraps across k's border once (§8.3)
                if form != 0 or wrapped or border_out is None:
                    raise Bad("walk")
                wrapped, c = True, border_out
            if c == first or len(walk) >= val:
                raise Bad("walk")
            walk.append(c)
        last = walk[-1]
    NEW = "new"
    if form == 0:
        b, d = m.out(first), m.inn(last)
    elif form == 1:
        b, d = (m.inn(border_in) if sp["side"] else NEW), (m.inn(last) if walk else m.out(border_out))
    elif form == 2:
        b, d = (m.out(first) if walk else m.inn(border_in)), (m.out(border_out) if sp["side"] else NEW)
    else:
        b, d = m.inn(border_in), m.out(border_out)
    if b == d or b == k or d == k:
        raise Bad("repeated corner")
    if form == 3:
        x, z = border_in, border_out
    else:
        x = None if b == NEW else next((c for c in cs if m.inn(c) == b), None)
        z = None if d == NEW else next((c for c in cs if m.out(c) == d), None)
    B = sub(m.p(k), scale(sp["r"], s))
    e = sp["e"]
    if sp["mode"] == 0:
        px = None if x is None else sub(add(m.p(b), m.p(m.C[step(x, 1)])), m.p(m.C[step(x, 2)]))
        pz = None if z is None else sub(add(m.p(d), m.p(m.C[step(z, 3)])), m.p(m.C[step(z, 2)]))
        P = half(add(px, pz)) if px and pz else px or pz or B
        K = add(P, e)
        par = [(sp["parity"] >> a) & 1 for a in range(3)]
        W = sub(add(scale(B, 2), par), K)
    else:
        K = B
        if b == NEW or d == NEW:
            W = add(B, e)
        elif sp["mode"] == 1:
            W = add(sub(add(m.p(b), m.p(d)), B), e)
        else:
            W = add(half(add(m.p(b), m.p(d))), e)
    K, W = m.on_grid(K), m.on_grid(W)
    V = len(m.pos)
    G = None
    if sp["g"] is not None:
        o = m.p(d) if b == NEW else m.p(b)
        G = m.on_grid(add(sub(add(K, W), o), sp["g"]))
    m.pos.append(W)
    if G is not None:
        m.pos.append(G)
    for c in walk:
        m.C[c] = V
    q = [k, V + 1 if b == NEW else b, V, V + 1 if d == NEW else d]
    rot = sp["rot"]
    m.C.extend(q[(rot + i) % 4] for i in range(4))
    m.pos[k] = K
    if sp["rotate"]:
        rotate_vertex(m, k, True)


def collapse(m, sp, s):
    """§8.3 and §8.4, coarsening."""
    k = sp["k"]
    if sp["rotate"]:
        rotate_vertex(m, k, False)
    f = len(m.C) // 4 - 1
    w = len(m.pos) - 1 - (sp["g"] is not None)
    for c in m.corners_of(w):
        if c // 4 != f:
            m.C[c] = k
    K, W = m.p(k), m.p(w)
    B = half(add(K, W)) if sp["mode"] == 0 else K
    del m.C[4 * f :]
    del m.pos[w:]
    m.pos[k] = add(B, scale(sp["r"], s))


def apply(m, rec, s, refine, k=None):
    kind = rec[0]
    if kind == "moves":
        sign = 1 if refine else -1
        ns = near(m, k) if any(isinstance(v, tuple) and v[0] == "near" for v, _ in rec[1]) else []
        ids = []
        for v, d in rec[1]:
            if isinstance(v, tuple):
                if v[0] == "near":
                    if v[1] >= len(ns):
                        raise Bad("no such near vertex")
                    v = ns[v[1]]
                else:
                    v = v[1]
            ids.append(v)
        if len(set(ids)) != len(ids):
            raise Bad("a vertex moves twice")
        for v, (_, d) in zip(ids, rec[1]):
            m.pos[v] = m.on_grid(add(m.p(v), scale(d, sign * s)))
    elif kind == "split":
        (split if refine else collapse)(m, rec[1], s)
    elif kind == "vrot":
        rotate_vertex(m, rec[1], refine)
    else:
        _, face, corner, cw = rec
        if refine:
            rotate_edge(m, face, corner, cw)
        elif not cw:
            rotate_edge(m, face, (corner + 1) % 4, True)
        else:
            rotate_edge(m, face, (corner + 3) % 4, False)


def split_k(tr):
    """The vertex of a transition's split (§8.1: a move batch is followed by it)."""
    return next(r[1]["k"] for r in tr if r[0] == "split")


class Level:
    """A mesh at one level, moved by refining or coarsening (§9)."""

    def __init__(self, f):
        self.f, self.m, self.n = f, f.base_mesh(), f.qb

    def set(self, n):
        while self.n < n:
            s = self.f.s(self.n)
            tr = self.f.transitions[self.n - self.f.qb]
            for r in tr:
                apply(self.m, r, s, True, split_k(tr))
            self.n += 1
        while self.n > n:
            self.n -= 1
            s = self.f.s(self.n)
            tr = self.f.transitions[self.n - self.f.qb]
            for r in reversed(tr):
                apply(self.m, r, s, False, split_k(tr))

    def raw(self):
        m = self.m
        lines = ["quads %d vertices %d" % (len(m.C) // 4, len(m.pos))]
        lines += ["v %d %d %d" % tuple(p) for p in m.pos]
        lines += ["f %d %d %d %d" % tuple(m.C[i : i + 4]) for i in range(0, len(m.C), 4)]
        return "\n".join(lines) + "\n"

    def f32_positions(self):
        # §6: binary64 multiply, then add, then round to binary32
        o, c = self.f.origin, self.f.cell
        f32 = lambda x: struct.unpack("<f", struct.pack("<f", x))[0]
        return [[f32(o[a] + float(p[a]) * c) for a in range(3)] for p in self.m.pos]


def move_kinds(f):
    """Version 2: how many moves name a vertex of ring 1 of their split, of ring 2, or by
    id; and how many dangling splits move no face (§8.3)."""
    lv, counts = Level(f), [0, 0, 0, 0]
    while lv.n < f.qf:
        tr = f.transitions[lv.n - f.qb]
        for r in tr:
            if r[0] == "split":
                sp = r[1]
                val = len(lv.m.corners_of(sp["k"]))
                if not sp["side"] and ((sp["form"] == 1 and sp["sel"] == 0) or (sp["form"] == 2 and sp["sel"] == val)):
                    counts[3] += 1
        if tr[0][0] == "moves":
            k, seen, r1 = split_k(tr), set(), 0
            for c in lv.m.corners_of(k):
                for j in (1, 2, 3):
                    w = lv.m.C[step(c, j)]
                    if w != k and w not in seen:
                        seen.add(w)
                        r1 += 1
            for v, _ in tr[0][1]:
                counts[2 if v[0] == "far" else 0 if v[1] < r1 else 1] += 1
        lv.set(lv.n + 1)
    return counts


def check_vectors():
    # version 2 vectors, and the version 1 files of vectors/v1/ (same levels, same expectations)
    files = sorted(VECTORS.glob("*.qlod")) + sorted((VECTORS / "v1").glob("*.qlod"))
    for path in files:
        name = path.stem
        f = File(path.read_bytes())
        counts = sorted(int(p.name.split(".")[1][1:]) for p in VECTORS.glob(name + ".q*.raw.txt"))
        refine = Level(f)
        for n in counts:
            refine.set(n)
            want = (VECTORS / ("%s.q%d.raw.txt" % (name, n))).read_text()
            assert refine.raw() == want, "%s at %d quads (refined) differs" % (name, n)
            obj = (VECTORS / ("%s.q%d.obj" % (name, n))).read_text().splitlines()
            # the OBJ prints each f32 in its shortest round-trip decimal form
            f32 = lambda x: struct.unpack("<f", struct.pack("<f", float(x)))[0]
            vs = [[f32(x) for x in l.split()[1:]] for l in obj if l.startswith("v ")]
            assert vs == refine.f32_positions(), "%s at %d quads: f32 positions differ" % (name, n)
        coarsen = Level(f)
        coarsen.set(f.qf)
        for n in reversed(counts):
            coarsen.set(n)
            want = (VECTORS / ("%s.q%d.raw.txt" % (name, n))).read_text()
            assert coarsen.raw() == want, "%s at %d quads (coarsened) differs" % (name, n)
        kinds = ""
        if f.major == 2:
            k = move_kinds(f)
            kinds = "; splits moving no face: %d; moves near ring 1 / ring 2 / far: %d / %d / %d" % (k[3], k[0], k[1], k[2])
        print("%s (version %d): %d transitions, levels %s decoded both ways%s: ok" % (name, f.major, len(f.transitions), counts, kinds))


if __name__ == "__main__":
    if len(sys.argv) == 3:
        lv = Level(File(Path(sys.argv[1]).read_bytes()))
        lv.set(int(sys.argv[2]))
        sys.stdout.write(lv.raw())
    else:
        check_vectors()
