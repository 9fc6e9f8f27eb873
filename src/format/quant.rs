//! Quantization (spec §6) and the coarse step of a level (spec §8.4).

use glam::DVec3;

/// The quantization grid: `p = origin + q * cell` per axis, `q` in `0..=2^bits - 1`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Quant {
    /// Grid origin (the bounding-box minimum of the full mesh).
    pub origin: [f64; 3],
    /// Grid step, the same on every axis.
    pub cell: f64,
    /// Bits per axis.
    pub bits: u8,
}

impl Quant {
    /// The grid of `bits` bits over the bounding box of `points` (cubic cells: the largest
    /// extent spans the whole range; a zero extent gives a cell of 1).
    pub fn over(points: &[DVec3], bits: u8) -> Quant {
        let (lo, hi) = crate::mesh::bbox(points);
        let ext = (hi - lo).max_element();
        let max = ((1u64 << bits) - 1) as f64;
        let cell = if ext > 0.0 && ext.is_finite() { ext / max } else { 1.0 };
        Quant { origin: lo.to_array(), cell, bits }
    }

    /// Largest grid coordinate.
    pub fn max(&self) -> i64 {
        (1i64 << self.bits) - 1
    }

    /// The first axis on which some grid point has no finite position in `f64` or as `f32`
    /// (spec §6), with that axis's two ends; `None` if every grid point has one. The
    /// dequantization is monotonic in the grid coordinate, so the two ends suffice.
    pub fn non_finite_axis(&self) -> Option<(usize, f64, f64)> {
        let top = self.max() as f64;
        self.origin.iter().enumerate().find_map(|(a, &lo)| {
            let hi = lo + top * self.cell;
            let finite = hi.is_finite() && (lo as f32).is_finite() && (hi as f32).is_finite();
            (!finite).then_some((a, lo, hi))
        })
    }

    /// Nearest grid point of `p` (clamped to the grid).
    pub fn quantize(&self, p: DVec3) -> [i32; 3] {
        let a = p.to_array();
        std::array::from_fn(|i| (((a[i] - self.origin[i]) / self.cell).round().clamp(0.0, self.max() as f64)) as i32)
    }

    /// The position of grid point `q` (spec §6: computed in `f64`).
    pub fn dequantize(&self, q: [i32; 3]) -> DVec3 {
        DVec3::new(
            self.origin[0] + q[0] as f64 * self.cell,
            self.origin[1] + q[1] as f64 * self.cell,
            self.origin[2] + q[2] as f64 * self.cell,
        )
    }

    /// As [`Self::dequantize`], rounded to `f32` (the format's float output).
    pub fn dequantize_f32(&self, q: [i32; 3]) -> [f32; 3] {
        self.dequantize(q).as_vec3().to_array()
    }
}

/// The coarse step of a level with `quads` quads (spec §8.4):
/// `max(1, isqrt(step_full² · quads_full / quads))`, in integers.
pub fn coarse_step(step_full: u32, quads_full: u32, quads: u32) -> i64 {
    let sq = step_full as u64 * step_full as u64;
    // the same integers in u64 when the product fits (the usual case: one division of the
    // reader's per-level work rather than a 128-bit one)
    if let Some(p) = sq.checked_mul(quads_full as u64) {
        return ((p / quads.max(1) as u64).isqrt() as i64).max(1);
    }
    let n = (sq as u128 * quads_full as u128) / quads.max(1) as u128;
    (n.isqrt() as i64).max(1)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn coarse_step_known_values() {
        assert_eq!(coarse_step(50, 1000, 1000), 50);
        assert_eq!(coarse_step(50, 1000, 250), 100);
        assert_eq!(coarse_step(50, 1000, 10), 500);
        assert_eq!(coarse_step(1, 10, 10), 1);
        assert_eq!(coarse_step(0, 10, 10), 1);
        // isqrt(7^2 * 3 / 2) = isqrt(73) = 8
        assert_eq!(coarse_step(7, 3, 2), 8);
    }

    #[test]
    fn quantize_round_trips_within_half_a_cell() {
        let pts = [DVec3::new(-1.0, 0.0, 2.0), DVec3::new(3.0, 0.5, 2.0), DVec3::new(0.3, 0.1, 2.0)];
        let q = Quant::over(&pts, 12);
        for p in pts {
            let back = q.dequantize(q.quantize(p));
            assert!((back - p).abs().max_element() <= 0.5 * q.cell + 1e-12, "{p} -> {back}");
        }
        assert_eq!(q.quantize(pts[1])[0], 4095);
    }
}
