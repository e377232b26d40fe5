//! Which slots a step may still read: a backward pass over the code. Jumps
//! go forward, so one pass gives the exact answer for a given set of slots
//! live at the end of the step.

use super::op::Op;
use super::Chunk;

/// The slots each op reads and writes.
pub fn reads_writes(op: &Op) -> (Vec<u16>, Vec<u16>) {
    match *op {
        Op::SwitchState { reg, timer, .. } => (vec![], vec![reg, timer]),
        Op::Tick { timer } => (vec![timer], vec![timer]),
        _ => {
            let dst = op.dst();
            let reads = op.slots().into_iter().filter(|s| Some(*s) != dst).collect();
            (reads, dst.into_iter().collect())
        }
    }
}

/// `live[pc][slot]`: the value the slot holds just before op `pc` may be
/// read later in the step, or at its end when `at_exit[slot]`;
/// `live[code.len()]` is `at_exit`.
pub fn live_before(chunk: &Chunk, at_exit: &[bool]) -> Vec<Vec<bool>> {
    let code = &chunk.code;
    let mut live = vec![at_exit.to_vec(); code.len() + 1];
    for pc in (0..code.len()).rev() {
        let op = &code[pc];
        let mut l = match *op {
            Op::Jump { to } => live[to as usize].clone(),
            _ => live[pc + 1].clone(),
        };
        if let Some(to) = op.jump_target().filter(|_| !matches!(op, Op::Jump { .. })) {
            for (x, y) in l.iter_mut().zip(&live[to as usize]) {
                *x |= *y;
            }
        }
        let (reads, writes) = reads_writes(op);
        for w in writes {
            l[usize::from(w)] = false;
        }
        for r in reads {
            l[usize::from(r)] = true;
        }
        live[pc] = l;
    }
    live
}
