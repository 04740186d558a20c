// The scene interpreter: the flattened tree (copper/gpu/program.py) is a list of instructions, folded
// with a small stack. Primitives carry their world-to-local transform, so groups need only PUSH/POP.

#include "primitives.wgsl"
#include "operators.wgsl"

const PRIM_SPHERE: i32 = 1;
const PRIM_BOX: i32 = 2;
const PRIM_ROUNDBOX: i32 = 3;
const PRIM_CYLINDER: i32 = 4;
const PRIM_CONE: i32 = 5;
const PRIM_TORUS: i32 = 6;
const PRIM_CAPSULE: i32 = 7;
const PRIM_ELLIPSOID: i32 = 8;
const CODE_PUSH: i32 = 16;   // open a group: a new empty running result
const CODE_POP: i32 = 17;    // close it: fold it into the one below with op and k
const CODE_HINT: i32 = 18;   // points inside the parts of a hard-union level: see hint_bound()
const STACK: i32 = 16;       // copper.gpu.program.STACK
// False where the instructions hold no HINT (a flat encoding, as the world grid's): the compiler then
// drops hint_bound() from the loop.
override HINTS: bool = true;

struct Inst {
    m0: vec4f,        // rows of the world-to-local affine map: local = (dot(m0.xyz, p) + m0.w, ...)
    m1: vec4f,
    m2: vec4f,
    p0: vec4f,        // sizes
    box_c: vec4f,     // xyz: centre of the world bounding box of what the instruction folds in
    color_k: vec4f,   // rgb, blend radius k in world units
    misc: vec4f,      // x: local-to-world distance scale; yzw: half extents of the bounding box
    code: vec4i,      // x: primitive or PUSH/POP, y: op, z: node id,
                      // w: flags (bit 0 selected) | index after the matching POP << 8 (PUSH only)
}

struct SceneInfo {
    count: u32,
    cull: u32,        // 1: skip what the bounding boxes prove cannot change the fold (exact)
    runs_at: u32,     // where the runs start in `cells` (4 words a cell before them)
    _pad: u32,
    dims: vec4u,      // xyz: cells along each axis of the world grid
    origin: vec4f,    // xyz: its low corner
    inv_cell: vec4f,  // xyz: 1 / the edges of a cell
}

@group(0) @binding(0) var<storage, read> insts: array<Inst>;
@group(0) @binding(1) var<uniform> scene_info: SceneInfo;
// The world grid (copper/gpu/grid.py): per cell (first run, run count, clear as f32 bits, 0), then per
// run (first instruction, end). A point folds only its cell's runs and caps the result by `clear`.
@group(0) @binding(15) var<storage, read> cells: array<u32>;

struct Cell {
    run: u32,    // the first run
    end: u32,    // one past the last
    cap: f32,    // the result is at most this: a lower bound of the distance to what the cell leaves out
}

fn grid_cell(p: vec3f) -> Cell {
    let dims = scene_info.dims.xyz;
    let lo = scene_info.origin.xyz;
    let local = (p - lo) * scene_info.inv_cell.xyz;
    let c = min(vec3u(max(local, vec3f(0.0))), dims - 1u);
    let idx = 4u * ((c.x * dims.y + c.y) * dims.z + c.z);
    // outside the grid: every left-out item lies inside it, at least `clear` from the nearest cell
    let inside = clamp(local, vec3f(0.0), vec3f(dims));
    let out = (local - inside) / scene_info.inv_cell.xyz;
    let clear = bitcast<f32>(cells[idx + 2u]);
    let first = cells[idx];
    return Cell(first, first + cells[idx + 1u], sqrt(dot(out, out) + clear * clear));
}

fn primitive_distance(kind: i32, q: vec3f, p0: vec4f) -> f32 {
    switch kind {
        case PRIM_SPHERE: { return sd_sphere(q, p0.x); }
        case PRIM_BOX: { return sd_box(q, p0.xyz); }
        case PRIM_ROUNDBOX: { return sd_roundbox(q, p0.xyz, p0.w); }
        case PRIM_CYLINDER: { return sd_cylinder(q, p0.x, p0.y); }
        case PRIM_CONE: { return sd_cone(q, p0.x, p0.y); }
        case PRIM_TORUS: { return sd_torus(q, p0.x, p0.y); }
        case PRIM_CAPSULE: { return sd_capsule(q, p0.x, p0.y); }
        default: { return sd_ellipsoid(q, p0.xyz); }
    }
}

// Primitives evaluated by this invocation: the benchmark's counting build of render.wgsl writes it out;
// elsewhere it is never read, and the compiler drops it.
var<private> evaluations: u32 = 0u;

// Instructions are read field by field, so that a skipped one costs its box and code, not 128 bytes.
fn inst_distance(i: u32, kind: i32, p: vec3f) -> f32 {
    evaluations++;
    let m0 = insts[i].m0;
    let m1 = insts[i].m1;
    let m2 = insts[i].m2;
    let q = vec3f(dot(m0.xyz, p) + m0.w, dot(m1.xyz, p) + m1.w, dot(m2.xyz, p) + m2.w);
    return primitive_distance(kind, q, insts[i].p0) * insts[i].misc.x;
}


// True where folding the instruction into running distance d1 provably leaves d1 as it is: outside its
// bounding box every node's field is at least the distance to that box, so a union (smooth: within k)
// or a subtraction that the box keeps away cannot reach the result. Inside the box nothing is known.
//
// In a run of hard unions, `bound` is an upper bound of the level's result (from its HINT): a part whose
// box is farther than it cannot hold the level's minimum, whichever part comes first in the list.
//
// Which instructions are tested: see tested().
fn skip(i: u32, op: i32, k: f32, p: vec3f, d1: f32, bound: f32) -> bool {
    if (scene_info.cull == 0u) {
        return false;
    }
    let q = abs(p - insts[i].box_c.xyz) - insts[i].misc.yzw;
    let dbox = length(max(q, vec3f(0.0)));
    if (dbox <= 0.0) {
        return false;
    }
    if (op == OP_UNION) {
        return dbox >= select(d1, min(d1, bound), k <= 0.0) + k;
    }
    if (op == OP_SUBTRACT) {
        return dbox >= k - d1;
    }
    return false;
}

// Whether an instruction's box is tested before it is folded in. A POP has nothing to test. In a flat
// encoding (HINTS off: the world grid's cell lists) only groups are: a primitive is listed because its box
// comes near the cell, so its test seldom spares the evaluation and costs about as much (measured on an
// H100 and on lavapipe, README).
fn tested(code: i32) -> bool {
    return code == CODE_PUSH || (HINTS && code != CODE_POP);
}

// The distance to the nearest of a HINT's points: each lies inside a part of the level (a primitive's
// inside), so the level's result is at most this. Unused points lie far away.
fn hint_bound(i: u32, p: vec3f) -> f32 {
    let m0 = insts[i].m0;
    let m1 = insts[i].m1;
    let m2 = insts[i].m2;
    var d = length(p - vec3f(m0.w, m1.w, m2.w));
    d = min(d, length(p - m0.xyz));
    d = min(d, length(p - m1.xyz));
    d = min(d, length(p - m2.xyz));
    d = min(d, length(p - insts[i].p0.xyz));
    d = min(d, length(p - insts[i].box_c.xyz));
    d = min(d, length(p - insts[i].color_k.xyz));
    return min(d, length(p - insts[i].misc.xyz));
}

// Whether the bound of a hard-union level survives an instruction: only hard unions keep it.
fn keeps_bound(code: vec4i, k: f32) -> bool {
    return code.y == OP_UNION && k <= 0.0 && code.x != CODE_POP;
}

// A running result as the stack keeps it: four words instead of six, since on some drivers (lavapipe)
// every invocation pays for the stack's size. Colours keep 16 bits a channel.
struct Slot {
    d: f32,
    rg: u32,
    b_flags: u32,   // blue in the low 16 bits, flags in the high
    id: i32,
}

fn to_slot(s: Sample) -> Slot {
    let b = pack2x16unorm(vec2f(s.color.b, 0.0)) & 0xffffu;
    return Slot(s.d, pack2x16unorm(s.color.rg), b | (u32(s.flags) << 16u), s.id);
}

fn from_slot(s: Slot) -> Sample {
    let rg = unpack2x16unorm(s.rg);
    let b = unpack2x16unorm(s.b_flags & 0xffffu).x;
    return Sample(s.d, vec3f(rg, b), s.id, i32(s.b_flags >> 16u));
}

// Run `run` of the cell lists as (first instruction, end), from `resume` on if a skip jumped past its start.
fn cell_run(run: u32, resume: u32) -> vec2u {
    let at = scene_info.runs_at + 2u * run;
    return vec2u(max(cells[at], resume), cells[at + 1u]);
}

// The stacks live at module scope, so they are zero-initialised once per invocation rather than at every
// call (on lavapipe that was a large part of a step's cost); every slot is written before it is read.
var<private> stack_slots: array<Slot, STACK>;
var<private> stack_d: array<f32, STACK>;

// Distance, colour and id of the scene at world point p: scene_distance() with samples for floats.
fn scene_sample(p: vec3f) -> Sample {
    var sp: i32 = 0;
    var acc = empty_sample();   // the top of the stack, kept unpacked
    var bound = FAR;
    let cell = grid_cell(p);
    var resume: u32 = 0u;
    for (var run = cell.run; run < cell.end; run++) {
        let r = cell_run(run, resume);
        var i = r.x;
        bound = FAR;
        loop {
            if (i >= r.y) {
                break;
            }
            let code = insts[i].code;
            let k = insts[i].color_k.w;
            if (HINTS && code.x == CODE_HINT) {
                bound = hint_bound(i, p);
                i++;
                continue;
            }
            let is_push = code.x == CODE_PUSH;
            let is_pop = code.x == CODE_POP;
            let skipped = tested(code.x) && skip(i, code.y, k, p, acc.d, bound);
            var s1 = acc;
            var s2 = empty_sample();
            if (is_pop) {
                sp = max(sp - 1, 0);
                s1 = from_slot(stack_slots[sp]);
                s2 = acc;
            } else if (!is_push && !skipped) {
                s2 = Sample(inst_distance(i, code.x, p), insts[i].color_k.rgb, code.z, code.w & 255);
            }
            let folded = fold(s1, s2, code.y, k);
            if (!keeps_bound(code, k) || (is_push && !skipped)) {
                bound = FAR;
            }
            if (is_push) {
                if (skipped) {
                    i = u32(code.w >> 8u);
                    resume = i;
                    continue;
                }
                stack_slots[sp] = to_slot(acc);
                sp = min(sp + 1, STACK - 1);
                acc = empty_sample();
            } else if (!skipped) {
                acc = folded;
            }
            i++;
        }
    }
    acc.d = min(acc.d, cell.cap);
    return acc;
}

// The distance alone: what marching and shadows need, with a stack of floats only. Every kind of
// instruction goes through one body with one fold: where a driver runs both sides of a branch with lanes
// masked off (lavapipe does), a step then costs one pass over it rather than one per kind. A cell's runs
// are an outer loop rather than a refill branch in the inner one, for the same reason.
fn scene_distance(p: vec3f) -> f32 {
    var sp: i32 = 0;
    var acc = FAR;   // the top of the stack, kept in a register
    var bound = FAR;
    let cell = grid_cell(p);
    var resume: u32 = 0u;   // a skipped PUSH's jump target: runs before it that it reaches into resume there
    for (var run = cell.run; run < cell.end; run++) {
        let r = cell_run(run, resume);
        var i = r.x;
        bound = FAR;
        loop {
            if (i >= r.y) {
                break;
            }
            let code = insts[i].code;
            let k = insts[i].color_k.w;
            if (HINTS && code.x == CODE_HINT) {
                bound = hint_bound(i, p);
                i++;
                continue;
            }
            let is_push = code.x == CODE_PUSH;
            let is_pop = code.x == CODE_POP;
            let skipped = tested(code.x) && skip(i, code.y, k, p, acc, bound);
            // a POP folds the group's result (acc) into the one below it; a primitive folds itself into acc
            var d1 = acc;
            var d2 = FAR;
            if (is_pop) {
                sp = max(sp - 1, 0);
                d1 = stack_d[sp];
                d2 = acc;
            } else if (!is_push && !skipped) {
                d2 = inst_distance(i, code.x, p);
            }
            let folded = fold_distance(d1, d2, code.y, k);
            if (!keeps_bound(code, k) || (is_push && !skipped)) {
                bound = FAR;
            }
            if (is_push) {
                if (skipped) {
                    i = u32(code.w >> 8u);
                    resume = i;
                    continue;
                }
                stack_d[sp] = acc;
                sp = min(sp + 1, STACK - 1);
                acc = FAR;
            } else if (!skipped) {
                acc = folded;
            }
            i++;
        }
    }
    return min(acc, cell.cap);
}
