//! Known-answer tests of `quadlod::metrics` on generated shapes and the shared meshes, and
//! of `quadlod stats`.

mod cli;
mod distance;
mod known;
mod shapes;
mod shared;
