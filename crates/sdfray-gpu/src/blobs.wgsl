// Soft-object sets (`blobs` nodes; Wyvill, McPheeters & Wyvill 1986) on the
// GPU: `sdf_blobs` is `sdfray_shape::BlobSet::value_gradient`, the field
// `T − Σ g_i(d_i)` and its gradient, summed over the skeletons near `p` in
// the CPU's order (its hierarchy walked in the order of the CPU's stack; every skeleton
// in turn for the Cauchy fall-off, which has no compact support). The sets
// of a tape lie in two storage buffers (`sdfray_gpu::lower::blob_buffers`):
// `blob_f` holds per set two `vec4` a node (its box) and two a skeleton
// (`(a, radius)`, `(b, energy)`); `blob_u` per set three words a node
// (`start`, `count`, `skip`: the first node after its subtree) and its leaf
// order.

@group(0) @binding(3) var<storage, read> blob_f: array<vec4<f32>>;
@group(0) @binding(4) var<storage, read> blob_u: array<u32>;

const BLOB_CUBIC: u32 = 0u;
const BLOB_QUARTIC: u32 = 1u;

// `Falloff::value` and `Falloff::derivative` at distance `x`.
fn blob_falloff(kind: u32, x: f32, e: f32, r: f32) -> vec2<f32> {
    let r2 = r * r;
    let a2 = (x * x) / r2;
    if (kind == BLOB_CUBIC || kind == BLOB_QUARTIC) {
        if (a2 >= 1.0) {
            return vec2<f32>(0.0);
        }
        let s = 1.0 - a2;
        if (kind == BLOB_CUBIC) {
            return vec2<f32>(e * s * s * s, -6.0 * e * x / r2 * s * s);
        }
        return vec2<f32>(e * s * s, -4.0 * e * x / r2 * (1.0 - a2));
    }
    let s = 1.0 + a2;
    return vec2<f32>(e / (s * s), -4.0 * e * x / (r2 * s * s * s));
}

// Skeleton `j` of the set whose skeletons begin at `skel_f`: its term's
// gradient (`xyz`, to subtract) and value (`w`, to add).
fn blob_term(skel_f: u32, j: u32, kind: u32, p: vec3<f32>) -> vec4<f32> {
    let ar = blob_f[skel_f + 2u * j];
    let be = blob_f[skel_f + 2u * j + 1u];
    let ba = be.xyz - ar.xyz;
    let len2 = dot(ba, ba);
    var closest = ar.xyz;
    if (len2 != 0.0) {
        closest = ar.xyz + ba * clamp(dot(p - ar.xyz, ba) / len2, 0.0, 1.0);
    }
    let q = p - closest;
    let d = length(q);
    let g = blob_falloff(kind, d, be.w, ar.w);
    var grad = vec3<f32>(0.0);
    if (d > 0.0) {
        grad = q * (g.y / d);
    }
    return vec4<f32>(grad, g.x);
}

// The set's gradient (`xyz`) and value (`w`) at `p`.
fn sdf_blobs(
    p: vec3<f32>,
    node_f: u32,
    node_u: u32,
    skel_f: u32,
    order_u: u32,
    skeletons: u32,
    nodes: u32,
    kind: u32,
    threshold: f32,
) -> vec4<f32> {
    var sum = 0.0;
    var grad = vec3<f32>(0.0);
    if (nodes == 0u) {
        return vec4<f32>(grad, threshold);
    }
    if (kind != BLOB_CUBIC && kind != BLOB_QUARTIC) {
        for (var j = 0u; j < skeletons; j += 1u) {
            let t = blob_term(skel_f, j, kind, p);
            sum += t.w;
            grad -= t.xyz;
        }
        return vec4<f32>(grad, threshold - sum);
    }
    // The hierarchy in depth-first order without a stack: a node's left
    // child is the next node, and `skip` is the first node after its
    // subtree, so the leaves are met in the order of the CPU's stack walk.
    // One loop: the leaf's skeletons (`k` up to `end`) before the next node.
    var n = 0u;
    var k = 0u;
    var end = 0u;
    loop {
        if (k < end) {
            let t = blob_term(skel_f, blob_u[order_u + k], kind, p);
            sum += t.w;
            grad -= t.xyz;
            k += 1u;
            continue;
        }
        if (n >= nodes) {
            break;
        }
        let lo = blob_f[node_f + 2u * n].xyz;
        let hi = blob_f[node_f + 2u * n + 1u].xyz;
        let start = blob_u[node_u + 3u * n];
        let count = blob_u[node_u + 3u * n + 1u];
        let skip = blob_u[node_u + 3u * n + 2u];
        if (all(p >= lo) && all(p <= hi)) {
            if (count > 0u) {
                k = start;
                end = start + count;
                n = skip;
            } else {
                n += 1u;
            }
        } else {
            n = skip;
        }
    }
    return vec4<f32>(grad, threshold - sum);
}
