// The header's part of a splice's shift (copper/gpu/incremental.py's Shift): the first runs of the world
// grid's cells first .. end rise by `add` (runs; a negative shift wraps around, as the CPU's sums do), so
// that an edit which adds or takes runs uploads the cells it touched rather than every header after them.

struct ShiftParams {
    first: u32,
    end: u32,
    add: u32,
    pad: u32,
}

@group(0) @binding(0) var<storage, read_write> words: array<u32>;
@group(0) @binding(1) var<uniform> shift: ShiftParams;

@compute @workgroup_size(256)
fn raise_first_runs(@builtin(global_invocation_id) gid: vec3u) {
    let c = shift.first + gid.x;
    if (c < shift.end) {
        words[4u * c] = words[4u * c] + shift.add;
    }
}
