// The report's §3.5 display on a programmable pipeline: per fragment, E(x) from the leaf's
// monomial polynomial (display::gpu_scene), then b = e + ρ max(0, n·E) per channel (3.6);
// on a curved leaf with harmonics, + ρ max(0, Σ_lm Â_l L_lm(x) Y_lm(n)) (docs/MATH.md
// "Directional irradiance").

struct Camera {
    view_proj: mat4x4<f32>,
};

@group(0) @binding(0) var<uniform> camera: Camera;
// LEAF_SLOTS (30) vec4 per leaf: channel c, monomial k at c * 10 + k (xyz used).
@group(0) @binding(1) var<storage, read> leaves: array<vec4<f32>>;
// HARMONIC_SLOTS (90) vec4 per leaf with harmonics: channel c, monomial k, L_j at
// (c * 10 + k) * 3 + j / 4, lane j % 4.
@group(0) @binding(2) var<storage, read> harmonics: array<vec4<f32>>;

const NO_LEAF: u32 = 0xffffffffu;

struct VertexIn {
    @location(0) position: vec3<f32>,
    @location(1) leaf: u32,
    @location(6) harmonics: u32,
    @location(2) normal: vec3<f32>,
    @location(3) local: vec2<f32>,
    @location(4) reflectance: vec3<f32>,
    @location(5) emittance: vec3<f32>,
};

struct VertexOut {
    @builtin(position) clip: vec4<f32>,
    @location(0) @interpolate(flat) leaf: u32,
    @location(1) normal: vec3<f32>,
    @location(2) local: vec2<f32>,
    @location(3) reflectance: vec3<f32>,
    @location(4) emittance: vec3<f32>,
    @location(5) @interpolate(flat) harmonics: u32,
};

// Â_l Y_lm(n) for l ≤ 2 in basis::harmonics::sh9's order.
fn cosine_lobe_sh(n: vec3<f32>) -> array<f32, 9> {
    let pi = 3.14159265358979;
    let a0 = pi * 0.282094791773878;
    let a1 = (2.0 * pi / 3.0) * 0.488602511902920;
    let a2 = (pi / 4.0) * 1.092548430592079;
    let a20 = (pi / 4.0) * 0.315391565252520;
    return array<f32, 9>(
        a0,
        a1 * n.y,
        a1 * n.z,
        a1 * n.x,
        a2 * n.x * n.y,
        a2 * n.y * n.z,
        a20 * (3.0 * n.z * n.z - 1.0),
        a2 * n.x * n.z,
        0.5 * a2 * (n.x * n.x - n.y * n.y),
    );
}

@vertex
fn vs_main(v: VertexIn) -> VertexOut {
    var out: VertexOut;
    out.clip = camera.view_proj * vec4<f32>(v.position, 1.0);
    out.leaf = v.leaf;
    out.harmonics = v.harmonics;
    out.normal = v.normal;
    out.local = v.local;
    out.reflectance = v.reflectance;
    out.emittance = v.emittance;
    return out;
}

@fragment
fn fs_main(in: VertexOut, @builtin(front_facing) front: bool) -> @location(0) vec4<f32> {
    // The back of a one-sided surface: nothing was computed there (as the software renderer).
    if (!front) {
        return vec4<f32>(0.0, 0.0, 0.0, 1.0);
    }
    let n = normalize(in.normal);
    var irr = vec3<f32>(0.0, 0.0, 0.0);
    if (in.leaf != NO_LEAF) {
        let s = in.local.x;
        let t = in.local.y;
        // The exponents of MONOMIAL_EXPONENTS, in order.
        var m = array<f32, 10>(1.0, s, t, s * t, s * s, t * t, s * s * t, s * t * t, s * s * s, t * t * t);
        let base = in.leaf * 30u;
        for (var c = 0u; c < 3u; c = c + 1u) {
            var e = vec3<f32>(0.0, 0.0, 0.0);
            for (var k = 0u; k < 10u; k = k + 1u) {
                e = e + leaves[base + c * 10u + k].xyz * m[k];
            }
            irr[c] = max(0.0, dot(n, e));
        }
        if (in.harmonics != NO_LEAF) {
            let y = cosine_lobe_sh(n);
            let hbase = in.harmonics * 90u;
            for (var c = 0u; c < 3u; c = c + 1u) {
                var sh = 0.0;
                for (var k = 0u; k < 10u; k = k + 1u) {
                    let slot = hbase + (c * 10u + k) * 3u;
                    let l0 = harmonics[slot];
                    let l1 = harmonics[slot + 1u];
                    let l2 = harmonics[slot + 2u];
                    let s = l0.x * y[0] + l0.y * y[1] + l0.z * y[2] + l0.w * y[3]
                        + l1.x * y[4] + l1.y * y[5] + l1.z * y[6] + l1.w * y[7]
                        + l2.x * y[8];
                    sh = sh + s * m[k];
                }
                irr[c] = irr[c] + max(0.0, sh);
            }
        }
    }
    return vec4<f32>(in.emittance + in.reflectance * irr, 1.0);
}
