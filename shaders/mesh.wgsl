// Lit, instanced meshes: spheres, cylinders, cones and points of the 3D view.
// Each instance carries its `world_from_object` matrix and colour; normals use the
// cofactor of the matrix so non-uniformly scaled cylinders shade correctly.
// Lighting is evaluated per vertex: on a software rasteriser (lavapipe) the fragment
// stage dominates, and the meshes are fine enough that per-vertex shading looks the same.

struct Frame {
    clip_from_world: mat4x4<f32>,
    eye_position: vec4<f32>,
    light_direction: vec4<f32>,
};

@group(0) @binding(0) var<uniform> frame: Frame;

struct VertexIn {
    @location(0) position: vec3<f32>,
    @location(1) normal: vec3<f32>,
    @location(2) m0: vec4<f32>,
    @location(3) m1: vec4<f32>,
    @location(4) m2: vec4<f32>,
    @location(5) m3: vec4<f32>,
    @location(6) color: vec4<f32>,
};

struct VertexOut {
    @builtin(position) clip: vec4<f32>,
    @location(0) color: vec4<f32>,
};

fn shade(world_normal: vec3<f32>, world_position: vec3<f32>, color: vec4<f32>) -> vec4<f32> {
    var n = normalize(world_normal);
    let to_eye = normalize(frame.eye_position.xyz - world_position);
    // Light both faces of open or flipped geometry the same way.
    if (dot(n, to_eye) < 0.0) {
        n = -n;
    }
    let l = normalize(-frame.light_direction.xyz);
    let diffuse = max(dot(n, l), 0.0);
    let fill = max(dot(n, to_eye), 0.0);
    let h = normalize(l + to_eye);
    let specular = pow(max(dot(n, h), 0.0), 40.0) * 0.25;
    let rgb = color.rgb * (0.28 + 0.52 * diffuse + 0.25 * fill) + vec3<f32>(specular);
    return vec4<f32>(rgb, color.a);
}

@vertex
fn vs_main(v: VertexIn) -> VertexOut {
    let world_from_object = mat4x4<f32>(v.m0, v.m1, v.m2, v.m3);
    let world = world_from_object * vec4<f32>(v.position, 1.0);
    let c0 = v.m0.xyz;
    let c1 = v.m1.xyz;
    let c2 = v.m2.xyz;
    // Cofactor matrix = det · inverse-transpose: the right normal transform up to scale.
    let cofactor = mat3x3<f32>(cross(c1, c2), cross(c2, c0), cross(c0, c1));
    var out: VertexOut;
    out.clip = frame.clip_from_world * world;
    out.color = shade(cofactor * v.normal, world.xyz, v.color);
    return out;
}

@fragment
fn fs_main(in: VertexOut) -> @location(0) vec4<f32> {
    return in.color;
}
