// The interpreter's loop (scene.wgsl includes it twice: SAMPLE=true and SAMPLE=false).
//
// The instructions' loop stops at the PUSH or the POP of a node with modifiers (FLAG_MODIFIED), and the
// loop around it (the one that takes a cell's runs) serves that event, then goes on. Lavapipe runs every
// branch of a loop body on every pass (with lanes masked off), even one that no lane takes, so there the
// modifiers' code costs a pass per run and event rather than one per instruction; pipelines for scenes
// without modifiers compile it out (MODIFIERS), and elsewhere scene_info.modified skips it.
$$ if SAMPLE
fn scene_sample(p: vec3f) -> Sample {
    if (UNIONS) {
        return union_sample(p);
    }
    var sp: i32 = 0;
    var acc = empty_sample();   // the top of the stack, kept unpacked
$$ else
fn scene_distance(p: vec3f) -> f32 {
    if (UNIONS) {
        return union_distance(p);
    }
    var sp: i32 = 0;
    var acc = FAR;   // the top of the stack, kept in a register
$$ endif
    var bound = FAR;
    var pt = p;   // the point the instructions see: a modified node's PUSH moves it, its POP puts it back
    var msp: i32 = 0;   // modified nodes open
    var event = 0u;   // the modified PUSH (1) or POP (2) at i, to serve
    var enter = NO_ENTER;   // the PUSH whose next pass starts now (the point goes in through its modifiers)
    let cell = grid_cell(p);
    var resume: u32 = 0u;   // a skipped PUSH's jump target: runs before it that it reaches into resume there
    var run = cell.run;
    var i = 0u;
    var end = 0u;   // where the current run ends
    let modifiers = MODIFIERS && scene_info.modified != 0u;
    loop {
        if (modifiers) {
            if (event == 1u) {   // a modified PUSH: open its level, save the point, send it through the modifiers
$$ if SAMPLE
                stack_slots[sp] = to_slot(acc);
                acc = empty_sample();
$$ else
                stack_d[sp] = acc;
                acc = FAR;
$$ endif
                sp = min(sp + 1, STACK - 1);
                let ms = clamp(msp, 0, MAX_NESTED - 1);
$$ if SAMPLE
                mod_slots[ms] = to_slot(empty_sample());
$$ else
                mod_d[ms] = FAR;
$$ endif
                mod_point[ms] = pt;
                mod_state[ms] = 0u;
                msp = ms + 1;
                enter = i;
                bound = FAR;
                i++;
            } else if (event == 2u) {   // its POP: the pass's value; the next copy, or the node's value folded in
                let ms = clamp(msp - 1, 0, MAX_NESTED - 1);
$$ if SAMPLE
                let r = mod_pass(i, ms, acc.d);
                var best = from_slot(mod_slots[ms]);
                if (r.x < best.d) {
                    best = acc;
                    best.d = r.x;
                    mod_slots[ms] = to_slot(best);
                }
$$ else
                let r = mod_pass(i, ms, acc);
                mod_d[ms] = min(mod_d[ms], r.x);
$$ endif
                pt = mod_point[ms];
                if (bitcast<u32>(r.y) != 0u) {
                    let push = u32(insts[i].code.w >> JUMP_SHIFT);
                    enter = push;
$$ if SAMPLE
                    acc = empty_sample();
$$ else
                    acc = FAR;
$$ endif
                    i = push + 1u;
                } else {
                    let code = insts[i].code;
                    msp = ms;
                    sp = max(sp - 1, 0);
$$ if SAMPLE
                    best.d = mod_final(i, ms, best.d);
                    acc = fold(from_slot(stack_slots[sp]), best, code.y, insts[i].color_k.w);
$$ else
                    acc = fold_distance(stack_d[sp], mod_final(i, ms, mod_d[ms]), code.y, insts[i].color_k.w);
$$ endif
                    i++;
                }
                bound = FAR;
            }
            if (enter != NO_ENTER) {   // the point for the pass that starts at the PUSH `enter`, at the top level
                pt = mod_enter(enter, msp - 1);
                enter = NO_ENTER;
            }
        }
        event = 0u;
        if (i >= end) {   // the next run of the cell
            if (run >= cell.end) {
                break;
            }
            let r = cell_run(run, resume);
            run++;
            i = r.x;
            end = r.y;
            bound = FAR;
        }
        loop {
            if (i >= end) {
                break;
            }
            let code = insts[i].code;
            let k = insts[i].color_k.w;
            if (HINTS && code.x == CODE_HINT) {
                bound = hint_bound(i, pt);
                i++;
                continue;
            }
            let is_push = code.x == CODE_PUSH;
            let is_pop = code.x == CODE_POP;
            // a POP folds the group's result (acc) into the one below it; a primitive folds itself into acc
$$ if SAMPLE
            let skipped = tested(code.x) && skip(i, code.y, k, pt, acc.d, bound);
$$ else
            let skipped = tested(code.x) && skip(i, code.y, k, pt, acc, bound);
$$ endif
            if (modifiers && (code.w & FLAG_MODIFIED) != 0 && (is_pop || !skipped)) {
                event = select(2u, 1u, is_push);
                break;
            }
$$ if SAMPLE
            var s1 = acc;
            var s2 = empty_sample();
            if (is_pop) {
                sp = max(sp - 1, 0);
                s1 = from_slot(stack_slots[sp]);
                s2 = acc;
            } else if (!is_push && !skipped) {
                s2 = Sample(inst_distance(i, code.x, pt), insts[i].color_k.rgb, material(i), code.z, code.w & FLAGS_MASK);
            }
            let folded = fold(s1, s2, code.y, k);
$$ else
            var d1 = acc;
            var d2 = FAR;
            if (is_pop) {
                sp = max(sp - 1, 0);
                d1 = stack_d[sp];
                d2 = acc;
            } else if (!is_push && !skipped) {
                d2 = inst_distance(i, code.x, pt);
            }
            let folded = fold_distance(d1, d2, code.y, k);
$$ endif
            if (!keeps_bound(code, k) || (is_push && !skipped)) {
                bound = FAR;
            }
            if (is_push) {
                if (skipped) {
                    i = u32(code.w >> JUMP_SHIFT);
                    resume = i;
                    continue;
                }
$$ if SAMPLE
                stack_slots[sp] = to_slot(acc);
                sp = min(sp + 1, STACK - 1);
                acc = empty_sample();
$$ else
                stack_d[sp] = acc;
                sp = min(sp + 1, STACK - 1);
                acc = FAR;
$$ endif
            } else if (!skipped) {
                acc = folded;
            }
            i++;
        }
    }
$$ if SAMPLE
    acc.d = min(acc.d, cell.cap);
    return acc;
$$ else
    return min(acc, cell.cap);
$$ endif
}
