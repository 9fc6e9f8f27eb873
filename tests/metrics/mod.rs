//! Known-answer tests of `quadlod::metrics` on generated shapes.

mod cli;
mod distance;
mod known;
mod shapes;
