//! One picture of one prepared scene through one camera: fill, edges, overlay, resolve,
//! valence dots.

use super::camera::{Camera, Projected};
use super::raster::{coverage_u8, stroke_bbox, stroke_segment, triangle_bbox, Bins, Samples, TileGrid, Vertex};
use super::scene::{Edge, Scene, ValenceClass, NO_FACE};
use super::{Image, RenderOptions};
use glam::DVec3;
use rayon::prelude::*;

/// Lighting: ambient + two-sided headlight + a key light from the upper left. A face turned
/// to the camera gets 1.02 (colour channels are clamped at 255), a face at 80° from the view
/// direction at least `AMBIENT + HEADLIGHT · cos 80°` ≈ 0.48, so grazing faces stay light
/// enough for their edges to read, and the key light separates faces of equal slope.
const AMBIENT: f64 = 0.40;
const HEADLIGHT: f64 = 0.45;
const KEY: f64 = 0.28;
/// Key light direction in camera axes (right, up, towards the camera).
const KEY_DIR: [f64; 3] = [-0.45, 0.65, 0.6];

/// A line sample over a surface that is not one of its own faces is visible when it is no
/// farther than the surface by this many line widths (plus one sample) of world size at that
/// depth. Three covers surfaces up to ~70° from the screen plane next to a vertex; hidden
/// edges are behind at least the part's thickness, far more than that on anything that is
/// not paper-thin.
const DEPTH_TOLERANCE_WIDTHS: f64 = 3.0;
/// Near an endpoint, a line sample over any face around that endpoint is visible: there the
/// line crosses the vertex's own faces, where a depth test is unreliable at grazing angles.
/// Radius in line widths.
const ENDPOINT_REACH_WIDTHS: f64 = 2.0;

/// Dense meshes: interior edges get the opacity that makes their ink cover at most this
/// fraction of the surface (ink ≈ line width × projected edge length per projected area),
/// never less than `MIN_EDGE_OPACITY`; contour and border edges stay opaque, so a dense mesh
/// shows its outline, its shading and a light texture of edges rather than a dark wash.
const MAX_EDGE_INK: f64 = 0.22;
const MIN_EDGE_OPACITY: f64 = 0.12;

/// Valence dot radius in line widths (at least `MIN_DOT_RADIUS_PX`) and outline width.
const DOT_RADIUS_WIDTHS: f64 = 3.4;
const MIN_DOT_RADIUS_PX: f64 = 3.0;
const DOT_OUTLINE_PX: f64 = 0.9;
/// Overlay polylines are this much wider than polygon edges.
const OVERLAY_WIDTH_FACTOR: f64 = 2.0;

/// Colours of the valence classes (valence 2 or less, 3, 5, 6+) as quad meshing papers use
/// them: yellow, blue, red, purple.
pub(crate) const VALENCE_COLORS: [[u8; 3]; 4] = [[250, 200, 20], [30, 100, 235], [225, 35, 35], [150, 40, 190]];

/// Output pixels per tile side: 32 px at 3×3 supersampling is 96² samples, about 90 KB of
/// buffers, which stays in L2 cache.
const TILE_PX: usize = 32;

/// A visible irregular vertex: view depth, vertex, class.
type Dot = (f64, u32, ValenceClass);

/// Everything the tiles share, read-only.
struct Frame<'a> {
    scene: &'a Scene<'a>,
    /// The camera on the sample grid.
    cam: &'a Camera,
    opts: &'a RenderOptions,
    ss: usize,
    proj: Vec<Projected>,
    verts: Vec<Vertex>,
    face_rgb: Vec<[f32; 3]>,
    tri_bins: Bins,
    edge_bins: Bins,
    half_w: f64,
    facing: Vec<bool>,
    interior_opacity: f32,
    overlay: Vec<(Projected, Projected)>,
    overlay_bins: Bins,
    dots: Vec<(u32, ValenceClass)>,
    dot_bins: Bins,
    dot_tol: f64,
}

/// Draws `scene` through `cam` (fitted for the output grid) into a new image.
pub(crate) fn draw(scene: &Scene, cam: &Camera, opts: &RenderOptions) -> Image {
    let ss = opts.supersample as usize;
    let grid = TileGrid::new(opts.width as usize * ss, opts.height as usize * ss, TILE_PX * ss);
    let cam_s = cam.scaled(ss as f64);
    let proj: Vec<Projected> = scene
        .mesh
        .positions
        .iter()
        .zip(&scene.used)
        .map(|(&p, &u)| if u { cam_s.project(p) } else { Projected { x: f64::NAN, y: f64::NAN, depth: f64::NAN } })
        .collect();
    let verts: Vec<Vertex> =
        proj.iter().map(|p| Vertex { x: p.x, y: p.y, inv_depth: (1.0 / p.depth) as f32 }).collect();
    // Seen from outside (the fitted camera always is), a point of a back face of a closed,
    // consistently oriented component is behind a front face of it: such faces, and edges
    // between two of them, are never visible and are not drawn.
    let facing = front_facing(scene, cam);
    let hidden = |f: u32| {
        let o = scene.orientation[f as usize];
        o != 0 && facing[f as usize] != (o > 0)
    };
    let tri_bins = Bins::new(&grid, scene.tris.len(), |i| {
        let (t, f) = scene.tris[i];
        (!hidden(f)).then(|| triangle_bbox(&[verts[t[0] as usize], verts[t[1] as usize], verts[t[2] as usize]]))
    });

    let width_px = edge_width_px(opts);
    let half_w = width_px * ss as f64 * 0.5;
    let xy = |p: &Projected| (p.x, p.y);
    let (edge_bins, interior_opacity) = if opts.edges {
        let bins = Bins::new(&grid, scene.edges.len(), |i| {
            let e = scene.edges[i];
            let culled = hidden(e.f0) && (e.f1 == NO_FACE || hidden(e.f1));
            (!culled).then(|| stroke_bbox(xy(&proj[e.a as usize]), xy(&proj[e.b as usize]), half_w))
        });
        let fade = if opts.fade_dense_edges { interior_edge_opacity(scene, &proj, ss as f64, width_px) } else { 1.0 };
        (bins, fade as f32)
    } else {
        (Bins::default(), 1.0)
    };

    let overlay: Vec<(Projected, Projected)> = opts
        .overlay
        .iter()
        .flat_map(|line| line.windows(2))
        .filter(|seg| seg[0].is_finite() && seg[1].is_finite())
        .map(|seg| (cam_s.project(seg[0]), cam_s.project(seg[1])))
        .filter(|(a, b)| a.depth > 0.0 && b.depth > 0.0)
        .collect();
    let overlay_half_w = half_w * OVERLAY_WIDTH_FACTOR;
    let overlay_bins =
        Bins::new(&grid, overlay.len(), |i| Some(stroke_bbox(xy(&overlay[i].0), xy(&overlay[i].1), overlay_half_w)));

    let dot_radius = (DOT_RADIUS_WIDTHS * width_px).max(MIN_DOT_RADIUS_PX);
    let dots = if opts.valence { scene.irregular_vertices() } else { Vec::new() };
    let dot_bins = Bins::new(&grid, dots.len(), |i| {
        let p = proj[dots[i].0 as usize];
        Some([p.x, p.y, p.x, p.y])
    });

    let frame = Frame {
        scene,
        cam: &cam_s,
        opts,
        ss,
        face_rgb: shade_faces(scene, cam, opts.surface_color),
        proj,
        verts,
        tri_bins,
        edge_bins,
        half_w,
        facing,
        interior_opacity,
        overlay,
        overlay_bins,
        dots,
        dot_bins,
        dot_tol: DEPTH_TOLERANCE_WIDTHS * dot_radius * ss as f64,
    };

    let mut img = Image::new(opts.width, opts.height, [0; 4]);
    let band_bytes = 4 * opts.width as usize * TILE_PX;
    let visible_dots: Vec<Vec<Dot>> = img
        .pixels_mut()
        .par_chunks_mut(band_bytes)
        .enumerate()
        .map_init(
            || None::<Samples>,
            |buf, (ty, out)| {
                let mut dots = Vec::new();
                for tx in 0..grid.nx {
                    let rect = grid.rect(tx, ty);
                    let s = match buf {
                        Some(s) => {
                            s.reset(rect);
                            s
                        }
                        None => buf.insert(Samples::new(rect)),
                    };
                    draw_tile(&frame, s, ty * grid.nx + tx, out, &mut dots);
                }
                dots
            },
        )
        .collect();

    let mut dots: Vec<Dot> = visible_dots.into_iter().flatten().collect();
    // Far dots first so near ones overlap them; ties by vertex id keep it deterministic.
    dots.sort_by(|a, b| b.0.total_cmp(&a.0).then(a.1.cmp(&b.1)));
    let outline = opts.edge_color.map(f32::from);
    for (_, v, class) in dots {
        let p = frame.proj[v as usize];
        let (x, y) = (p.x / ss as f64, p.y / ss as f64);
        disc(&mut img, x, y, dot_radius, outline);
        disc(&mut img, x, y, dot_radius - DOT_OUTLINE_PX, VALENCE_COLORS[class as usize].map(f32::from));
    }
    img
}

/// Draws tile `t` (buffers already reset to its rectangle) and resolves it into its
/// output pixels in `band` (the image rows of its tile row); collects visible dots.
fn draw_tile(fr: &Frame, s: &mut Samples, t: usize, band: &mut [u8], dots: &mut Vec<Dot>) {
    let scene = fr.scene;
    for &i in fr.tri_bins.tile(t) {
        let (tri, f) = scene.tris[i as usize];
        s.fill_triangle(tri.map(|v| fr.verts[v as usize]), f);
    }
    let rect = s.rect;
    let Samples { inv_depth, face, edge, overlay, .. } = s;
    // Visibility of a line sample over a surface that is not one of its faces: compare in
    // 1/depth, where "z_line ≤ z_surf + tol · pixel_size(z_surf)" is
    // "1/z_surf ≤ (1 + tol / focal) · 1/z_line".
    let tol = DEPTH_TOLERANCE_WIDTHS * (2.0 * fr.half_w + 1.0);
    let slack = (1.0 + tol * fr.cam.pixel_size_at(1.0)) as f32;
    let reach = ENDPOINT_REACH_WIDTHS * 2.0 * fr.half_w + 1.0;
    for &k in fr.edge_bins.tile(t) {
        let Edge { a, b, f0, f1 } = scene.edges[k as usize];
        let (pa, pb) = (fr.proj[a as usize], fr.proj[b as usize]);
        let (iza, izb) = (1.0 / pa.depth, 1.0 / pb.depth);
        let len = (pa.x - pb.x).hypot(pa.y - pb.y);
        let contour = f1 == NO_FACE || fr.facing[f0 as usize] != fr.facing[f1 as usize];
        let opacity = if contour { 1.0 } else { fr.interior_opacity };
        let (ring_a, ring_b) = (scene.ring(a), scene.ring(b));
        stroke_segment(rect, (pa.x, pa.y), (pb.x, pb.y), fr.half_w, |i, cov, t| {
            let f = face[i];
            let visible = f == NO_FACE || f == f0 || f == f1 || {
                let iz_line = (iza + (izb - iza) * t) as f32;
                inv_depth[i] <= slack * iz_line
                    || (t * len <= reach && ring_a.contains(&f))
                    || ((1.0 - t) * len <= reach && ring_b.contains(&f))
            };
            if visible {
                edge[i] = edge[i].max(coverage_u8(cov * opacity));
            }
        });
    }
    let overlay_half_w = fr.half_w * OVERLAY_WIDTH_FACTOR;
    let overlay_slack =
        (1.0 + DEPTH_TOLERANCE_WIDTHS * (2.0 * overlay_half_w + 1.0) * fr.cam.pixel_size_at(1.0)) as f32;
    for &k in fr.overlay_bins.tile(t) {
        let (pa, pb) = fr.overlay[k as usize];
        let (iza, izb) = (1.0 / pa.depth, 1.0 / pb.depth);
        stroke_segment(rect, (pa.x, pa.y), (pb.x, pb.y), overlay_half_w, |i, cov, t| {
            if face[i] == NO_FACE || inv_depth[i] <= overlay_slack * (iza + (izb - iza) * t) as f32 {
                overlay[i] = overlay[i].max(coverage_u8(cov));
            }
        });
    }
    let dot_slack = (1.0 + fr.dot_tol * fr.cam.pixel_size_at(1.0)) as f32;
    for &k in fr.dot_bins.tile(t) {
        let (v, class) = fr.dots[k as usize];
        let p = fr.proj[v as usize];
        if vertex_visible(s, scene, p, v, dot_slack) {
            dots.push((p.depth, v, class));
        }
    }
    resolve_tile(fr, s, band);
}

/// The line width in output pixels: given, or 1.1 px per 1024 px of the shorter side, at
/// least 0.8 px (thinner lines break up).
pub(crate) fn edge_width_px(opts: &RenderOptions) -> f64 {
    opts.edge_width_px.unwrap_or_else(|| (f64::from(opts.width.min(opts.height)) / 1024.0 * 1.1).max(0.8))
}

/// Flat colour of every face (0..=255 scale; unused for skipped faces).
fn shade_faces(scene: &Scene, cam: &Camera, base: [u8; 3]) -> Vec<[f32; 3]> {
    let (r, u, d) = cam.axes();
    let key = (r * KEY_DIR[0] + u * KEY_DIR[1] + d * KEY_DIR[2]).normalize();
    let base = base.map(f64::from);
    scene
        .normals
        .iter()
        .zip(&scene.centroids)
        .map(|(&n, &c)| {
            let to_eye = cam.dir_to_eye(c);
            let n = n.normalize_or_zero();
            // Two-sided: a face seen from behind is lit as if it faced the camera; a
            // zero-area face (no normal) is lit like one facing the camera.
            let n = if n == DVec3::ZERO {
                to_eye
            } else if n.dot(to_eye) < 0.0 {
                -n
            } else {
                n
            };
            let i = AMBIENT + HEADLIGHT * n.dot(to_eye).max(0.0) + KEY * n.dot(key).max(0.0);
            base.map(|b| (b * i).min(255.0) as f32)
        })
        .collect()
}

/// Whether each face turns its front (Newell normal side) towards the camera.
fn front_facing(scene: &Scene, cam: &Camera) -> Vec<bool> {
    scene.normals.iter().zip(&scene.centroids).map(|(&n, &c)| n.dot(cam.dir_to_eye(c)) > 0.0).collect()
}

/// Opacity of interior edges from the ink they would put on the surface (see
/// `MAX_EDGE_INK`). Projected lengths and areas include back faces on both sides of the
/// ratio, so it measures the on-screen density of the visible part too.
fn interior_edge_opacity(scene: &Scene, proj: &[Projected], ss: f64, width_px: f64) -> f64 {
    let xy = |v: u32| {
        let p = proj[v as usize];
        (p.x / ss, p.y / ss)
    };
    let mut length = 0.0;
    for e in &scene.edges {
        let (a, b) = (xy(e.a), xy(e.b));
        let l = (a.0 - b.0).hypot(a.1 - b.1);
        if l.is_finite() {
            length += l;
        }
    }
    let mut area = 0.0;
    for (t, _) in &scene.tris {
        let (a, b, c) = (xy(t[0]), xy(t[1]), xy(t[2]));
        let twice = ((b.0 - a.0) * (c.1 - a.1) - (b.1 - a.1) * (c.0 - a.0)).abs();
        if twice.is_finite() {
            area += 0.5 * twice;
        }
    }
    if !(length > 0.0 && area > 0.0) {
        return 1.0;
    }
    let ink = width_px * length / area;
    (MAX_EDGE_INK / ink).clamp(MIN_EDGE_OPACITY, 1.0)
}

/// Composites every sample of the tile (surface or background, then edges, then overlay,
/// in premultiplied alpha) and box-filters `ss × ss` blocks into output pixels.
fn resolve_tile(fr: &Frame, s: &Samples, band: &mut [u8]) {
    let (ss, opts) = (fr.ss, fr.opts);
    let ow = opts.width as usize;
    let bg_a = f32::from(opts.background[3]) / 255.0;
    let bg = [0, 1, 2].map(|k| f32::from(opts.background[k]) * bg_a);
    let edge_rgb = opts.edge_color.map(f32::from);
    let over_rgb = opts.overlay_color.map(f32::from);
    let inv_n = 1.0 / (ss * ss) as f32;
    let r = s.rect;
    // Neighbouring samples mostly show the same face: cache its colour (the face table is
    // large and, for meshes whose face order is not spatial, read at random).
    let (mut last_face, mut last_rgb) = (NO_FACE, bg);
    for ly in 0..r.h / ss {
        for lx in 0..r.w / ss {
            let mut acc = [0f32; 4];
            for sy in 0..ss {
                let row = (ly * ss + sy) * r.w + lx * ss;
                for i in row..row + ss {
                    let f = s.face[i];
                    let (mut c, mut a) = if f == NO_FACE {
                        (bg, bg_a)
                    } else {
                        if f != last_face {
                            (last_face, last_rgb) = (f, fr.face_rgb[f as usize]);
                        }
                        (last_rgb, 1.0)
                    };
                    for (cov, rgb) in [(s.edge[i], &edge_rgb), (s.overlay[i], &over_rgb)] {
                        if cov > 0 {
                            let k = f32::from(cov) / 255.0;
                            c = [0, 1, 2].map(|j| rgb[j] * k + c[j] * (1.0 - k));
                            a = k + a * (1.0 - k);
                        }
                    }
                    acc = [acc[0] + c[0], acc[1] + c[1], acc[2] + c[2], acc[3] + a];
                }
            }
            let a = acc[3] * inv_n;
            let o = 4 * (ly * ow + r.x0 / ss + lx);
            if a > 0.0 {
                for k in 0..3 {
                    band[o + k] = (acc[k] / acc[3]).round().clamp(0.0, 255.0) as u8;
                }
            }
            band[o + 3] = (a * 255.0).round().clamp(0.0, 255.0) as u8;
        }
    }
}

/// Whether vertex `v` (projected to `p` on the sample grid) is visible: one of the samples
/// around it in this tile shows one of its faces, the background, or a surface not nearer
/// than the tolerance (`slack` in 1/depth, as for edges).
fn vertex_visible(s: &Samples, scene: &Scene, p: Projected, v: u32, slack: f32) -> bool {
    let r = s.rect;
    let (cx, cy) = (p.x.floor() as i64, p.y.floor() as i64);
    let iz = (1.0 / p.depth) as f32;
    let ring = scene.ring(v);
    for dy in -1..=1 {
        for dx in -1..=1 {
            let (x, y) = (cx + dx - r.x0 as i64, cy + dy - r.y0 as i64);
            if x < 0 || y < 0 || x >= r.w as i64 || y >= r.h as i64 {
                continue;
            }
            let i = y as usize * r.w + x as usize;
            let f = s.face[i];
            if f == NO_FACE || ring.contains(&f) || s.inv_depth[i] <= slack * iz {
                return true;
            }
        }
    }
    false
}

/// An anti-aliased opaque disc composited over the image.
fn disc(img: &mut Image, cx: f64, cy: f64, r: f64, rgb: [f32; 3]) {
    if r <= 0.0 {
        return;
    }
    let (w, h) = (img.width() as i64, img.height() as i64);
    let px = img.pixels_mut();
    let (x0, x1) = (((cx - r - 1.0).floor() as i64).max(0), ((cx + r + 1.0).ceil() as i64).min(w - 1));
    let (y0, y1) = (((cy - r - 1.0).floor() as i64).max(0), ((cy + r + 1.0).ceil() as i64).min(h - 1));
    for y in y0..=y1 {
        for x in x0..=x1 {
            let d = (x as f64 + 0.5 - cx).hypot(y as f64 + 0.5 - cy);
            let k = (r + 0.5 - d).clamp(0.0, 1.0) as f32;
            if k <= 0.0 {
                continue;
            }
            let o = 4 * (y as usize * w as usize + x as usize);
            let a = f32::from(px[o + 3]) / 255.0;
            let a_out = k + a * (1.0 - k);
            for j in 0..3 {
                let c = rgb[j] * k + f32::from(px[o + j]) * a * (1.0 - k);
                px[o + j] = (c / a_out).round().clamp(0.0, 255.0) as u8;
            }
            px[o + 3] = (a_out * 255.0).round() as u8;
        }
    }
}
