//! Known-answer tests of `quadlod::metrics` on generated shapes.

mod distance;
mod known;
mod shapes;
