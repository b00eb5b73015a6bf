// The obstacles' translucent shells (spheres and capsules, and their margins) ray-cast exactly:
// each instance draws the far faces of its bounding box in display space, and each fragment
// intersects its view ray with the capsule in world mm (closed form: two spheres and the
// cylinder between them), shades the surface where the ray enters and the one where it leaves,
// and writes the entry's depth. An exaggerated sphere is an ellipsoid at any zoom, and a
// software rasteriser pays one fragment per covered pixel instead of one per tiny triangle.
// Branch-free on purpose (select, no discard): see tissue.wgsl on lavapipe and branches.

struct InstanceIn {
    @location(0) from_radius: vec4<f32>, // world mm: the segment's start, w = radius
    @location(1) to: vec4<f32>,          // world mm: the segment's end (= start: a sphere)
    @location(2) color: vec4<f32>,       // linear RGBA
};

struct VsOut {
    @builtin(position) clip: vec4<f32>,
    @location(0) far: vec3<f32>,
    @location(1) @interpolate(flat) from_radius: vec4<f32>,
    @location(2) @interpolate(flat) to: vec4<f32>,
    @location(3) @interpolate(flat) color: vec4<f32>,
};

struct FsOut {
    @location(0) color: vec4<f32>,
    @builtin(frag_depth) depth: f32,
};

const EMPTY: vec2<f32> = vec2<f32>(1.0, -1.0);
const BIG: f32 = 1e30;

fn display_scale() -> vec3<f32> {
    let e = max(g.block_min.w, 1e-3);
    return vec3<f32>(e, e, 1.0);
}

@vertex
fn vs_main(@builtin(vertex_index) vi: u32, inst: InstanceIn) -> VsOut {
    let r = inst.from_radius.w;
    let a = inst.from_radius.xyz;
    let b = inst.to.xyz;
    // The world box, padded for the anti-aliased fringe, in display units.
    let pad = vec3<f32>(r * 1.04 + 1e-3);
    let s = display_scale();
    let lo = (min(a, b) - pad) * s;
    let hi = (max(a, b) + pad) * s;
    let p = box_corner(vi, lo, hi);
    var out: VsOut;
    out.clip = g.view_proj * vec4<f32>(p, 1.0);
    out.far = p;
    out.from_radius = inst.from_radius;
    out.to = inst.to;
    out.color = inst.color;
    return out;
}

// The span of t where |o + t d − c| ≤ r (EMPTY when the line misses).
fn sphere_span(o: vec3<f32>, d: vec3<f32>, c: vec3<f32>, r: f32) -> vec2<f32> {
    let oc = o - c;
    let a = dot(d, d);
    let b = dot(d, oc);
    let k = dot(oc, oc) - r * r;
    let disc = b * b - a * k;
    let q = sqrt(max(disc, 0.0));
    return select(EMPTY, vec2<f32>(-b - q, -b + q) / a, disc >= 0.0);
}

// The span of t where o + t d lies within r of the axis p0 + h w, 0 ≤ h ≤ len (w unit).
fn cylinder_span(o: vec3<f32>, d: vec3<f32>, p0: vec3<f32>, w: vec3<f32>, len: f32, r: f32) -> vec2<f32> {
    let oc = o - p0;
    let dw = dot(d, w);
    let hw = dot(oc, w);
    let dp = d - dw * w;
    let mp = oc - hw * w;
    let a = dot(dp, dp);
    let b = dot(dp, mp);
    let k = dot(mp, mp) - r * r;
    let disc = b * b - a * k;
    let q = sqrt(max(disc, 0.0));
    let along = a <= 1e-12 * dot(d, d);
    // Along the axis: inside the infinite cylinder for every t, or for none.
    let round = select(EMPTY, vec2<f32>(-b - q, -b + q) / max(a, 1e-30), disc >= 0.0);
    let span = select(round, select(EMPTY, vec2<f32>(-BIG, BIG), k <= 0.0), along);
    let idw = 1.0 / select(dw, 1e-30, abs(dw) < 1e-30);
    let s0 = -hw * idw;
    let s1 = (len - hw) * idw;
    let in_slab = hw >= 0.0 && hw <= len;
    let slab = select(
        vec2<f32>(min(s0, s1), max(s0, s1)),
        select(EMPTY, vec2<f32>(-BIG, BIG), in_slab),
        abs(dw) < 1e-30,
    );
    let clipped = vec2<f32>(max(span.x, slab.x), min(span.y, slab.y));
    return select(EMPTY, clipped, len > 1e-6);
}

// Closest approach of the line o + t d to the segment p0 + s w, 0 ≤ s ≤ len (w unit):
// (t there, the distance).
fn closest_to_segment(o: vec3<f32>, d: vec3<f32>, p0: vec3<f32>, w: vec3<f32>, len: f32) -> vec2<f32> {
    let r0 = o - p0;
    let a = dot(d, d);
    let b = dot(d, w);
    let dr = dot(d, r0);
    let wr = dot(w, r0);
    let den = a - b * b;
    let t_free = select(-dr / a, (b * wr - dr) / den, den > 1e-9 * a);
    let s = clamp(t_free * b + wr, 0.0, len);
    let t = (s * b - dr) / a;
    return vec2<f32>(t, length(r0 + t * d - s * w));
}

// The outward unit normal of the capsule at world point p.
fn capsule_normal(p: vec3<f32>, p0: vec3<f32>, w: vec3<f32>, len: f32) -> vec3<f32> {
    let h = clamp(dot(p - p0, w), 0.0, len);
    return normalize(p - (p0 + h * w));
}

// The mesh shader's lighting of a surface with display normal n; v points towards the viewer.
fn lit(base: vec3<f32>, n: vec3<f32>, v: vec3<f32>) -> vec3<f32> {
    let l = normalize(g.light.xyz);
    let diff = max(dot(n, l), 0.0);
    let h = normalize(l + v);
    let spec = pow(max(dot(n, h), 0.0), 40.0) * 0.35;
    let rim = pow(1.0 - abs(dot(n, v)), 3.0) * 0.15;
    return base * (0.30 + 0.75 * diff) + vec3<f32>(spec + rim);
}

// A world normal as a display normal (the inverse transpose of the exaggeration).
fn display_normal(n: vec3<f32>) -> vec3<f32> {
    return normalize(n / display_scale());
}

fn depth_at(p: vec3<f32>) -> f32 {
    let c = g.view_proj * vec4<f32>(p, 1.0);
    return clamp(c.z / c.w, 0.0, 1.0);
}

@fragment
fn fs_main(in: VsOut) -> FsOut {
    let pf = in.far;
    // The view ray through this pixel, as in tissue.wgsl (display units, away from the viewer).
    let ortho = g.eye.w > 0.5;
    let dir = select(normalize(pf - g.eye.xyz), normalize(g.inv_view_proj[2].xyz), ortho);
    // The same line in world mm: o + t d, with t shared by both spaces.
    let s = display_scale();
    let o = pf / s;
    let d = dir / s;
    let r = in.from_radius.w;
    let a = in.from_radius.xyz;
    let b = in.to.xyz;
    let len = length(b - a);
    let w = select(vec3<f32>(0.0, 0.0, 1.0), (b - a) / len, len > 1e-6);

    let sa = sphere_span(o, d, a, r);
    let sb = sphere_span(o, d, b, r);
    let sc = cylinder_span(o, d, a, w, len, r);
    var t_in = BIG;
    var t_out = -BIG;
    for (var i = 0u; i < 3u; i++) {
        let span = select(select(sc, sb, i == 1u), sa, i == 0u);
        let hit = span.x <= span.y;
        t_in = select(t_in, min(t_in, span.x), hit);
        t_out = select(t_out, max(t_out, span.y), hit);
    }
    let hit = t_in <= t_out;
    // Not behind the eye (perspective): with the eye inside the shell only its far side shows.
    let t_eye = select(-length(pf - g.eye.xyz), -BIG, ortho);
    let front_seen = hit && t_in > t_eye;

    // Anti-aliased silhouette: coverage from the line's distance to the capsule in pixels.
    let near = closest_to_segment(o, d, a, w, len);
    let dist = near.y - r;
    let cover = clamp(0.5 - dist / max(fwidth(dist), 1e-6), 0.0, 1.0);

    let v = -dir;
    let t_front = select(near.x, t_in, hit);
    let n_front = display_normal(capsule_normal(o + t_front * d, a, w, len));
    let n_back = -display_normal(capsule_normal(o + t_out * d, a, w, len));
    let c_front = lit(in.color.rgb, n_front, v);
    let c_back = lit(in.color.rgb, n_back, v);
    let a_front = in.color.a * cover * select(0.0, 1.0, front_seen || !hit);
    let a_back = in.color.a * cover * select(0.0, 1.0, hit);
    // The far side first, the near side over it.
    let alpha = a_front + a_back * (1.0 - a_front);
    let rgb = (c_front * a_front + c_back * a_back * (1.0 - a_front)) / max(alpha, 1e-6);

    var out: FsOut;
    out.color = output_color(vec4<f32>(rgb, alpha));
    let t_depth = select(select(near.x, t_out, hit), t_front, front_seen || !hit);
    out.depth = select(1.0, depth_at(pf + t_depth * dir), alpha > 0.0);
    return out;
}
