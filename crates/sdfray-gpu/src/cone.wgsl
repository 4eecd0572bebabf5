// The per-tile cone pre-pass on the GPU (`sdfray_trace::cone_pass`,
// Aaltonen's Claybook cone pass with the conservative step of erratum E2,
// `t ← (t + D)/(1 + sin θ)`): one workgroup per tile of the image. Its
// first invocation marches the tile's cone (axis and half-angle from the
// CPU's own `tile_cones`) into workgroup memory; then the workgroup gives
// each pixel ray of the tile that falls in this chunk of rays its start
// (the far root of its intersection with the last ball the cone proved
// empty, `ConeTile::start`) and its share of the cone's evaluations, as
// `sdfray_trace::cone_pixel_starts` does. `trace_main` starts each ray
// there. Put after the lowered field and `trace_main.wgsl`.

struct ConeParams {
    // The camera's position (w unused).
    origin: vec4<f32>,
    // The image, the tile size and the tiles a row.
    width: u32,
    height: u32,
    tile: u32,
    tiles_x: u32,
    // This chunk of rays (pixels first .. first + count), its first tile
    // and the workgroups a dispatch row.
    first: u32,
    count: u32,
    first_tile: u32,
    groups_x: u32,
    max_steps: u32,
    t_min: f32,
    t_max: f32,
    inv_lipschitz: f32,
}

// A tile's cone: axis and sin θ, then cos θ and 1 where it is marched.
struct TileCone {
    axis_sin: vec4<f32>,
    cos_marched: vec4<f32>,
}

@group(0) @binding(7) var<storage, read> cones: array<TileCone>;
@group(0) @binding(9) var<uniform> cone: ConeParams;

var<workgroup> cone_t: f32;
var<workgroup> cone_evals: u32;

// The distance along the axis the cone of tile `c` proves empty (+∞: the
// whole tile misses), and its evaluations in `cone_evals`.
fn march_cone(c: TileCone) -> f32 {
    cone_evals = 0u;
    if (c.cos_marched.y == 0.0) {
        return 0.0;
    }
    let axis = c.axis_sin.xyz;
    let sin_t = c.axis_sin.w;
    let cos_t = c.cos_marched.x;
    let o = cone.origin.xyz;
    var t = cone.t_min;
    var evals = 0u;
    while (evals < cone.max_steps) {
        let d = sdf_field(o + axis * t) * cone.inv_lipschitz;
        evals += 1u;
        if (!(d > t * sin_t)) {
            break;
        }
        let next = (t + d) / (1.0 + sin_t);
        if (next <= t) {
            break;
        }
        t = next;
        if (t * cos_t > cone.t_max) {
            t = sdf_inf();
            break;
        }
    }
    cone_evals = evals;
    return t;
}

// `ConeTile::start`: where the pixel ray of unit direction `dir` leaves
// the last ball the cone proved empty.
fn cone_start(t: f32, c: TileCone, dir: vec3<f32>) -> f32 {
    if (t == sdf_inf()) {
        return sdf_inf();
    }
    let sin_t = c.axis_sin.w;
    let cos_phi = clamp(dot(dir, c.axis_sin.xyz), -1.0, 1.0);
    let sin2_phi = 1.0 - cos_phi * cos_phi;
    let s = sin_t * sin_t - sin2_phi;
    // Backed off by a relative 1e-4, as on the CPU.
    let v = t * (cos_phi + sqrt(max(s, 0.0))) * (1.0 - 1e-4);
    // `f32::max(v, 0)`: 0 for NaN too.
    return select(0.0, v, v > 0.0);
}

@compute @workgroup_size(64)
fn cone_main(@builtin(workgroup_id) wg: vec3<u32>, @builtin(local_invocation_index) lane: u32) {
    let k = cone.first_tile + wg.x + wg.y * cone.groups_x;
    let tiles_y = (cone.height + cone.tile - 1u) / cone.tile;
    let live = k < cone.tiles_x * tiles_y;
    let c = cones[min(k, cone.tiles_x * tiles_y - 1u)];
    if (lane == 0u && live) {
        cone_t = march_cone(c);
    }
    workgroupBarrier();
    if (!live) {
        return;
    }
    let t = cone_t;
    let evals = cone_evals;
    let x0 = (k % cone.tiles_x) * cone.tile;
    let y0 = (k / cone.tiles_x) * cone.tile;
    let w = min(x0 + cone.tile, cone.width) - x0;
    let h = min(y0 + cone.tile, cone.height) - y0;
    let n = w * h;
    // The tile's pixels in row-major order (the CPU's order of sharing out
    // the evaluations).
    for (var p = lane; p < n; p += 64u) {
        let i = (y0 + p / w) * cone.width + x0 + p % w;
        if (i < cone.first || i >= cone.first + cone.count) {
            continue;
        }
        let j = i - cone.first;
        let start = cone_start(t, c, rays_in[j].dir_t1.xyz);
        let extra = evals / n + select(0u, 1u, p < evals % n);
        starts[j] = vec2<u32>(bitcast<u32>(start), extra);
    }
}
