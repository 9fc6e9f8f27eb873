//! The one integration-test binary (one link of the crate instead of one per file).

mod io;
mod validate;
