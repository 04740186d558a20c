// A mesh node's field: its distance grid in the shared atlas texture (copper/gpu/mesh_atlas.py); the twin
// of copper/sdf/mesh_field.py's sample(). Trilinear inside the grid's box (the eight texels read, the
// weights in f32: a filtering sampler's 8-bit weights would not match the twin). Outside, the distance to
// the box plus MESH_PAD cells, with no texel read: the mesh lies inside the box shrunk by MESH_PAD cells,
// and outside a box the distance to it shrunk by m is at least the distance to it plus m.

{{ mesh_constants }}

fn sd_mesh(p: vec3f, half: vec3f, atlas_slot: f32) -> f32 {
    let head = mesh_grids[u32(atlas_slot)];
    let cell = bitcast<f32>(head.x);
    let corner = vec3i(vec3u(head.y & 0xffffu, head.y >> 16u, head.z & 0xffffu));
    let n = vec3u(head.z >> 16u, head.w & 0xffffu, head.w >> 16u);
    let local = (p + half) / cell;
    let c = clamp(local, vec3f(0.0), vec3f(n - 1u));
    let out = (local - c) * cell;
    let o = dot(out, out);
    if (o > 0.0) {
        return sqrt(o) + MESH_PAD * cell;
    }
    let i = min(vec3u(c), n - 2u);  // (c >= 0: the conversion is floor)
    let t = c - vec3f(i);
    let at = corner + vec3i(i.zyx);  // texel axes: the grid's z, y, x
    let c00 = mix(mesh_texel(at), mesh_texel(at + vec3i(1, 0, 0)), t.z);
    let c01 = mix(mesh_texel(at + vec3i(0, 1, 0)), mesh_texel(at + vec3i(1, 1, 0)), t.z);
    let c10 = mix(mesh_texel(at + vec3i(0, 0, 1)), mesh_texel(at + vec3i(1, 0, 1)), t.z);
    let c11 = mix(mesh_texel(at + vec3i(0, 1, 1)), mesh_texel(at + vec3i(1, 1, 1)), t.z);
    return mix(mix(c00, c01, t.y), mix(c10, c11, t.y), t.x);
}

fn mesh_texel(at: vec3i) -> f32 {
    return textureLoad(mesh_atlas, at, 0).x;
}
