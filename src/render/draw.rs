//! One picture of one prepared scene through one camera: fill, edges, overlay, resolve,
//! valence dots.

use super::camera::{Camera, Projected};
use super::raster::{coverage_u8, stroke_segment, Samples, Vertex};
use super::scene::{Edge, Scene, ValenceClass, NO_FACE};
use super::{Image, RenderOptions};
use glam::DVec3;

/// Lighting: ambient + two-sided headlight + a key light from the upper left. The sum
/// reaches 1 on faces facing the camera and the key light, and never goes below
/// `AMBIENT + HEADLIGHT · cos(80°)` on visible faces, so grazing faces stay light enough for
/// their edges to read.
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

/// Colors of the valence classes (valence 2-, 3, 5, 6+), as in quad meshing papers: cold
/// for valence below 4, warm above.
pub(crate) const VALENCE_COLORS: [[u8; 3]; 4] = [[250, 200, 20], [30, 100, 235], [225, 35, 35], [150, 40, 190]];

/// Draws `scene` through `cam` (fitted for the output grid) into a new image.
pub(crate) fn draw(scene: &Scene, cam: &Camera, opts: &RenderOptions) -> Image {
    let ss = opts.supersample as usize;
    let (w, h) = (opts.width as usize * ss, opts.height as usize * ss);
    let cam_s = cam.scaled(ss as f64);
    let proj: Vec<Projected> = scene
        .mesh
        .positions
        .iter()
        .zip(&scene.used)
        .map(|(&p, &u)| if u { cam_s.project(p) } else { Projected { x: f64::NAN, y: f64::NAN, depth: f64::NAN } })
        .collect();
    let vertex = |v: u32| {
        let p = proj[v as usize];
        Vertex { x: p.x, y: p.y, inv_depth: (1.0 / p.depth) as f32 }
    };

    let mut s = Samples::new(w, h);
    for &(t, f) in &scene.tris {
        s.fill_triangle([vertex(t[0]), vertex(t[1]), vertex(t[2])], f);
    }

    let width_px = edge_width_px(opts);
    let half_w = width_px * ss as f64 * 0.5;
    if opts.edges {
        let facing = front_facing(scene, cam);
        let opacity =
            if opts.fade_dense_edges { interior_edge_opacity(scene, &proj, ss as f64, width_px) } else { 1.0 };
        draw_edges(&mut s, scene, &proj, &cam_s, half_w, &facing, opacity as f32);
    }
    if !opts.overlay.is_empty() {
        draw_overlay(&mut s, &opts.overlay, &cam_s, half_w * OVERLAY_WIDTH_FACTOR);
    }

    let face_rgb = shade_faces(scene, cam, opts.surface_color);
    let mut img = resolve(&s, ss, &face_rgb, opts);
    if opts.valence {
        draw_valence_dots(&mut img, &s, scene, &proj, &cam_s, ss, width_px, opts.edge_color);
    }
    img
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
            let to_eye = cam.to_eye(c);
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
    scene.normals.iter().zip(&scene.centroids).map(|(&n, &c)| n.dot(cam.to_eye(c)) > 0.0).collect()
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

/// Polygon edges with hidden-line removal (see the constants above for the rules).
///
/// Contour edges (between a front and a back face) and border edges are drawn opaque,
/// the others with `opacity`.
fn draw_edges(
    s: &mut Samples,
    scene: &Scene,
    proj: &[Projected],
    cam: &Camera,
    half_w: f64,
    facing: &[bool],
    opacity: f32,
) {
    let (w, h) = (s.w, s.h);
    let reach = ENDPOINT_REACH_WIDTHS * 2.0 * half_w + 1.0;
    let tol = DEPTH_TOLERANCE_WIDTHS * (2.0 * half_w + 1.0);
    let Samples { inv_depth, face, edge, .. } = s;
    for &Edge { a, b, f0, f1 } in &scene.edges {
        let (pa, pb) = (proj[a as usize], proj[b as usize]);
        let (iza, izb) = (1.0 / pa.depth, 1.0 / pb.depth);
        let len = (pa.x - pb.x).hypot(pa.y - pb.y);
        let contour = f1 == NO_FACE || facing[f0 as usize] != facing[f1 as usize];
        let opacity = if contour { 1.0 } else { opacity };
        stroke_segment(w, h, (pa.x, pa.y), (pb.x, pb.y), half_w, |i, cov, t| {
            let f = face[i];
            let visible = f == NO_FACE || f == f0 || f == f1 || {
                let z_line = 1.0 / (iza + (izb - iza) * t);
                let z_surf = 1.0 / f64::from(inv_depth[i]);
                z_line <= z_surf + tol * cam.pixel_size_at(z_surf)
                    || (t * len <= reach && scene.face_has_vertex(f, a))
                    || ((1.0 - t) * len <= reach && scene.face_has_vertex(f, b))
            };
            if visible {
                let c = coverage_u8(cov * opacity);
                edge[i] = edge[i].max(c);
            }
        });
    }
}

/// Overlay polylines, depth-tested with the same tolerance as edges; non-finite points
/// break a polyline.
fn draw_overlay(s: &mut Samples, lines: &[Vec<DVec3>], cam: &Camera, half_w: f64) {
    let (w, h) = (s.w, s.h);
    let tol = DEPTH_TOLERANCE_WIDTHS * (2.0 * half_w + 1.0);
    let Samples { inv_depth, face, overlay, .. } = s;
    for line in lines {
        for seg in line.windows(2) {
            if !(seg[0].is_finite() && seg[1].is_finite()) {
                continue;
            }
            let (pa, pb) = (cam.project(seg[0]), cam.project(seg[1]));
            if !(pa.depth > 0.0 && pb.depth > 0.0) {
                continue;
            }
            let (iza, izb) = (1.0 / pa.depth, 1.0 / pb.depth);
            stroke_segment(w, h, (pa.x, pa.y), (pb.x, pb.y), half_w, |i, cov, t| {
                let visible = face[i] == NO_FACE || {
                    let z_line = 1.0 / (iza + (izb - iza) * t);
                    let z_surf = 1.0 / f64::from(inv_depth[i]);
                    z_line <= z_surf + tol * cam.pixel_size_at(z_surf)
                };
                if visible {
                    overlay[i] = overlay[i].max(coverage_u8(cov));
                }
            });
        }
    }
}

/// Composites every sample (surface or background, then edges, then overlay, in
/// premultiplied alpha) and box-filters `ss × ss` blocks into output pixels.
fn resolve(s: &Samples, ss: usize, face_rgb: &[[f32; 3]], opts: &RenderOptions) -> Image {
    let (ow, oh) = (opts.width as usize, opts.height as usize);
    let bg_a = f32::from(opts.background[3]) / 255.0;
    let bg = [0, 1, 2].map(|k| f32::from(opts.background[k]) * bg_a);
    let edge_rgb = opts.edge_color.map(f32::from);
    let over_rgb = opts.overlay_color.map(f32::from);
    let inv_n = 1.0 / (ss * ss) as f32;
    let mut img = Image::new(opts.width, opts.height, [0; 4]);
    let px = img.pixels_mut();
    for oy in 0..oh {
        for ox in 0..ow {
            let mut acc = [0f32; 4];
            for sy in 0..ss {
                let row = (oy * ss + sy) * s.w + ox * ss;
                for i in row..row + ss {
                    let f = s.face[i];
                    let (mut c, mut a) = if f == NO_FACE { (bg, bg_a) } else { (face_rgb[f as usize], 1.0) };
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
            let o = 4 * (oy * ow + ox);
            if a > 0.0 {
                for k in 0..3 {
                    px[o + k] = (acc[k] / acc[3]).round().clamp(0.0, 255.0) as u8;
                }
            }
            px[o + 3] = (a * 255.0).round().clamp(0.0, 255.0) as u8;
        }
    }
    img
}

/// Dots on the visible irregular vertices, far ones first.
fn draw_valence_dots(
    img: &mut Image,
    s: &Samples,
    scene: &Scene,
    proj: &[Projected],
    cam: &Camera,
    ss: usize,
    width_px: f64,
    outline: [u8; 3],
) {
    let radius = (DOT_RADIUS_WIDTHS * width_px).max(MIN_DOT_RADIUS_PX);
    let tol = DEPTH_TOLERANCE_WIDTHS * radius * ss as f64;
    let mut dots: Vec<(f64, u32, ValenceClass)> = scene
        .irregular_vertices()
        .into_iter()
        .filter(|&(v, _)| vertex_visible(s, scene, proj[v as usize], v, cam, tol))
        .map(|(v, c)| (proj[v as usize].depth, v, c))
        .collect();
    dots.sort_by(|a, b| b.0.total_cmp(&a.0).then(a.1.cmp(&b.1)));
    let outline = img_color(&outline);
    for (_, v, class) in dots {
        let p = proj[v as usize];
        let (x, y) = (p.x / ss as f64, p.y / ss as f64);
        let fill = img_color(&VALENCE_COLORS[class as usize]);
        disc(img, x, y, radius, outline);
        disc(img, x, y, radius - DOT_OUTLINE_PX, fill);
    }
}

fn img_color(c: &[u8; 3]) -> [f32; 3] {
    c.map(f32::from)
}

/// Whether vertex `v` (projected to `p` on the sample grid) is visible: some sample around
/// it shows one of its faces, the background, or a surface not nearer than the tolerance.
fn vertex_visible(s: &Samples, scene: &Scene, p: Projected, v: u32, cam: &Camera, tol: f64) -> bool {
    if !(p.x.is_finite() && p.y.is_finite()) {
        return false;
    }
    let (cx, cy) = (p.x.floor() as i64, p.y.floor() as i64);
    for dy in -1..=1 {
        for dx in -1..=1 {
            let (x, y) = (cx + dx, cy + dy);
            if x < 0 || y < 0 || x >= s.w as i64 || y >= s.h as i64 {
                continue;
            }
            let i = y as usize * s.w + x as usize;
            let f = s.face[i];
            if f == NO_FACE || scene.face_has_vertex(f, v) {
                return true;
            }
            let z_surf = 1.0 / f64::from(s.inv_depth[i]);
            if p.depth <= z_surf + tol * cam.pixel_size_at(z_surf) {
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
