//! The command line as clap sees it: raw flags, parsed and range-checked,
//! not yet combined with a scene file (that is [`crate::job`]'s work).

use clap::builder::PossibleValuesParser;
use clap::{Args, Parser, Subcommand, ValueEnum};
use sdfray_render::{ColorMap, Quantity};
use sdfray_trace::{Method, NormalMethod, Refiner};
use std::path::PathBuf;

/// Renders signed distance fields and other implicit surfaces by ray sampling.
///
/// Exit codes: 0 success, 1 runtime error (bad scene, unwritable file, ...),
/// 2 usage error (unknown flag, bad flag value).
#[derive(Debug, Parser)]
#[command(
    name = "sdfray",
    version,
    propagate_version = true,
    max_term_width = 100
)]
pub struct Cli {
    #[command(subcommand)]
    pub command: Command,
}

#[derive(Debug, Subcommand)]
pub enum Command {
    /// Render a scene to a PNG, and optionally depth, normals, step counts and statistics.
    Render(RenderArgs),
    /// Render a scene with several tracers: a mosaic of images and heatmaps, and a table.
    Compare(CompareArgs),
    /// Describe a scene's shape: nodes, exactness, Lipschitz bound, bounds, tape.
    Info(InfoArgs),
    /// Trace every scene of a suite with every tracer and tabulate the cost.
    Bench(BenchArgs),
    /// Bake a triangle mesh (OBJ, STL, PLY, OFF) into a distance grid.
    Bake(BakeArgs),
    /// Export a scene's shape as a watertight triangle mesh (STL, OBJ, PLY).
    Mesh(MeshArgs),
    /// Write a self-contained shader (field, gradient, tracer, shading): WGSL, GLSL or Shadertoy.
    Shader(ShaderArgs),
}

fn method_names() -> PossibleValuesParser {
    PossibleValuesParser::new(Method::ALL.map(Method::name))
}

fn normal_names() -> PossibleValuesParser {
    PossibleValuesParser::new(NormalMethod::ALL.map(NormalMethod::name))
}

fn refiner_names() -> PossibleValuesParser {
    PossibleValuesParser::new(Refiner::ALL.map(Refiner::name))
}

/// Parses `WxH` (or `N` for a square), checking the size limits.
pub fn parse_size(s: &str) -> Result<(u32, u32), String> {
    let parse = |v: &str| {
        v.trim()
            .parse::<u32>()
            .map_err(|_| format!("expected WIDTHxHEIGHT or N (whole numbers), got `{s}`"))
    };
    let (w, h) = match s.split_once(['x', 'X']) {
        Some((w, h)) => (parse(w)?, parse(h)?),
        None => {
            let n = parse(s)?;
            (n, n)
        }
    };
    sdfray_render::check_size(w, h).map_err(|e| e.to_string())?;
    Ok((w, h))
}

/// Parses `N` comma-separated finite numbers; `form` names them in errors
/// (`X,Y,Z`).
fn parse_numbers<const N: usize>(s: &str, count: &str, form: &str) -> Result<[f32; N], String> {
    let parts: Vec<&str> = s.split(',').collect();
    if parts.len() != N {
        return Err(format!("expected {count} numbers {form}, got `{s}`"));
    }
    let mut v = [0.0; N];
    for (slot, p) in v.iter_mut().zip(parts) {
        *slot = p
            .trim()
            .parse::<f32>()
            .ok()
            .filter(|x| x.is_finite())
            .ok_or_else(|| format!("`{}` is not a finite number", p.trim()))?;
    }
    Ok(v)
}

/// Parses `X0,Y0,X1,Y1`: four finite numbers.
pub fn parse_planar_colors(s: &str) -> Result<sdfray_render::PlanarColors, String> {
    sdfray_render::PlanarColors::from_name(s)
}

fn parse_rect(s: &str) -> Result<[f32; 4], String> {
    let v = parse_numbers::<4>(s, "four", "X0,Y0,X1,Y1")?;
    if !(v[0] < v[2] && v[1] < v[3]) {
        return Err(format!("expected X0 < X1 and Y0 < Y1, got `{s}`"));
    }
    Ok(v)
}

/// Parses `X,Y,Z`.
pub fn parse_vec3(s: &str) -> Result<[f32; 3], String> {
    parse_numbers::<3>(s, "three", "X,Y,Z")
}

fn parse_positive(s: &str) -> Result<f32, String> {
    match s.parse::<f32>() {
        Ok(v) if v.is_finite() && v > 0.0 => Ok(v),
        _ => Err(format!("expected a finite number > 0, got `{s}`")),
    }
}

fn parse_finite(s: &str) -> Result<f32, String> {
    match s.parse::<f32>() {
        Ok(v) if v.is_finite() => Ok(v),
        _ => Err(format!("expected a finite number, got `{s}`")),
    }
}

/// Where the work runs.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum Device {
    Cpu,
    Gpu,
}

/// What `render` draws (`--view`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum ViewName {
    Auto,
    #[value(name = "2d")]
    TwoD,
    #[value(name = "3d")]
    ThreeD,
}

/// Colour maps by name.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum MapName {
    Viridis,
    Turbo,
}

impl MapName {
    pub fn map(self) -> ColorMap {
        match self {
            MapName::Viridis => ColorMap::Viridis,
            MapName::Turbo => ColorMap::Turbo,
        }
    }
}

/// Heatmap quantities by name.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum QuantityName {
    Evals,
    Iterations,
    BoundEvals,
    TapeLength,
}

impl QuantityName {
    pub fn quantity(self) -> Quantity {
        match self {
            QuantityName::Evals => Quantity::Evals,
            QuantityName::Iterations => Quantity::Iterations,
            QuantityName::BoundEvals => Quantity::BoundEvals,
            QuantityName::TapeLength => Quantity::TapeLength,
        }
    }
}

/// Flags shared by `render` and `compare`; each overrides the scene file.
#[derive(Debug, Clone, Args)]
pub struct TraceArgs {
    /// Image size, `WIDTHxHEIGHT` or `N` (square); at most 16384 a side and 64 Mi pixels.
    #[arg(long, value_name = "WxH", value_parser = parse_size, allow_negative_numbers = true)]
    pub size: Option<(u32, u32)>,
    /// Side of the cone pre-pass tiles in pixels (1 to 256).
    #[arg(long, value_name = "N", value_parser = clap::value_parser!(u32).range(1..=256), allow_negative_numbers = true)]
    pub cone_tile: Option<u32>,
    /// Samples per pixel for anti-aliasing: 1, 4, 9, 16, 25, 36, 49 or 64
    /// (an n × n grid of sub-pixel centres).
    #[arg(long, value_name = "N", allow_negative_numbers = true)]
    pub spp: Option<u32>,
    /// Turn the cone pre-pass off, whatever the scene says.
    #[arg(long, conflicts_with = "cone_tile")]
    pub no_cone: bool,
    /// Turn spatial pruning off (for comparison), whatever the scene says.
    #[arg(long)]
    pub no_prune: bool,
    /// Tile sizes of the pruning hierarchy in pixels, coarsest first, e.g. `64,16,4`.
    #[arg(
        long,
        value_name = "N,N,..",
        value_delimiter = ',',
        conflicts_with = "no_prune"
    )]
    pub prune_tiles: Option<Vec<u32>>,
    /// Absolute hit tolerance ε.
    #[arg(long, value_name = "EPS", value_parser = parse_positive, conflicts_with = "pixel_eps", allow_negative_numbers = true)]
    pub eps: Option<f32>,
    /// Use the pixel-cone ε (`tan(fov/2)/H` per unit of distance) instead of `--eps`.
    #[arg(long)]
    pub pixel_eps: bool,
    /// Most tracer iterations per ray.
    #[arg(long, value_name = "N", value_parser = clap::value_parser!(u32).range(1..=16_777_216), allow_negative_numbers = true)]
    pub max_steps: Option<u32>,
    /// Smallest ray parameter.
    #[arg(long, value_name = "T", value_parser = parse_finite, allow_negative_numbers = true)]
    pub t_min: Option<f32>,
    /// Largest ray parameter.
    #[arg(long, value_name = "T", value_parser = parse_positive, allow_negative_numbers = true)]
    pub t_max: Option<f32>,
    /// Normal estimator.
    #[arg(long, value_name = "NAME", value_parser = normal_names())]
    pub normals: Option<String>,
    /// Refiner run after the tracer.
    #[arg(long, value_name = "NAME", value_parser = refiner_names())]
    pub refine: Option<String>,
    /// Over-relaxation ω of `relaxed`, in [1, 2).
    #[arg(long, value_name = "W", value_parser = parse_finite, allow_negative_numbers = true)]
    pub omega: Option<f32>,
    /// β of `accelerated` and `auto-relaxed`, in (0, 1].
    #[arg(long, value_name = "B", value_parser = parse_finite, allow_negative_numbers = true)]
    pub beta: Option<f32>,
    /// Segment growth κ of `segment`, ≥ 1.
    #[arg(long, value_name = "K", value_parser = parse_finite, allow_negative_numbers = true)]
    pub kappa: Option<f32>,
    /// Lipschitz bound to divide by instead of the shape's own.
    #[arg(long, value_name = "L", value_parser = parse_positive, allow_negative_numbers = true)]
    pub lipschitz: Option<f32>,
    /// Camera position.
    #[arg(long, value_name = "X,Y,Z", value_parser = parse_vec3, allow_hyphen_values = true)]
    pub camera_pos: Option<[f32; 3]>,
    /// Point the camera looks at.
    #[arg(long, value_name = "X,Y,Z", value_parser = parse_vec3, allow_hyphen_values = true)]
    pub look_at: Option<[f32; 3]>,
    /// The world's up axis (x, y, z, -x, -y, -z): the sky, the ambient term
    /// and the default key light follow it, and it is the camera's default
    /// up (`z` for z-up models).
    #[arg(long, value_name = "AXIS", allow_hyphen_values = true)]
    pub world_up: Option<String>,
    /// Camera up direction.
    #[arg(long, value_name = "X,Y,Z", value_parser = parse_vec3, allow_hyphen_values = true)]
    pub up: Option<[f32; 3]>,
    /// Vertical field of view in degrees (a perspective camera).
    #[arg(long, value_name = "DEG", value_parser = parse_positive, allow_negative_numbers = true, conflicts_with = "orthographic")]
    pub fov: Option<f32>,
    /// An orthographic camera whose view is HEIGHT world units tall (parallel
    /// rays along the view direction, from the plane through the position).
    #[arg(long, value_name = "HEIGHT", value_parser = parse_positive, allow_negative_numbers = true)]
    pub orthographic: Option<f32>,
    /// Worker threads (default: one per core).
    #[arg(long, value_name = "N", value_parser = clap::value_parser!(u32).range(1..=1024), allow_negative_numbers = true)]
    pub threads: Option<u32>,
    /// No shadows.
    #[arg(long, conflicts_with = "shadows")]
    pub no_shadows: bool,
    /// Shadows (when the scene turns them off).
    #[arg(long)]
    pub shadows: bool,
    /// No ambient occlusion.
    #[arg(long, conflicts_with = "ao")]
    pub no_ao: bool,
    /// Ambient occlusion (when the scene leaves it off).
    #[arg(long)]
    pub ao: bool,
    /// Background colour (linear R,G,B) instead of the sky gradient.
    #[arg(long, value_name = "R,G,B", value_parser = parse_vec3, allow_hyphen_values = true)]
    pub background: Option<[f32; 3]>,
    /// Any render setting by its scene-file name, such as `--set min_step=0.002`
    /// or `--set keep_omega=true` (repeatable; the README's settings table
    /// lists them all). It wins over the scene file and the other flags.
    #[arg(long, value_name = "NAME=VALUE")]
    pub set: Vec<String>,
    /// Where to run.
    #[arg(long, value_enum, default_value_t = Device::Cpu)]
    pub device: Device,
}

#[derive(Debug, Args)]
pub struct RenderArgs {
    /// Scene file (`.toml` or `.json`).
    pub scene: PathBuf,
    /// Also let the scene refer to files under DIR (repeatable); by default a
    /// scene may only read files under its own folder.
    #[arg(long = "allow-path", value_name = "DIR")]
    pub allow_path: Vec<PathBuf>,
    /// Shaded image (PNG); default: the scene's name with `.png`, in the current folder.
    #[arg(short, long, value_name = "FILE")]
    pub output: Option<PathBuf>,
    /// Tracer.
    #[arg(long, value_name = "NAME", value_parser = method_names())]
    pub method: Option<String>,
    #[command(flatten)]
    pub trace: TraceArgs,
    /// Depth (ray parameter t, +inf on misses) as `.exr` or `.npy`.
    #[arg(long, value_name = "FILE")]
    pub depth: Option<PathBuf>,
    /// Normal map (PNG, `(n + 1) / 2`, black on misses).
    #[arg(long, value_name = "FILE")]
    pub normal_map: Option<PathBuf>,
    /// Step-count heatmap with a colour bar (PNG).
    #[arg(long, value_name = "FILE")]
    pub steps_map: Option<PathBuf>,
    /// What the heatmap shows.
    #[arg(long, value_enum, default_value_t = QuantityName::Evals)]
    pub steps_quantity: QuantityName,
    /// Heatmap of the tape length each ray ended with, with a colour bar (PNG):
    /// where spatial pruning simplified the tape, and how far.
    #[arg(long, value_name = "FILE")]
    pub tape_map: Option<PathBuf>,
    /// Colour map of the heatmap.
    #[arg(long, value_enum, default_value_t = MapName::Viridis)]
    pub colormap: MapName,
    /// Statistics (JSON).
    #[arg(long, value_name = "FILE")]
    pub stats: Option<PathBuf>,
    /// What to draw: `3d` traces rays from the camera; `2d` draws a 2D
    /// shape's field over the xy plane as a signed-distance colour map
    /// (warm outside, cool inside, iso-distance bands, the zero contour in
    /// white); `auto` is `2d` for 2D shapes and `3d` for others. Default:
    /// the scene's `view` setting, else `auto`.
    #[arg(long, value_enum)]
    pub view: Option<ViewName>,
    /// The part of the xy plane a 2D image shows, as X0,Y0,X1,Y1 (widened
    /// about its centre to the image's aspect); default the scene's
    /// `bounds_2d` setting, else the shape's 2D box grown by 10 % of its
    /// larger side.
    #[arg(long, value_name = "X0,Y0,X1,Y1", value_parser = parse_rect, allow_hyphen_values = true)]
    pub bounds_2d: Option<[f32; 4]>,
    /// The colours of a 2D image: `signed` (warm outside, cool inside),
    /// `viridis` or `turbo` (the field from −m to m, m its largest
    /// magnitude in the image, through the map). Default: the scene's
    /// `colormap_2d` setting, else `signed`.
    #[arg(long, value_name = "NAME", value_parser = parse_planar_colors)]
    pub colormap_2d: Option<sdfray_render::PlanarColors>,
    /// Render a turntable of N frames instead of one image: the camera turns
    /// about its look-at point and its up vector (see --orbit). Every output
    /// is named with the frame's number (`out.png` → `out_0000.png`, ...),
    /// and all of them appear together once the last frame is done.
    #[arg(long, value_name = "N", value_parser = clap::value_parser!(u32).range(1..=100_000))]
    pub frames: Option<u32>,
    /// Degrees the turntable turns in all: 360 (the default) makes a loop
    /// whose last frame stops one step short of the first.
    #[arg(long, value_name = "DEG", value_parser = parse_finite, allow_negative_numbers = true, requires = "frames")]
    pub orbit: Option<f32>,
    /// Render the frames on the Dask cluster whose scheduler is at ADDRESS
    /// (`tcp://host:8786`) by running `python3 -m sdfray.distributed`: the
    /// Python package with its `dask` extra must be installed there
    /// (SDFRAY_PYTHON names another interpreter). Only --size, --method and
    /// --allow-path travel with it; put other settings in the scene file.
    #[arg(long, value_name = "ADDRESS", requires = "frames")]
    pub dask: Option<String>,
}

#[derive(Debug, Args)]
pub struct CompareArgs {
    /// Scene file (`.toml` or `.json`).
    pub scene: PathBuf,
    /// Also let the scene refer to files under DIR (repeatable); by default a
    /// scene may only read files under its own folder.
    #[arg(long = "allow-path", value_name = "DIR")]
    pub allow_path: Vec<PathBuf>,
    /// Tracers to compare, comma-separated; the first is the reference of the ratio column.
    #[arg(
        long,
        value_name = "NAMES",
        value_delimiter = ',',
        value_parser = method_names(),
        default_value = "sphere,relaxed,segment"
    )]
    pub methods: Vec<String>,
    /// The mosaic (PNG); default: the scene's name with `-compare.png`.
    #[arg(short, long, value_name = "FILE")]
    pub output: Option<PathBuf>,
    #[command(flatten)]
    pub trace: TraceArgs,
    /// What the heatmaps show.
    #[arg(long, value_enum, default_value_t = QuantityName::Evals)]
    pub steps_quantity: QuantityName,
    /// Colour map of the heatmaps.
    #[arg(long, value_enum, default_value_t = MapName::Viridis)]
    pub colormap: MapName,
}

#[derive(Debug, Args)]
pub struct InfoArgs {
    /// Scene file (`.toml` or `.json`).
    pub scene: PathBuf,
    /// With `gpu`: also open the GPU, name its adapter and say whether the
    /// scene's model can be traced there.
    #[arg(long, value_enum, default_value_t = Device::Cpu)]
    pub device: Device,
    /// Also write the shape's field as a `.vm` clause file (Matt Keeter's
    /// format, which `type = "vm"` nodes read back); soft objects, grids
    /// and image masks have no clause form.
    #[arg(long, value_name = "FILE")]
    pub vm: Option<PathBuf>,
    /// Also let the scene refer to files under DIR (repeatable); by default a
    /// scene may only read files under its own folder.
    #[arg(long = "allow-path", value_name = "DIR")]
    pub allow_path: Vec<PathBuf>,
}

/// Languages of `sdfray shader`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum ShaderLang {
    Wgsl,
    Glsl,
    /// GLSL ES with `mainImage`, to paste into Shadertoy.
    Shadertoy,
}

#[derive(Debug, Args)]
pub struct ShaderArgs {
    /// Scene file (`.toml` or `.json`).
    pub scene: PathBuf,
    /// Also let the scene refer to files under DIR (repeatable); by default a
    /// scene may only read files under its own folder.
    #[arg(long = "allow-path", value_name = "DIR")]
    pub allow_path: Vec<PathBuf>,
    /// The shader file; default: standard output.
    #[arg(short, long, value_name = "FILE")]
    pub output: Option<PathBuf>,
    /// Shading language.
    #[arg(long, value_enum, default_value_t = ShaderLang::Wgsl)]
    pub lang: ShaderLang,
    /// Tracer (one the GPU runs: sphere, sphere-planar, relaxed, accelerated, auto-relaxed).
    #[arg(long, value_name = "NAME", value_parser = method_names())]
    pub method: Option<String>,
    #[command(flatten)]
    pub trace: TraceArgs,
}

#[derive(Debug, Args)]
pub struct BakeArgs {
    /// Mesh file (`.obj`, `.stl`, `.ply` or `.off`).
    pub mesh: PathBuf,
    /// Grid file to write (`.sdfgrid`, or `.npy` for the fine level as f32).
    #[arg(short, long, value_name = "FILE")]
    pub output: PathBuf,
    /// Nodes along the longest side of the mesh's box.
    #[arg(long, default_value_t = 128, value_parser = clap::value_parser!(u32).range(2..=4096), allow_negative_numbers = true)]
    pub resolution: u32,
    /// Storage of distances.
    #[arg(long, default_value = "u8", value_parser = PossibleValuesParser::new(["u8", "u16", "f16", "f32"]))]
    pub storage: String,
    /// Half-width in voxels of the band of exact distances.
    #[arg(long, default_value_t = 4.0, value_parser = parse_positive, allow_negative_numbers = true)]
    pub band: f32,
    /// Build the mip pyramid of coarser levels.
    #[arg(long)]
    pub mips: bool,
}

/// Parses `X0,Y0,Z0,X1,Y1,Z1`: a box with `X0 < X1`, `Y0 < Y1`, `Z0 < Z1`.
pub fn parse_region(s: &str) -> Result<[f32; 6], String> {
    let parts: Vec<&str> = s.split(',').collect();
    if parts.len() != 6 {
        return Err(format!(
            "expected six numbers X0,Y0,Z0,X1,Y1,Z1 (two corners), got `{s}`"
        ));
    }
    let mut v = [0.0; 6];
    for (slot, p) in v.iter_mut().zip(parts) {
        *slot =
            parse_finite(p.trim()).map_err(|_| format!("`{}` is not a finite number", p.trim()))?;
    }
    if !(v[0] < v[3] && v[1] < v[4] && v[2] < v[5]) {
        return Err(format!(
            "the first corner must be below the second on every axis, got `{s}`"
        ));
    }
    Ok(v)
}

#[derive(Debug, Args)]
pub struct MeshArgs {
    /// Scene file (`.toml` or `.json`).
    pub scene: PathBuf,
    /// Also let the scene refer to files under DIR (repeatable); by default a
    /// scene may only read files under its own folder.
    #[arg(long = "allow-path", value_name = "DIR")]
    pub allow_path: Vec<PathBuf>,
    /// Mesh file to write: `.stl` (binary), `.obj`, `.ply` (binary), `.glb` or `.3mf`.
    #[arg(short, long, value_name = "FILE")]
    pub output: PathBuf,
    /// Cells along the longest side of the region.
    #[arg(long, default_value_t = 128, value_parser = clap::value_parser!(u32).range(8..=4096), allow_negative_numbers = true)]
    pub resolution: u32,
    /// The box to mesh, two corners; default: the shape's bounds grown by
    /// three cells (required for unbounded shapes). Where it cuts the shape,
    /// the mesh is closed half a cell inside it.
    #[arg(long, value_name = "X0,Y0,Z0,X1,Y1,Z1", value_parser = parse_region, allow_hyphen_values = true)]
    pub region: Option<[f32; 6]>,
    /// Write ASCII STL instead of binary (`.stl` files only).
    #[arg(long)]
    pub ascii: bool,
    /// Surface extraction: `dc` (manifold dual contouring: sharp edges and
    /// corners, always manifold, fewer triangles), `mc` (marching cubes: smooth, always manifold, about
    /// as many triangles) or `mt` (marching tetrahedra: smooth, always
    /// manifold, about three times the triangles).
    #[arg(long, value_name = "NAME", default_value = "dc", value_parser = PossibleValuesParser::new(sdfray_mesh::Algorithm::ALL.map(sdfray_mesh::Algorithm::name)))]
    pub algorithm: String,
    /// Steps of root refinement along each crossed edge (0: linear interpolation).
    #[arg(long, value_name = "N", default_value_t = 4, value_parser = clap::value_parser!(u32).range(0..=64), allow_negative_numbers = true)]
    pub refine: u32,
    /// Worker threads (default: one per core).
    #[arg(long, value_name = "N", value_parser = clap::value_parser!(u32).range(1..=1024), allow_negative_numbers = true)]
    pub threads: Option<u32>,
}

#[derive(Debug, Args)]
pub struct BenchArgs {
    /// `standard` (the `scenes/suite` folder of the project) or a folder of scene files.
    #[arg(long, value_name = "NAME|DIR", default_value = "standard")]
    pub suite: String,
    /// Also let the scene refer to files under DIR (repeatable); by default a
    /// scene may only read files under its own folder.
    #[arg(long = "allow-path", value_name = "DIR")]
    pub allow_path: Vec<PathBuf>,
    /// Print JSON instead of the table.
    #[arg(long)]
    pub json: bool,
    /// Image size per scene, `WIDTHxHEIGHT` or `N`.
    #[arg(long, value_name = "WxH", value_parser = parse_size, default_value = "128", allow_negative_numbers = true)]
    pub size: (u32, u32),
    /// Tracers, comma-separated (default: all).
    #[arg(long, value_name = "NAMES", value_delimiter = ',', value_parser = method_names())]
    pub methods: Vec<String>,
    /// Worker threads (default: one per core).
    #[arg(long, value_name = "N", value_parser = clap::value_parser!(u32).range(1..=1024), allow_negative_numbers = true)]
    pub threads: Option<u32>,
    /// Where to trace: the CPU, or the GPU's tracers (without spatial
    /// pruning; shader compilation timed apart, not in the trace time).
    #[arg(long, value_enum, default_value_t = Device::Cpu)]
    pub device: Device,
    /// Trace every ray with the full tape (no spatial pruning), as the GPU does.
    #[arg(long)]
    pub no_prune: bool,
    /// Timed traces per scene and tracer; times are their median.
    #[arg(long, value_name = "N", default_value_t = 1, value_parser = clap::value_parser!(u32).range(1..=1000), allow_negative_numbers = true)]
    pub repeats: u32,
    /// Only these scenes of the suite (file names without extension),
    /// comma-separated (default: all).
    #[arg(long, value_name = "NAMES", value_delimiter = ',')]
    pub scenes: Vec<String>,
    /// Refine every hit with this refiner, whatever the scenes say.
    #[arg(long, value_name = "NAME", value_parser = refiner_names())]
    pub refine: Option<String>,
    /// The cone pre-pass with tiles of N pixels (1 to 256) in every scene,
    /// whatever the scenes say.
    #[arg(long, value_name = "N", value_parser = clap::value_parser!(u32).range(1..=256))]
    pub cone_tile: Option<u32>,
}

#[cfg(test)]
mod tests {
    use super::*;
    use clap::CommandFactory;

    #[test]
    fn the_command_line_is_consistent() {
        Cli::command().debug_assert();
    }

    #[test]
    fn sizes_and_vectors_parse() {
        assert_eq!(parse_size("1024x768"), Ok((1024, 768)));
        assert_eq!(parse_size("32"), Ok((32, 32)));
        assert!(parse_size("0x10").unwrap_err().contains("at least 1"));
        assert!(parse_size("100000x100000").unwrap_err().contains("16384"));
        assert!(parse_size("axb").is_err());
        assert_eq!(parse_vec3("1,-2, 3.5"), Ok([1.0, -2.0, 3.5]));
        assert!(parse_vec3("1,2").is_err());
        assert!(parse_vec3("1,2,inf").is_err());
        assert_eq!(
            parse_region("-1,-2,-3,1,2,3"),
            Ok([-1.0, -2.0, -3.0, 1.0, 2.0, 3.0])
        );
        assert!(parse_region("1,2,3").unwrap_err().contains("six numbers"));
        assert!(parse_region("1,0,0,0,1,1").unwrap_err().contains("below"));
    }
}
