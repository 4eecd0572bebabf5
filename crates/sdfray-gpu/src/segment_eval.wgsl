// Segment bounds: `sdf_segment` (lowered from the tape over forward-mode
// intervals, put in front of this file with `interval.wgsl`) for each
// segment `a[i] → b[i]`: `x` the local Lipschitz bound (+∞ where the
// derivative may be NaN), `y`, `z` the value range, `w` 1 where the value
// may be NaN. The GPU counterpart of `sdfray_eval::SegmentBatchEvaluator`.

struct EvalParams {
    count: u32,
    row_stride: u32,
    pad0: u32,
    pad1: u32,
}

@group(0) @binding(0) var<uniform> eval_params: EvalParams;
@group(0) @binding(1) var<storage, read> ends: array<vec4<f32>>;
@group(0) @binding(2) var<storage, read_write> bounds: array<vec4<f32>>;

@compute @workgroup_size(64)
fn segment_main(@builtin(global_invocation_id) gid: vec3<u32>) {
    let i = gid.x + gid.y * eval_params.row_stride;
    if (i >= eval_params.count) {
        return;
    }
    let r = sdf_segment(ends[2u * i].xyz, ends[2u * i + 1u].xyz);
    var lambda = iv_mag(r.d);
    if (r.d.nan) {
        lambda = sdf_inf();
    }
    bounds[i] = vec4<f32>(lambda, r.v.lo, r.v.hi, select(0.0, 1.0, r.v.nan));
}
