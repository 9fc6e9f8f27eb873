//! The single integration test binary (one binary links the crate once).

mod render;
