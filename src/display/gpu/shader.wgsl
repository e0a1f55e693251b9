// The report's §3.5 display on a programmable pipeline: per fragment, E(x) from the leaf's
// monomial polynomial (display::gpu_scene), then b = e + ρ max(0, n·E) per channel (3.6).

struct Camera {
    view_proj: mat4x4<f32>,
};

@group(0) @binding(0) var<uniform> camera: Camera;
// LEAF_SLOTS (30) vec4 per leaf: channel c, monomial k at c * 10 + k (xyz used).
@group(0) @binding(1) var<storage, read> leaves: array<vec4<f32>>;

const NO_LEAF: u32 = 0xffffffffu;

struct VertexIn {
    @location(0) position: vec3<f32>,
    @location(1) leaf: u32,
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
};

@vertex
fn vs_main(v: VertexIn) -> VertexOut {
    var out: VertexOut;
    out.clip = camera.view_proj * vec4<f32>(v.position, 1.0);
    out.leaf = v.leaf;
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
    }
    return vec4<f32>(in.emittance + in.reflectance * irr, 1.0);
}
