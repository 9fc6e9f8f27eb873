//! Density maps (paper Sec. 4.1): the prescribed ratio `lambda` of local to mean edge length
//! at each vertex of the reference mesh.

use crate::mesh::TriMesh;
use glam::DVec3;

/// Per-vertex `lambda` of a triangle mesh (see the [module docs](super)).
#[derive(Debug, Clone, PartialEq)]
pub struct Density {
    /// `lambda` at each vertex.
    pub lambda: Vec<f64>,
}

/// A bad density map.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum DensityError {
    /// A value is not a positive finite number.
    #[error("density value {value} at vertex {vertex} is not a positive finite number")]
    BadValue {
        /// The vertex.
        vertex: usize,
        /// The value.
        value: f64,
    },
    /// A token of a density file is not a number.
    #[error("line {line}: value {index} ({token:?}) is not a number")]
    NotANumber {
        /// 1-based line number.
        line: usize,
        /// 1-based number of the value in the file.
        index: usize,
        /// The token (at most 40 characters of it).
        token: String,
    },
    /// A value of a density file is not positive and finite.
    #[error("line {line}: value {index} is {value} (must be a positive finite number)")]
    NotPositive {
        /// 1-based line number.
        line: usize,
        /// 1-based number of the value in the file (the vertex is one less).
        index: usize,
        /// The value.
        value: f64,
    },
    /// The map has the wrong length.
    #[error("density map has {found} values, the mesh has {expected} vertices")]
    WrongLength {
        /// Values given.
        found: usize,
        /// Vertices of the mesh.
        expected: usize,
    },
}

/// Parses a density file (`--sizing FILE`): whitespace-separated numbers, one per vertex of
/// the input mesh in file order (any layout: one per line, or several); `#` starts a comment
/// that runs to the end of its line. The values must be positive and finite and there must be
/// exactly `vertex_count` of them.
///
/// ```
/// use quadlod::features::parse_density;
/// assert_eq!(parse_density("# lambda\n0.5 1\n2  # last\n", 3).unwrap(), vec![0.5, 1.0, 2.0]);
/// assert!(parse_density("1 x 2", 3).unwrap_err().to_string().contains("value 2 (\"x\")"));
/// ```
///
/// # Errors
/// [`DensityError::NotANumber`] and [`DensityError::NotPositive`] naming the line and the
/// value, [`DensityError::WrongLength`].
pub fn parse_density(text: &str, vertex_count: usize) -> Result<Vec<f64>, DensityError> {
    let mut out = Vec::with_capacity(vertex_count.min(text.len() / 2 + 1));
    for (k, raw) in text.lines().enumerate() {
        for tok in raw.split('#').next().unwrap_or("").split_whitespace() {
            let x: f64 = tok.parse().map_err(|_| DensityError::NotANumber {
                line: k + 1,
                index: out.len() + 1,
                token: tok.chars().take(40).collect(),
            })?;
            if !(x.is_finite() && x > 0.0) {
                return Err(DensityError::NotPositive { line: k + 1, index: out.len() + 1, value: x });
            }
            out.push(x);
        }
    }
    if out.len() != vertex_count {
        return Err(DensityError::WrongLength { found: out.len(), expected: vertex_count });
    }
    Ok(out)
}

/// Ratio between the largest and the smallest `lambda` after [`curvature_density`]'s clamp.
const MAX_RATIO: f64 = 16.0;

impl Density {
    /// A map from given values (one per mesh vertex).
    ///
    /// # Errors
    /// A value that is not positive and finite, or a length that is not the mesh's.
    pub fn new(lambda: Vec<f64>, mesh: &TriMesh) -> Result<Density, DensityError> {
        if lambda.len() != mesh.vertex_count() {
            return Err(DensityError::WrongLength { found: lambda.len(), expected: mesh.vertex_count() });
        }
        if let Some((vertex, &value)) = lambda.iter().enumerate().find(|(_, x)| !(x.is_finite() && **x > 0.0)) {
            return Err(DensityError::BadValue { vertex, value });
        }
        Ok(Density { lambda })
    }

    /// Rescales so that the area-weighted mean of `1 / lambda^2` over the mesh is 1 (each
    /// vertex weighted by a third of its triangles' area).
    #[must_use]
    pub fn normalized(mut self, mesh: &TriMesh) -> Density {
        let area = vertex_areas(mesh);
        let total: f64 = area.iter().sum();
        let s: f64 = area.iter().zip(&self.lambda).map(|(a, l)| a / (l * l)).sum::<f64>();
        if total > 0.0 && s > 0.0 {
            let k = (s / total).sqrt();
            for l in &mut self.lambda {
                *l *= k;
            }
        }
        self
    }

    /// Smooths `log lambda` by `iterations` passes of neighbour averaging, so that it varies
    /// slowly over the surface (a quad mesh cannot change density abruptly).
    #[must_use]
    pub fn smoothed(mut self, mesh: &TriMesh, iterations: usize) -> Density {
        let mut log: Vec<f64> = self.lambda.iter().map(|l| l.ln()).collect();
        for _ in 0..iterations {
            let prev = log.clone();
            for v in 0..mesh.vertex_count() as u32 {
                let (mut s, mut n) = (prev[v as usize], 1.0);
                for u in mesh.neighbors(v) {
                    s += prev[u as usize];
                    n += 1.0;
                }
                log[v as usize] = s / n;
            }
        }
        self.lambda = log.into_iter().map(f64::exp).collect();
        self
    }

    /// The area-weighted mean of `1 / lambda^2` (1 after [`Self::normalized`]).
    #[must_use]
    pub fn mean_inverse_square(&self, mesh: &TriMesh) -> f64 {
        let area = vertex_areas(mesh);
        let total: f64 = area.iter().sum();
        area.iter().zip(&self.lambda).map(|(a, l)| a / (l * l)).sum::<f64>() / total.max(f64::MIN_POSITIVE)
    }
}

/// A third of the area of each vertex's triangles.
fn vertex_areas(mesh: &TriMesh) -> Vec<f64> {
    let mut a = vec![0.0; mesh.vertex_count()];
    for f in 0..mesh.face_count() as u32 {
        let [p, q, r] = mesh.face_positions(f);
        let t = 0.5 * (q - p).cross(r - p).length() / 3.0;
        for v in mesh.face(f) {
            a[v as usize] += t;
        }
    }
    a
}

/// Adaptive density from curvature (`--adaptive STRENGTH`): `lambda` falls where the surface
/// bends, as `(k_ref / (k + k_ref))^strength` with `k` a per-vertex curvature estimate (the
/// mean over its edges of the change of vertex normal per unit length) and `k_ref` its
/// median; then smoothed, clamped to a ratio of 16 between extremes, and normalized.
/// `strength` 0 is uniform; 0.5 roughly evens out the approximation error.
#[must_use]
pub fn curvature_density(mesh: &TriMesh, strength: f64) -> Density {
    let n = mesh.vertex_count();
    let mut normal = vec![DVec3::ZERO; n];
    for f in 0..mesh.face_count() as u32 {
        let [p, q, r] = mesh.face_positions(f);
        let c = (q - p).cross(r - p);
        for v in mesh.face(f) {
            normal[v as usize] += c;
        }
    }
    for x in &mut normal {
        *x = x.normalize_or_zero();
    }
    let kappa: Vec<f64> = (0..n as u32)
        .map(|v| {
            let (mut s, mut k) = (0.0, 0);
            for u in mesh.neighbors(v) {
                let d = mesh.position(v).distance(mesh.position(u));
                if d > 0.0 {
                    s += normal[v as usize].distance(normal[u as usize]) / d;
                    k += 1;
                }
            }
            if k == 0 {
                0.0
            } else {
                s / k as f64
            }
        })
        .collect();
    let mut sorted = kappa.clone();
    sorted.sort_by(f64::total_cmp);
    let k_ref = sorted.get(n / 2).copied().unwrap_or(0.0).max(f64::MIN_POSITIVE);
    let raw: Vec<f64> = kappa.iter().map(|&k| (k_ref / (k + k_ref)).powf(strength.max(0.0))).collect();
    let d = Density { lambda: raw }.smoothed(mesh, 8);
    let max = d.lambda.iter().copied().fold(0.0, f64::max);
    let lambda = d.lambda.iter().map(|&l| l.max(max / MAX_RATIO)).collect();
    Density { lambda }.normalized(mesh)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn grid(n: u32) -> TriMesh {
        let (p, q) = crate::mesh::test_grid(n, n);
        let f: Vec<[u32; 3]> = q.iter().flat_map(|&[a, b, c, d]| [[a, b, c], [a, c, d]]).collect();
        TriMesh::from_faces(p, &f).unwrap()
    }

    #[test]
    fn normalization_makes_the_mean_inverse_square_one() {
        let m = grid(10);
        let lambda: Vec<f64> = m.positions().iter().map(|p| if p.x < 5.0 { 0.5 } else { 1.0 }).collect();
        let d = Density::new(lambda, &m).unwrap().normalized(&m);
        assert!((d.mean_inverse_square(&m) - 1.0).abs() < 1e-12);
        // the ratio between the halves is kept
        assert!((d.lambda[0] / d.lambda[10] - 0.5).abs() < 1e-12);
        assert!(matches!(Density::new(vec![1.0; 3], &m), Err(DensityError::WrongLength { .. })));
        let mut bad = vec![1.0; m.vertex_count()];
        bad[7] = -1.0;
        assert_eq!(Density::new(bad, &m), Err(DensityError::BadValue { vertex: 7, value: -1.0 }));
    }

    #[test]
    fn density_files_parse_with_comments_and_name_what_is_wrong() {
        assert_eq!(parse_density("1\n\n  2.5 3e-1 # c\n#only\n4", 4).unwrap(), vec![1.0, 2.5, 0.3, 4.0]);
        assert_eq!(parse_density("", 0).unwrap(), Vec::<f64>::new());
        assert_eq!(
            parse_density("1 2\n3 four", 4),
            Err(DensityError::NotANumber { line: 2, index: 4, token: "four".into() })
        );
        assert_eq!(parse_density("1 0 2", 3), Err(DensityError::NotPositive { line: 1, index: 2, value: 0.0 }));
        assert!(matches!(parse_density("1\nNaN", 2), Err(DensityError::NotPositive { line: 2, index: 2, .. })));
        assert!(matches!(parse_density("1 -inf", 2), Err(DensityError::NotPositive { line: 1, index: 2, .. })));
        assert_eq!(parse_density("1 2", 3), Err(DensityError::WrongLength { found: 2, expected: 3 }));
        let long = "x".repeat(100);
        match parse_density(&long, 1) {
            Err(DensityError::NotANumber { token, .. }) => assert_eq!(token.len(), 40),
            other => panic!("{other:?}"),
        }
    }

    #[test]
    fn flat_mesh_is_uniform_under_curvature_density() {
        let m = grid(8);
        let d = curvature_density(&m, 1.0);
        assert!(d.lambda.iter().all(|&l| (l - 1.0).abs() < 1e-9), "{:?}", &d.lambda[..5]);
    }
}
