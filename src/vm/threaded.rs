//! The interpreter's execution form: the verified chunk translated once into
//! threaded code. Each instruction carries the address of its handler, and
//! each handler ends by calling the next instruction's handler in tail
//! position (compiled to a jump). A `match` in a loop dispatches every
//! instruction from one indirect jump, which the CPU predicts poorly when
//! ~100 different instructions pass through it each step; here every
//! handler has its own dispatch, so the jump from, say, a comparison to
//! the `And` after it is predicted from that pair's history.
//!
//! The bytecode stays the artefact that is verified, disassembled and
//! snapshotted; this form is built from it after `verify` and computes the
//! same IEEE operations in the same order (`tests/it/vm_vs_ir.rs`).
//!
//! Two fusions make fewer, shorter links (see [`plan`]): a comparison with
//! the conditional jump that tests it, and a chain of `&&` (or `||`)
//! gathered into one instruction.

use crate::bytecode::liveness::{live_before, reads_writes};
use crate::bytecode::op::Op;
use crate::bytecode::Chunk;
use crate::lower::ir::{SlotKind, Table};
use crate::sema::ops;

/// `(instruction, slot file, table pool, depth left) -> where to resume`:
/// a handler continues by calling the next handler in tail position
/// while `depth left` > 0, else returns the next instruction to the loop
/// in `run` (null after the last), so the stack stays bounded even where
/// the compiler does not turn the tail calls into jumps (debug builds).
type Handler = unsafe fn(*const Ins, *mut f64, *const Table, u32) -> *const Ins;

/// Instructions run by tail calls before the loop in `run` takes over again.
const DEPTH: u32 = 64;

/// One instruction: its handler and operands (slots, or a state number
/// where the handler says so); `k` is a forward jump distance or a table
/// index.
#[derive(Clone, Copy)]
struct Ins {
    f: Handler,
    dst: u16,
    a: u16,
    b: u16,
    c: u16,
    e: u16,
    k: u32,
}

/// What becomes of each bytecode op in the threaded form.
#[derive(Clone, Debug, PartialEq)]
enum Plan {
    /// One instruction, as it is.
    Keep,
    /// A comparison run together with the jump after it (which is `Skip`).
    CompareAndJump,
    /// An `&&` or `||` that also computes the ones feeding it (which are
    /// `Skip`): the result over all these operands at once.
    Many(Vec<u16>),
    /// Computed by another instruction.
    Skip,
}

pub(super) struct Threaded {
    code: Vec<Ins>,
}

impl Threaded {
    /// Translates a chunk that `verify` accepted.
    pub(super) fn new(chunk: &Chunk) -> Threaded {
        let code = &chunk.code;
        let plan = plan(chunk);
        // Old pc → new index (the ops another instruction computes shrink the code).
        let mut at = vec![0u32; code.len() + 1];
        let mut n = 0u32;
        for (pc, p) in plan.iter().enumerate() {
            at[pc] = n;
            n += u32::from(*p != Plan::Skip);
        }
        at[code.len()] = n;
        let mut out = Vec::with_capacity(n as usize + 1);
        for (pc, p) in plan.iter().enumerate() {
            let here = at[pc];
            let dist = |to: u32| at[to as usize] - here;
            let ins = match (p, code[pc]) {
                (Plan::Skip, _) => continue,
                (Plan::CompareAndJump, cmp) => {
                    let Op::JumpIfFalse { to, .. } = code[pc + 1] else {
                        unreachable!("plan() pairs a comparison with its jump")
                    };
                    let (f, a, b): (Handler, u16, u16) = match cmp {
                        Op::Lt { a, b, .. } => (jump_unless_lt, a, b),
                        Op::Le { a, b, .. } => (jump_unless_le, a, b),
                        Op::Gt { a, b, .. } => (jump_unless_gt, a, b),
                        Op::Ge { a, b, .. } => (jump_unless_ge, a, b),
                        Op::Eq { a, b, .. } => (jump_unless_eq, a, b),
                        Op::Ne { a, b, .. } => (jump_unless_ne, a, b),
                        _ => unreachable!("plan() pairs only comparisons"),
                    };
                    ins(f, 0, [a, b, 0, 0], dist(to))
                }
                (Plan::Many(xs), op) => {
                    let or = matches!(op, Op::Or { .. });
                    let (f, xs): (Handler, [u16; 4]) = match (or, xs.as_slice()) {
                        (false, &[a, b, c]) => (and3, [a, b, c, 0]),
                        (false, &[a, b, c, e]) => (and4, [a, b, c, e]),
                        (true, &[a, b, c]) => (or3, [a, b, c, 0]),
                        (true, &[a, b, c, e]) => (or4, [a, b, c, e]),
                        _ => unreachable!("plan() gathers 3 or 4 operands"),
                    };
                    ins(f, op.dst().unwrap_or(0), xs, 0)
                }
                (Plan::Keep, op) => match op {
                    Op::Copy { dst, src } => ins(copy, dst, [src, 0, 0, 0], 0),
                    Op::Add { dst, a, b } => ins(add, dst, [a, b, 0, 0], 0),
                    Op::Sub { dst, a, b } => ins(sub, dst, [a, b, 0, 0], 0),
                    Op::Mul { dst, a, b } => ins(mul, dst, [a, b, 0, 0], 0),
                    Op::Div { dst, a, b } => ins(div, dst, [a, b, 0, 0], 0),
                    Op::Neg { dst, a } => ins(neg, dst, [a, 0, 0, 0], 0),
                    Op::Not { dst, a } => ins(not, dst, [a, 0, 0, 0], 0),
                    Op::Abs { dst, a } => ins(abs, dst, [a, 0, 0, 0], 0),
                    Op::Min { dst, a, b } => ins(min, dst, [a, b, 0, 0], 0),
                    Op::Max { dst, a, b } => ins(max, dst, [a, b, 0, 0], 0),
                    Op::Lt { dst, a, b } => ins(lt, dst, [a, b, 0, 0], 0),
                    Op::Le { dst, a, b } => ins(le, dst, [a, b, 0, 0], 0),
                    Op::Gt { dst, a, b } => ins(gt, dst, [a, b, 0, 0], 0),
                    Op::Ge { dst, a, b } => ins(ge, dst, [a, b, 0, 0], 0),
                    Op::Eq { dst, a, b } => ins(eq, dst, [a, b, 0, 0], 0),
                    Op::Ne { dst, a, b } => ins(ne, dst, [a, b, 0, 0], 0),
                    Op::And { dst, a, b } => ins(and, dst, [a, b, 0, 0], 0),
                    Op::Or { dst, a, b } => ins(or, dst, [a, b, 0, 0], 0),
                    Op::Select { dst, c, a, b } => ins(select, dst, [a, b, c, 0], 0),
                    Op::Lookup1D { dst, t, x } => ins(lookup1, dst, [x, 0, 0, 0], u32::from(t)),
                    Op::Lookup2D { dst, t, x, y } => ins(lookup2, dst, [x, y, 0, 0], u32::from(t)),
                    Op::Jump { to } => ins(jump, 0, [0; 4], dist(to)),
                    Op::JumpIfFalse { c, to } => ins(jump_if_false, 0, [c, 0, 0, 0], dist(to)),
                    Op::JumpIfNotState { reg, state, to } => ins(jump_if_not_state, 0, [reg, state, 0, 0], dist(to)),
                    Op::SwitchState { reg, timer, state } => ins(switch_state, 0, [reg, timer, state, 0], 0),
                    Op::Tick { timer } => ins(tick, timer, [timer, 0, 0, 0], 0),
                },
            };
            out.push(ins);
        }
        out.push(ins(halt, 0, [0; 4], 0));
        Threaded { code: out }
    }

    /// Runs one step over the slot file.
    ///
    /// SAFETY: `slots` holds the chunk's `n_slots()` values and `tables` is
    /// the chunk's table pool; the chunk passed `verify` (every slot index
    /// in range, every table shaped as its lookups read it, every jump
    /// forward and within the code, which ends in `halt`).
    #[inline]
    pub(super) unsafe fn run(&self, slots: *mut f64, tables: *const Table) {
        let mut p = self.code.as_ptr();
        while !p.is_null() {
            p = unsafe { ((*p).f)(p, slots, tables, DEPTH) };
        }
    }
}

fn ins(f: Handler, dst: u16, [a, b, c, e]: [u16; 4], k: u32) -> Ins {
    Ins { f, dst, a, b, c, e, k }
}

/// Most operands an `&&` / `||` instruction takes.
const MANY: usize = 4;

/// Which ops run together (see [`Plan`]). Both fusions leave out the write
/// of a temporary that nothing else reads, so they are made only where that
/// holds on every path:
/// - a comparison and the conditional jump right after it that tests its
///   temporary, when the temporary is dead on both paths out of the jump
///   and nothing jumps to the jump itself (that path would skip the
///   comparison);
/// - an `&&` (`||`) whose operand is the temporary of an earlier `&&`
///   (`||`), in straight-line code (no jump and no jump target from the
///   earlier op to this one), when nothing in between reads that temporary
///   or writes the earlier op's operands, and the temporary is dead after
///   this op. `a && b && c` is evaluated as one conjunction instead of a
///   chain of two, each link of which would wait for the one before it.
fn plan(chunk: &Chunk) -> Vec<Plan> {
    let code = &chunk.code;
    let live = liveness(chunk);
    let mut targets = vec![false; code.len() + 1];
    for op in code {
        if let Some(to) = op.jump_target() {
            targets[to as usize] = true;
        }
    }
    let temp = |x: u16| chunk.slot_kinds[usize::from(x)] == SlotKind::Temp;
    let mut plan = vec![Plan::Keep; code.len()];
    for pc in 0..code.len() {
        if plan[pc] != Plan::Keep {
            continue;
        }
        match code[pc] {
            Op::Lt { dst, .. }
            | Op::Le { dst, .. }
            | Op::Gt { dst, .. }
            | Op::Ge { dst, .. }
            | Op::Eq { dst, .. }
            | Op::Ne { dst, .. } => {
                if let Some(&Op::JumpIfFalse { c, to }) = code.get(pc + 1) {
                    let d = usize::from(dst);
                    if c == dst && temp(dst) && !targets[pc + 1] && !live[pc + 2][d] && !live[to as usize][d] {
                        plan[pc] = Plan::CompareAndJump;
                        plan[pc + 1] = Plan::Skip;
                    }
                }
            }
            Op::And { a, b, .. } | Op::Or { a, b, .. } => {
                let or = matches!(code[pc], Op::Or { .. });
                let mut xs = vec![a, b];
                'grow: loop {
                    for i in 0..xs.len() {
                        let x = xs[i];
                        if !temp(x) || live[pc + 1][usize::from(x)] || xs.iter().filter(|&&y| y == x).count() > 1 {
                            continue;
                        }
                        let Some(l) = writer_in_line(code, &targets, pc, x) else {
                            continue;
                        };
                        let same = match code[l] {
                            Op::And { .. } => !or,
                            Op::Or { .. } => or,
                            _ => false,
                        };
                        let theirs = match &plan[l] {
                            Plan::Keep => match code[l] {
                                Op::And { a, b, .. } | Op::Or { a, b, .. } => vec![a, b],
                                _ => continue,
                            },
                            Plan::Many(ys) => ys.clone(),
                            _ => continue,
                        };
                        let between = &code[l + 1..pc];
                        let untouched = between.iter().all(|op| {
                            let (reads, writes) = reads_writes(op);
                            !reads.contains(&x) && !writes.iter().any(|w| theirs.contains(w))
                        });
                        if same && untouched && xs.len() - 1 + theirs.len() <= MANY {
                            xs.splice(i..=i, theirs);
                            plan[l] = Plan::Skip;
                            continue 'grow;
                        }
                    }
                    break;
                }
                if xs.len() > 2 {
                    plan[pc] = Plan::Many(xs);
                }
            }
            _ => {}
        }
    }
    plan
}

/// The op before `pc` that last wrote `x`, if the code from it to `pc` is
/// straight-line: no jump among them and no jump target after it.
fn writer_in_line(code: &[Op], targets: &[bool], pc: usize, x: u16) -> Option<usize> {
    for l in (0..pc).rev() {
        if targets[l + 1] || code[l].jump_target().is_some() {
            return None;
        }
        if reads_writes(&code[l]).1.contains(&x) {
            return Some(l);
        }
    }
    None
}

/// Liveness of every slot before each op, with everything but the
/// temporaries live at the end of the step, and a temporary too if a step
/// could read it before writing it (none does; the fixed point makes sure).
fn liveness(chunk: &Chunk) -> Vec<Vec<bool>> {
    let temp: Vec<bool> = chunk.slot_kinds.iter().map(|k| *k == SlotKind::Temp).collect();
    let mut exit: Vec<bool> = temp.iter().map(|t| !t).collect();
    loop {
        let live = live_before(chunk, &exit);
        let next: Vec<bool> = exit.iter().zip(&live[0]).map(|(e, l)| *e || *l).collect();
        if next == exit {
            return live;
        }
        exit = next;
    }
}

// --- handlers ---------------------------------------------------------
//
// SAFETY (all handlers): `Threaded::run`'s contract; each handler reads its
// own instruction, indexes the slot file only with operands `verify`
// checked, and continues at an instruction inside the code (the one after
// it, or a forward jump target, at worst the final `halt`).

macro_rules! next {
    ($n:expr, $s:ident, $t:ident, $d:ident) => {{
        let n = $n;
        if $d == 0 {
            n
        } else {
            ((*n).f)(n, $s, $t, $d - 1)
        }
    }};
}

macro_rules! go {
    ($i:ident, $s:ident, $t:ident, $d:ident) => {
        next!($i.add(1), $s, $t, $d)
    };
}

macro_rules! binary {
    ($($name:ident => |$x:ident, $y:ident| $e:expr;)*) => {$(
        unsafe fn $name(i: *const Ins, s: *mut f64, t: *const Table, d: u32) -> *const Ins {
            unsafe {
                let o = &*i;
                let ($x, $y) = (*s.add(o.a as usize), *s.add(o.b as usize));
                *s.add(o.dst as usize) = $e;
                go!(i, s, t, d)
            }
        }
    )*};
}

macro_rules! unary {
    ($($name:ident => |$x:ident| $e:expr;)*) => {$(
        unsafe fn $name(i: *const Ins, s: *mut f64, t: *const Table, d: u32) -> *const Ins {
            unsafe {
                let o = &*i;
                let $x = *s.add(o.a as usize);
                *s.add(o.dst as usize) = $e;
                go!(i, s, t, d)
            }
        }
    )*};
}

macro_rules! fall_through_if {
    ($($name:ident => |$o:ident, $s:ident| $e:expr;)*) => {$(
        unsafe fn $name(i: *const Ins, s: *mut f64, t: *const Table, d: u32) -> *const Ins {
            unsafe {
                let ($o, $s) = (&*i, s);
                let n = if $e { i.add(1) } else { i.add($o.k as usize) };
                next!(n, s, t, d)
            }
        }
    )*};
}

/// The value in slot `x`.
#[inline(always)]
unsafe fn at(s: *mut f64, x: u16) -> f64 {
    unsafe { *s.add(usize::from(x)) }
}

#[inline(always)]
fn truth(x: f64) -> bool {
    x != 0.0
}

/// 1.0 or 0.0, as `ops::b2f`, written as a select so that a flag from a
/// float comparison stays in the vector unit (compare mask AND 1.0): a
/// chain of `&&` and `||` is the critical path of a step, and the trip
/// through an integer register and back costs several cycles per link.
#[inline(always)]
fn flag(b: bool) -> f64 {
    if b {
        1.0
    } else {
        0.0
    }
}

binary! {
    add => |x, y| x + y;
    sub => |x, y| x - y;
    mul => |x, y| x * y;
    div => |x, y| x / y;
    min => |x, y| ops::min(x, y);
    max => |x, y| ops::max(x, y);
    lt => |x, y| flag(x < y);
    le => |x, y| flag(x <= y);
    gt => |x, y| flag(x > y);
    ge => |x, y| flag(x >= y);
    eq => |x, y| flag(x == y);
    ne => |x, y| flag(x != y);
    and => |x, y| flag(truth(x) & truth(y));
    or => |x, y| flag(truth(x) | truth(y));
}

macro_rules! many {
    ($($name:ident => |$w:ident, $o:ident| $e:expr;)*) => {$(
        unsafe fn $name(i: *const Ins, s: *mut f64, t: *const Table, d: u32) -> *const Ins {
            unsafe {
                let $o = &*i;
                let $w = |x: u16| truth(*s.add(x as usize));
                *s.add($o.dst as usize) = flag($e);
                go!(i, s, t, d)
            }
        }
    )*};
}

many! {
    and3 => |w, o| w(o.a) & w(o.b) & w(o.c);
    and4 => |w, o| (w(o.a) & w(o.b)) & (w(o.c) & w(o.e));
    or3 => |w, o| w(o.a) | w(o.b) | w(o.c);
    or4 => |w, o| (w(o.a) | w(o.b)) | (w(o.c) | w(o.e));
}

unary! {
    copy => |x| x;
    neg => |x| -x;
    not => |x| flag(x == 0.0);
    abs => |x| x.abs();
    tick => |x| x + 1.0;
}

// The conditional jumps fall through where the bytecode's would, and jump
// otherwise (NaN included): `JumpIfFalse` on s[a] == 0, `JumpIfNotState` on
// s[a] != state, and a comparison fused with the `JumpIfFalse` on its flag.
fall_through_if! {
    jump_if_false => |o, s| at(s, o.a) != 0.0;
    jump_if_not_state => |o, s| at(s, o.a) == f64::from(o.b);
    jump_unless_lt => |o, s| at(s, o.a) < at(s, o.b);
    jump_unless_le => |o, s| at(s, o.a) <= at(s, o.b);
    jump_unless_gt => |o, s| at(s, o.a) > at(s, o.b);
    jump_unless_ge => |o, s| at(s, o.a) >= at(s, o.b);
    jump_unless_eq => |o, s| at(s, o.a) == at(s, o.b);
    jump_unless_ne => |o, s| at(s, o.a) != at(s, o.b);
}

unsafe fn select(i: *const Ins, s: *mut f64, t: *const Table, d: u32) -> *const Ins {
    unsafe {
        let o = &*i;
        let m = if truth(*s.add(o.c as usize)) { u64::MAX } else { 0 };
        let (x, y) = ((*s.add(o.a as usize)).to_bits(), (*s.add(o.b as usize)).to_bits());
        *s.add(o.dst as usize) = f64::from_bits((x & m) | (y & !m));
        go!(i, s, t, d)
    }
}

unsafe fn lookup1(i: *const Ins, s: *mut f64, t: *const Table, d: u32) -> *const Ins {
    unsafe {
        let o = &*i;
        let tb = &*t.add(o.k as usize);
        *s.add(o.dst as usize) = ops::lookup1(tb.axes.get_unchecked(0), &tb.data, *s.add(o.a as usize), tb.extrapolate);
        go!(i, s, t, d)
    }
}

unsafe fn lookup2(i: *const Ins, s: *mut f64, t: *const Table, d: u32) -> *const Ins {
    unsafe {
        let o = &*i;
        let tb = &*t.add(o.k as usize);
        *s.add(o.dst as usize) = ops::lookup2(
            tb.axes.get_unchecked(0),
            tb.axes.get_unchecked(1),
            &tb.data,
            *s.add(o.a as usize),
            *s.add(o.b as usize),
            tb.extrapolate,
        );
        go!(i, s, t, d)
    }
}

unsafe fn jump(i: *const Ins, s: *mut f64, t: *const Table, d: u32) -> *const Ins {
    unsafe {
        let n = i.add((*i).k as usize);
        next!(n, s, t, d)
    }
}

unsafe fn switch_state(i: *const Ins, s: *mut f64, t: *const Table, d: u32) -> *const Ins {
    unsafe {
        let o = &*i;
        *s.add(o.a as usize) = f64::from(o.c);
        *s.add(o.b as usize) = 0.0;
        go!(i, s, t, d)
    }
}

unsafe fn halt(_: *const Ins, _: *mut f64, _: *const Table, _: u32) -> *const Ins {
    std::ptr::null()
}

#[cfg(test)]
mod tests {
    use super::{plan, Plan};
    use crate::bytecode::{Chunk, Op};
    use crate::diag::Span;
    use crate::hcu::HcuInputs;
    use crate::lower::ir::SlotKind;
    use crate::vm::Vm;

    /// A chunk over named signals `s0..` (with these reset values) and
    /// `temps` temporaries after them.
    fn chunk(init: &[f64], temps: usize, code: Vec<Op>) -> Chunk {
        let n = init.len() + temps;
        let kinds: Vec<SlotKind> = (0..n)
            .map(|i| {
                if i < init.len() {
                    SlotKind::Signal
                } else {
                    SlotKind::Temp
                }
            })
            .collect();
        Chunk {
            name: "t".into(),
            dt_s: 0.1,
            spans: vec![Span::default(); code.len()],
            code,
            slot_names: (0..n).map(|i| format!("s{i}")).collect(),
            slot_kinds: kinds,
            slot_init: init.iter().copied().chain(std::iter::repeat_n(0.0, temps)).collect(),
            tables: vec![],
            inputs: vec![],
            outputs: vec![],
            machines: vec![],
        }
    }

    fn run(c: Chunk) -> Vec<f64> {
        let mut vm = Vm::new(c).expect("verifies");
        vm.run(&HcuInputs::default());
        vm.slots().to_vec()
    }

    #[test]
    fn a_comparison_fuses_with_its_jump_only_when_its_temporary_is_dead() {
        // s0 = 1, s1 = 2, s2 = result; temporary 3.
        let code = |copy_from: u16| {
            vec![
                Op::Lt { dst: 3, a: 0, b: 1 },
                Op::JumpIfFalse { c: 3, to: 3 },
                Op::Copy { dst: 2, src: copy_from },
            ]
        };
        let dead = chunk(&[1.0, 2.0, -1.0], 1, code(0));
        assert_eq!(plan(&dead), [Plan::CompareAndJump, Plan::Skip, Plan::Keep]);
        assert_eq!(run(dead)[2], 1.0);
        let not_taken = chunk(&[3.0, 2.0, -1.0], 1, code(0));
        assert_eq!(run(not_taken)[2], -1.0);
        // The temporary read after the jump keeps its write.
        let live = chunk(&[1.0, 2.0, -1.0], 1, code(3));
        assert_eq!(plan(&live), vec![Plan::Keep, Plan::Keep, Plan::Keep]);
        assert_eq!(run(live)[2], 1.0);
        // A jump to the conditional jump itself would skip the comparison.
        let entered = chunk(
            &[1.0, 2.0, -1.0, 0.0],
            1,
            vec![
                Op::JumpIfFalse { c: 3, to: 2 },
                Op::Lt { dst: 4, a: 0, b: 1 },
                Op::JumpIfFalse { c: 4, to: 4 },
                Op::Copy { dst: 2, src: 0 },
            ],
        );
        assert_eq!(plan(&entered)[1], Plan::Keep);
    }

    #[test]
    fn and_or_chains_are_gathered_where_nothing_else_sees_the_links() {
        let nan = f64::NAN;
        // s4 = ((s0 && s1) && s2) || s3, NaN counting as true (S4).
        let code = vec![
            Op::And { dst: 5, a: 0, b: 1 },
            Op::And { dst: 6, a: 5, b: 2 },
            Op::Or { dst: 4, a: 6, b: 3 },
        ];
        let c = chunk(&[1.0, 1.0, 1.0, 0.0, 0.0], 2, code.clone());
        assert_eq!(plan(&c), [Plan::Skip, Plan::Many(vec![0, 1, 2]), Plan::Keep]);
        for bits in 0..81u32 {
            let v: Vec<f64> = (0..4)
                .map(|k| [0.0, 1.0, nan][(bits / 3u32.pow(k) % 3) as usize])
                .collect();
            let t = |x: f64| x != 0.0;
            let want = f64::from(u8::from((t(v[0]) && t(v[1]) && t(v[2])) || t(v[3])));
            let got = run(chunk(&[v[0], v[1], v[2], v[3], -1.0], 2, code.clone()))[4];
            assert_eq!(got.to_bits(), want.to_bits(), "{v:?}");
        }
        // Between the links, an operand rewritten or the link read
        // elsewhere: the first link stays.
        for between in [Op::Copy { dst: 0, src: 2 }, Op::Copy { dst: 3, src: 5 }] {
            let c = chunk(
                &[1.0, 1.0, 1.0, 0.0, -1.0],
                2,
                vec![Op::And { dst: 5, a: 0, b: 1 }, between, Op::And { dst: 4, a: 5, b: 2 }],
            );
            assert_eq!(plan(&c), vec![Plan::Keep, Plan::Keep, Plan::Keep], "{between:?}");
        }
        // Five operands: four gathered, the fifth by the last link.
        let long = chunk(
            &[1.0, 1.0, 1.0, 1.0, 1.0, -1.0],
            3,
            vec![
                Op::And { dst: 6, a: 0, b: 1 },
                Op::And { dst: 7, a: 6, b: 2 },
                Op::And { dst: 8, a: 7, b: 3 },
                Op::And { dst: 5, a: 8, b: 4 },
            ],
        );
        assert_eq!(
            plan(&long),
            [Plan::Skip, Plan::Skip, Plan::Many(vec![0, 1, 2, 3]), Plan::Keep]
        );
        assert_eq!(run(long)[5], 1.0);
    }
}
