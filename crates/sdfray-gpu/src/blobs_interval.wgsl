// Soft-object sets in the segment bound (after `interval.wgsl` and
// `blobs.wgsl`): `blob_ranges` and `blob_segment_slope` of
// `sdfray_eval::interval`, over the same buffers as `sdf_blobs`. Per
// skeleton near the box, the fall-off at the box's distance range bounds its
// term, and the fall-off's largest slope over that range bounds its
// derivative. The GPU's `sqrt` and division round more loosely than the
// CPU's (Vulkan: 2.5–3 ulp), so distance ranges are widened by
// `BLOB_IV_DIST` relative and sums by `BLOB_IV_TERM` per term, where the CPU
// widens by 1e-6 and 4e-7: valid, and slightly looser.

const BLOB_IV_DIST: f32 = 4.0e-6;
const BLOB_IV_TERM: f32 = 2.0e-6;

// `Falloff::slope_peak`: where |g'| peaks (it rises before, falls after).
fn blob_slope_peak(kind: u32, r: f32) -> f32 {
    if (kind == BLOB_QUARTIC) {
        return r * 0.57735026;
    }
    return r * 0.4472136;
}

// `Falloff::max_slope_on`: the largest |g'| over distances [lo, hi].
fn blob_max_slope_on(kind: u32, lo: f32, hi: f32, e: f32, r: f32) -> f32 {
    let x = clamp(blob_slope_peak(kind, r), lo, max(hi, lo));
    return abs(blob_falloff(kind, x, e, r).y);
}

// `Skeleton::distance_range` over the box [lo, hi], widened.
fn blob_distance_range(skel_f: u32, j: u32, lo: vec3<f32>, hi: vec3<f32>) -> vec2<f32> {
    let a = blob_f[skel_f + 2u * j].xyz;
    let b = blob_f[skel_f + 2u * j + 1u].xyz;
    var dmin = 0.0;
    var dmax = 0.0;
    if (all(a == b)) {
        dmin = length(max(max(lo - a, a - hi), vec3<f32>(0.0)));
        dmax = length(max(abs(a - lo), abs(a - hi)));
    } else {
        let cmin = min(a, b);
        let cmax = max(a, b);
        dmin = length(max(max(cmin - hi, lo - cmax), vec3<f32>(0.0)));
        let c = (lo + hi) * 0.5;
        let ba = b - a;
        let h = clamp(dot(c - a, ba) / dot(ba, ba), 0.0, 1.0);
        dmax = length(c - (a + ba * h)) + length(hi - lo) * 0.5;
    }
    return vec2<f32>(dmin * (1.0 - BLOB_IV_DIST), iv_up4(dmax * (1.0 + BLOB_IV_DIST)));
}

// The state of one walk over the skeletons whose support meets a box.
struct BlobWalk {
    n: u32,
    k: u32,
    end: u32,
}

// The next skeleton of the walk of the set (`node_u`, ...) over the box
// [lo, hi], in the CPU's order, or `0xffffffff` at the end: `sdf_blobs`'s
// walk with the point test replaced by a box overlap (`Aabb::overlaps`).
var<private> blob_walk: BlobWalk;
fn blob_next(node_f: u32, node_u: u32, order_u: u32, skeletons: u32, nodes: u32,
             kind: u32, lo: vec3<f32>, hi: vec3<f32>) -> u32 {
    if (kind != BLOB_CUBIC && kind != BLOB_QUARTIC) {
        // No compact support: every skeleton, in turn.
        if (blob_walk.k < skeletons) {
            blob_walk.k += 1u;
            return blob_walk.k - 1u;
        }
        return 0xffffffffu;
    }
    loop {
        if (blob_walk.k < blob_walk.end) {
            blob_walk.k += 1u;
            return blob_u[order_u + blob_walk.k - 1u];
        }
        if (blob_walk.n >= nodes) {
            return 0xffffffffu;
        }
        let n = blob_walk.n;
        let nlo = blob_f[node_f + 2u * n].xyz;
        let nhi = blob_f[node_f + 2u * n + 1u].xyz;
        let start = blob_u[node_u + 3u * n];
        let count = blob_u[node_u + 3u * n + 1u];
        let skip = blob_u[node_u + 3u * n + 2u];
        if (all(nlo <= hi) && all(lo <= nhi)) {
            if (count > 0u) {
                blob_walk.k = start;
                blob_walk.end = start + count;
                blob_walk.n = skip;
            } else {
                blob_walk.n = n + 1u;
            }
        } else {
            blob_walk.n = skip;
        }
    }
    return 0xffffffffu;
}

// `DirInterval::blobs`: the set's value range over the box of `(x, y, z)`
// and a bound of its derivative along the segment, from the point's speed.
fn di_blobs(x: DIv, y: DIv, z: DIv, node_f: u32, node_u: u32, skel_f: u32, order_u: u32,
            skeletons: u32, nodes: u32, kind: u32, threshold: f32) -> DIv {
    if (x.v.nan || y.v.nan || z.v.nan) {
        return DIv(iv_all(), iv_all());
    }
    let lo = vec3<f32>(x.v.lo, y.v.lo, z.v.lo);
    let hi = vec3<f32>(x.v.hi, y.v.hi, z.v.hi);
    var sum_lo = 0.0;
    var sum_hi = 0.0;
    var slope = 0.0;
    var count = 0u;
    if (nodes > 0u) {
        blob_walk = BlobWalk(0u, 0u, 0u);
        loop {
            let j = blob_next(node_f, node_u, order_u, skeletons, nodes, kind, lo, hi);
            if (j == 0xffffffffu) {
                break;
            }
            let be = blob_f[skel_f + 2u * j + 1u];
            let r = blob_f[skel_f + 2u * j].w;
            let d = blob_distance_range(skel_f, j, lo, hi);
            let g_far = blob_falloff(kind, d.y, be.w, r).x;
            let g_near = blob_falloff(kind, d.x, be.w, r).x;
            sum_lo += min(g_far, g_near);
            sum_hi += max(g_far, g_near);
            slope += blob_max_slope_on(kind, d.x, d.y, be.w, r);
            count += 1u;
        }
    }
    let widen = BLOB_IV_TERM * (f32(count) + 2.0);
    let margin = (abs(sum_hi) + abs(threshold)) * widen + 1.1754944e-38;
    let value = iv(iv_dn4(threshold - sum_hi - margin), iv_up4(threshold - sum_lo + margin), false);
    let mx = iv_mag(x.d);
    let my = iv_mag(y.d);
    let mz = iv_mag(z.d);
    let speed = iv_up4(sqrt(mx * mx + my * my + mz * mz));
    let s = iv_up4(slope * (1.0 + widen) * speed);
    return DIv(value, iv(-s, s, false));
}

// `blob_segment_slope`: for a set of the world point, a bound of
// `|d/dt Σ g_i|` along the segment from `a` to `b` (length `len`, unit
// direction `u`) from each skeleton's exact distance range along it and the
// largest `|cos|` between the segment and the radial direction (monotone
// along a line for point skeletons, so taken at the ends; 1 for segment
// skeletons). `v` is the set's `di_blobs`, whose value range it keeps.
fn di_blobs_world(v: DIv, a: vec3<f32>, b: vec3<f32>, node_f: u32, node_u: u32, skel_f: u32,
                  order_u: u32, skeletons: u32, nodes: u32, kind: u32) -> DIv {
    if (v.v.nan) {
        return v;
    }
    let lo = min(a, b);
    let hi = max(a, b);
    let ab = b - a;
    let len = length(ab);
    var u = vec3<f32>(1.0, 0.0, 0.0);
    if (len > 0.0) {
        u = ab / len;
    }
    var slope = 0.0;
    var count = 0u;
    if (nodes > 0u) {
        blob_walk = BlobWalk(0u, 0u, 0u);
        loop {
            let j = blob_next(node_f, node_u, order_u, skeletons, nodes, kind, lo, hi);
            if (j == 0xffffffffu) {
                break;
            }
            count += 1u;
            let ar = blob_f[skel_f + 2u * j];
            let be = blob_f[skel_f + 2u * j + 1u];
            var d = vec2<f32>(0.0);
            var cosine = 1.0;
            if (all(ar.xyz == be.xyz)) {
                let ca = ar.xyz - a;
                let cb = ar.xyz - b;
                let la = length(ca);
                let lb = length(cb);
                let l = dot(ca, u);
                var dmin = 0.0;
                if (l <= 0.0) {
                    dmin = la;
                } else if (l >= len) {
                    dmin = lb;
                } else {
                    // la² − l² cancels: widen it by its rounding first.
                    let q = la * la - l * l - 8.0 * FLT_EPSILON * la * la;
                    dmin = sqrt(max(q, 0.0));
                }
                var cos_a = 1.0;
                if (la > 0.0) {
                    cos_a = abs(dot(u, ca)) / la;
                }
                var cos_b = 1.0;
                if (lb > 0.0) {
                    cos_b = abs(dot(u, cb)) / lb;
                }
                d = vec2<f32>(dmin * (1.0 - BLOB_IV_DIST), iv_up4(max(la, lb) * (1.0 + BLOB_IV_DIST)));
                cosine = min(max(cos_a, cos_b) * (1.0 + BLOB_IV_DIST), 1.0);
            } else {
                d = blob_distance_range(skel_f, j, lo, hi);
            }
            slope += blob_max_slope_on(kind, d.x, d.y, be.w, ar.w) * cosine;
        }
    }
    let s = iv_up4(slope * (1.0 + BLOB_IV_TERM * (f32(count) + 2.0)));
    return DIv(v.v, iv(-s, s, false));
}
