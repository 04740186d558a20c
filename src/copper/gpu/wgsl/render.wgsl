// The renderer (docs/shading.md). `render_pixel`: one invocation per pixel sphere-traces one sample of the
// scene at this frame's offset inside the pixel, shades it in linear light, tone maps it and folds it into
// the pixel's running mean; the first frame's sample sits at the pixel centre and also writes the depth
// (distance along the ray, world units) and the id of what it hit (floor 0, background -1), so picking
// stays exact. `plain` runs it on every pixel without the scene and lists the tiles that need it; `render`
// runs it on those (or `fused` does both in one pass). Without a selection the pixel's mean, encoded to
// sRGB, is stored there too; with one, `resolve` stores it with the selection's outline.
//
// Every length is relative to the scene's size and the camera (params.scale), so scenes of 0.001 and of
// 10000 units render alike.

#include "scene.wgsl"

const FLAG_FLOOR: u32 = 1u;
const FLAG_SHADOWS: u32 = 2u;
const FLAG_AO: u32 = 4u;
const FLAG_OUTLINE: u32 = 8u;
const FLAG_UNBOUNDED: u32 = 16u;   // the surface reaches past the scene's box (a plane in a union)
const FLAG_PARTIAL: u32 = 32u;     // a first sample that redraws only the pixels an edit may have changed
const FLOOR_ID: i32 = 0;
const PI: f32 = 3.14159265;
const OUTLINE: vec3f = vec3f(1.0, 0.42, 0.05);   // the selection's outline, linear
const OUTLINE_PX: i32 = 2;                        // its width in pixels, outside and inside the shape
override COUNT_EVALUATIONS: bool = false;  // true in the benchmark's counting build: depth = evaluations
// The parts of a sample, each switchable so that its cost can be measured (copper bench --parts):
// false leaves the march alone, its hits drawn flat in their colour.
override SHADE: bool = true;
// False: every floor point takes its occlusion taps, however far from the scene (the tests' reference).
override CULL_AO: bool = true;
// False: plain's pipeline for frames without the floor, compiled without its code (a CPU driver such as
// lavapipe runs the floor's shading, lanes masked off, on every sky pixel otherwise)
override FLOOR: bool = true;

{{ RenderParams }}

{{ render_bindings }}

fn flag(f: u32) -> bool {
    return (params.flags & f) != 0u;
}

// The span [t0, t1] of the ray inside the scene's box grown by `grow` (t0 > t1: it misses).
fn box_span(ro: vec3f, rd: vec3f, grow: f32) -> vec2f {
    let inv = 1.0 / rd;
    let a = (params.box_lo.xyz - grow - ro) * inv;
    let b = (params.box_hi.xyz + grow - ro) * inv;
    let lo = min(a, b);
    let hi = max(a, b);
    return vec2f(max(max(lo.x, lo.y), max(lo.z, 0.0)), min(hi.x, min(hi.y, hi.z)));
}

fn far() -> f32 {
    return params.scale.y;
}

// Where the ray meets the floor plane (a plane needs no marching), or far().
fn floor_hit(ro: vec3f, rd: vec3f) -> f32 {
    if (!flag(FLAG_FLOOR) || abs(rd.y) < 1e-8) {
        return far();
    }
    let t = (params.scale.w - ro.y) / rd.y;
    return select(far(), t, t > 0.0);
}

// The march, the normal, the soft shadow and the ambient occlusion all need the scene's distance at some
// point: one loop does them all as phases and calls scene_distance() in one place, so the interpreter is
// compiled once rather than eleven times, and lanes in different phases still run it together.
const PHASE_MARCH: u32 = 0u;
const PHASE_NORMAL: u32 = 1u;   // 1..4: the four taps of the tetrahedron gradient
const PHASE_SHADOW: u32 = 5u;
const PHASE_AO: u32 = 6u;
const PHASE_DONE: u32 = 7u;
const SHADOW_STEPS: u32 = 48u;
// the shadow march ends once what its penumbra leaves of the key light, times the most that light can add to
// the pixel (`weight`: on the floor n.l and the share before it fades into the sky; 1 on objects, whose
// specular lobe n.l does not bound), is below this: smoothstep(0.05), what a penumbra of 0.05 leaves
// (docs/shading.md, "The soft shadow")
override SHADOW_DARK_LIGHT: f32 = 7.25e-3;   // 0: every shadow ray marches to its end (the tests' reference)
const AO_GAIN: f32 = 0.8;   // the occlusion of a full crease at strength 1
const AO_TAPS: u32 = 2u;     // a frame's; the frames' taps lie between each other's (params.jitter.z)

struct Shadow {
    origin: vec3f,
    dir: vec3f,
    t: f32,
    t_max: f32,
    res: f32,
    a: vec3f,   // the last three samples' t (a.x oldest) ...
    b: vec3f,   // ... and their distances (clamped to reach), for the valley between the middle two
    dark: f32,  // the march ends once res is below this
}

// Soft shadow towards the light, like the original's march (penumbra min(h / (softness t)) shaped by
// smoothstep) with at most 48 steps in [0.02, 1] reach, and a penumbra that stops widening at reach
// (params.scale.z), which lies within the world grid's exact margin (copper/gpu/grid.py), so the shadow
// is the same with and without acceleration.
fn reach() -> f32 {
    return params.scale.z;
}

// The shadow ray of hit point p (normal n, t_hit along the eye's ray), whose key light can add at most
// `weight` of itself to the pixel: where that is no more than SHADOW_DARK_LIGHT, it is not marched
fn shadow_start(p: vec3f, n: vec3f, t_hit: f32, weight: f32) -> Shadow {
    let to_l = params.light_pos.xyz - p;
    let dist_l = length(to_l);
    let l = to_l / dist_l;
    let origin = p + n * (2e-3 * reach() + 2e-4 * t_hit);
    // where the shadow ray stays farther than reach from the scene's box, nothing darkens it (but an
    // unbounded surface, which the ray marches the whole way to the light)
    let span = select(box_span(origin, l, reach()), vec2f(0.0, dist_l), flag(FLAG_UNBOUNDED));
    let left = SHADOW_DARK_LIGHT / max(weight, 1e-6);   // the key light that may be left at the end
    let dark = inverse_smoothstep(min(left, 1.0));
    let t_max = select(min(dist_l, span.y), 0.0, left >= 1.0);
    return Shadow(origin, l, max(0.05 * reach(), span.x), t_max, 1.0, vec3f(0.0), vec3f(-1.0), dark);
}

// x in [0, 1] with smoothstep(0, 1, x) = y
fn inverse_smoothstep(y: f32) -> f32 {
    return 0.5 - sin(asin(1.0 - 2.0 * y) / 3.0);
}

// The penumbra at a point of the shadow ray t along it, near (clamped to reach) from the scene.
fn penumbra(near: f32, t: f32) -> f32 {
    return near / min(params.light_pos.w * t, reach());
}

// One step of the shadow march at distance d from the scene. Besides the samples themselves, the penumbra
// takes the valley between the last two but one: where the distance falls before it and rises after it
// (a ray passing an edge, as a cut's rim), the lines through the samples on either side meet at the
// ray's closest approach. Taking only the samples, the least of them would depend on where the steps
// happen to fall, and neighbouring pixels' steps fall differently: bands.
fn shadow_step(sh: ptr<function, Shadow>, d: f32) {
    let near = min(d, reach());
    var res = min((*sh).res, penumbra(near, (*sh).t));
    let ta = vec4f((*sh).a, (*sh).t);
    let da = vec4f((*sh).b, near);
    let fall = (da.y - da.x) / max(ta.y - ta.x, 1e-30);
    let rise = (da.w - da.z) / max(ta.w - ta.z, 1e-30);
    if (da.x > 0.0 && da.z > 0.0 && fall < 0.0 && rise > 0.0) {
        // the two lines meet at tv, between the middle samples; no lower than the field's Lipschitz bound
        let tv = clamp((da.z - rise * ta.z - da.y + fall * ta.y) / (fall - rise), ta.y, ta.z);
        let dv = max(da.y + fall * (tv - ta.y), 0.5 * (da.y + da.z - (ta.z - ta.y)));
        res = min(res, penumbra(min(dv, min(da.y, da.z)), tv));
    }
    (*sh).res = res;
    (*sh).a = ta.yzw;
    (*sh).b = da.yzw;
    (*sh).t += clamp(near, 0.02 * reach(), reach());
}

fn shadow_factor(res: f32) -> f32 {
    let r = clamp(res, 0.0, 1.0);
    return r * r * (3.0 - 2.0 * r);
}

// Ambient occlusion as Quilez does it: taps along the normal out to the radius R (params.shade.w); where
// the scene is nearer than the tap's own distance h, something occludes the sky there, by (h - d) / R.
// A frame takes AO_TAPS taps, stratified over [0, R] and shifted from frame to frame, so the accumulated
// image integrates the occlusion over the whole radius while one frame pays for two taps.
fn ao_tap(i: u32) -> f32 {
    return params.shade.w * (f32(i) + params.jitter.z) / f32(AO_TAPS);
}

// Whether no tap of floor point p can find the scene nearer than the tap's own height h (< R): at least 2R
// from the scene's box, every tap point lies at least R from it, and the floor's own term is h - h = 0; so
// the occlusion is 0 without evaluating the scene (most of the floor, in a modeler's view of one object).
fn occlusion_free(p: vec3f) -> bool {
    if (flag(FLAG_UNBOUNDED)) {
        return false;  // a plane reaches out of the box: it may be near any floor point
    }
    let out = max(params.box_lo.xyz - p, p - params.box_hi.xyz);
    return length(max(out, vec3f(0.0))) >= 2.0 * params.shade.w;
}

// The four taps of the tetrahedron gradient, (1,-1,-1), (-1,-1,1), (-1,1,-1), (1,1,1), by arithmetic
fn tap(i: u32) -> vec3f {
    return vec3f(select(-1.0, 1.0, i == 0u || i == 3u), select(-1.0, 1.0, i >= 2u), select(-1.0, 1.0, i == 1u || i == 3u));
}

fn srgb_to_linear(c: vec3f) -> vec3f {
    return select(pow((c + 0.055) / 1.055, vec3f(2.4)), c / 12.92, c <= vec3f(0.04045));
}

fn linear_to_srgb(c: vec3f) -> vec3f {
    let x = clamp(c, vec3f(0.0), vec3f(1.0));
    return select(1.055 * pow(x, vec3f(1.0 / 2.4)) - 0.055, x * 12.92, x <= vec3f(0.0031308));
}

// The filmic curve of ACES as Narkowicz fits it (linear scene light -> linear display light in [0, 1]).
fn tone_map(x: vec3f) -> vec3f {
    let c = x * params.shade.x;
    return clamp((c * (2.51 * c + 0.03)) / (c * (2.43 * c + 0.59) + 0.14), vec3f(0.0), vec3f(1.0));
}

fn sky(dir_y: f32) -> vec3f {
    return mix(params.bg_bottom.rgb, params.bg_top.rgb, clamp(dir_y * 0.5 + 0.5, 0.0, 1.0));
}

const GRID_LINE: f32 = 0.04;   // the floor's lines' width, in cells

// Dark grey with lighter lines every params.scale.x: the lines' coverage of the pixel's footprint
// (`footprint` world units across), integrated exactly as Quilez's filtered grid does, so a sample holds
// the pixel's mean already and the far floor turns smoothly grey instead of shimmering.
fn floor_color(p: vec3f, footprint: f32) -> vec3f {
    let n = 1.0 / GRID_LINE;
    let w = vec2f(max(footprint / params.scale.x, 1e-4));
    let q = p.xz / params.scale.x + 0.5 * GRID_LINE;   // lines centred on the multiples of the cell
    let a = q + 0.5 * w;
    let b = q - 0.5 * w;
    let i = (floor(a) + min(fract(a) * n, vec2f(1.0)) - floor(b) - min(fract(b) * n, vec2f(1.0))) / (n * w);
    let line = 1.0 - (1.0 - i.x) * (1.0 - i.y);
    return srgb_to_linear(mix(vec3f(0.22), vec3f(0.42), clamp(line, 0.0, 1.0)));
}

// Linear light leaving p towards the eye: the key light (GGX specular, Lambert diffuse) with its shadow,
// the sky's light from every side dimmed by the occlusion, and the emission.
fn shade(p: vec3f, n: vec3f, v: vec3f, albedo: vec3f, mat: vec3f, shadow: f32, ao: f32) -> vec3f {
    let rough = clamp(mat.x, 0.04, 1.0);
    let metal = mat.y;
    let f0 = mix(vec3f(0.04), albedo, metal);
    let l = normalize(params.light_pos.xyz - p);
    let h = normalize(l + v);
    let ndl = max(dot(n, l), 0.0);
    let ndv = max(dot(n, v), 1e-4);
    let ndh = max(dot(n, h), 0.0);
    let a2 = rough * rough * rough * rough;
    let dd = ndh * ndh * (a2 - 1.0) + 1.0;
    let ggx = a2 / (PI * dd * dd);
    let k = (rough + 1.0) * (rough + 1.0) / 8.0;
    let vis = 1.0 / ((ndl * (1.0 - k) + k) * (ndv * (1.0 - k) + k) * 4.0);
    let fresnel = f0 + (1.0 - f0) * pow(1.0 - max(dot(v, h), 0.0), 5.0);
    let diffuse = (1.0 - fresnel) * (1.0 - metal) * albedo;
    let direct = (diffuse + PI * ggx * vis * fresnel) * ndl * shadow * params.light_color.rgb;
    // the sky: its gradient seen along the normal lights the diffuse part, along the reflection the glossy
    let r = reflect(-v, n);
    let f_env = f0 + (max(vec3f(1.0 - rough), f0) - f0) * pow(1.0 - ndv, 5.0);
    let env = mix(sky(n.y), sky(r.y), 1.0 - rough);
    let ambient = params.shade.y * ao * ((1.0 - f_env) * (1.0 - metal) * albedo * sky(n.y) + f_env * env);
    return direct + ambient + albedo * mat.z;
}

fn wants_shadow(p: vec3f, n: vec3f) -> bool {
    return SHADE && flag(FLAG_SHADOWS) && dot(n, params.light_pos.xyz - p) > 0.0;
}

// The tiles of 8x8 pixels (a workgroup each) with a pixel that needs the scene: `plain` lists them and
// makes the dispatch of `render` over them. Their buffer (copper.gpu.renderer._tile_buffer), for n tiles:
// a flag per tile (set: listed), the count listed, the dispatch's workgroups x, y, z (the dispatch's index
// is y * MAX_GROUPS + x), the list (x | y << 16, in tiles). The list is in the order the flags were set,
// which scatters neighbouring tiles over the GPU: drawn so, a scene that fills the image took 6 to 12 % more
// than the whole image in its own order (H200). So past a share of the tiles (1 / LIST_SHARE) the dispatch
// covers every tile in the image's order instead, and the tiles not flagged return at once.
const MAX_GROUPS: u32 = 65535u;   // WebGPU's maxComputeWorkgroupsPerDimension
const LIST_SHARE: u32 = 4u;

// Whether render walks every tile in the image's order rather than the list (of `count` tiles, of n)
fn walks_image(count: u32, n: u32) -> bool {
    return count > n / LIST_SHARE;
}
const TILE: u32 = 8u;

fn tile_columns() -> u32 {
    return (params.size.x + TILE - 1u) / TILE;
}

fn tile_count() -> u32 {
    return tile_columns() * ((params.size.y + TILE - 1u) / TILE);
}

struct Ray {
    ro: vec3f,
    rd: vec3f,
    pixel_angle: f32,
}

// The ray through this frame's sample of pixel gid
fn pixel_ray(gid: vec2u) -> Ray {
    let res = vec2f(params.size);
    let px = vec2f(gid) + params.jitter.xy;
    let tan_half = params.eye.w;
    let u = (2.0 * px.x / res.x - 1.0) * tan_half * params.forward.w;
    let v = (1.0 - 2.0 * px.y / res.y) * tan_half;
    let rd = normalize(params.forward.xyz + u * params.right.xyz + v * params.up.xyz);
    return Ray(params.eye.xyz, rd, 2.0 * tan_half / res.y);
}

// The span of the ray that is marched: inside the scene's box (an unbounded scene: to the far end), before
// the floor; empty (x > y) where the scene is not marched at all
fn march_span(ray: Ray, t_floor: f32) -> vec2f {
    let span = select(box_span(ray.ro, ray.rd, 1e-3 * params.box_hi.w), vec2f(0.0, far()), flag(FLAG_UNBOUNDED));
    let t_end = min(min(span.y, t_floor), far());
    return select(vec2f(span.x, t_end), vec2f(1.0, 0.0), params.max_steps == 0u);
}

// The floor's normal, towards the eye
fn floor_normal(ro: vec3f) -> vec3f {
    return vec3f(0.0, sign(ro.y - params.scale.w), 0.0);
}

// The shadow march from hit point p (normal n, t along the eye's ray) as it starts: none (t >= t_max)
// where it is not wanted. On the floor (diffuse, roughness 0.9) the key light adds at most n.l of itself,
// times the share of the pixel before the floor fades into the sky.
fn begin_shadow(p: vec3f, n: vec3f, t: f32, on_floor: bool) -> Shadow {
    if (wants_shadow(p, n)) {
        let weight = select(1.0, dot(n, normalize(params.light_pos.xyz - p)) * (1.0 - floor_fade(t)), on_floor);
        return shadow_start(p, n, t, weight);
    }
    return Shadow(p, n, 1.0, 0.0, 1.0, vec3f(0.0), vec3f(-1.0), 0.0);
}

// Whether hit point p takes the occlusion's taps
fn takes_occlusion(p: vec3f, on_floor: bool) -> bool {
    return flag(FLAG_AO) && !(CULL_AO && on_floor && occlusion_free(p));
}

fn occlusion(occ: f32) -> f32 {
    return select(1.0, clamp(1.0 - params.shade.z * AO_GAIN * occ / params.shade.w, 0.0, 1.0), flag(FLAG_AO));
}

// The colour of a hit with its albedo and material, its shadow and occlusion factors
fn lit(ray: Ray, p: vec3f, n: vec3f, base: vec3f, mat: vec3f, shadow: f32, ao: f32) -> vec3f {
    if (SHADE) {
        return tone_map(shade(p, n, -ray.rd, base, mat, shadow, ao));
    }
    return base;
}

const FLOOR_MATERIAL: vec3f = vec3f(0.9, 0.0, 0.0);

// How much of the floor at distance t along the ray has faded into the horizon's sky, where its grid would
// only alias
fn floor_fade(t: f32) -> f32 {
    return smoothstep(0.05, 0.6, t / far());
}

// The floor's colour at distance t along the ray, lit with those factors
fn floor_lit(ray: Ray, t: f32, n: vec3f, shadow: f32, ao: f32) -> vec3f {
    let p = ray.ro + ray.rd * t;
    let base = floor_color(p, t * ray.pixel_angle / max(abs(ray.rd.y), 0.05));
    return mix(lit(ray, p, n, base, FLOOR_MATERIAL, shadow, ao), sky(0.0), floor_fade(t));
}

// The pixel's running mean in 8 bytes: rgb (linear, in [0, 1]: every sample is) in 21-bit fixed point,
// r | g << 21 and g >> 11 | b << 10, and the selection in the top bit. Half floats are too coarse: a late
// sample moves the mean by less than their step, and at 256 samples 12 % of the demo's pixels were more
// than 2/255 off (21 bits: a step of 5e-7).
const MEAN_ONE: f32 = 2097151.0;   // 2^21 - 1

fn pack_mean(m: vec4f) -> vec2u {
    let q = vec3u(round(clamp(m.rgb, vec3f(0.0), vec3f(1.0)) * MEAN_ONE));
    return vec2u(q.r | (q.g << 21u), (q.g >> 11u) | (q.b << 10u) | select(0u, 1u << 31u, m.w > 0.5));
}

fn unpack_mean(v: vec2u) -> vec4f {
    let q = vec3u(v.x & 0x1fffffu, (v.x >> 21u) | ((v.y & 0x3ffu) << 11u), (v.y >> 10u) & 0x1fffffu);
    return vec4f(vec3f(q) / MEAN_ONE, f32(v.y >> 31u));
}

// Store the sample: fold it into the pixel's running mean (the first also writes depth and id) and,
// without a selection, that mean, sRGB (the resolve's work)
fn store_sample(gid: vec2u, color: vec3f, selected: f32, depth: f32, id: i32) {
    let pix = vec2i(gid);
    var mean = vec4f(color, selected);
    if (params.frame == 0u) {
        textureStore(out_depth, pix, vec4f(select(depth, f32(evaluations), COUNT_EVALUATIONS), 0.0, 0.0, 0.0));
        textureStore(out_id, pix, vec4i(id, 0, 0, 0));
    } else {
        let prev = unpack_mean(textureLoad(sum_prev, pix, 0).xy);
        mean = vec4f(prev.rgb + (color - prev.rgb) / f32(params.frame + 1u), prev.w);
    }
    textureStore(sum_next, pix, vec4u(pack_mean(mean), 0u, 0u));
    if (!flag(FLAG_OUTLINE)) {
        textureStore(out_color, pix, vec4f(linear_to_srgb(mean.rgb), 1.0));
    }
}

// Pixel gid without the scene, where it needs none: the sky, or the floor whose shadow ray stays away from
// the scene and that takes no occlusion taps (render_pixel's values for it); false where it needs the scene.
fn plain_pixel(gid: vec2u) -> bool {
    let ray = pixel_ray(gid);
    let t_floor = floor_hit(ray.ro, ray.rd);
    let span = march_span(ray, t_floor);
    if (span.x <= span.y) {
        return false;
    }
    var color = sky(ray.rd.y);
    var depth = 1e30;
    var id = -1;
    if (FLOOR && t_floor < far()) {
        let n = floor_normal(ray.ro);
        let p = ray.ro + ray.rd * t_floor;
        if (SHADE) {
            let sh = begin_shadow(p, n, t_floor, true);
            if (sh.t < sh.t_max || takes_occlusion(p, true)) {
                return false;
            }
        }
        color = floor_lit(ray, t_floor, n, select(1.0, shadow_factor(1.0), wants_shadow(p, n)), occlusion(0.0));
        depth = t_floor;
        id = FLOOR_ID;
    }
    store_sample(gid, color, 0.0, depth, id);
    return true;
}

// Whether a segment from ro along unit rd, t in [0, t_end], meets the box lo..hi
fn meets_box(ro: vec3f, rd: vec3f, t_end: f32, lo: vec3f, hi: vec3f) -> bool {
    let inv = 1.0 / select(rd, vec3f(1e-30), abs(rd) < vec3f(1e-30));   // (no 0 * inf)
    let a = (lo - ro) * inv;
    let b = (hi - ro) * inv;
    let near = max(max(min(a.x, b.x), min(a.y, b.y)), max(min(a.z, b.z), 0.0));
    return near <= min(min(max(a.x, b.x), max(a.y, b.y)), min(max(a.z, b.z), t_end));
}

// Whether this frame draws pixel gid: every pixel, but in a partial frame (a first sample after an edit
// whose field changed only inside the box params.dirty_lo..hi, the view as it was) only those whose first
// sample may differ from the one drawn before: the eye's ray meets the box before what it hit, or that
// point's segment to the light does. A ray that meets neither reads the same cells at every step of its
// march, normal, shadow and occlusion, so it would be drawn again exactly as it is.
fn redrawn(gid: vec2u) -> bool {
    if (!flag(FLAG_PARTIAL)) {
        return true;
    }
    let ray = pixel_ray(gid);
    let depth = textureLoad(depth_prev, vec2i(gid), 0).x;
    let t = min(depth, far());
    let grow = params.dirty_lo.w + 3e-4 * t;   // (the taps off the surface grow with the distance)
    let lo = params.dirty_lo.xyz - grow;
    let hi = params.dirty_hi.xyz + grow;
    if (meets_box(ray.ro, ray.rd, t + grow, lo, hi)) {
        return true;
    }
    if (depth >= far() || !flag(FLAG_SHADOWS)) {
        return false;
    }
    let p = ray.ro + ray.rd * depth;
    let to_l = params.light_pos.xyz - p;
    let dist = length(to_l);
    return meets_box(p, to_l / max(dist, 1e-30), dist, lo, hi);
}

// Every pixel, without the scene's code: the pixels that need none are stored here; a tile with any other
// is listed (by the first of its pixels to set its flag) for `render`, which draws the whole tile. So the
// interpreter, and the registers it holds, runs only where the scene is. (No workgroup barrier: on
// lavapipe two of them cost a quarter of this pass.)
@compute @workgroup_size(8, 8)
fn plain(@builtin(global_invocation_id) gid: vec3u, @builtin(workgroup_id) wg: vec3u) {
    if (gid.x < params.size.x && gid.y < params.size.y && redrawn(gid.xy) && !plain_pixel(gid.xy)) {
        if (atomicOr(&tiles[wg.y * tile_columns() + wg.x], 1u) == 0u) {
            let n = tile_count();
            let slot = atomicAdd(&tiles[n], 1u);
            atomicStore(&tiles[n + 4u + slot], wg.x | (wg.y << 16u));
            // the dispatch: the list's length, or every tile once the list is past its share (the largest
            // such value wins, and the final count says which render reads)
            let m = select(slot + 1u, n, walks_image(slot + 1u, n));
            atomicMax(&tiles[n + 1u], min(m, MAX_GROUPS));
            atomicMax(&tiles[n + 2u], (m - 1u) / MAX_GROUPS + 1u);
        }
    }
}

// Every pixel in one pass, for frames too short for the split to pay (copper.gpu.renderer decides by a
// race): each pixel that needs the scene draws it itself. No tile list, no second dispatch, no clear; the
// pixels `plain` would store are stored alike, the others as `render` draws them.
@compute @workgroup_size(8, 8)
fn fused(@builtin(global_invocation_id) gid: vec3u) {
    if (gid.x < params.size.x && gid.y < params.size.y && redrawn(gid.xy) && !plain_pixel(gid.xy)) {
        render_pixel(gid.xy);
    }
}

// The tiles `plain` listed, dispatched indirectly (or, to time a pipeline, every tile listed by hand): the
// list, or every tile in the image's order (walks_image)
@compute @workgroup_size(8, 8)
fn render(@builtin(workgroup_id) wg: vec3u, @builtin(local_invocation_id) lid: vec3u) {
    let n = tile_count();
    let i = wg.y * MAX_GROUPS + wg.x;
    let count = listed[n];
    var tile: u32;
    if (walks_image(count, n)) {
        if (i >= n || listed[i] == 0u) {
            return;
        }
        tile = (i % tile_columns()) | ((i / tile_columns()) << 16u);
    } else {
        if (i >= count) {
            return;
        }
        tile = listed[n + 4u + i];
    }
    let gid = vec2u(tile & 0xffffu, tile >> 16u) * TILE + lid.xy;
    // (a partial frame's listed tile is drawn whole: its pixels that plain did not redraw come out as they
    // were, to the bit, and the test would weigh on this kernel's registers)
    if (gid.x < params.size.x && gid.y < params.size.y) {
        render_pixel(gid);
    }
}

// The march's tolerance at distance t along the ray (size: the scene's): a step shorter is a hit, and the
// normal's taps are this far off the hit point
fn hit_tolerance(t: f32, size: f32) -> f32 {
    return 1e-4 * t + 1e-6 * size;
}

// Whether the march ends in a hit at t, the scene d away after `steps` steps: within the tolerance, or out of
// steps within the pixel's footprint of a surface (a plane seen edge on, whose steps shrink towards the
// horizon)
fn march_hits(d: f32, t: f32, steps: u32, t_end: f32, pixel_angle: f32, size: f32) -> bool {
    let spent = steps >= params.max_steps && d < pixel_angle * t && t + d <= t_end;
    return d < hit_tolerance(t, size) || spent;
}

// Whether the shadow march ends after `steps` steps
fn shadow_ends(sh: Shadow, steps: u32) -> bool {
    return sh.res < sh.dark || sh.t >= sh.t_max || steps >= SHADOW_STEPS;
}

// The distance an occlusion tap at q finds, the scene d away: the floor occludes too
fn occluder_distance(q: vec3f, d: f32) -> f32 {
    return select(d, min(d, abs(q.y - params.scale.w)), flag(FLAG_FLOOR));
}

// One sample of pixel gid, with the scene
fn render_pixel(gid: vec2u) {
    let ray = pixel_ray(gid);
    let ro = ray.ro;
    let rd = ray.rd;
    let pixel_angle = ray.pixel_angle;
    let size = params.box_hi.w;   // the scene's size (its box's diagonal), for tolerances

    let t_floor = floor_hit(ro, rd);
    let span = march_span(ray, t_floor);
    var t = span.x;
    let t_end = span.y;
    var hit = false;
    var on_floor = false;
    var phase = PHASE_MARCH;
    var steps = 0u;
    var p = ro;
    var n = vec3f(0.0);
    var h = 0.0;              // the normal's tap offset
    var sh = Shadow(ro, rd, 0.0, 0.0, 1.0, vec3f(0.0), vec3f(-1.0), 0.0);
    var occ = 0.0;            // the occlusion's sum
    var missed = t > t_end;
$$ if straight
    // (a scene unrolled in place of the interpreter: its distance is a few lines of straight code, so each
    // part marches in a loop of its own. The phases' one loop pays, at every step of every lane, for the
    // bookkeeping of all of them: a sphere's pixels took 2.4x the seed-compute mode's on an H200. The same
    // operations in the same order as the phases' loop below: the same bits.)
    if (!missed) {
        loop {
            let d = scene_distance(ro + rd * t);
            steps++;
            if (march_hits(d, t, steps, t_end, pixel_angle, size)) {
                t += d;
                hit = true;
                p = ro + rd * t;
                h = hit_tolerance(t, size);
                break;
            }
            t += d;
            if (t > t_end || steps >= params.max_steps) {
                missed = true;
                break;
            }
        }
    }
    if (missed && t_floor < far()) {
        t = t_floor;
        hit = true;
        on_floor = true;
        p = ro + rd * t;
        n = floor_normal(ro);
    } else if (hit && SHADE) {
        for (var i = 0u; i < 4u; i++) {
            n += tap(i) * scene_distance(p + tap(i) * h);
        }
        n = normalize(n);
    }
    if (hit && SHADE) {
        sh = begin_shadow(p, n, t, on_floor);
        steps = 0u;
        while (sh.t < sh.t_max) {
            shadow_step(&sh, scene_distance(sh.origin + sh.dir * sh.t));
            steps++;
            if (shadow_ends(sh, steps)) {
                break;
            }
        }
        if (takes_occlusion(p, on_floor)) {
            for (var i = 0u; i < AO_TAPS; i++) {
                let q = p + n * ao_tap(i);
                occ += max(ao_tap(i) - occluder_distance(q, scene_distance(q)), 0.0);
            }
        }
    }
$$ else
    loop {
        if (missed) {
            // the scene is not hit: the floor, if the ray meets it, with its shadow; else the sky
            missed = false;
            phase = PHASE_DONE;
            steps = 0u;
            if (t_floor < far()) {
                t = t_floor;
                hit = true;
                on_floor = true;
                p = ro + rd * t;
                n = floor_normal(ro);
                phase = select(PHASE_DONE, PHASE_SHADOW, SHADE);
            }
        }
        if (phase == PHASE_SHADOW && steps == 0u) {
            // entering the shadow phase (steps counts its steps from here)
            sh = begin_shadow(p, n, t, on_floor);
            if (sh.t >= sh.t_max) {
                phase = PHASE_AO;
            }
        }
        if (phase == PHASE_AO && steps == 0u && !takes_occlusion(p, on_floor)) {
            phase = PHASE_DONE;
        }
        if (phase == PHASE_DONE) {
            break;
        }
        var q: vec3f;
        if (phase == PHASE_MARCH) {
            q = ro + rd * t;
        } else if (phase < PHASE_SHADOW) {
            q = p + tap(phase - PHASE_NORMAL) * h;
        } else if (phase == PHASE_SHADOW) {
            q = sh.origin + sh.dir * sh.t;
        } else {
            q = p + n * ao_tap(steps);
        }
        var d = scene_distance(q);
        if (phase == PHASE_AO) {
            d = occluder_distance(q, d);
        }
        if (phase == PHASE_MARCH) {
            steps++;
            if (march_hits(d, t, steps, t_end, pixel_angle, size)) {
                t += d;  // one more step: the hit point lands on the surface to second order
                hit = true;
                p = ro + rd * t;
                h = hit_tolerance(t, size);
                phase = select(PHASE_DONE, PHASE_NORMAL, SHADE);
            } else {
                t += d;
                missed = t > t_end || steps >= params.max_steps;
            }
        } else if (phase < PHASE_SHADOW) {
            n += tap(phase - PHASE_NORMAL) * d;
            phase++;
            if (phase == PHASE_SHADOW) {
                n = normalize(n);
                steps = 0u;
            }
        } else if (phase == PHASE_SHADOW) {
            shadow_step(&sh, d);
            steps++;
            if (shadow_ends(sh, steps)) {
                phase = PHASE_AO;
                steps = 0u;
            }
        } else {
            let ht = ao_tap(steps);
            occ += max(ht - d, 0.0);
            steps++;
            if (steps >= AO_TAPS) {
                phase = PHASE_DONE;
            }
        }
    }
$$ endif
    let shadow = select(1.0, shadow_factor(sh.res), hit && wants_shadow(p, n));
    let ao = occlusion(occ);
    if (on_floor) {
        store_sample(gid, floor_lit(ray, t, n, shadow, ao), 0.0, t, FLOOR_ID);
    } else if (hit) {
        let s = scene_sample(p);
        let selected = select(0.0, 1.0, (s.flags & FLAG_SELECTED) != 0);
        store_sample(gid, lit(ray, p, n, srgb_to_linear(s.color), s.mat, shadow, ao), selected, t, s.id);
    } else {
        store_sample(gid, sky(rd.y), 0.0, 1e30, -1);   // the sky shows as its colours are set, past the tone curve
    }
}

// resolve (of frames with a selection only: the others resolve in render_pixel) reads the sum the frame's
// render wrote, bound as sum_prev

fn selected_at(x: i32, y: i32) -> bool {
    let c = clamp(vec2i(x, y), vec2i(0), vec2i(params.size) - 1);
    return (textureLoad(sum_prev, c, 0).y >> 31u) != 0u;
}

@compute @workgroup_size(8, 8)
fn resolve(@builtin(global_invocation_id) gid: vec3u) {
    if (gid.x >= params.size.x || gid.y >= params.size.y) {
        return;
    }
    let a = unpack_mean(textureLoad(sum_prev, vec2i(gid.xy), 0).xy);
    var color = a.rgb;
    if ((params.flags & FLAG_OUTLINE) != 0u) {
        // the outline: pixels within OUTLINE_PX of the border between the selection and the rest
        let x = i32(gid.x);
        let y = i32(gid.y);
        let mine = a.w > 0.5;
        var edge = false;
        for (var dy = -OUTLINE_PX; dy <= OUTLINE_PX; dy++) {
            for (var dx = -OUTLINE_PX; dx <= OUTLINE_PX; dx++) {
                if (dx * dx + dy * dy <= OUTLINE_PX * OUTLINE_PX + 1 && selected_at(x + dx, y + dy) != mine) {
                    edge = true;
                }
            }
        }
        if (edge) {
            color = OUTLINE;
        }
    }
    textureStore(out_color, vec2i(gid.xy), vec4f(linear_to_srgb(color), 1.0));
}
