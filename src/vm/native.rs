//! Native execution of a verified chunk (feature `jit`): the bytecode is
//! translated once, op by op, into Cranelift IR and compiled to machine code
//! for this CPU. The bytecode stays the artefact that is verified,
//! disassembled and snapshotted, and the interpreter the reference: the
//! native code computes the same IEEE operations in the same order
//! (`tests/it/vm_vs_ir.rs` checks every strategy and fixture bit for bit).
//!
//! Why it is faster: the interpreter dispatches every op (≈ 5 cycles each)
//! and goes through memory for every operand; here slots become SSA values
//! in registers, constants are folded in, and only the slots that persist
//! between steps are loaded at entry and stored at exit.

use crate::bytecode::liveness::{live_before, reads_writes};
use crate::bytecode::op::Op;
use crate::bytecode::Chunk;
use crate::hcu::signals::{FieldRepr, INPUTS};
use crate::hcu::HcuInputs;
use crate::lower::ir::{SlotKind, Table};
use crate::sema::ops;
use cranelift_codegen::ir::condcodes::{FloatCC, IntCC};
use cranelift_codegen::ir::{types, AbiParam, Block, InstBuilder, MemFlags, Signature, Value};
use cranelift_codegen::settings::{self, Configurable};
use cranelift_frontend::{FunctionBuilder, FunctionBuilderContext, Variable};
use cranelift_jit::{JITBuilder, JITModule};
use cranelift_module::{Linkage, Module};

/// Why a chunk could not be compiled to native code (the interpreter runs it then).
#[derive(Debug, thiserror::Error)]
#[error("native code for strategy `{name}` could not be built: {reason}")]
pub struct NativeError {
    pub name: String,
    pub reason: String,
}

/// The machine code of one chunk; it reads its tables from the chunk it was
/// built from, which must outlive it unchanged (the `Vm` owns both).
pub(super) struct Native {
    // Owns the executable memory `step` points into.
    _module: JITModule,
    step: StepFn,
}

/// `(slots, inputs) -> clamped`: reads and clamps the inputs in place and
/// runs the step; bit `i` of the result is set when input binding `i` was
/// clamped into its range.
type StepFn = unsafe extern "C" fn(*mut f64, *const HcuInputs) -> u64;

impl Native {
    pub(super) fn compile(chunk: &Chunk) -> Result<Native, NativeError> {
        let err = |reason: String| NativeError {
            name: chunk.name.clone(),
            reason,
        };
        if chunk.inputs.len() > 64 {
            return Err(err(format!("{} inputs (the clamp mask holds 64)", chunk.inputs.len())));
        }
        if let Some(b) = chunk
            .inputs
            .iter()
            .find(|b| INPUTS.get(b.signal).is_none_or(|s| s.repr == FieldRepr::Other))
        {
            return Err(err(format!("input {} is not a number or a flag", b.signal)));
        }
        let mut flags = settings::builder();
        for (k, v) in [
            ("opt_level", "speed"),
            ("is_pic", "false"),
            ("use_colocated_libcalls", "false"),
        ] {
            flags.set(k, v).map_err(|e| err(e.to_string()))?;
        }
        let isa = cranelift_native::builder()
            .map_err(|e| err(e.to_string()))?
            .finish(settings::Flags::new(flags))
            .map_err(|e| err(e.to_string()))?;
        let mut module = JITModule::new(JITBuilder::with_isa(isa, cranelift_module::default_libcall_names()));
        let ptr = module.target_config().pointer_type();
        let mut ctx = module.make_context();
        ctx.func
            .signature
            .params
            .extend([AbiParam::new(ptr), AbiParam::new(ptr)]);
        ctx.func.signature.returns.push(AbiParam::new(types::I64));
        let mut fbc = FunctionBuilderContext::new();
        translate(chunk, &mut FunctionBuilder::new(&mut ctx.func, &mut fbc), ptr);
        let id = module
            .declare_function("step", Linkage::Export, &ctx.func.signature)
            .map_err(|e| err(e.to_string()))?;
        module.define_function(id, &mut ctx).map_err(|e| err(e.to_string()))?;
        module.clear_context(&mut ctx);
        module.finalize_definitions().map_err(|e| err(e.to_string()))?;
        let code = module.get_finalized_function(id);
        // SAFETY: `code` is the function just defined with the signature
        // of `StepFn` in the C calling convention of this target.
        let step = unsafe { std::mem::transmute::<*const u8, StepFn>(code) };
        Ok(Native { _module: module, step })
    }

    /// One step over `slots`, the inputs read from `inputs`; returns the
    /// mask of clamped inputs.
    ///
    /// SAFETY: `slots` holds the chunk's `n_slots()` values and the chunk
    /// this was built from is alive and unchanged (its tables are read).
    #[inline]
    pub(super) unsafe fn run(&self, slots: *mut f64, inputs: &HcuInputs) -> u64 {
        unsafe { (self.step)(slots, inputs) }
    }
}

/// Reads and clamps each input as `Vm::run` does (`clamp_input`), defines
/// its slot (value and truth) and returns the mask of clamped inputs.
fn read_inputs(
    chunk: &Chunk,
    b: &mut FunctionBuilder<'_>,
    inp: Value,
    vars: &[Variable],
    truths: &[Variable],
) -> Value {
    let f64t = types::F64;
    let mem = MemFlags::trusted();
    let mut mask = b.ins().iconst(types::I64, 0);
    for (i, bind) in chunk.inputs.iter().enumerate() {
        let sig = &INPUTS[bind.signal];
        let x = match sig.repr {
            FieldRepr::Bool => {
                let byte = b.ins().load(types::I8, mem, inp, sig.offset as i32);
                let t = b.ins().icmp_imm(IntCC::NotEqual, byte, 0);
                let one = b.ins().iconst(types::I64, 1.0f64.to_bits() as i64);
                let zero = b.ins().iconst(types::I64, 0);
                let bits = b.ins().select(t, one, zero);
                b.ins().bitcast(f64t, MemFlags::new(), bits)
            }
            _ => b.ins().load(f64t, mem, inp, sig.offset as i32),
        };
        // if x >= lo { if x <= hi { x } else { hi } } else if lo finite { lo }
        // else if x is NaN { 0 } else { x }
        let (lo, hi) = (b.ins().f64const(bind.lo), b.ins().f64const(bind.hi));
        let ge = b.ins().fcmp(FloatCC::GreaterThanOrEqual, x, lo);
        let le = b.ins().fcmp(FloatCC::LessThanOrEqual, x, hi);
        let inner = b.ins().select(le, x, hi);
        let below = if bind.lo.is_finite() {
            lo
        } else {
            let nan = b.ins().fcmp(FloatCC::Unordered, x, x);
            let zero = b.ins().f64const(0.0);
            b.ins().select(nan, zero, x)
        };
        let y = b.ins().select(ge, inner, below);
        let slot = bind.slot.ix();
        b.def_var(vars[slot], y);
        let zero = b.ins().f64const(0.0);
        let t = b.ins().fcmp(FloatCC::NotEqual, y, zero);
        b.def_var(truths[slot], t);
        // Clamped: the bits changed.
        let (xb, yb) = (
            b.ins().bitcast(types::I64, MemFlags::new(), x),
            b.ins().bitcast(types::I64, MemFlags::new(), y),
        );
        let changed = b.ins().icmp(IntCC::NotEqual, xb, yb);
        let bit = b.ins().uextend(types::I64, changed);
        let bit = b.ins().ishl_imm(bit, i as i64);
        mask = b.ins().bor(mask, bit);
    }
    mask
}

/// Table lookups are calls into the same Rust code the interpreter runs.
extern "C" fn lookup1(t: *const Table, x: f64) -> f64 {
    // SAFETY: `t` points at a table of the live chunk (see `Native`).
    let t = unsafe { &*t };
    match t.axes.first() {
        Some(ax) => ops::lookup1(ax, &t.data, x, t.extrapolate),
        None => 0.0, // unreachable: verify checked the axes
    }
}

extern "C" fn lookup2(t: *const Table, x: f64, y: f64) -> f64 {
    // SAFETY: as `lookup1`.
    let t = unsafe { &*t };
    match (t.axes.first(), t.axes.get(1)) {
        (Some(ax), Some(ay)) => ops::lookup2(ax, ay, &t.data, x, y, t.extrapolate),
        _ => 0.0, // unreachable: verify checked the axes
    }
}

/// Which slots must be loaded at entry (read before written on some path)
/// and which stored at exit: the state carried to the next step (what it
/// reads before writing), the outputs and the state registers. Signals,
/// locals and temporaries are recomputed before they are read, so they stay
/// in registers. Jumps go forward, so one backward pass gives the liveness
/// for a given exit set; the exit set is iterated to its fixed point.
fn loads_and_stores(chunk: &Chunk) -> (Vec<bool>, Vec<bool>) {
    let n = chunk.n_slots();
    let code = &chunk.code;
    let input: Vec<bool> = (0..n).map(|i| chunk.inputs.iter().any(|b| b.slot.ix() == i)).collect();
    let observed: Vec<bool> = (0..n)
        .map(|i| chunk.outputs.iter().any(|o| o.slot.ix() == i) || chunk.slot_kinds.get(i) == Some(&SlotKind::StateReg))
        .collect();
    let mut exit = observed.clone();
    loop {
        let live = live_before(chunk, &exit);
        // Inputs are defined at entry, before the code.
        let entry: Vec<bool> = live[0].iter().zip(&input).map(|(l, i)| *l && !i).collect();
        let next: Vec<bool> = (0..n).map(|i| observed[i] || entry[i]).collect();
        if next == exit {
            // A slot nothing writes keeps its value in the slot file.
            let written: Vec<bool> = (0..n)
                .map(|i| input[i] || code.iter().any(|op| reads_writes(op).1.contains(&(i as u16))))
                .collect();
            let stores = (0..n).map(|i| exit[i] && written[i]).collect();
            return (entry, stores);
        }
        exit = next;
    }
}

fn translate(chunk: &Chunk, b: &mut FunctionBuilder<'_>, ptr: types::Type) {
    let f64t = types::F64;
    let mem = MemFlags::trusted();
    let code = &chunk.code;
    let (load, store) = loads_and_stores(chunk);

    // A block at every jump target and after every jump.
    let mut starts: Vec<Option<Block>> = vec![None; code.len() + 1];
    let entry = b.create_block();
    for (pc, op) in code.iter().enumerate() {
        if let Some(to) = op.jump_target() {
            starts[to as usize].get_or_insert_with(|| b.create_block());
            starts[pc + 1].get_or_insert_with(|| b.create_block());
        }
    }
    let exit = *starts[code.len()].get_or_insert_with(|| b.create_block());

    b.append_block_params_for_function_params(entry);
    b.switch_to_block(entry);
    let (base, inp) = (b.block_params(entry)[0], b.block_params(entry)[1]);
    let vars: Vec<Variable> = (0..chunk.n_slots()).map(|_| b.declare_var(f64t)).collect();
    // Each slot's truth (`x != 0.0`, true for NaN) beside its value: a
    // comparison feeding `&&`, `||`, `!`, a select or a branch stays a flag
    // instead of going through 1.0 / 0.0 (unused ones are removed as dead code).
    let truths: Vec<Variable> = (0..chunk.n_slots()).map(|_| b.declare_var(types::I8)).collect();
    let zero_f = b.ins().f64const(0.0);
    for (i, &v) in vars.iter().enumerate() {
        let constant = chunk.slot_kinds.get(i) == Some(&SlotKind::Const) && !store[i];
        let x = if constant {
            b.ins().f64const(chunk.slot_init[i])
        } else if load[i] {
            b.ins().load(f64t, mem, base, (i * 8) as i32)
        } else {
            b.ins().f64const(0.0)
        };
        b.def_var(v, x);
        let t = b.ins().fcmp(FloatCC::NotEqual, x, zero_f);
        b.def_var(truths[i], t);
    }
    let clamped = read_inputs(chunk, b, inp, &vars, &truths);

    let mut sig1 = Signature::new(b.func.signature.call_conv);
    sig1.params.extend([AbiParam::new(ptr), AbiParam::new(f64t)]);
    sig1.returns.push(AbiParam::new(f64t));
    let mut sig2 = sig1.clone();
    sig2.params.push(AbiParam::new(f64t));
    let (sig1, sig2) = (b.import_signature(sig1), b.import_signature(sig2));

    let v = |b: &mut FunctionBuilder<'_>, s: u16| b.use_var(vars[usize::from(s)]);
    let tv = |b: &mut FunctionBuilder<'_>, s: u16| b.use_var(truths[usize::from(s)]);
    let set = |b: &mut FunctionBuilder<'_>, s: u16, x: Value| {
        b.def_var(vars[usize::from(s)], x);
        let zero = b.ins().f64const(0.0);
        let t = b.ins().fcmp(FloatCC::NotEqual, x, zero);
        b.def_var(truths[usize::from(s)], t);
    };
    // A flag into a slot: its value exactly 1.0 / 0.0 (as `ops::b2f`), without a branch.
    let set_bool = |b: &mut FunctionBuilder<'_>, s: u16, t: Value| {
        let one = b.ins().iconst(types::I64, 1.0f64.to_bits() as i64);
        let zero = b.ins().iconst(types::I64, 0);
        let bits = b.ins().select(t, one, zero);
        let x = b.ins().bitcast(f64t, MemFlags::new(), bits);
        b.def_var(vars[usize::from(s)], x);
        b.def_var(truths[usize::from(s)], t);
    };
    let cmp = |b: &mut FunctionBuilder<'_>, cc: FloatCC, dst: u16, a: u16, c: u16| {
        let (x, y) = (v(b, a), v(b, c));
        let t = b.ins().fcmp(cc, x, y);
        set_bool(b, dst, t);
    };
    let mut terminated = false;
    for (pc, op) in code.iter().enumerate() {
        if pc > 0 {
            if let Some(blk) = starts[pc] {
                if !terminated {
                    b.ins().jump(blk, &[]);
                }
                b.switch_to_block(blk);
                terminated = false;
            }
        }
        let target = |to: u32| starts[to as usize].unwrap_or(exit);
        match *op {
            Op::Copy { dst, src } => {
                let x = v(b, src);
                set(b, dst, x);
            }
            Op::Add { dst, a, b: c }
            | Op::Sub { dst, a, b: c }
            | Op::Mul { dst, a, b: c }
            | Op::Div { dst, a, b: c } => {
                let (x, y) = (v(b, a), v(b, c));
                let r = match op {
                    Op::Add { .. } => b.ins().fadd(x, y),
                    Op::Sub { .. } => b.ins().fsub(x, y),
                    Op::Mul { .. } => b.ins().fmul(x, y),
                    _ => b.ins().fdiv(x, y),
                };
                set(b, dst, r);
            }
            Op::Neg { dst, a } | Op::Abs { dst, a } => {
                let x = v(b, a);
                let r = if matches!(op, Op::Neg { .. }) {
                    b.ins().fneg(x)
                } else {
                    b.ins().fabs(x)
                };
                set(b, dst, r);
            }
            // `x == 0.0` is exactly `!(x != 0.0)`, NaN included.
            Op::Not { dst, a } => {
                let t = tv(b, a);
                let n = b.ins().bxor_imm(t, 1);
                set_bool(b, dst, n);
            }
            // `ops::min` / `ops::max`: NaN in `a` gives `b`; otherwise `b`
            // only when strictly smaller (larger), so ties keep `a`.
            Op::Min { dst, a, b: c } | Op::Max { dst, a, b: c } => {
                let (x, y) = (v(b, a), v(b, c));
                let cc = if matches!(op, Op::Min { .. }) {
                    FloatCC::LessThan
                } else {
                    FloatCC::GreaterThan
                };
                let takes_y = b.ins().fcmp(cc, y, x);
                let nan_x = b.ins().fcmp(FloatCC::Unordered, x, x);
                let either = b.ins().bor(takes_y, nan_x);
                let r = b.ins().select(either, y, x);
                set(b, dst, r);
            }
            Op::Lt { dst, a, b: c } => cmp(b, FloatCC::LessThan, dst, a, c),
            Op::Le { dst, a, b: c } => cmp(b, FloatCC::LessThanOrEqual, dst, a, c),
            Op::Gt { dst, a, b: c } => cmp(b, FloatCC::GreaterThan, dst, a, c),
            Op::Ge { dst, a, b: c } => cmp(b, FloatCC::GreaterThanOrEqual, dst, a, c),
            Op::Eq { dst, a, b: c } => cmp(b, FloatCC::Equal, dst, a, c),
            Op::Ne { dst, a, b: c } => cmp(b, FloatCC::NotEqual, dst, a, c),
            Op::And { dst, a, b: c } | Op::Or { dst, a, b: c } => {
                let (tx, ty) = (tv(b, a), tv(b, c));
                let t = if matches!(op, Op::And { .. }) {
                    b.ins().band(tx, ty)
                } else {
                    b.ins().bor(tx, ty)
                };
                set_bool(b, dst, t);
            }
            Op::Select { dst, c, a, b: e } => {
                let (t, x, y) = (tv(b, c), v(b, a), v(b, e));
                let r = b.ins().select(t, x, y);
                set(b, dst, r);
            }
            Op::Lookup1D { dst, t, x } => {
                let tab = b
                    .ins()
                    .iconst(ptr, &chunk.tables[usize::from(t)] as *const Table as i64);
                let f = b
                    .ins()
                    .iconst(ptr, lookup1 as extern "C" fn(*const Table, f64) -> f64 as usize as i64);
                let xv = v(b, x);
                let call = b.ins().call_indirect(sig1, f, &[tab, xv]);
                let r = b.inst_results(call)[0];
                set(b, dst, r);
            }
            Op::Lookup2D { dst, t, x, y } => {
                let tab = b
                    .ins()
                    .iconst(ptr, &chunk.tables[usize::from(t)] as *const Table as i64);
                let f = b.ins().iconst(
                    ptr,
                    lookup2 as extern "C" fn(*const Table, f64, f64) -> f64 as usize as i64,
                );
                let (xv, yv) = (v(b, x), v(b, y));
                let call = b.ins().call_indirect(sig2, f, &[tab, xv, yv]);
                let r = b.inst_results(call)[0];
                set(b, dst, r);
            }
            Op::Jump { to } => {
                b.ins().jump(target(to), &[]);
                terminated = true;
            }
            Op::JumpIfFalse { c, to } => {
                let t = tv(b, c);
                let next = starts[pc + 1].unwrap_or(exit);
                b.ins().brif(t, next, &[], target(to), &[]);
                terminated = true;
            }
            Op::JumpIfNotState { reg, state, to } => {
                let x = v(b, reg);
                let s = b.ins().f64const(f64::from(state));
                let other = b.ins().fcmp(FloatCC::NotEqual, x, s);
                let next = starts[pc + 1].unwrap_or(exit);
                b.ins().brif(other, target(to), &[], next, &[]);
                terminated = true;
            }
            Op::SwitchState { reg, timer, state } => {
                let s = b.ins().f64const(f64::from(state));
                set(b, reg, s);
                let zero = b.ins().f64const(0.0);
                set(b, timer, zero);
            }
            Op::Tick { timer } => {
                let x = v(b, timer);
                let one = b.ins().f64const(1.0);
                let r = b.ins().fadd(x, one);
                set(b, timer, r);
            }
        }
    }
    if !terminated {
        b.ins().jump(exit, &[]);
    }
    b.switch_to_block(exit);
    for (i, &var) in vars.iter().enumerate() {
        if store[i] {
            let x = b.use_var(var);
            b.ins().store(mem, x, base, (i * 8) as i32);
        }
    }
    b.ins().return_(&[clamped]);
    b.seal_all_blocks();
}
