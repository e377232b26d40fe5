//! The bytecode VM: runs a verified [`Chunk`] once per simulation step.
//! `step` never allocates and never panics on a verified chunk; a
//! non-finite output is a [`VmFault`]: the output falls back to its default
//! and the fault is counted with the pc that produced it.

#[cfg(feature = "jit")]
mod native;
#[cfg(feature = "jit")]
pub use native::NativeError;

use crate::bytecode::op::Op;
use crate::bytecode::verify::{verify, VerifyError};
use crate::bytecode::Chunk;
use crate::diag::Span;
use crate::hcu::signals::{write_output, INPUTS};
use crate::hcu::{Controller, HcuInputs, HcuOutputs};
use crate::lower::interp::clamp_input;
use crate::sema::ops;

/// A run-time fault, mapped back to the source through the span table.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum VmFault {
    /// An input was outside its declared range and was clamped (S2).
    InputClamped { input: usize },
    /// An output was NaN or infinite; its default was used instead.
    NonFiniteOutput { output: usize, pc: usize, span: Span },
}

/// One input binding resolved for the hot loop: reader, slot, clamp range.
#[derive(Clone, Copy)]
struct Reader {
    read: fn(&HcuInputs) -> f64,
    slot: usize,
    lo: f64,
    hi: f64,
}

pub struct Vm {
    chunk: Chunk,
    readers: Vec<Reader>,
    slots: Vec<f64>,
    /// Index of the last instruction that wrote each slot (for fault spans).
    faults: u64,
    last_fault: Option<VmFault>,
    clamped: u64,
    /// Machine code of the chunk, when built with [`Vm::with_native`].
    #[cfg(feature = "jit")]
    native: Option<native::Native>,
}

impl Vm {
    /// Verifies the chunk; a chunk that fails is a compiler bug, reported as an error.
    pub fn new(chunk: Chunk) -> Result<Vm, VerifyError> {
        verify(&chunk)?;
        let slots = chunk.slot_init.clone();
        let readers = chunk
            .inputs
            .iter()
            .map(|b| Reader {
                read: INPUTS[b.signal].read,
                slot: b.slot.ix(),
                lo: b.lo,
                hi: b.hi,
            })
            .collect();
        Ok(Vm {
            chunk,
            readers,
            slots,
            faults: 0,
            last_fault: None,
            clamped: 0,
            #[cfg(feature = "jit")]
            native: None,
        })
    }

    /// The same VM running the chunk as native code (feature `jit`); the
    /// interpreter stays the default and the reference.
    #[cfg(feature = "jit")]
    pub fn with_native(mut self) -> Result<Vm, NativeError> {
        self.native = Some(native::Native::compile(&self.chunk)?);
        Ok(self)
    }

    /// Whether steps run as native code.
    pub fn is_native(&self) -> bool {
        #[cfg(feature = "jit")]
        return self.native.is_some();
        #[cfg(not(feature = "jit"))]
        false
    }

    pub fn chunk(&self) -> &Chunk {
        &self.chunk
    }

    pub fn slots(&self) -> &[f64] {
        &self.slots
    }

    /// Number of faults (non-finite outputs) so far, and the last one.
    pub fn faults(&self) -> (u64, Option<VmFault>) {
        (self.faults, self.last_fault)
    }

    /// Number of input samples clamped into their declared range.
    pub fn clamped_inputs(&self) -> u64 {
        self.clamped
    }

    pub fn reset(&mut self) {
        self.slots.copy_from_slice(&self.chunk.slot_init);
        self.faults = 0;
        self.last_fault = None;
        self.clamped = 0;
    }

    /// Sets a tunable param's slot (`SlotKind::Param`) to `si`, for this and
    /// every later run (its reset value too). `Err` for any other slot.
    pub fn set_param(&mut self, slot: usize, si: f64) -> Result<(), String> {
        if self.chunk.slot_kinds.get(slot) != Some(&crate::lower::ir::SlotKind::Param) {
            return Err(format!("slot {slot} is not a tunable param"));
        }
        self.chunk.slot_init[slot] = si;
        self.slots[slot] = si;
        Ok(())
    }

    /// Current state name of machine `m`.
    pub fn state_of(&self, m: usize) -> Option<&str> {
        let (_, reg, states) = self.chunk.machines.get(m)?;
        let s = *self.slots.get(*reg as usize)?;
        states.get(s as usize).map(|x| x.as_str())
    }

    /// Run one step: latch inputs, execute, return raw output slot values via `out`.
    #[inline]
    pub fn run(&mut self, inputs: &HcuInputs) {
        #[cfg(feature = "jit")]
        if let Some(n) = &self.native {
            // SAFETY: the slot file is the chunk's (n_slots long, from
            // slot_init) and `self.chunk`, whose tables the code reads, is
            // the chunk it was built from, owned here and never changed.
            let clamped = unsafe { n.run(self.slots.as_mut_ptr(), inputs) };
            if clamped != 0 {
                self.clamped += u64::from(clamped.count_ones());
                self.last_fault = Some(VmFault::InputClamped {
                    input: 63 - clamped.leading_zeros() as usize,
                });
            }
            return;
        }
        let s = &mut self.slots[..];
        for (i, b) in self.readers.iter().enumerate() {
            let x = (b.read)(inputs);
            let y = clamp_input(x, b.lo, b.hi);
            if y.to_bits() != x.to_bits() {
                self.clamped += 1;
                self.last_fault = Some(VmFault::InputClamped { input: i });
            }
            s[b.slot] = y;
        }
        let code = &self.chunk.code[..];
        let tables = &self.chunk.tables[..];
        // SAFETY (all unchecked accesses below): `Vm::new` ran `verify`, which
        // proves every slot index < slots.len(), every table index valid with
        // the right number of axes and matching data length, and every jump
        // target ≤ code.len(); the chunk cannot be changed afterwards.
        macro_rules! r {
            ($i:expr) => {
                unsafe { *s.get_unchecked($i as usize) }
            };
        }
        macro_rules! w {
            ($i:expr, $v:expr) => {{
                let v = $v;
                unsafe { *s.get_unchecked_mut($i as usize) = v }
            }};
        }
        #[inline(always)]
        fn t(x: f64) -> bool {
            x != 0.0
        }
        let mut pc = 0usize;
        while pc < code.len() {
            let op = unsafe { code.get_unchecked(pc) };
            pc += 1;
            match *op {
                Op::Copy { dst, src } => w!(dst, r!(src)),
                Op::Add { dst, a, b } => w!(dst, r!(a) + r!(b)),
                Op::Sub { dst, a, b } => w!(dst, r!(a) - r!(b)),
                Op::Mul { dst, a, b } => w!(dst, r!(a) * r!(b)),
                Op::Div { dst, a, b } => w!(dst, r!(a) / r!(b)),
                Op::Neg { dst, a } => w!(dst, -r!(a)),
                Op::Not { dst, a } => w!(dst, ops::not(r!(a))),
                Op::Abs { dst, a } => w!(dst, r!(a).abs()),
                Op::Min { dst, a, b } => w!(dst, ops::min(r!(a), r!(b))),
                Op::Max { dst, a, b } => w!(dst, ops::max(r!(a), r!(b))),
                Op::Lt { dst, a, b } => w!(dst, ops::b2f(r!(a) < r!(b))),
                Op::Le { dst, a, b } => w!(dst, ops::b2f(r!(a) <= r!(b))),
                Op::Gt { dst, a, b } => w!(dst, ops::b2f(r!(a) > r!(b))),
                Op::Ge { dst, a, b } => w!(dst, ops::b2f(r!(a) >= r!(b))),
                Op::Eq { dst, a, b } => w!(dst, ops::b2f(r!(a) == r!(b))),
                Op::Ne { dst, a, b } => w!(dst, ops::b2f(r!(a) != r!(b))),
                // Both operands are plain values (no side effects): evaluate
                // both, without branches; same result as `&&` / `||`.
                Op::And { dst, a, b } => w!(dst, ops::b2f(t(r!(a)) & t(r!(b)))),
                Op::Or { dst, a, b } => w!(dst, ops::b2f(t(r!(a)) | t(r!(b)))),
                Op::Select { dst, c, a, b } => w!(dst, if t(r!(c)) { r!(a) } else { r!(b) }),
                Op::Lookup1D { dst, t: ti, x } => {
                    let tb = unsafe { tables.get_unchecked(ti as usize) };
                    w!(dst, ops::lookup1(&tb.axes[0], &tb.data, r!(x), tb.extrapolate));
                }
                Op::Lookup2D { dst, t: ti, x, y } => {
                    let tb = unsafe { tables.get_unchecked(ti as usize) };
                    w!(
                        dst,
                        ops::lookup2(&tb.axes[0], &tb.axes[1], &tb.data, r!(x), r!(y), tb.extrapolate)
                    );
                }
                Op::Jump { to } => pc = to as usize,
                Op::JumpIfFalse { c, to } => {
                    if r!(c) == 0.0 {
                        pc = to as usize
                    }
                }
                Op::JumpIfNotState { reg, state, to } => {
                    if r!(reg) != state as f64 {
                        pc = to as usize
                    }
                }
                Op::SwitchState { reg, timer, state } => {
                    w!(reg, state as f64);
                    w!(timer, 0.0);
                }
                Op::Tick { timer } => w!(timer, r!(timer) + 1.0),
            }
        }
    }

    /// Output slot values in declaration order (after `run`).
    pub fn output_values(&self) -> impl Iterator<Item = f64> + '_ {
        self.chunk.outputs.iter().map(|o| self.slots[o.slot.ix()])
    }

    fn last_writer(&self, slot: usize) -> (usize, Span) {
        let pc = self
            .chunk
            .code
            .iter()
            .rposition(|op| op.dst() == Some(slot as u16))
            .unwrap_or(0);
        (pc, self.chunk.spans.get(pc).copied().unwrap_or_default())
    }
}

impl Controller for Vm {
    fn reset(&mut self) {
        Vm::reset(self);
    }

    fn step(&mut self, inputs: &HcuInputs, outputs: &mut HcuOutputs) {
        self.run(inputs);
        for i in 0..self.chunk.outputs.len() {
            let b = &self.chunk.outputs[i];
            let mut x = self.slots[b.slot.ix()];
            if !x.is_finite() {
                let (pc, span) = self.last_writer(b.slot.ix());
                self.faults += 1;
                self.last_fault = Some(VmFault::NonFiniteOutput { output: i, pc, span });
                x = b.fallback;
            }
            write_output(outputs, b.actuator, x);
        }
    }
}
