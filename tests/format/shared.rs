//! Exactness on every mesh of `../shared/data/meshes/` (issue 5): bake (triangle meshes are
//! quadrangulated first, as `quadlod bake` does), then [`check_exact`] at the base, the
//! full level and about twenty levels spread in between (every level on the small meshes).

use super::check_exact;
use quadlod::format::{bake_observed, BakeOptions};
use quadlod::oplog::OpLog;
use quadlod::{io, validate, QuadMesh, RepairOptions, TriMesh, ValidMesh};
use std::path::{Path, PathBuf};

/// Meshes up to this many quads are checked at every level.
const EVERY_LEVEL_UP_TO: usize = 1100;
/// Larger meshes: about this many levels besides the base and the full level.
const SPREAD_LEVELS: usize = 20;

fn load(path: &Path) -> (QuadMesh, Option<TriMesh>) {
    let name = path.display();
    let poly = io::read_mesh(path).unwrap_or_else(|e| panic!("{name}: {e}"));
    let v = validate(&poly, &RepairOptions::default()).unwrap_or_else(|e| panic!("{name}: {e}"));
    match v.mesh {
        ValidMesh::Quad(q) => (q, None),
        ValidMesh::Tri(t) => {
            let q = quadlod::quadrangulate::quadrangulate(&t, &Default::default(), None)
                .unwrap_or_else(|e| panic!("{name}: quadrangulate: {e}"));
            (q.mesh, Some(t))
        }
    }
}

fn check_file(path: &Path) -> (String, usize, usize, usize) {
    let name = path.file_name().unwrap().to_string_lossy().into_owned();
    let (m0, reference) = load(path);
    let opts = BakeOptions::default();
    let mut log = OpLog::default();
    let baked = bake_observed(&m0, reference.as_ref(), &opts, Some(&mut log), None)
        .unwrap_or_else(|e| panic!("{name}: bake: {e}"));
    let (full, base) = (baked.report.quads_full, baked.report.quads_base);
    let every = if full <= EVERY_LEVEL_UP_TO { 1 } else { ((full - base) / SPREAD_LEVELS).max(1) };
    let levels = check_exact(&name, &m0, &baked, &log, opts.tolerance_rel_mu, every);
    (name, full, base, levels)
}

#[test]
fn every_shared_mesh_is_exact_at_many_levels() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../shared/data/meshes");
    let Ok(entries) = std::fs::read_dir(&dir) else {
        println!("skipped: {} not found", dir.display());
        return;
    };
    let mut files: Vec<(u64, PathBuf)> = entries
        .filter_map(|e| e.ok())
        .map(|e| e.path())
        .filter(|p| p.extension().and_then(|x| x.to_str()).is_some_and(|x| ["obj", "ply", "off"].contains(&x)))
        .map(|p| (std::fs::metadata(&p).map_or(0, |m| m.len()), p))
        .collect();
    assert!(!files.is_empty(), "{}: no meshes", dir.display());
    // largest first over two workers, so the big bakes overlap
    files.sort_by(|a, b| b.0.cmp(&a.0).then_with(|| a.1.cmp(&b.1)));
    let next = std::sync::atomic::AtomicUsize::new(0);
    let results = std::sync::Mutex::new(Vec::new());
    std::thread::scope(|s| {
        for _ in 0..2 {
            s.spawn(|| loop {
                let i = next.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
                let Some((_, p)) = files.get(i) else { break };
                let r = check_file(p);
                results.lock().unwrap().push(r);
            });
        }
    });
    let mut results = results.into_inner().unwrap();
    results.sort();
    assert_eq!(results.len(), files.len());
    for (name, full, base, levels) in &results {
        println!("{name}: {full} -> {base} quads, {levels} levels exact both ways");
        assert!(*levels >= 3.min(full - base + 1), "{name}: {levels} levels compared");
    }
}
