//! Quad mesh simplification (paper Secs. 3 and 5).

pub(crate) mod ops;
pub(crate) mod work;
