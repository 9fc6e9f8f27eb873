//! The single integration-test binary (one module per area; one binary links the crate once).

mod common;
mod metrics;
mod render;
mod simplify;
