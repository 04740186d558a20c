// The scene interpreter: the flattened tree (copper/gpu/program.py) is a list of instructions, folded
// with a small stack. Primitives carry their world-to-local transform, so groups need only PUSH/POP.

#include "primitives.wgsl"
#include "operators.wgsl"
#include "mesh_grid.wgsl"
#include "profile.wgsl"
#include "modifiers.wgsl"

{{ scene_constants }}
// False where the instructions hold no HINT (a flat encoding, as the world grid's): the compiler then
// drops hint_bound() from the loop.
override HINTS: bool = true;
// False where no node has modifiers: the compiler then drops their code (which lavapipe would otherwise
// run, masked, once per cell run of every evaluation).
override MODIFIERS: bool = true;
// True where every instruction is a primitive folded in by a hard union, none boxed and none modified (a
// flat row or cloud of shapes, as the world grid lists it): the fold is then a minimum over the cell's
// runs, with no stack, no box test and no operator (copper/gpu/specialise.py builds such a pipeline).
override UNIONS: bool = false;
// True where every primitive's map is a translation alone (no rotation, no scale, so none is boxed either):
// its local point is p + t, with no 3x3 map and no distance scale.
override TRANSLATED: bool = false;

{{ Inst }}

{{ SceneInfo }}

{{ scene_bindings }}

#include "boxed.wgsl"

{{ Material }}

{{ material_bindings }}

fn material(i: u32) -> vec3f {
    let m = materials[i];
    return vec3f(m.roughness, m.metalness, m.emission);
}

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

{{ primitive_distance }}

// Primitives evaluated by this invocation: the benchmark's counting build of render.wgsl writes it out;
// elsewhere it is never read, and the compiler drops it.
var<private> evaluations: u32 = 0u;

// Instructions are read field by field, so that a skipped one costs its box and code, not 128 bytes.
// Instruction i's world-to-local map applied to p (a primitive's, or a modified node's on its PUSH and POP).
fn node_local(i: u32, p: vec3f) -> vec3f {
    let m0 = insts[i].m0;
    let m1 = insts[i].m1;
    let m2 = insts[i].m2;
    return vec3f(dot(m0.xyz, p) + m0.w, dot(m1.xyz, p) + m1.w, dot(m2.xyz, p) + m2.w);
}

// Primitive i's distance at world point p before boxed.wgsl's bound: its field at its local point, in world
// units.
fn own_distance(i: u32, kind: i32, p: vec3f) -> f32 {
    evaluations++;
    if (TRANSLATED) {
        return primitive_distance(kind, p + vec3f(insts[i].m0.w, insts[i].m1.w, insts[i].m2.w), insts[i].p0);
    }
    return primitive_distance(kind, node_local(i, p), insts[i].p0) * insts[i].misc.x;
}

fn inst_distance(i: u32, kind: i32, p: vec3f) -> f32 {
    if (TRANSLATED) {
        return own_distance(i, kind, p);
    }
    return boxed_distance(i, own_distance(i, kind, p), p);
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

// A running result as the stack keeps it: five words instead of nine, since on some drivers (lavapipe)
// every invocation pays for the stack's size. Colours keep 16 bits a channel; roughness and metalness 8
// bits, emission a half float.
struct Slot {
    d: f32,
    rg: u32,
    b_flags: u32,   // blue in the low 16 bits, flags in the high
    mat: u32,       // roughness, metalness (unorm8), emission (f16 in the high half)
    id: i32,
}

fn to_slot(s: Sample) -> Slot {
    let b = pack2x16unorm(vec2f(s.color.b, 0.0)) & 0xffffu;
    let m = (pack4x8unorm(vec4f(s.mat.xy, 0.0, 0.0)) & 0xffffu) | (pack2x16float(vec2f(0.0, s.mat.z)) & 0xffff0000u);
    return Slot(s.d, pack2x16unorm(s.color.rg), b | (u32(s.flags) << 16u), m, s.id);
}

fn from_slot(s: Slot) -> Sample {
    let rg = unpack2x16unorm(s.rg);
    let b = unpack2x16unorm(s.b_flags & 0xffffu).x;
    let m = vec3f(unpack4x8unorm(s.mat).xy, unpack2x16float(s.mat).y);
    return Sample(s.d, vec3f(rg, b), m, s.id, i32(s.b_flags >> 16u));
}

// Run `run` of the cell lists as (first instruction, end), from `resume` on if a skip jumped past its start.
fn cell_run(run: u32, resume: u32) -> vec2u {
    let at = scene_info.runs_at + 2u * run;
    return vec2u(max(cells[at], resume), cells[at + 1u]);
}

// A node with modifiers (FLAG_MODIFIED on its PUSH and POP, which hold its world-to-local map, its scale
// in misc.x and its record's index in p0.x): at the PUSH the point is saved and replaced by where its
// modifiers send it, so that what lies inside (whose maps and boxes are the unmodified world's) works
// unchanged; at the POP the pass's result goes back out through them, and while copies of a repetition
// are left the POP jumps back to the PUSH, which runs its instructions again at the next copy. The least
// over the passes, raised to the distance to the node's modified box outside it, is what the POP folds
// in with the node's op and k.
// the inverse of node_local: the node's local-to-world map, kept in its record
fn node_world(i: u32, q: vec3f) -> vec3f {
    let rec = mod_record(i);
    let a0 = mods[rec + 3u];
    let a1 = mods[rec + 4u];
    let a2 = mods[rec + 5u];
    return vec3f(dot(a0.xyz, q) + a0.w, dot(a1.xyz, q) + a1.w, dot(a2.xyz, q) + a2.w);
}

fn mod_record(i: u32) -> u32 {
    return bitcast<u32>(insts[i].p0.x);
}

fn mod_flags(rec: u32) -> u32 {
    return u32(mods[rec].y);
}

// The PUSH at i of the modified node open at level ms: the point for the pass its odometer is at.
fn mod_enter(i: u32, ms: i32) -> vec3f {
    let q = node_local(i, mod_point[ms]);
    return node_world(i, mod_in(mod_record(i), q, mod_state[ms], u32(ms) * MAX_MODIFIERS));
}

// The POP at i of the modified node open at level ms, after a pass whose result is d_pass (world units):
// (the pass's value through the modifiers (world units), the odometer's next state or 0 when done). A
// world value over the map's greatest stretch bounds the local distance, a local one times its least
// (misc.x) the world's: one factor where the scales are uniform.
fn mod_pass(i: u32, ms: i32, d_pass: f32) -> vec2f {
    let rec = mod_record(i);
    let empty = (mod_flags(rec) & MOD_EMPTY) != 0u;
    let r = mod_out(rec, d_pass / mods[rec].z, mod_state[ms], u32(ms) * MAX_MODIFIERS);
    let next = select(bitcast<u32>(r.y), 0u, empty);
    mod_state[ms] = next;
    return vec2f(select(r.x * insts[i].misc.x, FAR, d_pass >= FAR || empty), bitcast<f32>(next));
}

// The node's value once every pass is done: the least of them, raised outside its modified box (and its
// world box, where its map is more than a scaled rotation, as a stretched primitive's: boxed.wgsl).
fn mod_final(i: u32, ms: i32, d: f32) -> f32 {
    if (d >= FAR) {
        return FAR;
    }
    let rec = mod_record(i);
    let flags = mod_flags(rec);
    let s = insts[i].misc.x;
    let p = mod_point[ms];
    var out = d;
    if ((flags & MOD_UNBOUNDED) == 0u) {
        out = mod_clamp(rec, node_local(i, p), d / s) * s;
    }
    if ((flags & MOD_GENERAL) != 0u) {
        let e = length(max(abs(p - insts[i].box_c.xyz) - insts[i].misc.yzw, vec3f(0.0)));
        out = select(out, max(out, e), e > 0.0);
    }
    return out;
}

const NO_ENTER: u32 = 0xffffffffu;   // (the interpreter's `enter`: no pass starts)

// Per open modified node: the point it saved, its odometer and the least value of its passes so far.
var<private> mod_point: array<vec3f, MAX_NESTED>;
var<private> mod_state: array<u32, MAX_NESTED>;
var<private> mod_d: array<f32, MAX_NESTED>;
var<private> mod_slots: array<Slot, MAX_NESTED>;

// The stacks live at module scope, so they are zero-initialised once per invocation rather than at every
// call (on lavapipe that was a large part of a step's cost); every slot is written before it is read.
var<private> stack_slots: array<Slot, STACK>;
var<private> stack_d: array<f32, STACK>;

// UNIONS: the nearest of the cell's primitives (the first of equals, as the fold takes it), capped.
fn union_distance(p: vec3f) -> f32 {
    let cell = grid_cell(p);
    var d = FAR;
    for (var run = cell.run; run < cell.end; run++) {
        let r = cell_run(run, 0u);
        for (var i = r.x; i < r.y; i++) {
            d = min(d, own_distance(i, insts[i].code.x, p));
        }
    }
    return min(d, cell.cap);
}

// (once a pixel, so each primitive goes through fold() as the interpreter's does: the same bits, where the
// minimum alone would take the nearest colour exactly and fold() blends to it, a + (b - a) * 1)
fn union_sample(p: vec3f) -> Sample {
    let cell = grid_cell(p);
    var acc = empty_sample();
    for (var run = cell.run; run < cell.end; run++) {
        let r = cell_run(run, 0u);
        for (var i = r.x; i < r.y; i++) {
            let code = insts[i].code;
            let s = Sample(own_distance(i, code.x, p), insts[i].color_k.rgb, material(i), code.z, code.w & FLAGS_MASK);
            acc = fold(acc, s, OP_UNION, 0.0);
        }
    }
    acc.d = min(acc.d, cell.cap);
    return acc;
}

// One loop, two variants: scene_sample(p), the distance, colour, id and flags of the scene at world point
// p, with its stack packed in Slots; and scene_distance(p), the distance alone (what marching and shadows
// need) with a stack of floats only. Every kind of instruction goes through one body with one fold: where
// a driver runs both sides of a branch with lanes masked off (lavapipe does), a step then costs one pass
// over it rather than one per kind. A cell's runs are an outer loop rather than a refill branch in the
// inner one, for the same reason.
#include "interpreter.wgsl" SAMPLE=true
#include "interpreter.wgsl" SAMPLE=false
