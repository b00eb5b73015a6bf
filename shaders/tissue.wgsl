// The tissue block and all its layers in ONE pass: the back faces of the block are drawn and
// each fragment intersects its view ray with the block, composes the layers crossed (front to
// back, opacity from the length crossed in each layer) over the back wall with its mm grid.
// One fragment per covered pixel, whatever the number of layers (lavapipe overdraw is costly).

struct VsOut {
    @builtin(position) clip: vec4<f32>,
    @location(0) world: vec3<f32>,
};

@vertex
fn vs_main(@builtin(vertex_index) vi: u32) -> VsOut {
    let p = block_corner(vi);
    var out: VsOut;
    out.clip = g.view_proj * vec4<f32>(p, 1.0);
    out.world = p;
    return out;
}

fn layer_start(i: u32) -> f32 { return g.layer_start[i / 4u][i % 4u]; }
fn layer_end(i: u32) -> f32 { return g.layer_end[i / 4u][i % 4u]; }

// Anti-aliased grid line coverage for coordinate u with spacing s and width w px.
fn grid_line(u: f32, s: f32, w: f32) -> f32 {
    let fw = max(fwidth(u / s), 1e-6);
    let d = abs(fract(u / s + 0.5) - 0.5) / fw;
    // Fade lines that get denser than ~3 px apart.
    let fade = clamp(1.0 / fw / 3.0 - 1.0, 0.0, 1.0);
    return clamp(w * 0.5 + 0.5 - d, 0.0, 1.0) * fade;
}

@fragment
fn fs_main(in: VsOut) -> @location(0) vec4<f32> {
    let lo = g.block_min.xyz;
    let hi = g.block_max.xyz;
    let pf = in.world; // a point on a far face
    // View ray through this pixel, without branching on the projection: lavapipe (Mesa 22)
    // leaks about 1 MB per draw of a fragment shader that branches on a uniform around this
    // much code, and slows down tenfold after a hundred draws (measured with heaptrack).
    // Orthographic rays are parallel: the far-minus-near direction, column 2 of the inverse.
    let persp_dir = normalize(pf - g.eye.xyz);
    let ortho_dir = normalize(g.inv_view_proj[2].xyz);
    let ortho = g.eye.w > 0.5;
    let dir = select(persp_dir, ortho_dir, ortho);
    // Entry point: slab intersection walking back from the exit point.
    let inv = 1.0 / select(dir, vec3<f32>(1e-9), abs(dir) < vec3<f32>(1e-9));
    let t_lo = (lo - pf) * inv;
    let t_hi = (hi - pf) * inv;
    let t_near = max(max(min(t_lo.x, t_hi.x), min(t_lo.y, t_hi.y)), min(t_lo.z, t_hi.z));
    let t_far = min(min(max(t_lo.x, t_hi.x), max(t_lo.y, t_hi.y)), max(t_lo.z, t_hi.z));
    // Robust to which faces the rasterizer kept: the exit point is the slab's far end.
    let p1 = pf + dir * max(t_far, 0.0);
    let t_near1 = t_near - max(t_far, 0.0);
    // Perspective: not behind the eye.
    let t0 = select(max(min(t_near1, 0.0), -length(p1 - g.eye.xyz)), min(t_near1, 0.0), ortho);
    let p0 = p1 + dir * t0;
    let ray_len = -t0;

    // Grid coordinates on the back wall: the face the exit point lies on.
    let ex = max(g.block_min.w, 1e-3);
    let dlo = abs(p1 - lo);
    let dhi = abs(p1 - hi);
    let dx = min(dlo.x, dhi.x);
    let dy = min(dlo.y, dhi.y);
    let dz = min(dlo.z, dhi.z);
    let ystep = g.params.z;
    let zstep = g.params.w;
    // Derivatives in uniform control flow: compute every candidate, select after.
    let gy_minor = grid_line(p1.y, ystep, 1.0);
    let gy_major = grid_line(p1.y, ystep * 5.0, 1.6);
    let gx_minor = grid_line(p1.x, ystep, 1.0);
    let gx_major = grid_line(p1.x, ystep * 5.0, 1.6);
    let gz_minor = grid_line(p1.z, zstep, 1.0);
    let gz_major = grid_line(p1.z, zstep * 5.0, 1.6);
    var minor = 0.0;
    var major = 0.0;
    if (dx <= dy && dx <= dz) {
        minor = max(gy_minor, gz_minor);
        major = max(gy_major, gz_major);
    } else if (dy <= dz) {
        minor = max(gx_minor, gz_minor);
        major = max(gx_major, gz_major);
    } else {
        minor = max(gx_minor, gy_minor);
        major = max(gx_major, gy_major);
    }
    let n_layers = u32(g.params.x);
    // Layer boundaries on the back wall, as lines in the layer's own tint.
    var boundary = 0.0;
    let fz = max(fwidth(p1.z), 1e-6);
    for (var i = 1u; i < n_layers; i = i + 1u) {
        let d = abs(p1.z - layer_start(i));
        boundary = max(boundary, clamp(1.5 - d / fz, 0.0, 1.0));
    }

    var wall = mix(g.background.rgb, vec3<f32>(0.20, 0.22, 0.25), 0.85);
    if (g.block_max.w > 0.5) {
        wall = mix(wall, vec3<f32>(0.42, 0.46, 0.52), minor * 0.45);
        wall = mix(wall, vec3<f32>(0.70, 0.74, 0.80), major * 0.75);
    }
    wall = mix(wall, vec3<f32>(0.95, 0.95, 0.95), boundary * 0.6);

    // Compose the layers crossed, front to back.
    var color = vec3<f32>(0.0);
    var trans = 1.0;
    let z_a = p0.z;
    let z_b = p1.z;
    let zmin = min(z_a, z_b);
    let zmax = max(z_a, z_b);
    let dz_ray = max(zmax - zmin, 1e-6);
    for (var k = 0u; k < n_layers; k = k + 1u) {
        // Front-to-back order: increasing z if the ray goes deeper.
        var i = k;
        if (z_b < z_a) { i = n_layers - 1u - k; }
        let s = max(layer_start(i), zmin);
        let e = min(layer_end(i), zmax);
        var len = 0.0;
        if (e > s) {
            len = (e - s) / dz_ray * ray_len;
        }
        if (zmax - zmin < 1e-4 && z_a >= layer_start(i) && z_a < layer_end(i)) {
            len = ray_len; // a ray in a constant-depth plane
        }
        let tint = g.layer_tint[i];
        let a = 1.0 - pow(1.0 - clamp(tint.a, 0.0, 0.99), len / 40.0);
        color = color + trans * a * tint.rgb;
        trans = trans * (1.0 - a);
    }
    let rgb = color + trans * wall;
    return output_color(vec4<f32>(rgb, 1.0));
}
