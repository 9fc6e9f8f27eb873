//! Table 1 quality measures of a quad mesh (regularity and homeometry), with the
//! definitions of `../shared/eval/qmetrics.py`, for the tests until `quadlod::metrics`
//! lands.
#![allow(dead_code)]

use quadlod::QuadMesh;

/// Regularity and homeometry of a quad mesh.
#[derive(Debug, Clone, Copy)]
pub struct Quality {
    /// Interior vertices of valence 4, percent of interior vertices.
    pub regular_interior_pct: f64,
    /// Regular vertices (interior 4, border 3; border corners of valence 2 count as
    /// regular), percent of all vertices.
    pub regular_all_pct: f64,
    pub max_valence: usize,
    pub h_min: f64,
    pub h_max: f64,
    pub h_std: f64,
    pub h_var: f64,
}

pub fn quality(m: &QuadMesh) -> Quality {
    let (mut interior, mut reg_int, mut reg_all, mut maxv) = (0usize, 0usize, 0usize, 0usize);
    for v in 0..m.vertex_count() as u32 {
        let k = m.valence(v);
        maxv = maxv.max(k);
        if m.is_border_vertex(v) {
            if k == 3 || k == 2 {
                reg_all += 1;
            }
        } else {
            interior += 1;
            if k == 4 {
                reg_int += 1;
                reg_all += 1;
            }
        }
    }
    let mut area = 0.0;
    for f in 0..m.quad_count() as u32 {
        let p = m.face_positions(f);
        let a1 = (p[1] - p[0]).cross(p[2] - p[0]).length() + (p[2] - p[0]).cross(p[3] - p[0]).length();
        let a2 = (p[2] - p[1]).cross(p[3] - p[1]).length() + (p[3] - p[1]).cross(p[0] - p[1]).length();
        area += 0.25 * (a1 + a2);
    }
    let mu = (area / m.quad_count() as f64).sqrt();
    let mut xs = Vec::with_capacity(m.edge_count() + 2 * m.quad_count());
    for h in m.edges() {
        xs.push(m.position(m.origin(h)).distance(m.position(m.dest(h))) / mu);
    }
    for f in 0..m.quad_count() as u32 {
        let p = m.face_positions(f);
        xs.push(p[0].distance(p[2]) / (2f64.sqrt() * mu));
        xs.push(p[1].distance(p[3]) / (2f64.sqrt() * mu));
    }
    let n = xs.len() as f64;
    let mean = xs.iter().sum::<f64>() / n;
    let var = xs.iter().map(|x| (x - mean) * (x - mean)).sum::<f64>() / n;
    Quality {
        regular_interior_pct: 100.0 * reg_int as f64 / interior.max(1) as f64,
        regular_all_pct: 100.0 * reg_all as f64 / m.vertex_count() as f64,
        max_valence: maxv,
        h_min: xs.iter().copied().fold(f64::INFINITY, f64::min),
        h_max: xs.iter().copied().fold(0.0, f64::max),
        h_std: var.sqrt(),
        h_var: var,
    }
}
