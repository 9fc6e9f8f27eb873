//! Progress bars for long-running commands (the library itself stays silent and takes a
//! callback).

use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};
use std::io::IsTerminal;

/// Settings shared by all subcommands.
#[derive(Debug, Clone, Copy)]
pub struct Ctx {
    /// No progress bars.
    pub quiet: bool,
}

impl Ctx {
    /// A progress bar of `len` steps labelled `what`; hidden when quiet or not on a terminal.
    pub fn bar(&self, len: u64, what: &str) -> ProgressBar {
        let pb = ProgressBar::new(len);
        if self.quiet || !std::io::stderr().is_terminal() {
            pb.set_draw_target(ProgressDrawTarget::hidden());
        }
        pb.set_style(
            ProgressStyle::with_template("{msg:>14} [{bar:40}] {pos}/{len} ({eta})")
                .unwrap_or_else(|_| ProgressStyle::default_bar())
                .progress_chars("=> "),
        );
        pb.set_message(what.to_string());
        pb
    }
}

/// A progress callback for the simplifier that shows its phase and progress on `bar`.
pub fn simplify_phases(bar: &ProgressBar) -> impl FnMut(quadlod::simplify::Progress) + '_ {
    use quadlod::simplify::Phase;
    let mut phase = None;
    move |p| {
        if phase != Some(p.phase) {
            phase = Some(p.phase);
            bar.set_message(match p.phase {
                Phase::InitialSmoothing => "smoothing",
                Phase::Simplifying => "simplifying",
                Phase::FinalSmoothing => "final smoothing",
            });
            bar.set_position(0);
        }
        bar.set_length(p.total.max(1));
        bar.set_position(p.done);
    }
}
