//! Metrics of the shared development meshes against the counts in
//! `../shared/data/meshes/MANIFEST.md` (computed there by a separate parser).

use quadlod::metrics::mesh_stats;
use std::path::Path;

/// file, used vertices, faces, edges, boundary edges, boundary loops, genus, components,
/// non-manifold edges, and the two most common valences with their counts.
#[allow(clippy::type_complexity)]
const MANIFEST: [(&str, usize, usize, usize, usize, usize, Option<f64>, usize, usize, [(usize, usize); 2]); 12] = [
    ("bunny.obj", 34_834, 69_451, 104_288, 223, 5, Some(0.0), 1, 0, [(6, 26_169), (5, 3_948)]),
    ("fertility.off", 4_994, 10_000, 15_000, 0, 0, Some(4.0), 1, 0, [(6, 2_243), (5, 1_232)]),
    ("fandisk.obj", 6_475, 12_946, 19_419, 0, 0, Some(0.0), 1, 0, [(6, 5_191), (5, 599)]),
    ("fandisk_quad.off", 766, 764, 1_528, 0, 0, Some(0.0), 1, 0, [(4, 736), (3, 19)]),
    ("moai.obj", 17_385, 34_766, 52_149, 0, 0, Some(0.0), 1, 0, [(6, 16_883), (7, 247)]),
    ("demosthenes.obj", 8_394, 16_719, 25_112, 67, 1, Some(0.0), 1, 0, [(6, 7_689), (7, 294)]),
    ("spot_quad.obj", 2_930, 2_928, 5_856, 0, 0, Some(0.0), 1, 0, [(4, 2_830), (3, 56)]),
    ("spot_control.obj", 188, 180, 366, 0, 0, Some(0.0), 1, 0, [(4, 108), (3, 52)]),
    ("amo.ply", 90_112, 180_220, 270_330, 0, 0, Some(0.0), 1, 0, [(6, 72_597), (5, 8_762)]),
    ("knight.off", 502, 1_000, 1_500, 0, 0, Some(0.0), 1, 0, [(6, 159), (5, 127)]),
    ("woody.obj", 694, 1_267, 1_960, 119, 1, Some(0.0), 1, 0, [(6, 289), (5, 172)]),
    ("beetle.obj", 1_148, 2_053, 3_204, 296, 23, None, 2, 47, [(6, 486), (4, 229)]),
];

#[test]
fn shared_meshes_match_the_manifest() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../shared/data/meshes");
    if !dir.is_dir() {
        eprintln!("skipped: {} not found", dir.display());
        return;
    }
    let mut checked = 0;
    for (file, v, f, e, be, loops, genus, comps, nme, top) in MANIFEST {
        let mesh = quadlod::io::read_mesh(dir.join(file)).unwrap();
        let s = mesh_stats(&mesh).unwrap();
        let t = &s.topology;
        let got = (s.counts.vertices_referenced, s.counts.faces, s.counts.edges, t.boundary_edges, t.boundary_loops);
        assert_eq!(got, (v, f, e, be, loops), "{file}");
        assert_eq!(
            (t.genus, t.components, t.nonmanifold_edges, t.nonmanifold_vertices),
            (genus, comps, nme, 0),
            "{file}"
        );
        assert_eq!(t.inconsistently_oriented_edges, 0, "{file}");
        for (valence, count) in top {
            assert_eq!(s.valence.histogram.get(&valence), Some(&count), "{file}: valence {valence}");
        }
        checked += 1;
    }
    assert_eq!(checked, 12);
}
