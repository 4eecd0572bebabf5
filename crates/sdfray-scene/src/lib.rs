//! Scene files for sdfray: the shape tree, camera, lights and render settings,
//! in one serde schema read from JSON (`.json`) and TOML (`.toml`).
//!
//! ```no_run
//! let scene = sdfray_scene::load("scenes/showcase.toml")?;
//! println!("{} nodes, {}x{} with {}", scene.shape.node_count(),
//!          scene.render.width, scene.render.height, scene.render.method);
//! # Ok::<(), sdfray_scene::SceneError>(())
//! ```
//!
//! - [`load`] reads, parses and builds a file (the extension picks the format);
//!   [`load_str`] does the same for text. Both return a [`LoadedScene`]: the built
//!   [`Shape`](sdfray_shape::Shape), the [`Camera`], checked [`Light`]s and
//!   [`RenderSettings`] with defaults filled in, and the [`SceneFile`] as parsed.
//! - [`SceneFile::read`], [`SceneFile::parse`] and [`SceneFile::parse_named`] only
//!   parse; [`SceneFile::to_json_string`] and [`SceneFile::to_toml_string`] write a
//!   description back (parse → write → parse gives an equal value).
//! - [`ShapeDesc::build`] turns a shape tree into a shape graph, and
//!   [`ShapeDesc::describe`] a shape graph back into a tree (for every node
//!   the schema can express; others are [`SceneError::Unwritable`]).
//!
//! Every error is a [`SceneError`] whose message starts with the file: parse
//! errors read `file:line:column: message` and say what was expected; shape
//! errors name the node, e.g. `scene.toml: shape.children[1].shape: sphere:
//! parameter `radius` = -1 is invalid: ...`. No input panics: files over
//! [`MAX_FILE_SIZE`] and trees nested deeper than [`MAX_DEPTH`] are refused.
//!
//! # The schema
//!
//! A scene has four top-level entries; only `shape` is required. Unknown fields
//! are errors everywhere, so typos are reported. Vectors are `[x, y, z]`,
//! colours linear `[r, g, b]`, angles degrees, sizes full extents.
//!
//! | entry | fields (defaults) |
//! |---|---|
//! | `camera` | `position` (`[0, 0, 5]`), `look_at` (`[0, 0, 0]`), `up` (`[0, 1, 0]`), `fov` vertical degrees (45), `projection` (`"perspective"` or `"orthographic"`), `height` (the orthographic view's height in world units) |
//! | `lights` | a list of `{ direction` *or* `position, color ([1, 1, 1]), intensity (1) }`; `direction` is the way the light travels. Absent: one key light; `[]`: none |
//! | `render` | every setting of [`SETTINGS`] (`width`, `height`, `method`, `eps`, ...): [`RenderSettings`] and the README's settings table give each one's meaning and default (the tracer's and shader's own) |
//! | `shape` | a node (below) |
//!
//! Every node is a table/object with a `type` and, optionally, `color` (which
//! paints its whole subtree). "n or [x, y, z]" means a number (the same on every
//! axis) or a vector. Child nodes are `shape` (one), `children` (a list) or `by`.
//!
//! | `type` | fields |
//! |---|---|
//! | `sphere` | `radius` |
//! | `box` | `size` (n or [x, y, z]) |
//! | `round_box` | `size` (n or [x, y, z]), `radius` |
//! | `torus` | `major`, `minor` (ring in the xz plane) |
//! | `capped_torus` | `major`, `minor`, `angle` (full opening, degrees) |
//! | `capsule` | `a`, `b` (end points), `radius` |
//! | `cylinder` | `radius`, `height` (along y) |
//! | `cone` | `height`, `bottom`, `top` (radii at −height/2 and +height/2) |
//! | `plane` | `normal`, `offset` (0): `normal·p − offset` |
//! | `ellipsoid` | `radii` (n or [x, y, z]) |
//! | `octahedron` | `size` (centre to vertex) |
//! | `hex_prism`, `tri_prism` | `radius` (inradius), `height` (along y) |
//! | `union` | `children` (one or more), `k` (0; > 0 is a smooth union) |
//! | `intersection` | `children` (two or more), `k` (0) |
//! | `difference` | `children` (the first minus the others), `k` (0) |
//! | `round` | `shape`, `radius` |
//! | `onion` | `shape`, `thickness` |
//! | `elongate` | `shape`, `amount` (n or [x, y, z], full extents added) |
//! | `translate` | `shape`, `offset` |
//! | `rotate` | `shape`, and `axis` + `degrees`, or `euler` ([x, y, z] degrees, applied x, y, z) |
//! | `scale` | `shape`, `factor` (n: exact; [x, y, z]: a bound) |
//! | `mirror` | `shape`, `axes` (`"xz"` or `["x", "z"]`) |
//! | `repeat` | `shape`, `period` (n or [x, y, z]; 0 leaves an axis alone), `count` ([nx, ny, nz] copies each side; infinite when absent) |
//! | `twist` | `shape`, `rate` (degrees per unit of y) |
//! | `bend` | `shape`, `rate` (degrees per unit of x) |
//! | `taper` | `shape`, `rate` (xz scale change per unit of y) |
//! | `displace` | `shape`, `by` (a node), `amplitude`, `lipschitz` (`by`'s own) |
//! | `blobs` | `points` ([[x, y, z], ...]) and/or `segments` ([[[ax, ay, az], [bx, by, bz]], ...]), `radius`, `energy` (1) (each one number, or a list of one per skeleton: points first, then segments), `threshold`, `falloff` (`"cubic"`, `"quartic"`, `"cauchy"`) |
//! | `expr` | `expr`: a formula in x, y, z, e.g. `"sqrt(x*x + y*y + z*z) - 1"` |
//! | `vm` | `path`: a `.vm` file, relative to the scene file's folder and under it (below) |
//! | `rounded_x` | `width`, `radius` (2D: Quilez's rounded X) |
//! | `vesica` | `radius`, `distance` (2D: the lens of two circles about `(±distance, 0)`) |
//! | `rounded_rectangle` | `size` ([w, h]), `radius` (n, or four clockwise from the top right) (2D: fogleman/sdf's rounded rectangle, exact) |
//! | `pie` | `radius`, `angle` (full opening in degrees, about +y) (2D: Quilez's pie) |
//! | `arc` | `radius`, `thickness` (full), `angle` (full span in degrees, about +y) (2D: Quilez's arc, round ends) |
//! | `moon` | `radius`, `cut`, `distance` (2D: the disc of `radius` less the disc of `cut` about `(distance, 0)`) |
//! | `heart` | `height` (2D: Quilez's heart, centred on its box) |
//! | `egg` | `bottom`, `top` (2D: Quilez's egg, the radii below and at the top) |
//! | `horseshoe` | `radius`, `angle` (full opening at the top in degrees), `length` (of each leg), `thickness` (full) (2D: Quilez's horseshoe) |
//! | `rounded_cross` | `width`, `height` (between opposite tips) (2D: Quilez's rounded cross) |
//! | `quadratic_bezier` | `a`, `b`, `c` ([x, y] each: start, control point, end), `thickness` (full) (2D: Quilez's Bézier segment, stroked) |
//! | `cubic_bezier` | `a`, `b`, `c`, `d` ([x, y] each: start, two control points, end), `thickness` (full) (2D: a cubic Bézier segment, stroked) |
//! | `ellipse` | `radii` ([a, b], the semi-axes) (2D: Quilez's ellipse, exact) |
//! | `parabola` | `k` (2D: the inside of y = k·x², Quilez's parabola) |
//! | `parabola_segment` | `width` (of the chord on y = 0), `height` (of the arc) (2D: Quilez's parabola segment, closed by its chord) |
//! | `hexagram` | `radius` (of the tips) (2D, one point up; a `polygon`) |
//! | `regular_polygon` | `sides`, `radius` (inradius) (2D, one side down; a `polygon`) |
//! | `star` | `points`, `outer`, `inner` (2D, one point up; a `polygon`) |
//! | `cross` | `length`, `thickness` (2D: a plus sign; a `polygon`) |
//! | `trapezoid` | `bottom`, `top` (half-widths), `height` (2D; a `polygon`) |
//! | `parallelogram` | `width`, `height`, `skew` (0) (2D; a `polygon`) |
//! | `line` | `normal` ([x, y], towards the inside), `point` ([0, 0]) (2D: fogleman/sdf's half-plane) |
//! | `image` | `path`: a PNG file, relative to the scene file's folder and under it; `width` *or* `height` (default height 1); `threshold` (0.5); `invert` (false) (2D: the mask's signed distance grid) |
//!
//! A file a node refers to (`vm`, `image`, a `text` node's `font`) must lie under the scene file's folder
//! (for text, the `base_dir` given), once `..` and symbolic links are
//! resolved: an absolute path, a `../` climb or a link leading out is
//! [`SceneError::Refused`] before the file is opened, unless it lies under a
//! folder the caller allows ([`load_allowing`], [`load_str_allowing`]; the
//! command line's `--allow-path DIR`, Python's `allow_paths=`).
//!
//! Aliases are not accepted: each type has the one name above. Write `type`
//! first in each node (as this crate does when it writes one): errors inside
//! the node then point at the offending key or value rather than at the node.
//!
//! # Example in TOML
//!
//! Nodes nest as sub-tables (`[shape.children.shape]`), arrays of tables
//! (`[[shape.children]]`) or inline tables (`shape = { type = "sphere", radius = 1 }`).
//!
#![doc = concat!("```toml\n", include_str!("../doc/example.toml"), "```\n")]
//!
//! # The same scene in JSON
//!
#![doc = concat!("```json\n", include_str!("../doc/example.json"), "```\n")]
#![warn(missing_docs)]

mod access;
mod build;
mod desc;
mod describe;
mod error;
mod read;
mod resolve;
mod settings;
mod stack;

pub use build::MAX_DEPTH;
pub use desc::{
    BlobFalloff, Camera, LightDesc, MirrorAxes, ProjectionKind, RenderDesc, ScalarOrList,
    ScalarOrVec3, SceneFile, ShapeDesc,
};
pub use error::SceneError;
pub use read::{read_vm_text, Format, MAX_FILE_SIZE};
pub use resolve::{
    load, load_allowing, load_str, load_str_allowing, Light, LightKind, LoadedScene,
};
pub use settings::{
    unknown as unknown_setting, Kind, RenderSettings, Setting, Value, View, SETTINGS,
};

/// The example scene of the crate documentation, in TOML.
pub const EXAMPLE_TOML: &str = include_str!("../doc/example.toml");

/// The example scene of the crate documentation, in JSON.
pub const EXAMPLE_JSON: &str = include_str!("../doc/example.json");
