// A mesh node's field: its distance grid in the shared atlas texture (copper/gpu/mesh_atlas.py); the twin
// of copper/sdf/mesh_field.py's sample(). Trilinear inside the grid's box (the eight texels read, the
// weights in f32: a filtering sampler's 8-bit weights would not match the twin). Outside, the larger of two
// lower bounds, with at most one texel read: the length of (distance to the box, a bound of the distance
// at the box's nearest point from its nearest sample), and the distance to the box plus MESH_PAD cells
// (the mesh lies inside the box shrunk by that). Beyond the grid's `reach` (cells from the box: its
// header's w) the second is the larger whatever the sample, so no texel is read there.

{{ mesh_constants }}

// `half`: the grid box's half extents (the box is centred on the node's origin, and the box culling reads
// them too); `atlas_slot`: the grid's header in mesh_grids.
fn sd_mesh(p: vec3f, half: vec3f, atlas_slot: f32) -> f32 {
    let head = mesh_grids[u32(atlas_slot)];
    let corner = vec3i(vec3u(head.x & 0xffffu, head.x >> 16u, head.y & 0xffffu));
    let n = vec3u(head.y >> 16u, head.z & 0xffffu, head.z >> 16u);
    let cell = 2.0 * half.x / f32(n.x - 1u);
    let local = (p + half) / cell;
    let c = clamp(local, vec3f(0.0), vec3f(n - 1u));
    let out = length(local - c);  // cells outside the box
    if (out > bitcast<f32>(head.w)) {
        return (out + MESH_PAD) * cell;
    }
    if (out > 0.0) {  // the sample s nearest to c: the distance at c is at least its value less |c - s|
        let s = vec3u(round(c));
        let g = max(mesh_texel(corner + vec3i(s.zyx)) - length(c - vec3f(s)) * cell, 0.0);
        let o = out * cell;
        return max(o + MESH_PAD * cell, sqrt(o * o + g * g));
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
