//! Summary statistics of a set of values (population moments, linear-interpolated
//! percentiles as numpy's default).

use serde::Serialize;

/// Statistics of a non-empty set of finite values.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Summary {
    /// Number of values.
    pub n: usize,
    /// Smallest value.
    pub min: f64,
    /// Largest value.
    pub max: f64,
    /// Arithmetic mean.
    pub mean: f64,
    /// Population standard deviation, `sqrt(var)`.
    pub std: f64,
    /// Population variance `sum((x - mean)^2) / n` (ddof = 0).
    pub var: f64,
    /// 1st percentile, linear interpolation between closest ranks
    /// (numpy's default: rank `0.01 * (n - 1)`).
    pub p01: f64,
    /// 99th percentile, same rule.
    pub p99: f64,
}

impl Summary {
    /// Summarises `values` (reordered in place); `None` if empty.
    ///
    /// Non-finite values must have been removed by the caller. O(n); the sums run in
    /// slice order, so the result is deterministic.
    pub(crate) fn of(values: &mut [f64]) -> Option<Summary> {
        let n = values.len();
        if n == 0 {
            return None;
        }
        let mut min = f64::INFINITY;
        let mut max = f64::NEG_INFINITY;
        let mut sum = 0.0;
        for &x in values.iter() {
            min = min.min(x);
            max = max.max(x);
            sum += x;
        }
        let mean = sum / n as f64;
        let var = values.iter().map(|&x| (x - mean) * (x - mean)).sum::<f64>() / n as f64;
        let p01 = percentile(values, 1.0);
        let p99 = percentile(values, 99.0);
        Some(Summary { n, min, max, mean, std: var.sqrt(), var, p01, p99 })
    }
}

/// The `q`-th percentile (0..=100) with linear interpolation; reorders `values`.
fn percentile(values: &mut [f64], q: f64) -> f64 {
    let n = values.len();
    let pos = q / 100.0 * (n - 1) as f64;
    let lo = (pos.floor() as usize).min(n - 1);
    let frac = pos - lo as f64;
    let (_, &mut a, right) = values.select_nth_unstable_by(lo, f64::total_cmp);
    if frac == 0.0 || right.is_empty() {
        return a;
    }
    let b = right.iter().copied().fold(f64::INFINITY, f64::min);
    a + (b - a) * frac
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn matches_numpy_conventions() {
        // numpy: x = arange(1, 11); var 8.25, percentile(x, 1) = 1.09, percentile(x, 99) = 9.91
        let mut x: Vec<f64> = (1..=10).rev().map(f64::from).collect();
        let s = Summary::of(&mut x).unwrap();
        assert_eq!((s.n, s.min, s.max, s.mean), (10, 1.0, 10.0, 5.5));
        assert!((s.var - 8.25).abs() < 1e-12);
        assert!((s.std - 8.25f64.sqrt()).abs() < 1e-12);
        assert!((s.p01 - 1.09).abs() < 1e-12, "{}", s.p01);
        assert!((s.p99 - 9.91).abs() < 1e-12, "{}", s.p99);
        assert_eq!(Summary::of(&mut []), None);
        let s = Summary::of(&mut [2.0]).unwrap();
        assert_eq!((s.p01, s.p99, s.var), (2.0, 2.0, 0.0));
    }
}
