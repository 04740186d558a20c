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
const STACK: i32 = 16;       // copper.scene.MAX_DEPTH

struct Inst {
    m0: vec4f,        // rows of the world-to-local affine map: local = (dot(m0.xyz, p) + m0.w, ...)
    m1: vec4f,
    m2: vec4f,
    p0: vec4f,        // sizes
    p1: vec4f,
    color_k: vec4f,   // rgb, blend radius k in world units
    misc: vec4f,      // x: local-to-world distance scale
    code: vec4i,      // x: primitive or PUSH/POP, y: op, z: node id, w: flags (bit 0: selected)
}

struct SceneInfo {
    count: u32,
    _pad0: u32,
    _pad1: u32,
    _pad2: u32,
}

@group(0) @binding(0) var<storage, read> insts: array<Inst>;
@group(0) @binding(1) var<uniform> scene_info: SceneInfo;

fn primitive_distance(kind: i32, q: vec3f, p0: vec4f, p1: vec4f) -> f32 {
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

// Distance, colour and id of the scene at world point p.
fn scene_sample(p: vec3f) -> Sample {
    var stack: array<Sample, STACK>;
    var sp: i32 = 0;
    stack[0] = empty_sample();
    for (var i: u32 = 0u; i < scene_info.count; i++) {
        let inst = insts[i];
        let code = inst.code;
        if (code.x == CODE_PUSH) {
            sp = min(sp + 1, STACK - 1);
            stack[sp] = empty_sample();
        } else if (code.x == CODE_POP) {
            let top = stack[sp];
            sp = max(sp - 1, 0);
            stack[sp] = fold(stack[sp], top, code.y, inst.color_k.w);
        } else {
            let q = vec3f(dot(inst.m0.xyz, p) + inst.m0.w, dot(inst.m1.xyz, p) + inst.m1.w,
                          dot(inst.m2.xyz, p) + inst.m2.w);
            let d = primitive_distance(code.x, q, inst.p0, inst.p1) * inst.misc.x;
            stack[sp] = fold(stack[sp], Sample(d, inst.color_k.rgb, code.z), code.y, inst.color_k.w);
        }
    }
    return stack[0];
}
