//! The operation log: every change the simplifier makes to its working mesh goes through one
//! [`OpSink`] as a [`Record`] carrying what is needed to undo it.
//!
//! [`OpLog`] keeps the records in memory and replays them on a [`FaceState`] (a plain
//! face-corner mesh with stable ids) forward — coarsening from `M0` — and backward —
//! refining back to `M0` —, reproducing connectivity and positions exactly.

mod record;

pub use record::{Collapse, CollapseKind, FaceChange, Move, Record, Rewrite, RewriteKind, Spin};

use crate::mesh::QuadMesh;
use glam::DVec3;

/// Receives every change the simplifier makes, in order.
pub trait OpSink {
    /// Called once per change, after it was applied to the working mesh.
    fn record(&mut self, r: &Record);
}

/// A sink that drops everything.
#[derive(Debug, Default, Clone, Copy)]
pub struct NullSink;

impl OpSink for NullSink {
    fn record(&mut self, _: &Record) {}
}

/// An in-memory operation log.
#[derive(Debug, Default, Clone, PartialEq)]
pub struct OpLog {
    /// The records in the order they happened.
    pub records: Vec<Record>,
}

impl OpSink for OpLog {
    fn record(&mut self, r: &Record) {
        self.records.push(r.clone());
    }
}

/// Why a record does not apply to a [`FaceState`].
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum ReplayError {
    /// A record names a face or vertex that is out of range or not in the expected state.
    #[error("record {record}: {what} {index} is not in the state the record expects")]
    Mismatch {
        /// Index of the record in the log.
        record: usize,
        /// "face" or "vertex".
        what: &'static str,
        /// The element.
        index: u32,
    },
}

/// A face-corner mesh with stable ids: what a log replays on.
#[derive(Debug, Clone, PartialEq)]
pub struct FaceState {
    /// Corners of every face slot (dead slots keep their last corners).
    pub faces: Vec<[u32; 4]>,
    /// Which face slots are live.
    pub face_alive: Vec<bool>,
    /// Position of every vertex slot.
    pub positions: Vec<DVec3>,
    /// Which vertex slots are live.
    pub vertex_alive: Vec<bool>,
}

impl FaceState {
    /// The state of a quad mesh: every face and vertex live, ids as in the mesh.
    pub fn from_quad_mesh(m: &QuadMesh) -> FaceState {
        FaceState {
            faces: m.faces().collect(),
            face_alive: vec![true; m.quad_count()],
            positions: m.positions().to_vec(),
            vertex_alive: vec![true; m.vertex_count()],
        }
    }

    /// Live quad count.
    pub fn quad_count(&self) -> usize {
        self.face_alive.iter().filter(|&&a| a).count()
    }

    /// Applies `r` forward (as the simplifier did).
    ///
    /// # Errors
    /// If the state is not the one the record was made in (checked element by element).
    pub fn apply(&mut self, index: usize, r: &Record) -> Result<(), ReplayError> {
        let bad = |what, i| ReplayError::Mismatch { record: index, what, index: i };
        match r {
            Record::Collapse(c) => {
                if !self.face_is(c.face, true) || self.faces[c.face as usize] != c.corners {
                    return Err(bad("face", c.face));
                }
                for v in [Some(c.keep), Some(c.gone), c.dangling].into_iter().flatten() {
                    if !self.vertex_is(v, true) {
                        return Err(bad("vertex", v));
                    }
                }
                if self.positions[c.keep as usize] != c.keep_from || self.positions[c.gone as usize] != c.gone_at {
                    return Err(bad("vertex", c.keep));
                }
                self.face_alive[c.face as usize] = false;
                for &f in &c.renamed {
                    self.replace_corner(f, c.gone, c.keep).ok_or_else(|| bad("face", f))?;
                }
                self.vertex_alive[c.gone as usize] = false;
                if let Some(d) = c.dangling {
                    self.vertex_alive[d as usize] = false;
                }
                self.positions[c.keep as usize] = c.keep_to;
            }
            Record::Rewrite(w) => {
                for fc in &w.faces {
                    if !self.face_is(fc.face, true) || self.faces[fc.face as usize] != fc.before {
                        return Err(bad("face", fc.face));
                    }
                    self.faces[fc.face as usize] = fc.after;
                }
            }
            Record::Move(m) => {
                if !self.vertex_is(m.vertex, true) || self.positions[m.vertex as usize] != m.from {
                    return Err(bad("vertex", m.vertex));
                }
                self.positions[m.vertex as usize] = m.to;
            }
        }
        Ok(())
    }

    /// Undoes `r` (refines).
    ///
    /// # Errors
    /// If the state is not the one the record left.
    pub fn undo(&mut self, index: usize, r: &Record) -> Result<(), ReplayError> {
        let bad = |what, i| ReplayError::Mismatch { record: index, what, index: i };
        match r {
            Record::Collapse(c) => {
                if !self.face_is(c.face, false) {
                    return Err(bad("face", c.face));
                }
                for v in [Some(c.gone), c.dangling].into_iter().flatten() {
                    if !self.vertex_is(v, false) {
                        return Err(bad("vertex", v));
                    }
                }
                if !self.vertex_is(c.keep, true) || self.positions[c.keep as usize] != c.keep_to {
                    return Err(bad("vertex", c.keep));
                }
                for &f in c.renamed.iter().rev() {
                    self.replace_corner(f, c.keep, c.gone).ok_or_else(|| bad("face", f))?;
                }
                self.faces[c.face as usize] = c.corners;
                self.face_alive[c.face as usize] = true;
                self.vertex_alive[c.gone as usize] = true;
                self.positions[c.gone as usize] = c.gone_at;
                if let Some(d) = c.dangling {
                    self.vertex_alive[d as usize] = true;
                    self.positions[d as usize] = c.dangling_at;
                }
                self.positions[c.keep as usize] = c.keep_from;
            }
            Record::Rewrite(w) => {
                for fc in w.faces.iter().rev() {
                    if !self.face_is(fc.face, true) || self.faces[fc.face as usize] != fc.after {
                        return Err(bad("face", fc.face));
                    }
                    self.faces[fc.face as usize] = fc.before;
                }
            }
            Record::Move(m) => {
                if !self.vertex_is(m.vertex, true) || self.positions[m.vertex as usize] != m.to {
                    return Err(bad("vertex", m.vertex));
                }
                self.positions[m.vertex as usize] = m.from;
            }
        }
        Ok(())
    }

    fn face_is(&self, f: u32, alive: bool) -> bool {
        self.face_alive.get(f as usize) == Some(&alive)
    }

    fn vertex_is(&self, v: u32, alive: bool) -> bool {
        self.vertex_alive.get(v as usize) == Some(&alive)
    }

    fn replace_corner(&mut self, f: u32, from: u32, to: u32) -> Option<()> {
        if !self.face_is(f, true) {
            return None;
        }
        let q = &mut self.faces[f as usize];
        let i = q.iter().position(|&v| v == from)?;
        q[i] = to;
        Some(())
    }
}

impl OpLog {
    /// Replays every record forward on `s`.
    ///
    /// # Errors
    /// The first record that does not apply.
    pub fn replay_forward(&self, s: &mut FaceState) -> Result<(), ReplayError> {
        self.records.iter().enumerate().try_for_each(|(i, r)| s.apply(i, r))
    }

    /// Undoes every record, last first.
    ///
    /// # Errors
    /// The first record that does not undo.
    pub fn replay_backward(&self, s: &mut FaceState) -> Result<(), ReplayError> {
        self.records.iter().enumerate().rev().try_for_each(|(i, r)| s.undo(i, r))
    }
}
