// copper.distance(): the scene's field at a list of points.

#include "scene.wgsl"

struct FieldParams {
    count: u32,
    row: u32,     // invocations per row of the 2D dispatch
    eps: f32,     // eval_gradients: the step of the differences (world units)
    _pad1: u32,
}

@group(0) @binding(2) var<uniform> field: FieldParams;
@group(0) @binding(3) var<storage, read> points: array<f32>;        // x, y, z per point
@group(0) @binding(4) var<storage, read_write> out_sample: array<vec4f>;  // d, r, g, b
@group(0) @binding(5) var<storage, read_write> out_id: array<i32>;

@compute @workgroup_size(64)
fn eval_points(@builtin(global_invocation_id) gid: vec3u) {
    let i = gid.x + gid.y * field.row;
    if (i >= field.count) {
        return;
    }
    let p = vec3f(points[3u * i], points[3u * i + 1u], points[3u * i + 2u]);
    let s = scene_sample(p);
    out_sample[i] = vec4f(s.d, s.color);
    out_id[i] = s.id;
}

// The mesher's sampling: the field on blocks of a regular grid, generated here rather than uploaded.
// Block b covers grid indices block_base[b].xyz + [0, dims); the grid point (i, j, k) lies at
// origin + voxel * (i, j, k). Output index: b * (dims.x * dims.y * dims.z) + (x * dims.y + y) * dims.z + z.
struct GridParams {
    origin: vec3f,
    voxel: f32,
    dims: vec3u,   // samples along each axis of a block
    count: u32,    // blocks * dims.x * dims.y * dims.z
    row: u32,      // invocations per row of the 2D dispatch (eval_grid_color)
    band: f32,     // eval_grid: exact values only within this distance of the surface (world units)
    _pad1: u32,
    _pad2: u32,
}

@group(0) @binding(6) var<uniform> grid: GridParams;
@group(0) @binding(7) var<storage, read> block_base: array<vec4i>;
@group(0) @binding(8) var<storage, read_write> grid_d: array<f32>;
@group(0) @binding(9) var<storage, read_write> grid_color: array<vec4f>;

fn grid_point(i: u32) -> vec3f {
    let n = grid.dims;
    let per_block = n.x * n.y * n.z;
    let b = i / per_block;
    let l = i % per_block;
    let q = vec3i(i32(l / (n.y * n.z)), i32((l / n.z) % n.y), i32(l % n.z)) + block_base[b].xyz;
    return grid.origin + grid.voxel * vec3f(q);
}

var<workgroup> octant_d: array<f32, 8>;

fn bits3(v: u32) -> vec3u {
    return vec3u((v >> 2u) & 1u, (v >> 1u) & 1u, v & 1u);
}

// One workgroup per brick of 4x4x4 points (dims are multiples of 4), eight invocations per octant of
// 2x2x2, so an octant fills one SIMD batch of a CPU driver. With a finite grid.band the first eight
// invocations measure the field at the octant centres; an octant that this proves farther than
// grid.band from the surface writes that bound (with the right sign) and skips its own evaluation:
// the mesher needs exact values only near the surface.
@compute @workgroup_size(64)
fn eval_grid(@builtin(workgroup_id) wid: vec3u, @builtin(num_workgroups) nwg: vec3u,
             @builtin(local_invocation_index) li: u32) {
    let n = grid.dims;
    let bricks = (n / 4u);
    let per_block = bricks.x * bricks.y * bricks.z;
    let brick = wid.x + wid.y * nwg.x;
    if (brick >= (grid.count / (n.x * n.y * n.z)) * per_block) {
        return;  // uniform: the whole workgroup leaves
    }
    let b = brick / per_block;
    let l = brick % per_block;
    let corner = vec3u(l / (bricks.y * bricks.z), (l / bricks.z) % bricks.y, l % bricks.z) * 4u;
    let base = vec3f(block_base[b].xyz);
    let banded = grid.band < 1e38;
    if (banded && li < 8u) {
        octant_d[li] = scene_distance(grid.origin + grid.voxel * (base + vec3f(corner + 2u * bits3(li)) + vec3f(0.5)));
    }
    workgroupBarrier();
    let q = corner + 2u * bits3(li >> 3u) + bits3(li & 7u);
    let out = b * (n.x * n.y * n.z) + (q.x * n.y + q.y) * n.z + q.z;
    if (banded) {
        let dc = octant_d[li >> 3u];
        let bound = abs(dc) - grid.voxel * 0.5 * sqrt(3.0);
        if (bound > grid.band) {
            grid_d[out] = sign(dc) * bound;
            return;
        }
    }
    grid_d[out] = scene_distance(grid.origin + grid.voxel * (vec3f(q) + base));
}

@compute @workgroup_size(64)
fn eval_grid_color(@builtin(global_invocation_id) gid: vec3u) {
    let i = gid.x + gid.y * grid.row;
    if (i >= grid.count) {
        return;
    }
    let s = scene_sample(grid_point(i));
    grid_d[i] = s.d;
    grid_color[i] = vec4f(s.color, 0.0);
}

// The mesher's normals: the field's gradient at points (binding 3, as eval_points) by the tetrahedral
// difference with step field.eps; out_sample gets (mean distance, unnormalised gradient).
@compute @workgroup_size(64)
fn eval_gradients(@builtin(global_invocation_id) gid: vec3u) {
    let i = gid.x + gid.y * field.row;
    if (i >= field.count) {
        return;
    }
    let p = vec3f(points[3u * i], points[3u * i + 1u], points[3u * i + 2u]);
    let e = field.eps;
    let a = scene_distance(p + vec3f(e, -e, -e));
    let b = scene_distance(p + vec3f(-e, -e, e));
    let c = scene_distance(p + vec3f(-e, e, -e));
    let d = scene_distance(p + vec3f(e, e, e));
    let g = vec3f(a - b - c + d, -a - b + c + d, -a + b - c + d) / (4.0 * e);
    out_sample[i] = vec4f(0.25 * (a + b + c + d), g);
}

// The distance alone at points (the mesher's brick tests and root finding): scene_distance, no colour fold.
@compute @workgroup_size(64)
fn eval_distances(@builtin(global_invocation_id) gid: vec3u) {
    let i = gid.x + gid.y * field.row;
    if (i >= field.count) {
        return;
    }
    let p = vec3f(points[3u * i], points[3u * i + 1u], points[3u * i + 2u]);
    grid_d[i] = scene_distance(p);
}
