// Field values and gradients at points: `sdf_gradient` (lowered from the
// tape, put in front of this file) at each point, `xyz` the gradient, `w`
// the value. The GPU counterpart of `sdfray_eval::GradientEvaluator`.

struct EvalParams {
    count: u32,
    row_stride: u32,
    pad0: u32,
    pad1: u32,
}

@group(0) @binding(0) var<uniform> eval_params: EvalParams;
@group(0) @binding(1) var<storage, read> points: array<vec4<f32>>;
@group(0) @binding(2) var<storage, read_write> values: array<vec4<f32>>;

@compute @workgroup_size(64)
fn eval_main(@builtin(global_invocation_id) gid: vec3<u32>) {
    let i = gid.x + gid.y * eval_params.row_stride;
    if (i >= eval_params.count) {
        return;
    }
    let p = points[i].xyz;
    let g = sdf_gradient(p);
    // The value as `sdf_field` computes it (what the tracers sample).
    values[i] = vec4<f32>(g.xyz, sdf_field(p));
}
