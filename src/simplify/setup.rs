//! Building a [`Simplifier`]: the reference surface, the curves vertices are held to
//! (borders, creases, user lines), the constraint of every vertex and the density map.

use super::driver::Simplifier;
use super::queue::{CollapseSlot, Ids, MaxQueue, MinQueue, RotateSlot};
use super::reference::{Curves, ReferenceSurface};
use super::smooth::Constraint;
use super::work::WorkMesh;
use super::{Options, Report, SimplifyError};
use crate::features::{self, Density, FeatureLine};
use crate::mesh::{NGonMesh, QuadMesh, TriMesh};
use glam::DVec3;

/// How the density map (paper Sec. 4.1) is given.
#[derive(Debug, Clone, PartialEq)]
pub enum DensitySpec {
    /// `lambda` (relative edge length) at each vertex of `M0`, e.g. from a PLY vertex
    /// property; smoothed lightly and normalized.
    PerVertex(Vec<f64>),
    /// From curvature, with this strength (see [`features::curvature_density`]).
    Curvature(f64),
}

/// What guides the simplification beyond the mesh itself (paper Sec. 4).
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Guides {
    /// User feature lines (points on the surface), enforced like creases.
    pub lines: Vec<FeatureLine>,
    /// The density map, if any.
    pub density: Option<DensitySpec>,
}

/// Neighbour-averaging passes applied to a user density map so it varies slowly.
const USER_DENSITY_SMOOTHING: usize = 2;

/// The reference surface of a quad mesh: each quad split into four triangles around its
/// centroid. Unlike a split on one diagonal this never creates an edge shared by more than
/// two triangles (two quads may share a diagonal, e.g. around a doublet) and it follows
/// a non-planar quad without favouring either diagonal. Reference vertex `i < V` is vertex
/// `i` of the quad mesh; the centroids follow in quad order.
fn centroid_split(m: &QuadMesh) -> Result<TriMesh, crate::mesh::MeshError> {
    let mut p = m.positions().to_vec();
    let mut t = Vec::with_capacity(m.quad_count() * 4);
    for q in m.faces() {
        let c = p.len() as u32;
        p.push(q.iter().map(|&v| m.position(v)).sum::<DVec3>() * 0.25);
        for i in 0..4 {
            t.push([q[i], q[(i + 1) % 4], c]);
        }
    }
    TriMesh::from_faces(p, &t)
}

/// A spatial order of `points` (Morton, or Z-order, of their cells on a grid of 2^21 per
/// axis over their bounding box; ties in index order): point `order[i]` comes `i`-th. Points
/// near each other in space come near each other in the order, mostly.
fn morton_order(points: &[DVec3]) -> Vec<u32> {
    fn spread(x: u64) -> u64 {
        // the 21 low bits of `x` to every third bit
        let mut x = x & 0x1f_ffff;
        x = (x | x << 32) & 0x001f_0000_0000_ffff;
        x = (x | x << 16) & 0x001f_0000_ff00_00ff;
        x = (x | x << 8) & 0x100f_00f0_0f00_f00f;
        x = (x | x << 4) & 0x10c3_0c30_c30c_30c3;
        (x | x << 2) & 0x1249_2492_4924_9249
    }
    let (lo, hi) = points.iter().fold((DVec3::INFINITY, DVec3::NEG_INFINITY), |(l, h), &p| (l.min(p), h.max(p)));
    let cells = ((1u64 << 21) - 1) as f64;
    let scale = (hi - lo).max_element();
    let scale = if scale > 0.0 { cells / scale } else { 0.0 };
    let mut keyed: Vec<(u64, u32)> = points
        .iter()
        .enumerate()
        .map(|(i, &p)| {
            let c = ((p - lo) * scale).clamp(DVec3::ZERO, DVec3::splat(cells));
            (spread(c.x as u64) | spread(c.y as u64) << 1 | spread(c.z as u64) << 2, i as u32)
        })
        .collect();
    keyed.sort_unstable();
    keyed.into_iter().map(|(_, i)| i).collect()
}

/// `m` renumbered for locality: vertices in [`morton_order`], faces by their lowest new
/// corner (ties in input order), each face's corners in their input order. Returns it, and
/// for each new vertex and face its id in `m`. The simplifier's inner loops walk fans and
/// stars of the working mesh, and every projection reads reference triangles and walks
/// across their edges; with neighbours near each other in memory they miss the cache less.
/// Without this, the bunny to 3K quads took ~15 % longer in its file's order and ~25 %
/// longer again with its vertices and faces shuffled; with it, the order of the input does
/// not matter to the speed.
fn spatially_ordered<const N: usize>(
    m: &NGonMesh<N>,
) -> Result<(NGonMesh<N>, Vec<u32>, Vec<u32>), crate::mesh::MeshError> {
    let inverse = |order: &[u32]| {
        let mut inv = vec![0u32; order.len()];
        for (i, &o) in order.iter().enumerate() {
            inv[o as usize] = i as u32;
        }
        inv
    };
    let vorig = morton_order(m.positions());
    let vnew = inverse(&vorig);
    let mut keyed: Vec<(u32, u32)> = m
        .faces()
        .enumerate()
        .map(|(f, c)| (c.iter().map(|&v| vnew[v as usize]).min().unwrap_or(0), f as u32))
        .collect();
    keyed.sort_unstable();
    let forig: Vec<u32> = keyed.into_iter().map(|(_, f)| f).collect();
    let fnew = inverse(&forig);
    let n = N as u32;
    let positions = vorig.iter().map(|&o| m.position(o)).collect();
    let mut corners = Vec::with_capacity(N * forig.len());
    let mut twin = Vec::with_capacity(N * forig.len());
    for &f in &forig {
        corners.extend(m.face(f).map(|v| vnew[v as usize]));
        for h in n * f..n * f + n {
            twin.push(m.twin(h).map_or(crate::mesh::INVALID, |g| n * fnew[(g / n) as usize] + g % n));
        }
    }
    Ok((NGonMesh::from_corners_and_twins(positions, corners, twin)?, vorig, forig))
}

impl Simplifier {
    /// Prepares the simplification of `m0`, whose vertices stay on `reference` (`None`:
    /// `m0` itself, each quad split into four triangles at its centroid). Creases are found
    /// on the reference as [`Options::crease_angle_deg`] says; see [`Self::with_guides`] for
    /// user feature lines and density maps.
    ///
    /// O(n log n) (spatial index).
    ///
    /// # Errors
    /// A bad option or reference mesh.
    pub fn new(m0: &QuadMesh, reference: Option<&TriMesh>, opts: Options) -> Result<Simplifier, SimplifyError> {
        Self::with_guides(m0, reference, opts, &Guides::default())
    }

    /// Like [`Self::new`], with user feature lines and a density map (paper Sec. 4).
    ///
    /// # Errors
    /// A bad option, reference mesh or density map.
    pub fn with_guides(
        m0: &QuadMesh,
        reference: Option<&TriMesh>,
        opts: Options,
        guides: &Guides,
    ) -> Result<Simplifier, SimplifyError> {
        if !(opts.relaxation > 0.0 && opts.relaxation < 2.0) {
            return Err(SimplifyError::BadOption { name: "relaxation", value: opts.relaxation, range: "(0, 2)" });
        }
        if !(opts.spread_threshold_rel_mu >= 0.0 && opts.spread_threshold_rel_mu.is_finite()) {
            return Err(SimplifyError::BadOption {
                name: "spread_threshold_rel_mu",
                value: opts.spread_threshold_rel_mu,
                range: ">= 0",
            });
        }
        if !(0.0..=10.0).contains(&opts.valence_weight) {
            return Err(SimplifyError::BadOption {
                name: "valence_weight",
                value: opts.valence_weight,
                range: "[0, 10]",
            });
        }
        if !(opts.feature_radius >= 0.0 && opts.feature_radius.is_finite()) {
            return Err(SimplifyError::BadOption { name: "feature_radius", value: opts.feature_radius, range: ">= 0" });
        }
        // angles: a NaN or out-of-range angle would silently mean "no corners" or "no creases"
        let angles = [("corner_angle_deg", Some(opts.corner_angle_deg)), ("crease_angle_deg", opts.crease_angle_deg)];
        for (name, a) in angles {
            if let Some(a) = a.filter(|a| !(0.0..=180.0).contains(a)) {
                return Err(SimplifyError::BadOption { name, value: a, range: "[0, 180]" });
            }
        }
        for (name, x) in [
            ("global_tolerance_rel_mu", opts.global_tolerance_rel_mu),
            ("min_crease_length_rel", opts.min_crease_length_rel),
            ("feature_min_length_rel_mu", opts.feature_min_length_rel_mu),
            ("corner_cluster_rel_mu", opts.corner_cluster_rel_mu),
        ] {
            if !(x >= 0.0 && x.is_finite()) {
                return Err(SimplifyError::BadOption { name, value: x, range: ">= 0" });
            }
        }
        let tri = match reference {
            Some(t) => t.clone(),
            None => centroid_split(m0)?,
        };
        // (the density map is given on the reference's own vertices)
        let ref_lambda = match &guides.density {
            None => None,
            Some(spec) => Some(reference_lambda(spec, m0, &tri, tri.vertex_count())?),
        };
        let (tri, ref_vorig, _) = spatially_ordered(&tri)?;
        let ref_lambda = ref_lambda.map(|l| ref_vorig.iter().map(|&o| l[o as usize]).collect::<Vec<f64>>());
        let reference = ReferenceSurface::new(tri)?;
        let mut lines = features::borders(&reference.mesh);
        if let Some(angle) = opts.crease_angle_deg {
            let min_len = opts.min_crease_length_rel * features::mean_edge_length(&reference.mesh);
            lines.extend(features::creases(&reference.mesh, angle, min_len));
        }
        lines.extend(guides.lines.iter().filter(|l| l.points.len() >= 2).cloned());
        let mut curves = Curves::new(&lines, opts.corner_angle_deg);
        // (the simplifier works on a renumbered copy; `run` and `mesh` translate back)
        let (m0s, vorig, forig) = spatially_ordered(m0)?;
        let m = WorkMesh::from_quad_mesh(&m0s);
        let scale = m0.bbox_diagonal().max(f64::MIN_POSITIVE);
        let on = 1e-9 * scale;
        let cons: Vec<Constraint> = (0..m.vertex_slots() as u32)
            .map(|v| {
                let p = m.pos[v as usize];
                if curves.corner_index_near(p, on).is_some() {
                    return Constraint::Pinned;
                }
                // border vertices are on a border curve by construction; any vertex lying
                // on a feature line starts on it
                if let Some((q, s)) = curves.nearest(p) {
                    let border_curve = !curves.attracts[curves.curve_of[s as usize] as usize];
                    if m.is_border_vertex(v) || (q.distance(p) <= on && !border_curve) {
                        return Constraint::Curve(s);
                    }
                }
                Constraint::Free(reference.nearest(p).1)
            })
            .collect();
        let mut lam = vec![1.0; m.vertex_slots()];
        if let Some(rl) = &ref_lambda {
            for s in 0..curves.seg.len() {
                curves.seg_lambda[s] = curves.seg[s].map(|p| lambda_on(&reference, rl, p, reference.nearest(p).1));
            }
            for v in 0..m.vertex_slots() {
                let p = m.pos[v];
                lam[v] = match cons[v] {
                    Constraint::Free(t) => lambda_on(&reference, rl, p, t),
                    Constraint::Curve(s) => curves.lambda_at(p, s),
                    Constraint::Pinned => lambda_on(&reference, rl, p, reference.nearest(p).1),
                };
            }
        }
        let ids = Ids::new(m.face_slots());
        let nv = m.vertex_slots();
        let area = reference.area;
        let mu = (area / m0.quad_count() as f64).sqrt();
        let mut s = Simplifier {
            cs: vec![CollapseSlot::NEW; ids.collapse_count()],
            rs: vec![RotateSlot::NEW; ids.rotate_count(nv)],
            refresh_epoch: 0,
            mark: vec![0; nv],
            sched: vec![0; nv],
            seen: vec![0; nv],
            stamp: 0,
            move_epoch: 1,
            dirty: Vec::new(),
            touched: Vec::new(),
            fan_buf: Vec::new(),
            valence_cache: vec![(0, None); nv],
            cq: MinQueue::default(),
            rq: MaxQueue::default(),
            report: Report { quads_in: m0.quad_count(), ..Report::default() },
            quads_in: m0.quad_count(),
            started: false,
            since_area: 0,
            debug_checks: false,
            pin_tol: on,
            lam,
            ref_lambda,
            moved_from: Vec::new(),
            smooth_bufs: Default::default(),
            vorig,
            forig,
            near_feature: vec![false; nv],
            m,
            reference,
            curves,
            cons,
            opts,
            mu,
            area,
            ids,
        };
        for v in 0..nv as u32 {
            s.mark_near_feature(v);
        }
        Ok(s)
    }
}

/// `lambda` at point `p` of reference triangle `t`, interpolated from its corners.
pub(crate) fn lambda_on(reference: &ReferenceSurface, ref_lambda: &[f64], p: DVec3, t: u32) -> f64 {
    let w = reference.bary(p, t);
    let c = reference.mesh.face(t);
    let l: f64 = (0..3).map(|i| w[i].clamp(0.0, 1.0) * ref_lambda[c[i] as usize]).sum();
    let s: f64 = w.iter().map(|x| x.clamp(0.0, 1.0)).sum();
    if s > 0.0 {
        l / s
    } else {
        ref_lambda[c[0] as usize]
    }
}

/// The normalized `lambda` at each reference vertex.
fn reference_lambda(
    spec: &DensitySpec,
    m0: &QuadMesh,
    reference: &TriMesh,
    n: usize,
) -> Result<Vec<f64>, SimplifyError> {
    let d = match spec {
        DensitySpec::Curvature(strength) => features::curvature_density(reference, *strength),
        DensitySpec::PerVertex(values) => {
            if values.len() != m0.vertex_count() {
                return Err(SimplifyError::Density(features::DensityError::WrongLength {
                    found: values.len(),
                    expected: m0.vertex_count(),
                }));
            }
            // reference vertex i < V is M0's vertex i when they coincide (a triangle input:
            // M0 adds border midpoints after the input's vertices; a quad input: centroids
            // follow); any other reference vertex takes the value of its nearest M0 vertex
            // among the corners of its triangles
            let mut lam = vec![f64::NAN; n];
            for i in 0..n.min(m0.vertex_count()) {
                if reference.position(i as u32) == m0.position(i as u32) {
                    lam[i] = values[i];
                }
            }
            for _ in 0..n {
                let mut changed = false;
                for v in 0..n as u32 {
                    if lam[v as usize].is_nan() {
                        let known: Vec<f64> =
                            reference.neighbors(v).map(|u| lam[u as usize]).filter(|x| !x.is_nan()).collect();
                        if !known.is_empty() {
                            lam[v as usize] = known.iter().sum::<f64>() / known.len() as f64;
                            changed = true;
                        }
                    }
                }
                if !changed {
                    break;
                }
            }
            for x in &mut lam {
                if x.is_nan() {
                    *x = 1.0;
                }
            }
            Density::new(lam, reference)?.smoothed(reference, USER_DENSITY_SMOOTHING).normalized(reference)
        }
    };
    Ok(d.lambda)
}
