//! The checked program: names resolved, units converted to SI, types known,
//! calibration bound, evaluation order fixed. Lints and lowering read this.

use crate::diag::Span;
use crate::hcu::signals::Actuator;
use crate::syntax::ast::{BinOp, UnOp};
use crate::units::{Dim, Unit};

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Ty {
    Bool,
    Mode,
    Num(Dim),
    /// The expression had an error that was already reported; compatible with anything.
    Unknown,
}

impl Ty {
    pub fn describe(self) -> String {
        match self {
            Ty::Bool => "bool".into(),
            Ty::Mode => "mode".into(),
            Ty::Num(d) => d.describe(),
            Ty::Unknown => "unknown".into(),
        }
    }
}

macro_rules! id {
    ($n:ident) => {
        #[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
        pub struct $n(pub u32);
        impl $n {
            pub fn ix(self) -> usize {
                self.0 as usize
            }
        }
    };
}
id!(InputId);
id!(OutputId);
id!(ParamId);
id!(TableId);
id!(SignalId);
id!(MachineId);
id!(StateId);
id!(PrevId);
id!(HeldId);
id!(LatchId);

#[derive(Clone, Debug, PartialEq)]
pub struct HExpr {
    pub kind: HKind,
    pub ty: Ty,
    pub span: Span,
}

#[derive(Clone, Debug, PartialEq)]
pub enum HKind {
    Const(f64),
    Input(InputId),
    Param(ParamId),
    Signal(SignalId),
    Output(OutputId),
    /// Machine-scoped `local`.
    Local(MachineId, u32),
    /// State memory: machine, state, index.
    Mem(MachineId, StateId, u32),
    /// `after(t)`: time in the current state of the machine ≥ `steps`·dt.
    After(MachineId, u32),
    InState(MachineId, StateId),
    Unary(UnOp, Box<HExpr>),
    Binary(BinOp, Box<HExpr>, Box<HExpr>),
    If(Box<HExpr>, Box<HExpr>, Box<HExpr>),
    Min(Box<HExpr>, Box<HExpr>),
    Max(Box<HExpr>, Box<HExpr>),
    Abs(Box<HExpr>),
    Lookup(TableId, Vec<HExpr>),
    Prev(PrevId),
    Held(HeldId),
    Latch(LatchId),
}

impl HExpr {
    pub fn walk<'a>(&'a self, f: &mut dyn FnMut(&'a HExpr)) {
        f(self);
        match &self.kind {
            HKind::Unary(_, a) | HKind::Abs(a) => a.walk(f),
            HKind::Binary(_, a, b) | HKind::Min(a, b) | HKind::Max(a, b) => {
                a.walk(f);
                b.walk(f);
            }
            HKind::If(c, a, b) => {
                c.walk(f);
                a.walk(f);
                b.walk(f);
            }
            HKind::Lookup(_, args) => args.iter().for_each(|a| a.walk(f)),
            _ => {}
        }
    }
}

#[derive(Clone, Debug)]
pub struct InputInfo {
    pub name: String,
    pub span: Span,
    pub ty: Ty,
    pub unit: Option<Unit>,
    /// Declared range in SI, clamped at step start (S2).
    pub range: Option<(f64, f64)>,
    /// Index into `hcu::INPUTS`.
    pub signal: usize,
}

#[derive(Clone, Debug)]
pub struct OutputInfo {
    pub name: String,
    pub span: Span,
    pub ty: Ty,
    pub unit: Option<Unit>,
    pub default: Option<HExpr>,
    pub writer: Option<MachineId>,
    pub actuator: Actuator,
}

#[derive(Clone, Debug)]
pub struct ParamInfo {
    pub name: String,
    pub span: Span,
    pub ty: Ty,
    pub unit: Option<Unit>,
    /// SI value.
    pub value: f64,
    pub from_calibration: bool,
    /// Free for `emsc identify` within this SI range.
    pub fit: Option<Fit>,
}

/// A calibration value `emsc identify` may move: `fit in [lo, hi]` (SI; a
/// table marked `fit` without a range has ±∞).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Fit {
    pub lo: f64,
    pub hi: f64,
    /// The `fit …` clause.
    pub span: Span,
}

#[derive(Clone, Debug)]
pub struct AxisInfo {
    pub name: String,
    pub unit: Unit,
    /// SI breakpoints, strictly increasing.
    pub points: Vec<f64>,
}

#[derive(Clone, Debug)]
pub struct TableInfo {
    pub name: String,
    pub span: Span,
    pub axes: Vec<AxisInfo>,
    pub out_unit: Unit,
    /// SI values, row-major over the first axis.
    pub data: Vec<f64>,
    pub extrapolate: bool,
    pub from_calibration: bool,
    /// Every cell free for `emsc identify` within this SI range.
    pub fit: Option<Fit>,
}

#[derive(Clone, Debug)]
pub struct SignalInfo {
    pub name: String,
    pub span: Span,
    pub ty: Ty,
    pub expr: HExpr,
}

#[derive(Clone, Debug)]
pub struct LocalInfo {
    pub name: String,
    pub span: Span,
    pub ty: Ty,
    pub default: HExpr,
}

#[derive(Clone, Debug)]
pub struct MemInfo {
    pub name: String,
    pub span: Span,
    pub ty: Ty,
    pub init: HExpr,
}

/// What a state equation assigns.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum Target {
    Output(OutputId),
    Local(u32),
}

#[derive(Clone, Debug)]
pub struct Equation {
    pub target: Target,
    pub expr: HExpr,
    pub span: Span,
}

#[derive(Clone, Debug)]
pub struct TransitionInfo {
    pub prio: Option<u32>,
    pub guard: HExpr,
    pub target: StateId,
    pub span: Span,
    pub target_span: Span,
}

#[derive(Clone, Debug)]
pub struct StateInfo {
    pub name: String,
    pub span: Span,
    pub is_final: bool,
    pub mems: Vec<MemInfo>,
    /// Entry actions assign mems of this state: (mem index, value).
    pub entry: Vec<(u32, HExpr, Span)>,
    /// In evaluation order (dependencies first). Targets the state does not
    /// assign take their default; see `MachineInfo::owned`.
    pub equations: Vec<Equation>,
    /// In firing order: by `prio`, then text order.
    pub transitions: Vec<TransitionInfo>,
}

#[derive(Clone, Debug)]
pub struct MachineInfo {
    pub name: String,
    pub span: Span,
    pub initial: StateId,
    pub initial_span: Span,
    pub locals: Vec<LocalInfo>,
    pub states: Vec<StateInfo>,
    /// Outputs this machine writes.
    pub outputs: Vec<OutputId>,
}

#[derive(Clone, Debug)]
pub struct PrevInfo {
    pub source: HExpr,
    pub init: f64,
    pub span: Span,
}

#[derive(Clone, Debug)]
pub struct HeldInfo {
    pub cond: HExpr,
    pub steps: u32,
    pub span: Span,
    /// The machine whose guard it appears in, if any (for lints).
    pub owner: Option<MachineId>,
}

#[derive(Clone, Debug)]
pub struct LatchInfo {
    pub set: HExpr,
    pub reset: HExpr,
    pub span: Span,
}

/// One node of the per-step schedule.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum Node {
    Signal(SignalId),
    Machine(MachineId),
    Held(HeldId),
    Latch(LatchId),
    /// An output no machine writes: its default expression is its equation.
    OutputDefault(OutputId),
}

#[derive(Clone, Debug)]
pub struct Allow {
    pub code: crate::diag::Code,
    pub reason: String,
    pub span: Span,
}

#[derive(Clone, Debug)]
pub struct Program {
    pub name: String,
    pub target: Option<crate::hcu::Architecture>,
    pub dt_s: f64,
    pub inputs: Vec<InputInfo>,
    pub outputs: Vec<OutputInfo>,
    pub params: Vec<ParamInfo>,
    pub tables: Vec<TableInfo>,
    pub signals: Vec<SignalInfo>,
    pub machines: Vec<MachineInfo>,
    pub prevs: Vec<PrevInfo>,
    pub helds: Vec<HeldInfo>,
    pub latches: Vec<LatchInfo>,
    /// Evaluation order of one step (S4).
    pub schedule: Vec<Node>,
    pub allows: Vec<Allow>,
    /// The times of every `after(t)` and `held(c, t)`, s (for a step that suits them).
    pub timers_s: Vec<f64>,
}

impl Program {
    pub fn node_name(&self, n: Node) -> String {
        match n {
            Node::Signal(s) => format!("signal `{}`", self.signals[s.ix()].name),
            Node::Machine(m) => format!("machine `{}`", self.machines[m.ix()].name),
            Node::Held(_) => "`held(…)`".into(),
            Node::Latch(_) => "`latch(…)`".into(),
            Node::OutputDefault(o) => format!("output `{}`", self.outputs[o.ix()].name),
        }
    }
}
