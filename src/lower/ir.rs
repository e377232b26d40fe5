//! The flat step IR: statements over named `f64` slots. Structured control
//! flow (if / switch on a state register) with no loops, so every step
//! terminates.

use crate::diag::Span;
use crate::hcu::signals::Actuator;
use crate::syntax::ast::{BinOp, UnOp};

#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct Slot(pub u32);

impl Slot {
    pub fn ix(self) -> usize {
        self.0 as usize
    }
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum SlotKind {
    Input,
    Const,
    Signal,
    Output,
    Local,
    Mem,
    StateReg,
    Timer,
    Held,
    Latch,
    Prev,
    First,
    Temp,
    /// A strategy param kept as a slot (`CompileInput::tunable`): its value
    /// is set before a run instead of being folded into the code.
    Param,
}

#[derive(Clone, Debug, PartialEq)]
pub struct SlotInfo {
    pub name: String,
    pub kind: SlotKind,
    /// Value at reset (constants, initial prev values, the first-step flag).
    pub init: f64,
}

#[derive(Clone, Debug, PartialEq)]
pub struct Table {
    pub name: String,
    pub axes: Vec<Vec<f64>>,
    pub data: Vec<f64>,
    pub extrapolate: bool,
}

#[derive(Clone, Debug, PartialEq)]
pub struct InputBind {
    pub slot: Slot,
    /// Index into `hcu::INPUTS`.
    pub signal: usize,
    pub lo: f64,
    pub hi: f64,
}

#[derive(Clone, Debug, PartialEq)]
pub struct OutputBind {
    pub slot: Slot,
    pub actuator: Actuator,
    pub name: String,
    /// Used when the slot holds a non-finite value (a VM fault).
    pub fallback: f64,
}

#[derive(Clone, Debug, PartialEq)]
pub enum Expr {
    Const(f64),
    Slot(Slot),
    Unary(UnOp, Box<Expr>),
    Binary(BinOp, Box<Expr>, Box<Expr>),
    Min(Box<Expr>, Box<Expr>),
    Max(Box<Expr>, Box<Expr>),
    Abs(Box<Expr>),
    Select(Box<Expr>, Box<Expr>, Box<Expr>),
    Lookup(u32, Vec<Expr>),
}

#[derive(Clone, Debug, PartialEq)]
pub enum Stmt {
    Assign {
        dst: Slot,
        expr: Expr,
        span: Span,
    },
    If {
        cond: Expr,
        then: Vec<Stmt>,
        els: Vec<Stmt>,
        span: Span,
    },
    /// Run the arm whose index equals the state register.
    Switch {
        reg: Slot,
        arms: Vec<Vec<Stmt>>,
        span: Span,
    },
    /// Enter a state: register := state, timer := 0.
    SetState {
        reg: Slot,
        timer: Slot,
        state: u32,
        span: Span,
    },
    /// One more step in the current state.
    Tick {
        timer: Slot,
        span: Span,
    },
}

#[derive(Clone, Debug, PartialEq)]
pub struct Ir {
    pub name: String,
    pub dt_s: f64,
    pub slots: Vec<SlotInfo>,
    pub tables: Vec<Table>,
    pub inputs: Vec<InputBind>,
    pub outputs: Vec<OutputBind>,
    pub first: Slot,
    pub body: Vec<Stmt>,
    /// State names per machine, for disassembly and traces: (machine, register, states).
    pub machines: Vec<(String, Slot, Vec<String>)>,
}
