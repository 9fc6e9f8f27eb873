#![no_main]
//! Fuzzes the two side-file parsers of `simplify` and `stats`: the feature-line file
//! (`--features`, [`quadlod::features::parse_polylines`]) and the density file (`--sizing`,
//! [`quadlod::features::parse_density`]). The first byte picks the vertex count (0-255) of
//! a small mesh; the rest is the file's text (non-UTF-8 bytes are refused before either
//! parser sees them, as the CLI's `read_to_string` does).
//!
//! Properties: no panic; a parsed feature file has one line per non-blank, non-comment
//! line of text, each with at least two points, every point one of the mesh's positions, a
//! closed line at least three; a parsed density file has exactly one positive finite value
//! per vertex, and printing those values and parsing them again gives the same bits; an
//! error message names a line (feature files) or says what is wrong (density files).

use glam::DVec3;
use quadlod::features::{parse_density, parse_polylines};

libfuzzer_sys::fuzz_target!(|data: &[u8]| {
    let Some((&n, rest)) = data.split_first() else { return };
    let Ok(text) = std::str::from_utf8(rest) else { return };
    let positions: Vec<DVec3> = (0..n as u32).map(|i| DVec3::new(i as f64, (i * i) as f64, 1.0)).collect();

    match parse_polylines(text, &positions) {
        Ok(lines) => {
            let content = text.lines().filter(|l| !l.split('#').next().unwrap_or("").trim().is_empty()).count();
            assert_eq!(lines.len(), content, "one polyline per line with indices");
            for l in &lines {
                assert!(l.points.len() >= 2 + l.closed as usize, "{} points, closed {}", l.points.len(), l.closed);
                assert!(l.points.iter().all(|p| positions.contains(p)));
                assert!(l.points.windows(2).all(|w| w[0] != w[1]), "consecutive repeats are merged");
                assert!(l.length().is_finite());
            }
        }
        Err(e) => assert!(e.to_string().starts_with("line "), "{e}"),
    }

    match parse_density(text, n as usize) {
        Ok(values) => {
            assert_eq!(values.len(), n as usize);
            assert!(values.iter().all(|x| x.is_finite() && *x > 0.0));
            let printed: String = values.iter().map(|x| format!("{x:?}\n")).collect();
            let again = parse_density(&printed, n as usize).expect("printed values parse");
            assert_eq!(
                values.iter().map(|x| x.to_bits()).collect::<Vec<_>>(),
                again.iter().map(|x| x.to_bits()).collect::<Vec<_>>()
            );
        }
        Err(e) => assert!(!e.to_string().is_empty()),
    }
});
