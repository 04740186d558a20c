// Modifiers: the twin of copper/sdf/modifiers.py, on the records of copper/gpu/modifier_records.py.
// A node's modifiers map the point on the way in (mod_in, outermost first) and the distance on the way
// out (mod_out, innermost first), in the node's own frame and units. A repetition evaluates the copies
// near the point, one per pass of the interpreter over the node's instructions; `state` holds each
// repetition's copy counter (COUNTER_BITS each, the innermost lowest), and counts like an odometer.
//
// Each of the two is one loop, and nothing here loops inside it: on lavapipe (Mesa 22.3) a second loop
// in the interpreter's loop body ended that loop early for some lanes, so the way in keeps what the way
// out needs (way_vals, way_totals at the node's nesting level) instead of the way out running it again.

{{ modifier_constants }}

const BIG: f32 = 1e18;   // "no bound": squared, still finite in f32

// The modifier kinds a pipeline draws (bit `code` for each; copper.gpu.modifier_records.kinds_mask): the
// kinds pipeline sets its scene's, and the compiler drops the others' code, which a driver that runs
// every branch with lanes masked off (lavapipe) would otherwise run at every pass. All elsewhere.
override MOD_KINDS: u32 = 0xffffffffu;

fn drawn(code: u32) -> bool {
    return (MOD_KINDS & (1u << code)) != 0u;
}

// What the way in leaves for the way out, one value a modifier (a twist's or bend's Lipschitz bound, a
// repetition's bound of the copies it left out), and each repetition's number of copies at the point,
// per open modified node (MAX_MODIFIERS from its level times MAX_MODIFIERS on).
var<private> way_vals: array<f32, MAX_NESTED * i32(MAX_MODIFIERS)>;
var<private> way_totals: array<u32, MAX_NESTED * i32(MAX_MODIFIERS)>;

fn mod_word(rec: u32, m: u32, j: u32) -> vec4f {
    return mods[rec + MOD_HEADER + MOD_WORDS * m + j];
}

// p turned by `angle` radians about axis 0, 1, 2 (x, y, z), right-handed (copper.sdf.modifiers.turn)
fn turn(q: vec3f, axis: u32, angle: f32) -> vec3f {
    let c = cos(angle);
    let s = sin(angle);
    if (axis == 0u) {
        return vec3f(q.x, q.y * c - q.z * s, q.y * s + q.z * c);
    }
    if (axis == 1u) {
        return vec3f(q.z * s + q.x * c, q.y, q.z * c - q.x * s);
    }
    return vec3f(q.x * c - q.y * s, q.x * s + q.y * c, q.z);
}

// the point's (u, v) in the plane across the axis, so that u -> v is a positive turn
fn across(q: vec3f, axis: u32) -> vec2f {
    if (axis == 0u) {
        return q.yz;
    }
    if (axis == 1u) {
        return q.zx;
    }
    return q.xy;
}

fn smooth_abs(x: f32, k: f32) -> f32 {
    if (k <= 0.0 || abs(x) >= 0.5 * k) {
        return abs(x);
    }
    return x * x / k + 0.25 * k;
}

fn shear_norm(c: f32) -> f32 {
    return 0.5 * (c + sqrt(c * c + 4.0));
}

fn wrap(a: f32) -> f32 {
    let t = 6.28318530718;
    return a + 3.14159265359 - t * floor((a + 3.14159265359) / t) - 3.14159265359;
}

// A grid's copies at q: its point in copy `offset`'s frame, the bound of those left out, how many it evaluates.
struct Copies {
    q: vec3f,
    bound: f32,
    total: u32,
}

struct Axis {
    first: f32,
    span: f32,
    gap: f32,
    near: f32,
}

// copper.sdf.modifiers.grid_margin: how far outside its box a copy is evaluated along an axis
fn grid_margin(s: f32, lo: f32, hi: f32) -> f32 {
    let e = MARGIN * s;
    let clear = 0.5 * (s - (hi - lo));
    return select(e, min(e, clear), clear >= MARGIN_MIN * s);
}

// One axis of a grid: the first copy evaluated, how many, how far the nearest left out lies, and how far
// the nearest copy's box (the grid's hull, for one copy).
fn grid_axis(c: f32, s: f32, x: f32, lo: f32, hi: f32) -> Axis {
    if (c <= 1.0) {
        return Axis(0.0, 1.0, BIG, max(max(lo - x, x - hi), 0.0));
    }
    let half = (c - 1.0) * 0.5;
    let e = grid_margin(s, lo, hi);
    let centre = 0.5 * (lo + hi);
    let nearest = clamp(floor((x - centre) / s + half + 0.5), 0.0, c - 1.0);
    let near = max(abs(x - (nearest - half) * s - centre) - 0.5 * (hi - lo), 0.0);
    let j_lo = ceil((x - hi - e) / s + half);
    let j_hi = floor((x - lo + e) / s + half);
    var w0 = max(min(j_lo, nearest), 0.0);
    var w1 = min(max(j_hi, nearest), c - 1.0);
    w0 = max(w0, min(nearest - 1.0, w1 - (GRID_WINDOW - 1.0)));
    w1 = min(w1, w0 + (GRID_WINDOW - 1.0));
    var gap = BIG;
    if (w0 >= 1.0) {
        gap = x - ((w0 - 1.0 - half) * s + hi);
    }
    if (w1 <= c - 2.0) {
        gap = min(gap, ((w1 + 1.0 - half) * s + lo) - x);
    }
    return Axis(w0, w1 - w0 + 1.0, max(gap, 0.0), near);
}

fn grid_in(rec: u32, m: u32, q: vec3f, offset: u32) -> Copies {
    let count = mod_word(rec, m, 0u).yzw;
    let spacing = mod_word(rec, m, 1u).xyz;
    let lo = mod_word(rec, m, 2u).xyz;
    let hi = mod_word(rec, m, 3u).xyz;
    let half = (count - 1.0) * 0.5;
    let ax = grid_axis(count.x, spacing.x, q.x, lo.x, hi.x);
    let ay = grid_axis(count.y, spacing.y, q.y, lo.y, hi.y);
    let az = grid_axis(count.z, spacing.z, q.z, lo.z, hi.z);
    let first = vec3f(ax.first, ay.first, az.first);
    let span = vec3f(ax.span, ay.span, az.span);
    let out_gap = vec3f(ax.gap, ay.gap, az.gap);
    // a copy left out along one axis lies out_gap away along it, and at least `near` along the others
    let near = vec3f(ax.near, ay.near, az.near);
    let h2 = near * near;
    let g2 = out_gap * out_gap;
    let bound = sqrt(min(min(g2.x + h2.y + h2.z, h2.x + g2.y + h2.z), h2.x + h2.y + g2.z));
    let n = vec3u(span);
    let o = vec3u(offset % n.x, (offset / n.x) % n.y, offset / (n.x * n.y));
    let j = first + vec3f(o);
    return Copies(q - (j - half) * spacing, bound, n.x * n.y * n.z);
}

fn polar_in(rec: u32, m: u32, q: vec3f, offset: u32) -> Copies {
    let w0_ = mod_word(rec, m, 0u);
    let lay = mod_word(rec, m, 1u);
    let c = mod_word(rec, m, 2u);
    let lo = c.xyz;
    let hi = mod_word(rec, m, 3u).xyz;
    let n = w0_.y;
    let axis = u32(w0_.z);
    let full = w0_.w > 0.5;
    if (n <= 1.0) {
        return Copies(q, BIG, 1u);
    }
    let alpha = 6.28318530718 / n;
    let rmin = lay.x;
    let rmax = lay.y;
    let d_lo = lay.w;
    let d_hi = c.w;
    let uv = across(q, axis);
    let rho = length(uv);
    let delta = wrap(atan2(uv.y, uv.x) - lay.z);
    let nearest = floor(delta / alpha + 0.5);
    var w0: f32;
    var w1: f32;
    if (full) {
        w0 = nearest - floor(n / 2.0);
        w1 = w0 + n - 1.0;
    } else {
        let margin = MARGIN * alpha;
        w0 = min(ceil((delta - d_hi - margin) / alpha), nearest);
        w1 = max(floor((delta - d_lo + margin) / alpha), nearest);
        w1 = min(w1, w0 + n - 1.0);
    }
    w0 = max(w0, min(nearest - (POLAR_WINDOW / 2.0 - 1.0), w1 - (POLAR_WINDOW - 1.0)));
    w1 = min(w1, w0 + (POLAR_WINDOW - 1.0));
    let span = w1 - w0 + 1.0;
    var gap = 0.0;
    if (!full) {
        gap = min(d_lo + (w1 + 1.0) * alpha - delta, delta - (d_hi + (w0 - 1.0) * alpha));
    }
    gap = clamp(gap, 0.0, 1.57079632679);
    let inplane = max(max(rho * sin(gap), rmin - rho), max(rho - rmax, 0.0));
    let along = q[axis];
    let axial = max(max(lo[axis] - along, along - hi[axis]), 0.0);
    var bound = sqrt(inplane * inplane + axial * axial);
    if (span >= n) {
        bound = BIG;
    }
    let j = w0 + f32(min(offset, u32(span) - 1u));
    return Copies(turn(q, axis, -j * alpha), bound, u32(span));
}

// The way in: the point (the node's own frame) through the modifiers, outermost first, for the copies
// that `state` counts; what the way out needs goes into way_vals and way_totals from `base` on.
fn mod_in(rec: u32, q_in: vec3f, state: u32, base: u32) -> vec3f {
    var q = q_in;
    let n = u32(mods[rec].x);
    for (var i = 0u; i < n; i++) {
        let m = n - 1u - i;
        let a = mod_word(rec, m, 0u);
        let code = u32(a.x);
        var val = BIG;
        var total = 1u;
        if (drawn(MOD_ELONGATE) && code == MOD_ELONGATE) {
            q = q - clamp(q, -a.yzw, a.yzw);
        } else if (drawn(MOD_MIRROR) && code == MOD_MIRROR) {
            let mask = u32(a.y);
            if ((mask & 1u) != 0u) {
                q.x = smooth_abs(q.x, a.z);
            }
            if ((mask & 2u) != 0u) {
                q.y = smooth_abs(q.y, a.z);
            }
            if ((mask & 4u) != 0u) {
                q.z = smooth_abs(q.z, a.z);
            }
        } else if (drawn(MOD_TWIST) && code == MOD_TWIST) {
            let axis = u32(a.z);
            let rho = length(across(q, axis));
            val = shear_norm(abs(a.y) * max(rho, a.w));
            q = turn(q, axis, -a.y * q[axis]);
        } else if (drawn(MOD_BEND) && code == MOD_BEND) {
            let axis = u32(a.z);
            let rho = length(across(q, axis));
            val = 1.0 + abs(a.y) * max(rho, mod_word(rec, m, 1u).x);
            q = turn(q, axis, -a.y * q[u32(a.w)]);
        } else if ((drawn(MOD_REPEAT) && code == MOD_REPEAT) || (drawn(MOD_POLAR) && code == MOD_POLAR)) {
            let shift = u32(mod_word(rec, m, 3u).w);
            let offset = (state >> shift) & ((1u << COUNTER_BITS) - 1u);
            var c: Copies;
            if (!drawn(MOD_POLAR) || code == MOD_REPEAT) {
                c = grid_in(rec, m, q, offset);
            } else {
                c = polar_in(rec, m, q, offset);
            }
            q = c.q;
            val = c.bound;
            total = c.total;
        }
        way_vals[base + m] = val;
        way_totals[base + m] = total;
    }
    return q;
}

// The way out: the unmodified shape's distance d (local units) through the modifiers, innermost first,
// with what the way in left from `base` on; and the odometer's next state after `state` (the innermost
// repetition counts fastest), or 0 once the outermost has wrapped around: every copy has been evaluated.
fn mod_out(rec: u32, d_in: f32, state: u32, base: u32) -> vec2f {
    var d = d_in;
    let n = u32(mods[rec].x);
    let field = (1u << COUNTER_BITS) - 1u;
    var s = state;
    var carry = true;
    for (var m = 0u; m < n; m++) {
        let a = mod_word(rec, m, 0u);
        let code = u32(a.x);
        let val = way_vals[base + m];
        if (drawn(MOD_ROUND) && code == MOD_ROUND) {
            d = d - a.y;
        } else if (drawn(MOD_SHELL) && code == MOD_SHELL) {
            d = abs(d) - a.y;
        } else if ((drawn(MOD_TWIST) && code == MOD_TWIST) || (drawn(MOD_BEND) && code == MOD_BEND)) {
            d = d / val;
        } else if ((drawn(MOD_REPEAT) && code == MOD_REPEAT) || (drawn(MOD_POLAR) && code == MOD_POLAR)) {
            d = min(d, val);
            if (carry) {
                let shift = u32(mod_word(rec, m, 3u).w);
                let o = ((s >> shift) & field) + 1u;
                s = s & ~(field << shift);
                if (o < way_totals[base + m]) {
                    s = s | (o << shift);
                    carry = false;
                }
            }
        }
    }
    return vec2f(d, bitcast<f32>(select(s, 0u, carry)));
}

// Outside the node's modified box the value is at least the distance to it (the culling invariant).
fn mod_clamp(rec: u32, q: vec3f, d: f32) -> f32 {
    let e = max(abs(q - mods[rec + 1u].xyz) - mods[rec + 2u].xyz, vec3f(0.0));
    let outside = length(e);
    return select(d, max(d, outside), outside > 0.0);
}
