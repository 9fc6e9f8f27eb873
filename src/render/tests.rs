//! Tests of the whole renderer through its public functions, on generated meshes.

use super::*;
use glam::DVec3;

const WHITE: [u8; 4] = [255, 255, 255, 255];

fn opts(w: u32, h: u32) -> RenderOptions {
    RenderOptions { width: w, height: h, view: View::FRONT, margin: 0.1, ..RenderOptions::default() }
}

fn square() -> PolyMesh {
    PolyMesh::from_faces(vec![DVec3::ZERO, DVec3::X, DVec3::new(1.0, 1.0, 0.0), DVec3::Y], &[[0, 1, 2, 3]])
}

/// Axis-aligned box `lo..hi` as 6 outward quads.
fn cuboid(lo: DVec3, hi: DVec3) -> PolyMesh {
    let p: Vec<DVec3> = (0..8)
        .map(|i| DVec3::new([lo.x, hi.x][i & 1], [lo.y, hi.y][(i >> 1) & 1], [lo.z, hi.z][(i >> 2) & 1]))
        .collect();
    let faces = [[0, 2, 3, 1], [4, 5, 7, 6], [0, 1, 5, 4], [2, 6, 7, 3], [0, 4, 6, 2], [1, 3, 7, 5]];
    PolyMesh::from_faces(p, &faces)
}

/// A bumpy sphere of quads (irregular enough that rounding never lines up with samples).
fn bumpy_sphere(n: usize) -> PolyMesh {
    let mut pos = Vec::new();
    for i in 0..=n {
        for j in 0..2 * n {
            let (th, ph) = (std::f64::consts::PI * i as f64 / n as f64, std::f64::consts::PI * j as f64 / n as f64);
            let r = 1.0 + 0.08 * (3.0 * th).sin() * (5.0 * ph).cos();
            pos.push(DVec3::new(r * th.sin() * ph.cos(), r * th.cos(), r * th.sin() * ph.sin()));
        }
    }
    let id = |i: usize, j: usize| (i * 2 * n + j % (2 * n)) as u32;
    let faces: Vec<[u32; 4]> = (0..n)
        .flat_map(|i| (0..2 * n).map(move |j| [id(i, j), id(i, j + 1), id(i + 1, j + 1), id(i + 1, j)]))
        .collect();
    PolyMesh::from_faces(pos, &faces)
}

fn map(m: &PolyMesh, f: impl Fn(DVec3) -> DVec3) -> PolyMesh {
    PolyMesh { positions: m.positions.iter().map(|&p| f(p)).collect(), ..m.clone() }
}

fn is_dark(p: [u8; 4]) -> bool {
    p[0] < 110 && p[1] < 110 && p[2] < 110
}

/// Bounding box `(x0, y0, x1, y1)` (inclusive) of the pixels that differ from `bg`.
fn ink_box(img: &Image, bg: [u8; 4]) -> Option<(u32, u32, u32, u32)> {
    let mut b: Option<(u32, u32, u32, u32)> = None;
    for y in 0..img.height() {
        for x in 0..img.width() {
            if img.pixel(x, y) != bg {
                b = Some(b.map_or((x, y, x, y), |(a, c, d, e)| (a.min(x), c.min(y), d.max(x), e.max(y))));
            }
        }
    }
    b
}

/// Number of 8-connected regions of pixels of exactly `rgb`.
fn blobs(img: &Image, rgb: [u8; 3]) -> usize {
    let (w, h) = (img.width() as i64, img.height() as i64);
    let mut seen = vec![false; (w * h) as usize];
    let mut n = 0;
    for start in 0..w * h {
        if seen[start as usize] || img.pixel((start % w) as u32, (start / w) as u32)[..3] != rgb {
            continue;
        }
        n += 1;
        let mut stack = vec![start];
        seen[start as usize] = true;
        while let Some(i) = stack.pop() {
            for (dx, dy) in (-1..=1).flat_map(|dx| (-1..=1).map(move |dy| (dx, dy))) {
                let (x, y) = (i % w + dx, i / w + dy);
                let j = y * w + x;
                if (0..w).contains(&x)
                    && (0..h).contains(&y)
                    && !seen[j as usize]
                    && img.pixel(x as u32, y as u32)[..3] == rgb
                {
                    seen[j as usize] = true;
                    stack.push(j);
                }
            }
        }
    }
    n
}

fn fraction_equal(a: &Image, b: &Image) -> f64 {
    let same = a.as_rgba().chunks_exact(4).zip(b.as_rgba().chunks_exact(4)).filter(|(p, q)| p == q).count();
    same as f64 / (a.width() * a.height()) as f64
}

#[test]
fn square_head_on_covers_the_expected_pixel_box() {
    // Margin 0.1 of the half frame: the square spans pixels 5..95 of 100.
    let img = render(&square(), &RenderOptions { edges: false, ..opts(100, 100) }).unwrap();
    assert_eq!(ink_box(&img, WHITE), Some((5, 5, 94, 94)));
    let inside = img.pixel(50, 50);
    for y in 6..94 {
        for x in 6..94 {
            assert_eq!(img.pixel(x, y), inside, "({x}, {y}) is not the flat face colour");
        }
    }
    // Faces the camera, lit by headlight and key light: light, never clipped to white.
    assert!(inside[..3].iter().all(|&c| (150..255).contains(&c)), "{inside:?}");
}

#[test]
fn edges_are_dark_along_the_boundary_but_not_on_the_diagonal() {
    // A 2 px line centred on the border at 5.0 and 95.0 covers pixels 4, 5 and 94, 95.
    let img = render(&square(), &RenderOptions { edge_width_px: Some(2.0), ..opts(100, 100) }).unwrap();
    for k in [10, 30, 50, 70, 90] {
        for (x, y) in [(4, k), (5, k), (94, k), (95, k), (k, 4), (k, 5), (k, 94), (k, 95)] {
            assert!(is_dark(img.pixel(x, y)), "boundary pixel ({x}, {y}) = {:?}", img.pixel(x, y));
        }
    }
    let face = render(&square(), &RenderOptions { edges: false, ..opts(100, 100) }).unwrap().pixel(50, 50);
    for k in 10..90 {
        // Both diagonals: neither triangulation split is drawn.
        assert_eq!(img.pixel(k, k), face, "diagonal pixel {k}");
        assert_eq!(img.pixel(k, 99 - k), face, "anti-diagonal pixel {k}");
    }
}

#[test]
fn hidden_edges_of_a_cube_are_not_drawn() {
    // Head on, only the front face of the cube shows; the back face's edges project to a
    // smaller square inside it and must stay hidden. The closed cube is drawn with back
    // faces culled; without its bottom face it is open, so hiding relies on the depth test.
    let cube = cuboid(DVec3::splat(-1.0), DVec3::splat(1.0));
    let without_face = |gone: fn(&[u32]) -> bool| {
        let faces: Vec<Vec<u32>> = cube.faces().filter(|f| !gone(f)).map(<[u32]>::to_vec).collect();
        PolyMesh::from_faces(cube.positions.clone(), &faces)
    };
    let bottomless = without_face(|f| f.iter().all(|&v| v & 2 == 0));
    let frontless = without_face(|f| f.iter().all(|&v| v & 4 != 0));
    assert_eq!((bottomless.face_count(), frontless.face_count()), (5, 5));
    let o = opts(200, 200);
    for (name, m) in [("closed", &cube), ("bottomless", &bottomless)] {
        let with = render(m, &o).unwrap();
        let without = render(m, &RenderOptions { edges: false, ..o.clone() }).unwrap();
        let (x0, y0, x1, y1) = ink_box(&without, WHITE).unwrap();
        assert!(x1 - x0 > 150, "{name}: front face spans {x0}..{x1}");
        let mut checked = 0;
        for y in y0 + 4..=y1 - 4 {
            for x in x0 + 4..=x1 - 4 {
                assert_eq!(with.pixel(x, y), without.pixel(x, y), "{name}: an edge shows at ({x}, {y})");
                checked += 1;
            }
        }
        assert!(checked > 20_000);
    }
    // Control: without its front face the box shows the back edges inside the frame.
    let xray = render(&frontless, &o).unwrap();
    let dark =
        (20..180).flat_map(|y| (20..180).map(move |x| (x, y))).filter(|&(x, y)| is_dark(xray.pixel(x, y))).count();
    assert!(dark > 100, "back edges not visible through the open side: {dark} dark pixels");
}

#[test]
fn output_is_byte_identical_across_runs_and_thread_counts() {
    let m = bumpy_sphere(24);
    let o = RenderOptions { width: 160, height: 120, valence: true, ..RenderOptions::default() };
    let a = render(&m, &o).unwrap().encode_png();
    let b = render(&m, &o).unwrap().encode_png();
    let one = rayon::ThreadPoolBuilder::new().num_threads(1).build().unwrap();
    let c = one.install(|| render(&m, &o).unwrap().encode_png());
    assert!(a == b && a == c);
}

#[test]
fn azimuth_turns_the_camera_about_y_as_documented() {
    let m = bumpy_sphere(20);
    let o = RenderOptions { width: 120, height: 120, edges: true, ..opts(120, 120) };
    // Camera on +X (azimuth 90) sees what a camera on +Z sees after the mesh is turned so
    // that +X goes to +Z (and image right, -Z, goes to +X).
    let side =
        render(&m, &RenderOptions { view: View { azimuth_deg: 90.0, elevation_deg: 0.0 }, ..o.clone() }).unwrap();
    let turned = render(&map(&m, |p| DVec3::new(-p.z, p.y, p.x)), &o).unwrap();
    assert!(fraction_equal(&side, &turned) > 0.99, "{}", fraction_equal(&side, &turned));
    assert!(fraction_equal(&side, &render(&m, &o).unwrap()) < 0.9, "azimuth had no effect");
    // Camera above (elevation 90, image up = -Z) sees what the front camera sees after +Y
    // goes to +Z and -Z to +Y.
    let top = render(&m, &RenderOptions { view: View { azimuth_deg: 0.0, elevation_deg: 90.0 }, ..o.clone() }).unwrap();
    let tilted = render(&map(&m, |p| DVec3::new(p.x, -p.z, p.y)), &o).unwrap();
    assert!(fraction_equal(&top, &tilted) > 0.99, "{}", fraction_equal(&top, &tilted));
}

#[test]
fn z_up_views_read_the_convention_in_the_frame_x_z_minus_y() {
    let m = bumpy_sphere(20);
    let o = RenderOptions { view: View { azimuth_deg: 35.0, elevation_deg: 25.0 }, ..opts(120, 100) };
    let z_up = render(&m, &RenderOptions { up: UpAxis::Z, ..o.clone() }).unwrap();
    // World w is frame (w.x, w.z, -w.y): render the frame coordinates with +Y up.
    let y_up = render(&map(&m, |w| DVec3::new(w.x, w.z, -w.y)), &o).unwrap();
    assert!(fraction_equal(&z_up, &y_up) > 0.99, "{}", fraction_equal(&z_up, &y_up));
    assert!(fraction_equal(&z_up, &render(&m, &o).unwrap()) < 0.9, "up axis had no effect");
}

#[test]
fn a_long_box_is_wide_from_the_front_and_narrow_end_on() {
    let bar = cuboid(DVec3::ZERO, DVec3::new(4.0, 1.0, 1.0));
    let o = RenderOptions { edges: false, ..opts(200, 200) };
    let aspect = |view| {
        let (x0, y0, x1, y1) = ink_box(&render(&bar, &RenderOptions { view, ..o.clone() }).unwrap(), WHITE).unwrap();
        f64::from(x1 - x0 + 1) / f64::from(y1 - y0 + 1)
    };
    assert!(aspect(View::FRONT) > 3.0);
    let end_on = aspect(View { azimuth_deg: 90.0, elevation_deg: 0.0 });
    assert!((0.8..1.25).contains(&end_on), "{end_on}");
}

#[test]
fn png_decodes_to_the_same_pixels() {
    let o = RenderOptions { width: 64, height: 40, background: [255, 255, 255, 0], ..RenderOptions::default() };
    let img = render(&bumpy_sphere(8), &o).unwrap();
    let bytes = img.encode_png();
    let mut reader = png::Decoder::new(bytes.as_slice()).read_info().unwrap();
    let mut buf = vec![0; reader.output_buffer_size()];
    let info = reader.next_frame(&mut buf).unwrap();
    assert_eq!((info.width, info.height, info.color_type), (64, 40, png::ColorType::Rgba));
    assert_eq!(&buf[..info.buffer_size()], img.as_rgba());
    // Transparent background, opaque surface, partial coverage at the silhouette.
    assert_eq!(img.pixel(0, 0)[3], 0);
    assert_eq!(img.pixel(32, 20)[3], 255);
    assert!(img.as_rgba().chunks_exact(4).any(|p| p[3] > 0 && p[3] < 255));
}

#[test]
fn non_planar_quad_is_shaded_flat() {
    let m = PolyMesh::from_faces(
        vec![DVec3::ZERO, DVec3::X, DVec3::new(1.0, 1.0, 0.3), DVec3::new(0.0, 1.0, -0.1)],
        &[[0, 1, 2, 3]],
    );
    let img = render(&m, &RenderOptions { edges: false, ..opts(80, 80) }).unwrap();
    let colours: std::collections::BTreeSet<[u8; 4]> =
        (20..60).flat_map(|y| (20..60).map(move |x| (x, y))).map(|(x, y)| img.pixel(x, y)).collect();
    assert_eq!(colours.len(), 1, "{colours:?}");
}

#[test]
fn line_width_scales_with_image_size() {
    let dark_in_row = |size: u32| {
        let with = render(&square(), &opts(size, size)).unwrap();
        let without = render(&square(), &RenderOptions { edges: false, ..opts(size, size) }).unwrap();
        let y = size / 2;
        // Ink across the left border, in pixels of full edge colour (red channel 28).
        (0..size / 4)
            .map(|x| f64::from(without.pixel(x, y)[0] - with.pixel(x, y)[0]) / f64::from(without.pixel(x, y)[0] - 28))
            .sum::<f64>()
    };
    let (small, large) = (dark_in_row(1024), dark_in_row(2048));
    assert!((1.0..1.5).contains(&small), "{small}");
    assert!((1.7..2.3).contains(&(large / small)), "{small} -> {large}");
}

#[test]
fn valence_dots_mark_cube_corners_in_the_valence_3_colour() {
    let cube = cuboid(DVec3::splat(-1.0), DVec3::splat(1.0));
    let o = RenderOptions { width: 200, height: 200, ..RenderOptions::default() };
    let blue = draw::VALENCE_COLORS[1];
    let count = |img: &Image| img.as_rgba().chunks_exact(4).filter(|p| p[..3] == blue).count();
    let plain = render(&cube, &o).unwrap();
    let dots = render(&cube, &RenderOptions { valence: true, ..o }).unwrap();
    assert_eq!(count(&plain), 0);
    // One dot on each of the 7 visible corners; the hidden 8th is not drawn.
    assert!(count(&dots) >= 7 * 5, "{} valence-3 pixels", count(&dots));
    assert_eq!(blobs(&dots, blue), 7);
    for c in &draw::VALENCE_COLORS[2..] {
        assert!(!dots.as_rgba().chunks_exact(4).any(|p| p[..3] == *c));
    }
}

#[test]
fn overlay_is_drawn_in_its_colour_and_hidden_behind_the_surface() {
    let cube = cuboid(DVec3::splat(-1.0), DVec3::splat(1.0));
    let o = opts(120, 120);
    // Default overlay colour (255, 120, 0), also when partly covering a pixel.
    let orange = |p: &[u8]| p[0] > 200 && (70..180).contains(&p[1]) && p[2] < 100;
    let count = |overlay: Vec<Vec<DVec3>>| {
        let img = render(&cube, &RenderOptions { overlay, ..o.clone() }).unwrap();
        img.as_rgba().chunks_exact(4).filter(|p| orange(p)).count()
    };
    let front = vec![vec![DVec3::new(-0.5, 0.0, 1.0), DVec3::new(0.5, 0.0, 1.0)]];
    let back = vec![vec![DVec3::new(-0.5, 0.0, -1.0), DVec3::new(0.5, 0.0, -1.0)]];
    assert!(count(front) > 60);
    assert_eq!(count(back), 0);
    assert_eq!(count(vec![vec![DVec3::NAN, DVec3::ONE]]), 0);
}

#[test]
fn bad_mesh_data_is_skipped_and_empty_meshes_give_the_background() {
    let o = opts(50, 40);
    let empty = render(&PolyMesh::new(), &o).unwrap();
    assert_eq!(empty, Image::new(50, 40, WHITE));
    let garbage = PolyMesh {
        positions: vec![DVec3::ZERO, DVec3::NAN, DVec3::X, DVec3::INFINITY],
        starts: vec![0, 3, 5, 9, 7],
        corners: vec![0, 1, 2, 0, 2, 0, 2, 99],
        ..PolyMesh::default()
    };
    assert_eq!(render(&garbage, &o).unwrap(), empty);
    // One good triangle among bad faces is drawn.
    let mut m = square();
    m.push_face(&[0, 1, 77]);
    m.positions.push(DVec3::NAN);
    m.push_face(&[0, 1, 4]);
    assert_eq!(render(&m, &o).unwrap(), render(&square(), &o).unwrap());
    // A single point, or all points on a line: no panic, no picture of nothing.
    let line = PolyMesh::from_faces(vec![DVec3::ZERO, DVec3::X, DVec3::X * 2.0], &[[0, 1, 2]]);
    render(&line, &o).unwrap();
    let point = PolyMesh::from_faces(vec![DVec3::ONE; 3], &[[0, 1, 2]]);
    render(&point, &o).unwrap();
}

#[test]
fn invalid_options_are_errors() {
    let m = square();
    let bad = |o: RenderOptions| render(&m, &o).unwrap_err();
    let d = RenderOptions::default();
    assert!(matches!(bad(RenderOptions { width: 0, ..d.clone() }), RenderError::InvalidOption { name: "width", .. }));
    assert!(matches!(bad(RenderOptions { supersample: 5, ..d.clone() }), RenderError::InvalidOption { .. }));
    assert!(matches!(bad(RenderOptions { width: 9000, height: 9000, ..d.clone() }), RenderError::TooLarge { .. }));
    assert!(matches!(bad(RenderOptions { fov_y_deg: f64::NAN, ..d.clone() }), RenderError::InvalidOption { .. }));
    let up = View { azimuth_deg: 0.0, elevation_deg: 91.0 };
    assert!(matches!(bad(RenderOptions { view: up, ..d.clone() }), RenderError::InvalidOption { .. }));
    assert!(matches!(bad(RenderOptions { edge_width_px: Some(0.0), ..d.clone() }), RenderError::InvalidOption { .. }));
    let msg = bad(RenderOptions { margin: 2.0, ..d }).to_string();
    assert_eq!(msg, "option margin = 2 is out of range (expected 0..=0.9)");
}

#[test]
fn sheet_cells_share_one_camera() {
    let m = bumpy_sphere(12);
    let half = map(&m, |p| p * 0.5);
    let o = RenderOptions { width: 90, height: 80, ..RenderOptions::default() };
    let sheet = render_sheet(&[("full".into(), &m), ("half".into(), &half)], &o, 2).unwrap();
    let band = sheet.height() - 80;
    assert_eq!(sheet.width(), 180);
    assert!(band >= 11, "label band {band}");
    // The first cell is exactly the single picture (the union is the larger mesh).
    let single = render(&m, &o).unwrap();
    let cell = |x0: u32| {
        let mut c = Image::new(90, 80, WHITE);
        for y in 0..80 {
            for x in 0..90 {
                let i = 4 * (y * 90 + x) as usize;
                c.pixels_mut()[i..i + 4].copy_from_slice(&sheet.pixel(x0 + x, y));
            }
        }
        c
    };
    assert_eq!(cell(0), single);
    // The half-size copy is drawn at half size, not refitted.
    let (a, b) = (ink_box(&cell(0), WHITE).unwrap(), ink_box(&cell(90), WHITE).unwrap());
    let (wa, wb) = (f64::from(a.2 - a.0), f64::from(b.2 - b.0));
    assert!((0.4..0.6).contains(&(wb / wa)), "{wa} vs {wb}");
    // Labels are drawn in the band below each cell.
    let label_ink = |x0: u32| {
        (80..sheet.height()).flat_map(|y| (x0..x0 + 90).map(move |x| (x, y))).any(|(x, y)| is_dark(sheet.pixel(x, y)))
    };
    assert!(label_ink(0) && label_ink(90));
}

#[test]
fn per_mesh_sheet_cameras_frame_each_mesh() {
    let m = bumpy_sphere(12);
    let half = map(&m, |p| p * 0.5 + DVec3::X * 7.0);
    let o = RenderOptions { width: 90, height: 80, sheet_camera: SheetCamera::PerMesh, ..RenderOptions::default() };
    let sheet = render_sheet(&[("a".into(), &m), ("b".into(), &half)], &o, 2).unwrap();
    // Both cells show the same picture: the shape is the same, only size and place differ.
    let same = (0..80)
        .flat_map(|y| (0..90).map(move |x| (x, y)))
        .filter(|&(x, y)| sheet.pixel(x, y) == sheet.pixel(x + 90, y))
        .count();
    assert!(same as f64 > 0.97 * 90.0 * 80.0, "{same}");
}

#[test]
fn sheet_layout_and_errors() {
    let m = square();
    let o = RenderOptions { width: 30, height: 20, ..RenderOptions::default() };
    let items: Vec<(String, &PolyMesh)> = (0..5).map(|i| (format!("{i}"), &m)).collect();
    let s = render_sheet(&items, &o, 2).unwrap();
    let band = s.height() / 3 - 20;
    assert_eq!((s.width(), s.height()), (60, 3 * (20 + band)));
    assert_eq!(render_sheet(&items, &o, 9).unwrap().width(), 150);
    assert!(matches!(render_sheet(&items, &o, 0), Err(RenderError::InvalidOption { name: "columns", .. })));
    assert!(matches!(render_sheet(&[], &o, 1), Err(RenderError::EmptySheet)));
    let big = RenderOptions { width: 9000, height: 100, ..o };
    assert!(matches!(render_sheet(&items, &big, 2), Err(RenderError::TooLarge { .. })));
    // The unused sixth cell stays background.
    assert_eq!(s.pixel(45, s.height() - 5), WHITE);
}

mod garbage {
    use super::*;
    use proptest::prelude::*;

    const VALUES: [f64; 9] = [0.0, 1.0, -1.0, 0.5, 1e-300, 1e300, -1e300, f64::NAN, f64::INFINITY];

    fn mesh() -> impl Strategy<Value = PolyMesh> {
        let coord = prop_oneof![4 => -2.0f64..2.0, 1 => prop::sample::select(VALUES.to_vec())];
        let positions = prop::collection::vec((coord.clone(), coord.clone(), coord), 0..12);
        let faces = prop::collection::vec(prop::collection::vec(0u32..14, 0..7), 0..10);
        (positions, faces, any::<bool>()).prop_map(|(p, f, break_offsets)| {
            let mut m = PolyMesh::from_faces(p.into_iter().map(|(x, y, z)| DVec3::new(x, y, z)).collect(), &f);
            if break_offsets && m.starts.len() > 2 {
                m.starts.swap(1, 2); // non-monotonic CSR offsets
                m.starts.push(u32::MAX);
            }
            m
        })
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(200))]
        #[test]
        fn garbage_meshes_never_panic(m in mesh(), az in -400.0f64..400.0, el in -90.0f64..=90.0, ss in 1u32..=2) {
            let o = RenderOptions {
                width: 24,
                height: 17,
                supersample: ss,
                view: View { azimuth_deg: az, elevation_deg: el },
                valence: true,
                overlay: vec![m.positions.clone()],
                ..RenderOptions::default()
            };
            let img = render(&m, &o).unwrap();
            prop_assert_eq!((img.width(), img.height()), (24, 17));
            render_sheet(&[("a".into(), &m), ("b".into(), &square())], &o, 2).unwrap();
        }
    }
}
