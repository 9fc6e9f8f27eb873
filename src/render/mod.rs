//! Pictures of meshes: a small deterministic software rasterizer.
//!
//! [`render`] draws one [`PolyMesh`] and [`render_sheet`] draws several side by side,
//! by default through one shared camera (a LOD sequence stays comparable). The look is that of geometry
//! processing figures: a light, flat-shaded surface (one colour per face, from its Newell
//! normal), the polygon edges as thin dark anti-aliased lines with hidden lines removed, and
//! optionally dots on irregular vertices coloured by valence and overlay polylines.
//!
//! ```
//! use quadlod::render::{render, RenderOptions, View};
//! use quadlod::PolyMesh;
//! use glam::DVec3;
//!
//! let square = PolyMesh::from_faces(
//!     vec![DVec3::ZERO, DVec3::X, DVec3::new(1.0, 1.0, 0.0), DVec3::Y],
//!     &[[0, 1, 2, 3]],
//! );
//! let opts = RenderOptions { width: 64, height: 48, view: View::FRONT, ..RenderOptions::default() };
//! let img = render(&square, &opts)?;
//! assert_eq!((img.width(), img.height()), (64, 48));
//! let png: Vec<u8> = img.encode_png();
//! assert_eq!(&png[1..4], b"PNG");
//! # Ok::<(), quadlod::render::RenderError>(())
//! ```
//!
//! # How it draws
//! - **Camera**: perspective, nominal vertical field of view [`RenderOptions::fov_y_deg`]
//!   (30° by default: depth cues without visible distortion), aimed at the scene from
//!   [`RenderOptions::view`] with [`RenderOptions::up`] up, and fitted so that the drawn
//!   geometry fills the frame up to [`RenderOptions::margin`]. See [`View`] for the angle
//!   convention.
//! - **Surface**: every face is split into triangles for filling (quads along a diagonal
//!   inside the quad, larger polygons as a fan) but shaded and outlined as one polygon.
//!   Lighting is two-sided: ambient, a headlight and a key light from the upper left. Back
//!   faces of closed, consistently oriented components (outward or inward) are culled:
//!   seen from outside they are always hidden.
//! - **Edges**: each polygon edge once, as a round-capped line of
//!   [`RenderOptions::edge_width_px`] (by default 1.1 px per 1024 px of the shorter side).
//!   A line sample is kept if it lies on the background, on one of the edge's own faces, on
//!   a face around one of its endpoints close to that endpoint, or on a surface that is not
//!   nearer than a small depth tolerance (a few line widths): hidden edges are hidden, and
//!   grazing faces do not break their own edges. Contour edges (between a front and a back
//!   face) and border edges are always opaque; on dense meshes the other edges fade (see
//!   [`RenderOptions::fade_dense_edges`]).
//! - **Anti-aliasing**: everything is drawn on a grid [`RenderOptions::supersample`] times
//!   finer in each direction and box-filtered; lines also get a one-sample coverage ramp.
//! - **Determinism**: triangles are rasterized with integer edge functions (top-left rule,
//!   1/256 sample precision) and everything runs in a fixed order, so equal inputs give
//!   byte-identical images, whatever the thread count.
//!
//! Hand-written rather than built on a 2D library such as tiny-skia: the edge lines need a
//! per-sample visibility test against this renderer's own depth and face-id buffers, which a
//! 2D painter does not offer, and the rest (triangles, round-capped lines, box filter) is a
//! few hundred lines.
//!
//! # Bad input
//! `PolyMesh` is unchecked, so the renderer checks what it uses: faces with fewer than 3
//! corners, a corner index out of range or a non-finite corner position are skipped, and
//! so are non-finite overlay points. A mesh with nothing drawable gives a picture of the
//! background (for a sheet: an empty cell with its label). Only invalid options are errors.
//!
//! # Cost
//! The sample grid is drawn in tiles of 32 × 32 output pixels, each start to finish in
//! buffers of about `10 · (32 · supersample)²` bytes (90 KB at 3×3) that stay in cache; tile
//! rows run in parallel on the rayon pool. Beyond the image (4 bytes per pixel), memory is
//! linear in the mesh. Time is linear in faces plus samples: a 180K-triangle mesh at
//! 1024² and 3×3 takes about half a second on one core.

mod camera;
mod draw;
mod font;
mod image;
mod raster;
mod scene;
#[cfg(test)]
mod tests;

pub use image::Image;

use crate::PolyMesh;
use camera::Camera;
use glam::DVec3;
use rayon::prelude::*;
use scene::Scene;
use std::path::PathBuf;

/// Largest accepted image side in pixels (output, and a whole sheet).
pub const MAX_SIDE: u32 = 16_384;
/// Largest accepted supersampling factor.
pub const MAX_SUPERSAMPLE: u32 = 4;
/// Largest accepted number of samples (`width · height · supersample²`) of one picture:
/// bounds the work of one render (8192² pixels without supersampling, 4096² at 2×2).
pub const MAX_SAMPLES: u64 = 1 << 26;

/// Where the camera looks from.
///
/// With +Y up ([`UpAxis::Y`]), the camera sits in direction
/// `(sin az · cos el, sin el, cos az · cos el)` from the scene: azimuth 0 and elevation 0
/// look along −Z from the +Z side ([`View::FRONT`]); positive azimuth turns the camera
/// towards +X (counter-clockwise seen from above, so the object appears to turn clockwise);
/// positive elevation raises the camera to look down. Image up is the projection of +Y (at
/// elevation ±90°, ∓Z). With +Z up ([`UpAxis::Z`]) the same holds in the frame (X, Z, −Y):
/// the front view looks along +Y from the −Y side, azimuth 90° puts the camera on +X,
/// elevation raises it along +Z.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct View {
    /// Rotation about +Y in degrees.
    pub azimuth_deg: f64,
    /// Angle above the XZ plane in degrees, in [−90, 90].
    pub elevation_deg: f64,
}

impl View {
    /// Looking along −Z.
    pub const FRONT: View = View { azimuth_deg: 0.0, elevation_deg: 0.0 };
}

impl Default for View {
    /// A three-quarter view from slightly above: azimuth 30°, elevation 20°.
    fn default() -> Self {
        View { azimuth_deg: 30.0, elevation_deg: 20.0 }
    }
}

/// Which world axis points up in the picture (scans and graphics assets are usually +Y up,
/// CAD parts +Z up).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum UpAxis {
    /// +Y up (default).
    #[default]
    Y,
    /// +Z up.
    Z,
}

/// How the cells of a sheet are framed.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum SheetCamera {
    /// One camera fitted to the union of all meshes: cells are drawn at the same scale and
    /// position, so levels of detail of one shape compare pixel for pixel (default).
    #[default]
    Shared,
    /// Each cell's camera is fitted to its own mesh (same view angles): for comparing
    /// different meshes.
    PerMesh,
}

/// Settings of a picture. Start from [`RenderOptions::default`]; every default is a safe
/// choice.
#[derive(Debug, Clone, PartialEq)]
pub struct RenderOptions {
    /// Image width in pixels, 1..=[`MAX_SIDE`] (default 1024). For a sheet: of each cell.
    pub width: u32,
    /// Image height in pixels, 1..=[`MAX_SIDE`] (default 1024). For a sheet: of each cell,
    /// not counting its label band.
    pub height: u32,
    /// Camera direction (default: [`View::default`]).
    pub view: View,
    /// The world axis that points up in the picture (default [`UpAxis::Y`]).
    pub up: UpAxis,
    /// Nominal vertical field of view in degrees, in [1, 120] (default 30). It sets the
    /// strength of perspective; the framing is then fitted to the geometry.
    pub fov_y_deg: f64,
    /// Fraction of the half frame left empty around the geometry, in [0, 0.9]
    /// (default 0.04).
    pub margin: f64,
    /// Samples per pixel along each axis, 1..=[`MAX_SUPERSAMPLE`] (default 3: 9 samples).
    pub supersample: u32,
    /// Background RGBA; alpha below 255 gives a translucent PNG (default opaque white).
    pub background: [u8; 4],
    /// Surface colour before shading (default a light blue-grey).
    pub surface_color: [u8; 3],
    /// Draw the polygon edges (default true).
    pub edges: bool,
    /// Edge colour (default near black). Also outlines valence dots.
    pub edge_color: [u8; 3],
    /// Edge line width in output pixels, in (0, 64]; `None` (default) scales with the image:
    /// 1.1 px per 1024 px of the shorter side, at least 0.8 px.
    pub edge_width_px: Option<f64>,
    /// Fade the edges of dense meshes (default true): edge opacity becomes
    /// `median projected edge length / (6 · line width)`, clamped to [0.25, 1], so coarse
    /// meshes get fully dark edges and dense ones a light texture that does not hide the
    /// shape.
    pub fade_dense_edges: bool,
    /// Mark irregular vertices with dots (default false): valence 3 blue, 5 red, 6+ purple,
    /// 2 or less yellow; interior valence 4 is regular, and a border vertex counts one more
    /// than its edges (straight border regular, convex corner as valence 3). Meant for quad
    /// meshes.
    pub valence: bool,
    /// Polylines drawn over the mesh (e.g. feature lines), twice as wide as edges, with
    /// hidden parts removed; the camera fit includes their points. Drawn on every cell of a
    /// sheet (default none).
    pub overlay: Vec<Vec<DVec3>>,
    /// Overlay colour (default orange).
    pub overlay_color: [u8; 3],
    /// Framing of the cells of a sheet (default [`SheetCamera::Shared`]); ignored by
    /// [`render`].
    pub sheet_camera: SheetCamera,
}

impl Default for RenderOptions {
    fn default() -> Self {
        RenderOptions {
            width: 1024,
            height: 1024,
            view: View::default(),
            up: UpAxis::Y,
            fov_y_deg: 30.0,
            margin: 0.04,
            supersample: 3,
            background: [255, 255, 255, 255],
            surface_color: [206, 216, 230],
            edges: true,
            edge_color: [28, 28, 34],
            edge_width_px: None,
            fade_dense_edges: true,
            valence: false,
            overlay: Vec::new(),
            overlay_color: [255, 120, 0],
            sheet_camera: SheetCamera::Shared,
        }
    }
}

/// Why a picture could not be made.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum RenderError {
    /// An option is outside its documented range.
    #[error("option {name} = {value} is out of range (expected {expected})")]
    InvalidOption {
        /// Field name in [`RenderOptions`] (or `columns` for a sheet).
        name: &'static str,
        /// The value given.
        value: f64,
        /// The accepted range.
        expected: &'static str,
    },
    /// The picture would be larger than [`MAX_SIDE`] or [`MAX_SAMPLES`] allow.
    #[error("image of {width}x{height} pixels at {supersample}x{supersample} supersampling exceeds the limits ({MAX_SIDE} per side, {MAX_SAMPLES} samples)")]
    TooLarge {
        /// Width in pixels (of the whole sheet for a sheet).
        width: u64,
        /// Height in pixels (of the whole sheet for a sheet).
        height: u64,
        /// Supersampling factor.
        supersample: u32,
    },
    /// A sheet needs at least one item.
    #[error("a sheet needs at least one mesh")]
    EmptySheet,
    /// Writing a PNG file failed.
    #[error("cannot write {}", path.display())]
    Write {
        /// The file being written.
        path: PathBuf,
        /// The underlying error.
        #[source]
        source: std::io::Error,
    },
}

/// Draws `mesh` as described in the [module docs](self).
///
/// O(faces · log faces + width · height · supersample²).
///
/// # Errors
/// [`RenderError::InvalidOption`] or [`RenderError::TooLarge`] for options outside their
/// documented ranges. Bad mesh data is never an error (see "Bad input" above).
pub fn render(mesh: &PolyMesh, opts: &RenderOptions) -> Result<Image, RenderError> {
    validate(opts)?;
    let scene = Scene::new(mesh);
    let cam = fit_camera(std::slice::from_ref(&scene), opts);
    Ok(draw::draw(&scene, &cam, opts))
}

/// Draws several meshes in a grid of `columns` cells per row, left to right then top to
/// bottom, each with its label in a band below it.
///
/// Every cell is `opts.width × opts.height` plus the label band (about 3% of the cell
/// height, at least 11 px). By default ([`SheetCamera::Shared`]) all cells share one camera,
/// fitted to the union of the meshes (and the overlay), so a LOD sequence is drawn at the
/// same scale and position; [`SheetCamera::PerMesh`] fits each cell to its mesh. `columns`
/// larger than the number of items is reduced to it. Labels use a built-in 5×7 pixel font
/// (printable ASCII; other characters show as `?`) and are clipped to the cell. Cells are
/// drawn in parallel; the result does not depend on the thread count.
///
/// # Errors
/// [`RenderError::EmptySheet`] without items, [`RenderError::InvalidOption`] for
/// `columns == 0` or an invalid option, [`RenderError::TooLarge`] if the whole sheet
/// exceeds [`MAX_SIDE`].
pub fn render_sheet(items: &[(String, &PolyMesh)], opts: &RenderOptions, columns: usize) -> Result<Image, RenderError> {
    validate(opts)?;
    if items.is_empty() {
        return Err(RenderError::EmptySheet);
    }
    if columns == 0 {
        return Err(RenderError::InvalidOption { name: "columns", value: 0.0, expected: "at least 1" });
    }
    let cols = columns.min(items.len()) as u64;
    let rows = (items.len() as u64).div_ceil(cols);
    let scale = label_scale(opts.height);
    let band = font::LINE_H * scale + 2 * scale;
    let (cell_w, cell_h) = (u64::from(opts.width), u64::from(opts.height) + u64::from(band));
    let (sheet_w, sheet_h) = (cols * cell_w, rows * cell_h);
    if sheet_w > u64::from(MAX_SIDE) || sheet_h > u64::from(MAX_SIDE) {
        return Err(RenderError::TooLarge { width: sheet_w, height: sheet_h, supersample: opts.supersample });
    }
    let scenes: Vec<Scene> = items.iter().map(|(_, m)| Scene::new(m)).collect();
    let shared = fit_camera(&scenes, opts);
    let cells: Vec<Image> = scenes
        .par_iter()
        .map(|s| match opts.sheet_camera {
            SheetCamera::Shared => draw::draw(s, &shared, opts),
            SheetCamera::PerMesh => draw::draw(s, &fit_camera(std::slice::from_ref(s), opts), opts),
        })
        .collect();

    let mut sheet = Image::new(sheet_w as u32, sheet_h as u32, opts.background);
    let ink = [opts.edge_color[0], opts.edge_color[1], opts.edge_color[2], 255];
    for (k, (cell, (label, _))) in cells.iter().zip(items).enumerate() {
        let (x, y) = ((k as u64 % cols * cell_w) as u32, (k as u64 / cols * cell_h) as u32);
        sheet.blit(cell, x, y);
        let tx = opts.width.saturating_sub(font::text_width(label, scale)) / 2;
        let ty = (band - font::GLYPH_H * scale) / 2;
        let mut strip = Image::new(opts.width, band, opts.background);
        font::draw_text(&mut strip, label, tx, ty, scale, ink);
        sheet.blit(&strip, x, y + opts.height);
    }
    Ok(sheet)
}

/// Font scale for labels of cells `height` pixels high: text about 2-3% of the height.
fn label_scale(height: u32) -> u32 {
    ((height + 150) / 300).max(1)
}

/// One camera for all `scenes`, fitted to the points they draw plus the overlay.
fn fit_camera(scenes: &[Scene], opts: &RenderOptions) -> Camera {
    let points = scenes.iter().flat_map(|s| s.used_points()).chain(opts.overlay.iter().flatten());
    Camera::fit(
        points,
        opts.view,
        opts.up,
        opts.fov_y_deg,
        (f64::from(opts.width), f64::from(opts.height)),
        opts.margin,
    )
}

fn validate(o: &RenderOptions) -> Result<(), RenderError> {
    let bad = |name, value: f64, expected| Err(RenderError::InvalidOption { name, value, expected });
    if !(1..=MAX_SIDE).contains(&o.width) {
        return bad("width", f64::from(o.width), "1..=16384");
    }
    if !(1..=MAX_SIDE).contains(&o.height) {
        return bad("height", f64::from(o.height), "1..=16384");
    }
    if !(1..=MAX_SUPERSAMPLE).contains(&o.supersample) {
        return bad("supersample", f64::from(o.supersample), "1..=4");
    }
    let samples = u64::from(o.width) * u64::from(o.height) * u64::from(o.supersample).pow(2);
    if samples > MAX_SAMPLES {
        return Err(RenderError::TooLarge {
            width: u64::from(o.width),
            height: u64::from(o.height),
            supersample: o.supersample,
        });
    }
    if !(1.0..=120.0).contains(&o.fov_y_deg) {
        return bad("fov_y_deg", o.fov_y_deg, "1..=120");
    }
    if !(0.0..=0.9).contains(&o.margin) {
        return bad("margin", o.margin, "0..=0.9");
    }
    if !o.view.azimuth_deg.is_finite() {
        return bad("view.azimuth_deg", o.view.azimuth_deg, "a finite angle");
    }
    if !(-90.0..=90.0).contains(&o.view.elevation_deg) {
        return bad("view.elevation_deg", o.view.elevation_deg, "-90..=90");
    }
    if let Some(w) = o.edge_width_px {
        if !(w > 0.0 && w <= 64.0) {
            return bad("edge_width_px", w, "0 < w <= 64");
        }
    }
    Ok(())
}
