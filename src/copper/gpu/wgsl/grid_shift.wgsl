// The GPU's part of a splice (copper/gpu/incremental.py's Renumber and Shift), so that an edit which adds or
// takes runs uploads the cells it touched rather than every run and header after them: the runs after a
// splice's place renumbered with the instructions (renumber_runs), and the first runs of the world grid's
// cells after the splice's raised by `add` (raise_first_runs; runs). A negative `add` wraps around, as the
// CPU's sums do.

struct ShiftParams {
    first: u32,
    end: u32,
    add: u32,
    past: u32,  // renumber_runs: a start from here on, an end beyond it, moves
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

// words first .. end are runs (a start, an end; first is a start); the dispatch is two-dimensional, since
// a large grid has more than 65535 workgroups of them
@compute @workgroup_size(256)
fn renumber_runs(@builtin(global_invocation_id) gid: vec3u, @builtin(num_workgroups) groups: vec3u) {
    let i = gid.x + gid.y * groups.x * 256u;
    let w = shift.first + i;
    if (w < shift.end && words[w] >= shift.past + (i & 1u)) {
        words[w] = words[w] + shift.add;
    }
}
