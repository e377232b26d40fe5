//! The bytecode VM: runs a verified [`Chunk`] once per simulation step.
//! `step` never allocates and never panics on a verified chunk; a
//! non-finite output is a [`VmFault`]: the output falls back to its default
//! and the fault is counted with the pc that produced it.

#[cfg(feature = "jit")]
mod native;
mod threaded;
#[cfg(feature = "jit")]
pub use native::NativeError;

use crate::bytecode::verify::{verify, VerifyError};
use crate::bytecode::Chunk;
use crate::diag::Span;
use crate::hcu::signals::{write_output, FieldRepr, INPUTS};
use crate::hcu::{Controller, HcuInputs, HcuOutputs};
use crate::lower::interp::clamp_input;
use threaded::Threaded;

/// A run-time fault, mapped back to the source through the span table.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum VmFault {
    /// An input was outside its declared range and was clamped (S2).
    InputClamped { input: usize },
    /// An output was NaN or infinite; its default was used instead.
    NonFiniteOutput { output: usize, pc: usize, span: Span },
}

/// One input binding resolved for the hot loop: where the field is, its
/// slot and clamp range.
#[derive(Clone, Copy)]
struct Reader {
    repr: FieldRepr,
    /// Byte offset of the field in `HcuInputs` (read directly for `F64`
    /// and `Bool`, an indirect call per input being most of their cost).
    offset: usize,
    read: fn(&HcuInputs) -> f64,
    slot: usize,
    lo: f64,
    hi: f64,
}

impl Reader {
    #[inline(always)]
    fn value(&self, inputs: &HcuInputs) -> f64 {
        let base = (inputs as *const HcuInputs).cast::<u8>();
        match self.repr {
            // SAFETY: `offset` and `repr` come from `INPUTS`, generated with
            // `offset_of!` and the field's type for this struct: an f64
            // (aligned) or a bool (one byte, 0 or 1) lies there.
            FieldRepr::F64 => unsafe { base.add(self.offset).cast::<f64>().read() },
            FieldRepr::Bool => f64::from(unsafe { base.add(self.offset).read() } & 1),
            FieldRepr::Other => (self.read)(inputs),
        }
    }
}

pub struct Vm {
    chunk: Chunk,
    /// The chunk as threaded code, what `run` executes.
    threaded: Threaded,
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
                repr: INPUTS[b.signal].repr,
                offset: INPUTS[b.signal].offset,
                read: INPUTS[b.signal].read,
                slot: b.slot.ix(),
                lo: b.lo,
                hi: b.hi,
            })
            .collect();
        Ok(Vm {
            threaded: Threaded::new(&chunk),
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
            let x = b.value(inputs);
            let y = clamp_input(x, b.lo, b.hi);
            if y.to_bits() != x.to_bits() {
                self.clamped += 1;
                self.last_fault = Some(VmFault::InputClamped { input: i });
            }
            s[b.slot] = y;
        }
        // SAFETY: `Vm::new` ran `verify` on this chunk, which cannot change
        // afterwards, and built `threaded` from it; the slot file is the
        // chunk's (n_slots long, from slot_init).
        unsafe { self.threaded.run(s.as_mut_ptr(), self.chunk.tables.as_ptr()) }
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
