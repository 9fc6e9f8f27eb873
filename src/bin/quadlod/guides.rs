//! Command-line options for feature lines and density maps (paper Sec. 4), shared by the
//! commands that simplify.

use crate::load::LoadedQuads;
use anyhow::{bail, Context};
use quadlod::features::{self, FeatureSource};
use quadlod::simplify::{DensitySpec, Guides, Options};
use std::path::{Path, PathBuf};

/// Feature-line and density options.
#[derive(clap::Args, Debug, Clone)]
pub struct GuideArgs {
    /// Sharp creases: edges whose two faces' normals differ by more than DEG degrees are
    /// feature lines that the simplified mesh follows with its edges (small isolated crease
    /// networks, typical of scan noise, are ignored).
    #[arg(long, value_name = "DEG", default_value_t = Options::default().crease_angle_deg.unwrap_or(60.0))]
    pub crease_angle: f64,
    /// No automatic creases (borders and --features lines still count).
    #[arg(long)]
    pub no_creases: bool,
    /// Feature lines from a text file: one polyline per line, as 0-based indices of the
    /// input file's vertices; a line whose last index equals its first is closed; '#'
    /// starts a comment. The `edge` element of a PLY input (vertex1, vertex2) is read as
    /// feature lines too.
    #[arg(long, value_name = "FILE")]
    pub features: Option<PathBuf>,
    /// Variable density: the relative edge length (lambda) at each input vertex, from a PLY
    /// vertex property of that name, or from a text file with one number per input vertex
    /// (in file order, separated by any whitespace; '#' starts a comment). 0.5 asks for edges half as long as average; the map is normalized
    /// so the quad count stays what --quads says.
    #[arg(long, value_name = "PROPERTY|FILE", conflicts_with = "adaptive")]
    pub sizing: Option<String>,
    /// Adaptive density from curvature: smaller quads where the surface bends. STRENGTH 0
    /// is uniform; 0.5 roughly evens out the approximation error; 1 is strong.
    #[arg(long, value_name = "STRENGTH")]
    pub adaptive: Option<f64>,
    /// Feature lines attract vertices within this many local edge lengths (the paper's k).
    #[arg(long, value_name = "K", default_value_t = Options::default().feature_radius)]
    pub feature_radius: f64,
    /// Feature lines (between corners) shorter than L current edge lengths are released as
    /// the mesh coarsens past them, so they no longer pin short edges; 0 keeps every line.
    #[arg(long, value_name = "L", default_value_t = Options::default().feature_min_length_rel_mu)]
    pub feature_min_length: f64,
    /// Feature corners nearer each other than K current edge lengths are released but one
    /// as the mesh coarsens past them (corners on a border stay); 0 keeps every corner.
    #[arg(long, value_name = "K", default_value_t = Options::default().corner_cluster_rel_mu)]
    pub corner_cluster: f64,
}

impl GuideArgs {
    /// Checks the numeric options (before any file is read, so a bad value fails at once).
    ///
    /// # Errors
    /// A value out of its range, named by its flag.
    pub fn check(&self) -> anyhow::Result<()> {
        if !self.no_creases && !(0.0..=180.0).contains(&self.crease_angle) {
            bail!("--crease-angle must be in [0, 180] degrees, got {}", self.crease_angle);
        }
        for (flag, x) in [
            ("--feature-radius", self.feature_radius),
            ("--feature-min-length", self.feature_min_length),
            ("--corner-cluster", self.corner_cluster),
        ] {
            if !(x >= 0.0 && x.is_finite()) {
                bail!("{flag} must be a non-negative number, got {x}");
            }
        }
        if let Some(s) = self.adaptive.filter(|s| !(*s >= 0.0 && s.is_finite())) {
            bail!("--adaptive must be a non-negative number, got {s}");
        }
        Ok(())
    }

    /// Applies the options to `opts` and reads the guides they name.
    ///
    /// # Errors
    /// An unreadable or malformed feature or sizing file, a missing PLY property.
    pub fn resolve(&self, input: &Path, loaded: &LoadedQuads, opts: &mut Options) -> anyhow::Result<Guides> {
        self.check()?;
        opts.crease_angle_deg = if self.no_creases { None } else { Some(self.crease_angle) };
        opts.feature_radius = self.feature_radius;
        opts.feature_min_length_rel_mu = self.feature_min_length;
        opts.corner_cluster_rel_mu = self.corner_cluster;
        let mut guides = Guides::default();
        let raw = &loaded.input;
        if let Some(path) = &self.features {
            let text = std::fs::read_to_string(path).with_context(|| format!("cannot read {}", path.display()))?;
            let lines =
                features::parse_polylines(&text, &raw.positions).with_context(|| format!("{}", path.display()))?;
            guides.lines.extend(lines);
        }
        if !raw.edges.is_empty() {
            guides.lines.extend(features::chain_edges(&raw.positions, &raw.edges, FeatureSource::User));
        }
        if let Some(s) = self.adaptive {
            guides.density = Some(DensitySpec::Curvature(s));
        }
        if let Some(src) = &self.sizing {
            let values = read_sizing(src, raw, input)?;
            // input vertex -> M0 vertex
            let mut per_m0 = vec![f64::NAN; loaded.quads.vertex_count()];
            for (i, &o) in loaded.vertex_map.iter().enumerate() {
                if (o as usize) < per_m0.len() && per_m0[o as usize].is_nan() {
                    per_m0[o as usize] = values[i];
                }
            }
            // vertices M0 added (border midpoints) take the mean of the known values
            let known: Vec<f64> = per_m0.iter().copied().filter(|x| !x.is_nan()).collect();
            let mean = known.iter().sum::<f64>() / known.len().max(1) as f64;
            for x in &mut per_m0 {
                if x.is_nan() {
                    *x = mean;
                }
            }
            guides.density = Some(DensitySpec::PerVertex(per_m0));
        }
        Ok(guides)
    }
}

/// The `--sizing` values: a vertex property of `raw` named `src`, or a text file `src` with one
/// number per vertex of `raw` (read from `input`; format: [`features::parse_density`]).
pub fn read_sizing(src: &str, raw: &quadlod::PolyMesh, input: &Path) -> anyhow::Result<Vec<f64>> {
    let n = raw.positions.len();
    if let Some(v) = raw.vertex_scalars.get(src) {
        if v.len() != n {
            bail!("--sizing {src}: {} values for {n} input vertices", v.len());
        }
        if let Some(k) = v.iter().position(|x| !(x.is_finite() && *x > 0.0)) {
            bail!(
                "--sizing {src}: the property is {} at vertex {k} of {} (must be a positive number)",
                v[k],
                input.display()
            );
        }
        Ok(v.clone())
    } else if Path::new(src).exists() {
        let text = std::fs::read_to_string(src).with_context(|| format!("cannot read {src}"))?;
        features::parse_density(&text, n).with_context(|| format!("--sizing {src} (for {})", input.display()))
    } else {
        bail!("--sizing {src}: neither a vertex property of {} nor a file", input.display());
    }
}
