// The GPU's part of a splice inside the root's list (copper/gpu/incremental.py's Renumber), so that an edit
// which puts instructions in or takes them out uploads the cells it listed again rather than every run
// after its place: the runs after the place renumbered with the instructions. A negative `add` wraps
// around, as the CPU's sums do.

struct RenumberParams {
    first: u32,
    end: u32,
    add: u32,
    past: u32,  // a start from here on, an end beyond it, moves
}

@group(0) @binding(0) var<storage, read_write> words: array<u32>;
@group(0) @binding(1) var<uniform> renumber: RenumberParams;

// words first .. end are runs (a start, an end; first is a start); the dispatch is two-dimensional, since
// a large grid has more than 65535 workgroups of them
@compute @workgroup_size(256)
fn renumber_runs(@builtin(global_invocation_id) gid: vec3u, @builtin(num_workgroups) groups: vec3u) {
    let i = gid.x + gid.y * groups.x * 256u;
    let w = renumber.first + i;
    if (w < renumber.end && words[w] >= renumber.past + (i & 1u)) {
        words[w] = words[w] + renumber.add;
    }
}
