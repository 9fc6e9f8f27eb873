//! The refinement-order encoder: turns the coarsening pass into a file.
//!
//! It renumbers the elements in progressive-mesh order (the base first, then each split's
//! new face and vertices), replays every transition *forward* on the reader's own
//! [`LevelMesh`] and encodes each record against the state the reader will have, so
//! decoding reproduces the writer's view by construction; the encoder checks it does.

use super::bytes::{bincode_varint_len, crc32, id_width, varint_len, zigzag};
use super::error::BakeError;
use super::header::*;
use super::mesh::{LevelMesh, NONE};
use super::quant::coarse_step;
use super::records::{Form, Move, PosMode, Record, Spin, Split};
use super::streams::Streams;
use super::writer::{Base, Pass};
use super::{BakeOptions, BakeReport, Baked, RecordBytes};
use crate::mesh::QuadMesh;

/// Bytes of the varint residuals of `r`.
fn res_cost(r: [i64; 3]) -> usize {
    r.iter().map(|&x| varint_len(zigzag(x))).sum()
}

fn sub(a: [i32; 3], b: [i64; 3]) -> [i64; 3] {
    [a[0] as i64 - b[0], a[1] as i64 - b[1], a[2] as i64 - b[2]]
}

fn to_i32(r: [i64; 3], quads: u32) -> Result<[i32; 3], BakeError> {
    let mut o = [0; 3];
    for a in 0..3 {
        o[a] = i32::try_from(r[a]).map_err(|_| BakeError::Internal { quads, detail: "residual overflow".into() })?;
    }
    Ok(o)
}

/// Size of `r` had it been written with bincode 2's standard varints (for the report).
fn bincode_len(r: &Record, moves: &[Move]) -> usize {
    let b = |v: u64| bincode_varint_len(v);
    let s3 = |a: [i32; 3]| a.iter().map(|&x| b(zigzag(x as i64))).sum::<usize>();
    match *r {
        Record::Moves { start, len, .. } => {
            let mut prev: i64 = -1;
            1 + b(len as u64)
                + moves[start as usize..(start + len) as usize]
                    .iter()
                    .map(|m| {
                        let g = (m.v as i64 - prev - 1) as u64;
                        prev = m.v as i64;
                        b(g) + s3(m.delta)
                    })
                    .sum::<usize>()
        }
        Record::Split(s) => {
            2 + b(s.k as u64) + b(s.sel as u64) + s3(s.r) + s3(s.res) + if s.dangling() { s3(s.dres) } else { 0 }
        }
        Record::VertexRotation { v } => 1 + b(v as u64),
        Record::EdgeRotation { face, .. } => 1 + b(face as u64),
    }
}

/// A transition the encoder cannot express, for an internal error.
fn describe(mesh: &LevelMesh, forig: &[u32], t: &super::writer::Trans, sp: &Split, b: u32, d: u32) -> String {
    let k = sp.k;
    let fan: Vec<_> =
        (0..mesh.face_count()).filter(|&f| mesh.face(f).contains(&k)).map(|f| (f, mesh.face(f))).collect();
    let fo: Vec<_> = fan.iter().map(|&(f, _)| forig[f as usize]).collect();
    format!(
        "split {sp:?}; fan of {k} {fan:?} (input faces {fo:?}); collapse of face {} {:?} keep {} gone {} dangling {:?} \
         renamed {:?}; rotations {:?}; b {b} d {d}",
        t.face, t.corners, t.keep, t.gone, t.dangling, t.renamed, t.rots
    )
}

struct Chunker {
    level: i32,
    target: u32,
    buf: Streams,
    records: u32,
    chunks: Vec<u8>,
    index: Vec<ChunkEntry>,
    errors: Vec<(u32, f32)>,
}

impl Chunker {
    fn error_at(&self, n: u32) -> f32 {
        self.errors.iter().rev().find(|e| e.0 <= n).map_or(0.0, |e| e.1)
    }

    fn flush(&mut self, quads_end: u32, vertices_end: u32) -> Result<(), BakeError> {
        if self.records == 0 {
            return Ok(());
        }
        let raw = self.buf.raw_len() as u32;
        let z = self.buf.take_chunk(self.level)?;
        self.index.push(ChunkEntry {
            offset: self.chunks.len() as u64,
            compressed_len: z.len() as u32,
            decompressed_len: raw,
            records: self.records,
            quads_end,
            vertices_end,
            error_end: self.error_at(quads_end),
            crc: crc32(&z),
        });
        self.chunks.extend_from_slice(&z);
        self.records = 0;
        Ok(())
    }
}

/// Encodes a finished pass over `m0` into a file.
pub(crate) fn encode_pass(pass: &Pass, m0: &QuadMesh, opts: &BakeOptions) -> Result<Baked, BakeError> {
    let internal = |quads: u32, detail: String| BakeError::Internal { quads, detail };
    let nv0 = m0.vertex_count();
    let mut vmap = vec![NONE; nv0];
    let mut fmap = vec![NONE; m0.quad_count()];
    let mut vorig: Vec<u32> = Vec::with_capacity(nv0);
    let mut forig: Vec<u32> = Vec::with_capacity(m0.quad_count());
    // base: live faces in input order, vertices in order of first appearance
    let mut base_faces = Vec::new();
    for (f, q) in pass.faces.iter().enumerate() {
        if pass.face_alive[f] {
            fmap[f] = forig.len() as u32;
            forig.push(f as u32);
            base_faces.push(q.map(|v| {
                if vmap[v as usize] == NONE {
                    vmap[v as usize] = vorig.len() as u32;
                    vorig.push(v);
                }
                vmap[v as usize]
            }));
        }
    }
    let base_pos: Vec<[i32; 3]> = vorig.iter().map(|&v| pass.view[v as usize]).collect();
    let base_raw = super::base::encode(&base_faces, &base_pos);
    let mut mesh = LevelMesh::new(pass.quant.bits);
    super::base::decode(&base_raw, 0, base_faces.len() as u32, base_pos.len() as u32, &mut mesh)
        .map_err(|e| internal(base_faces.len() as u32, format!("base mesh does not decode: {e}")))?;
    mesh.reserve(nv0 as u32, m0.quad_count() as u32);

    let mut levels: Vec<(u32, f32)> = pass.samples.iter().rev().map(|&(n, e)| (n, e as f32)).collect();
    levels.retain(|l| l.0 < pass.quads_full);
    levels.push((pass.quads_full, 0.0));
    if levels[0].0 != mesh.face_count() {
        levels.insert(0, (mesh.face_count(), levels[0].1));
    }
    let mut ch = Chunker {
        level: opts.zstd_level,
        target: opts.chunk_records.max(1),
        buf: Streams::default(),
        records: 0,
        chunks: Vec::new(),
        index: Vec::new(),
        errors: levels.clone(),
    };
    let mut bytes = RecordBytes::default();
    let mut moves: Vec<Move> = Vec::new();
    let mut near = Vec::new();
    let emit =
        |ch: &mut Chunker, bytes: &mut RecordBytes, r: &Record, moves: &[Move], near: &[u32], mesh: &LevelMesh| {
            let before = ch.buf.raw_len();
            ch.buf.encode(r, moves, near, mesh.vertex_count(), mesh.face_count());
            let n = (ch.buf.raw_len() - before) as u64;
            bytes.bincode += bincode_len(r, moves) as u64;
            match r {
                Record::Moves { len, .. } => {
                    bytes.moves += n;
                    bytes.move_batches += 1;
                    bytes.move_count += *len as u64;
                }
                Record::Split(_) => {
                    bytes.splits += n;
                    bytes.split_count += 1;
                }
                Record::VertexRotation { .. } => {
                    bytes.vertex_rotations += n;
                    bytes.vertex_rotation_count += 1;
                }
                Record::EdgeRotation { .. } => {
                    bytes.edge_rotations += n;
                    bytes.edge_rotation_count += 1;
                }
            }
            ch.records += 1;
        };

    for t in pass.trans.iter().rev() {
        let n = mesh.face_count();
        let s = coarse_step(pass.step_full, pass.quads_full, n);
        // 1. moves (refining subtracts what coarsening added)
        moves.clear();
        for &(v, d) in &t.moves {
            let id = vmap[v as usize];
            if id == NONE || id >= mesh.vertex_count() {
                return Err(internal(n, format!("move of vertex {v} not in the level")));
            }
            moves.push(Move { v: id, delta: [-d[0], -d[1], -d[2]] });
        }
        moves.sort_unstable_by_key(|m| m.v);
        if !moves.is_empty() {
            let k = vmap[t.keep as usize];
            if k == NONE {
                return Err(internal(n, "keep not in the level".into()));
            }
            let r = Record::Moves { start: 0, len: moves.len() as u32, k };
            mesh.sync_lists();
            mesh.near(k, usize::MAX, &mut near);
            emit(&mut ch, &mut bytes, &r, &moves, &near, &mesh);
            mesh.refine(&r, &moves, s, false).map_err(|e| internal(n, format!("moves: {e}")))?;
        }
        // 2. the split
        let k = vmap[t.keep as usize];
        let ik =
            t.corners.iter().position(|&v| v == t.keep).ok_or_else(|| internal(n, "keep not in its face".into()))?;
        if t.corners[(ik + 2) % 4] != t.gone || k == NONE {
            return Err(internal(n, "collapse is not across a diagonal".into()));
        }
        let (b0, d0) = (t.corners[(ik + 1) % 4], t.corners[(ik + 3) % 4]);
        let (bd, dd) = (Some(b0) == t.dangling, Some(d0) == t.dangling);
        let (b, d) = (if bd { NONE } else { vmap[b0 as usize] }, if dd { NONE } else { vmap[d0 as usize] });
        let val = mesh.corners_of_count(k);
        let out_b = if b == NONE { NONE } else { mesh.corner_with_out(k, b) };
        // is the fine edge gone-d (gone-b) shared with a renamed face?
        let d_inside = !dd && t.renamed.iter().any(|(_, q)| (0..4).any(|i| q[i] == d0 && q[(i + 1) % 4] == t.gone));
        let (form, start, side_exists) = match (bd, dd) {
            (true, true) => return Err(internal(n, "collapse of an isolated quad".into())),
            (true, false) => (Form::BorderCount, mesh.out_border_corner(k), false),
            (false, true) => (Form::FaceBorder, out_b, false),
            (false, false) if t.renamed.is_empty() => (Form::Gap, NONE, false),
            (false, false) if out_b == NONE => (Form::BorderCount, mesh.out_border_corner(k), true),
            (false, false) if !d_inside => (Form::FaceBorder, out_b, true),
            _ => (Form::FaceCount, out_b, false),
        };
        let sel = if form == Form::Gap || (form == Form::BorderCount && !side_exists && t.renamed.is_empty()) {
            0
        } else if form == Form::FaceBorder && !side_exists && t.renamed.is_empty() {
            val
        } else {
            if start == NONE {
                return Err(internal(
                    n,
                    format!(
                        "split has no first face ({form:?}); {}",
                        describe(
                            &mesh,
                            &forig,
                            t,
                            &Split {
                                k,
                                form,
                                sel: 0,
                                rot: 0,
                                parity: 0,
                                then_rotate: false,
                                side_exists,
                                mode: PosMode::Mid,
                                r: [0; 3],
                                res: [0; 3],
                                dres: [0; 3]
                            },
                            b,
                            d
                        )
                    ),
                ));
            }
            let j = mesh.corner_rank(k, start);
            let count = t.renamed.len() as u32;
            match form {
                Form::FaceCount => j * (val + 1) + count,
                Form::BorderCount => count,
                _ => j,
            }
        };
        let then_rotate = t.rots.last().is_some_and(|r| r.centre == t.keep);
        let mut sp = Split {
            k,
            form,
            sel,
            rot: ((4 - ik) % 4) as u8,
            parity: 0,
            then_rotate,
            side_exists,
            mode: PosMode::Mid,
            r: t.r,
            res: [0; 3],
            dres: [0; 3],
        };
        let (_, _, x, z) = mesh
            .split_fan_pub(&sp)
            .map_err(|e| internal(n, format!("split fan: {e}; {}", describe(&mesh, &forig, t, &sp, b, d))))?;
        let [kf, vf, df] = t.fine;
        let kc = mesh.pos[k as usize];
        let bpos: [i64; 3] = std::array::from_fn(|a| kc[a] as i64 - t.r[a] as i64 * s);
        match t.base {
            Base::Mid => {
                sp.parity = (0..3).map(|a| (((kf[a] as i64 + vf[a] as i64) & 1) as u8) << a).sum();
                let pred = mesh.predict_k_pub(x, z, bpos);
                sp.res = to_i32(sub(kf, pred), n)?;
            }
            Base::Keep => {
                if sub(kf, bpos) != [0; 3] {
                    return Err(internal(n, "kept vertex moved".into()));
                }
                let pv = |v: u32| mesh.pos[v as usize].map(|x| x as i64);
                let (para, midp) = if b == NONE || d == NONE {
                    (bpos, bpos)
                } else {
                    let (pb, pd) = (pv(b), pv(d));
                    (
                        std::array::from_fn(|a| pb[a] + pd[a] - bpos[a]),
                        std::array::from_fn(|a| (pb[a] + pd[a]).div_euclid(2)),
                    )
                };
                let (r1, r2) = (sub(vf, para), sub(vf, midp));
                if res_cost(r2) < res_cost(r1) {
                    sp.mode = PosMode::KeepMid;
                    sp.res = to_i32(r2, n)?;
                } else {
                    sp.mode = PosMode::Keep;
                    sp.res = to_i32(r1, n)?;
                }
            }
        }
        if t.dangling.is_some() {
            let other = mesh.pos[if b == NONE { d } else { b } as usize].map(|x| x as i64);
            let pred: [i64; 3] = std::array::from_fn(|a| kf[a] as i64 + vf[a] as i64 - other[a]);
            sp.dres = to_i32(sub(df, pred), n)?;
        }
        let vnew = mesh.vertex_count();
        vmap[t.gone as usize] = vnew;
        vorig.push(t.gone);
        if let Some(dv) = t.dangling {
            vmap[dv as usize] = vnew + 1;
            vorig.push(dv);
        }
        fmap[t.face as usize] = mesh.face_count();
        forig.push(t.face);
        let r = Record::Split(sp);
        emit(&mut ch, &mut bytes, &r, &[], &[], &mesh);
        if let Err(e) = mesh.refine(&r, &[], s, true) {
            let fan: Vec<_> =
                (0..mesh.face_count()).filter(|&f| mesh.face(f).contains(&k)).map(|f| (f, mesh.face(f))).collect();
            let fo: Vec<_> = fan.iter().map(|&(f, _)| forig[f as usize]).collect();
            return Err(internal(
                n,
                format!(
                    "split {sp:?}: {e}; fan {fan:?} orig faces {fo:?} want {:?} renamed {:?}; rots {:?}",
                    t.corners, t.renamed, t.rots
                ),
            ));
        }
        // check: the new face, the renamed faces, the positions
        let mut want = vec![(mesh.face_count() - 1, t.corners.map(|v| vmap[v as usize]))];
        want.extend(t.renamed.iter().map(|&(f, q)| (fmap[f as usize], q.map(|v| vmap[v as usize]))));
        if let Some(rot) = t.rots.last().filter(|_| then_rotate) {
            // faces the rotation touched must be as they were before it
            let rotated: Vec<u32> = rot.faces.iter().map(|x| fmap[x.0 as usize]).collect();
            want.retain(|w| !rotated.contains(&w.0));
            want.extend(rot.faces.iter().map(|&(f, before, _)| (fmap[f as usize], before.map(|v| vmap[v as usize]))));
        }
        for (f, q) in want {
            if mesh.face(f) != q {
                return Err(internal(n, format!("split of {k}: face {f} is {:?}, want {q:?}", mesh.face(f))));
            }
        }
        if mesh.pos[k as usize] != kf || mesh.pos[vnew as usize] != vf {
            return Err(internal(n, format!("split of {k}: positions differ")));
        }
        // 3. rotations, last first (the one ending an edge collapse is part of the split)
        let rots = &t.rots[..t.rots.len() - then_rotate as usize];
        for rot in rots.iter().rev() {
            let r = if rot.centre != NONE {
                Record::VertexRotation { v: vmap[rot.centre as usize] }
            } else {
                let (f1, f2) = (fmap[rot.faces[0].0 as usize], fmap[rot.faces[1].0 as usize]);
                let before = |i: usize| rot.faces[i].1.map(|v| vmap[v as usize]);
                let mut found = None;
                'search: for face in [f1, f2] {
                    for corner in 0..4u8 {
                        let Some(other) = mesh.face_across(face, corner) else { continue };
                        let saved = [(face, mesh.face(face)), (other, mesh.face(other))];
                        for spin in [Spin::Ccw, Spin::Cw] {
                            if mesh.rotate_edge(face, corner, spin, false).is_ok() {
                                let ok = mesh.face(f1) == before(0) && mesh.face(f2) == before(1);
                                for (f, q) in saved {
                                    mesh.set_face(f, q);
                                }
                                if ok {
                                    found = Some(Record::EdgeRotation { face, corner, spin });
                                    break 'search;
                                }
                            }
                        }
                    }
                }
                found.ok_or_else(|| {
                    internal(
                        n + 1,
                        format!(
                            "edge rotation not found: faces {f1} {f2} are {:?} {:?}, want {:?} {:?} (log {:?})",
                            mesh.face(f1),
                            mesh.face(f2),
                            before(0),
                            before(1),
                            rot.faces
                        ),
                    )
                })?
            };
            emit(&mut ch, &mut bytes, &r, &[], &[], &mesh);
            mesh.refine(&r, &[], s, true).map_err(|e| internal(n + 1, format!("rotation: {e}")))?;
            for &(f, before, _) in &rot.faces {
                if mesh.face(fmap[f as usize]) != before.map(|v| vmap[v as usize]) {
                    return Err(internal(n + 1, format!("rotation leaves face {f} wrong")));
                }
            }
        }
        if ch.records >= ch.target {
            ch.flush(mesh.face_count(), mesh.vertex_count())?;
        }
    }
    ch.flush(mesh.face_count(), mesh.vertex_count())?;
    // the full level must be M0 on the grid
    for (f, q) in m0.faces().enumerate() {
        if mesh.face(fmap[f]) != q.map(|v| vmap[v as usize]) {
            return Err(internal(mesh.face_count(), format!("full level face {f} differs")));
        }
    }
    for (v, &p) in m0.positions().iter().enumerate() {
        if mesh.pos[vmap[v] as usize] != pass.quant.quantize(p) {
            return Err(internal(mesh.face_count(), format!("full level vertex {v} differs")));
        }
    }
    let base_z = zstd::bulk::compress(&base_raw, opts.zstd_level)?;
    let header = Header {
        version_major: VERSION_MAJOR,
        version_minor: VERSION_MINOR,
        quant: pass.quant,
        quads_base: base_faces.len() as u32,
        vertices_base: base_pos.len() as u32,
        quads_full: m0.quad_count() as u32,
        vertices_full: nv0 as u32,
        chunk_count: ch.index.len() as u32,
        step_full: pass.step_full,
        tolerance_rel_mu: opts.tolerance_rel_mu as f32,
    };
    let mut file = header.to_bytes();
    let mut index = Vec::with_capacity(ch.index.len() * INDEX_ENTRY_LEN);
    for e in &ch.index {
        e.write(&mut index);
    }
    let mut lv = (levels.len() as u32).to_le_bytes().to_vec();
    for (q, e) in &levels {
        lv.extend_from_slice(&q.to_le_bytes());
        lv.extend_from_slice(&e.to_le_bytes());
    }
    let mut base = (base_raw.len() as u32).to_le_bytes().to_vec();
    base.extend_from_slice(&base_z);
    for (kind, payload) in [(SECTION_INDEX, &index), (SECTION_LEVELS, &lv), (SECTION_BASE, &base)] {
        SectionHeader { kind, flags: 0, len: payload.len() as u64, crc: crc32(payload) }.write(&mut file);
        file.extend_from_slice(payload);
    }
    SectionHeader { kind: SECTION_CHUNKS, flags: 0, len: ch.chunks.len() as u64, crc: 0 }.write(&mut file);
    file.extend_from_slice(&ch.chunks);
    bytes.raw = ch.index.iter().map(|e| e.decompressed_len as u64).sum();
    let report = BakeReport {
        quads_full: header.quads_full as usize,
        quads_base: header.quads_base as usize,
        vertices_full: header.vertices_full as usize,
        vertices_base: header.vertices_base as usize,
        file_bytes: file.len(),
        header_bytes: HEADER_LEN as usize,
        index_bytes: index.len() + SECTION_HEADER_LEN,
        levels_bytes: lv.len() + SECTION_HEADER_LEN,
        base_bytes: base.len() + SECTION_HEADER_LEN,
        chunk_bytes: ch.chunks.len() + SECTION_HEADER_LEN,
        chunk_count: ch.index.len(),
        records: bytes,
        max_deviation: pass.stats.max_dev,
        max_deviation_rel_mu: pass.stats.max_dev_rel_mu,
        log_moves: pass.stats.log_moves,
        tolerance_rel_mu: opts.tolerance_rel_mu,
        step_full: pass.step_full,
        max_error: levels.first().map_or(0.0, |l| l.1 as f64),
        simplifier: Default::default(),
    };
    let _ = id_width;
    let base_n = header.quads_base;
    let mut view_digests = vec![0; (header.quads_full - base_n + 1) as usize];
    for &(n, d) in &pass.digests {
        if let Some(x) = n.checked_sub(base_n).and_then(|i| view_digests.get_mut(i as usize)) {
            *x = d;
        }
    }
    Ok(Baked { bytes: file, report, vertex_origin: vorig, face_origin: forig, view_digests })
}
