//! Hostile files: truncations, bit flips, wrong versions, huge counts.
