//! The single integration-test binary (one module per area; one binary links the crate once).

mod common;
mod features;
mod format;
mod io;
mod metrics;
mod quadrangulate;
mod render;
mod simplify;
mod validate;
