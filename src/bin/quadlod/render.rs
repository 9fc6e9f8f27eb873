//! `quadlod render`: PNG pictures of meshes.

use quadlod::io::read_mesh;

use anyhow::{bail, Context, Result};
use quadlod::render::{render, render_sheet, RenderOptions, SheetCamera, UpAxis, View};
use quadlod::PolyMesh;
use std::path::{Path, PathBuf};
use std::time::Instant;

/// Draw meshes to a PNG: one mesh gives one picture, several give a labelled sheet drawn
/// by default with one shared camera (so a LOD sequence stays comparable).
///
/// The picture shows a light flat-shaded surface (one colour per polygon) with its polygon
/// edges as thin dark lines, hidden lines removed, seen through a perspective camera
/// (30° vertical field of view, +Y up) fitted to the geometry.
#[derive(clap::Args, Debug)]
#[command(after_help = "Examples:
  quadlod render spot.obj -o spot.png
  quadlod render spot.obj -o spot.png --view -60,10 --valence
  quadlod render lod0.obj lod1.obj lod2.obj -o lods.png --size 512x512 --columns 3")]
pub struct RenderArgs {
    /// Mesh files; several make a sheet, in the order given, each labelled with its file
    /// name and face count.
    #[arg(required = true, value_name = "MESH")]
    meshes: Vec<PathBuf>,
    /// Output PNG file (written atomically: a temporary file, then a rename).
    #[arg(short, long, value_name = "OUT.png")]
    output: PathBuf,
    /// Camera direction as azimuth,elevation in degrees. Azimuth 0 looks along -Z from the +Z
    /// side; positive azimuth moves the camera towards +X (counter-clockwise seen from
    /// above); positive elevation (up to 90) moves it up, looking down.
    #[arg(long, value_name = "AZ,EL", default_value = "30,20", value_parser = parse_view, allow_hyphen_values = true)]
    view: View,
    /// The world axis that points up in the picture; with z, the view angles are read in
    /// the frame (X, Z, -Y): azimuth 0 looks along +Y, elevation moves the camera up +Z.
    #[arg(long, value_name = "AXIS", default_value = "y")]
    up: Up,
    /// Picture size in pixels; for a sheet, the size of each cell (a label band is added
    /// below each cell).
    #[arg(long, value_name = "WxH", default_value = "1024x1024", value_parser = parse_size)]
    size: (u32, u32),
    /// Do not draw polygon edges (surface only).
    #[arg(long)]
    no_edges: bool,
    /// Mark irregular vertices with dots: valence 3 blue, 5 red, 6+ purple, 2 yellow
    /// (border vertices count one more than their edges).
    #[arg(long)]
    valence: bool,
    /// Fit each cell of a sheet to its own mesh instead of one camera for all (for
    /// comparing different meshes rather than levels of detail of one).
    #[arg(long)]
    fit_each: bool,
    /// Cells per row of a sheet [default: the number of meshes, at most 4].
    #[arg(long, value_name = "N", value_parser = clap::value_parser!(u64).range(1..))]
    columns: Option<u64>,
    /// Edge line width in pixels [default: 1.1 per 1024 pixels of the shorter side].
    #[arg(long, value_name = "PX")]
    edge_width: Option<f64>,
    /// Samples per pixel along each axis, 1 to 4 (anti-aliasing quality).
    #[arg(long, value_name = "N", default_value_t = 3)]
    supersample: u32,
    /// Transparent background instead of white.
    #[arg(long)]
    transparent: bool,
}

/// `--up` values.
#[derive(clap::ValueEnum, Clone, Copy, Debug)]
enum Up {
    /// +Y up (scans, graphics assets).
    Y,
    /// +Z up (CAD parts).
    Z,
}

/// Runs the command.
pub fn run(args: RenderArgs, quiet: bool) -> Result<()> {
    if !args.output.extension().is_some_and(|e| e.eq_ignore_ascii_case("png")) {
        bail!("cannot write {}: the output of render is a PNG picture (OUT.png)", args.output.display());
    }
    for input in &args.meshes {
        crate::output::check_distinct(input, &args.output)?;
    }
    let start = Instant::now();
    let meshes: Vec<PolyMesh> = args.meshes.iter().map(|p| Ok(read_mesh(p)?)).collect::<Result<_>>()?;
    let read_s = start.elapsed().as_secs_f64();
    for (path, m) in args.meshes.iter().zip(&meshes) {
        crate::load::require_faces(path, m, "draw")?;
    }
    let opts = RenderOptions {
        width: args.size.0,
        height: args.size.1,
        view: args.view,
        up: match args.up {
            Up::Y => UpAxis::Y,
            Up::Z => UpAxis::Z,
        },
        edges: !args.no_edges,
        valence: args.valence,
        edge_width_px: args.edge_width,
        supersample: args.supersample,
        background: if args.transparent { [255, 255, 255, 0] } else { [255, 255, 255, 255] },
        sheet_camera: if args.fit_each { SheetCamera::PerMesh } else { SheetCamera::Shared },
        ..RenderOptions::default()
    };
    let t = Instant::now();
    let img = if let [mesh] = meshes.as_slice() {
        render(mesh, &opts)?
    } else {
        let items: Vec<(String, &PolyMesh)> = args.meshes.iter().zip(&meshes).map(|(p, m)| (label(p, m), m)).collect();
        let columns = args.columns.map_or(items.len().min(4), |c| c as usize);
        render_sheet(&items, &opts, columns)?
    };
    let render_s = t.elapsed().as_secs_f64();
    let t = Instant::now();
    img.write_png(&args.output).with_context(|| format!("writing {}", args.output.display()))?;
    if !quiet {
        let faces: usize = meshes.iter().map(PolyMesh::face_count).sum();
        eprintln!(
            "wrote {} ({}x{}, {} faces): read {:.3} s, render {:.3} s, png {:.3} s",
            args.output.display(),
            img.width(),
            img.height(),
            faces,
            read_s,
            render_s,
            t.elapsed().as_secs_f64()
        );
    }
    Ok(())
}

/// "name.obj  2928 quads" (or triangles, or faces for mixed meshes).
fn label(path: &Path, m: &PolyMesh) -> String {
    let name = path.file_name().map_or_else(|| path.display().to_string(), |n| n.to_string_lossy().into_owned());
    let kind = if m.all_faces_have_arity(4) {
        "quads"
    } else if m.all_faces_have_arity(3) {
        "triangles"
    } else {
        "faces"
    };
    format!("{name}  {} {kind}", m.face_count())
}

fn parse_view(s: &str) -> Result<View, String> {
    let (a, e) = s.split_once(',').ok_or("expected AZ,EL, e.g. 30,20")?;
    let az: f64 = a.trim().parse().map_err(|_| format!("bad azimuth {a:?}"))?;
    let el: f64 = e.trim().parse().map_err(|_| format!("bad elevation {e:?}"))?;
    if !az.is_finite() || !(-90.0..=90.0).contains(&el) {
        return Err("azimuth must be finite and elevation within -90..=90".into());
    }
    Ok(View { azimuth_deg: az, elevation_deg: el })
}

fn parse_size(s: &str) -> Result<(u32, u32), String> {
    let (w, h) = s.split_once(['x', 'X']).ok_or("expected WxH, e.g. 1024x768")?;
    let w: u32 = w.trim().parse().map_err(|_| format!("bad width {w:?}"))?;
    let h: u32 = h.trim().parse().map_err(|_| format!("bad height {h:?}"))?;
    if w == 0 || h == 0 {
        return Err("width and height must be at least 1".into());
    }
    Ok((w, h))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn view_and_size_parse() {
        assert_eq!(parse_view("-30, 15").unwrap(), View { azimuth_deg: -30.0, elevation_deg: 15.0 });
        assert!(parse_view("30").is_err() && parse_view("0,91").is_err() && parse_view("nan,0").is_err());
        assert_eq!(parse_size("640x480").unwrap(), (640, 480));
        assert!(parse_size("640").is_err() && parse_size("0x5").is_err());
    }
}
