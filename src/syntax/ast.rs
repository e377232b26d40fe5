//! The syntax tree of an `.ems` file. Every node carries its byte span.

use crate::diag::Span;

#[derive(Clone, Debug, PartialEq)]
pub struct Ident {
    pub name: String,
    pub span: Span,
}

#[derive(Clone, Debug, PartialEq)]
pub struct File {
    pub name: Ident,
    /// Architecture the strategy targets (`strategy x for p2;`).
    pub target: Option<Ident>,
    pub items: Vec<Item>,
}

#[derive(Clone, Debug, PartialEq)]
pub enum Item {
    Input(InputDecl),
    Output(OutputDecl),
    Param(ParamDecl),
    Table(TableDecl),
    Signal(SignalDecl),
    Machine(MachineDecl),
    Allow(AllowDecl),
}

#[derive(Clone, Debug, PartialEq)]
pub enum TypeRef {
    Bool(Span),
    Mode(Span),
    Unit(UnitRef),
}

impl TypeRef {
    pub fn span(&self) -> Span {
        match self {
            TypeRef::Bool(s) | TypeRef::Mode(s) => *s,
            TypeRef::Unit(u) => u.span,
        }
    }
}

/// A unit as written (`km/h`); resolved to a `units::Unit` by sema.
#[derive(Clone, Debug, PartialEq)]
pub struct UnitRef {
    pub text: String,
    pub span: Span,
}

#[derive(Clone, Debug, PartialEq)]
pub struct InputDecl {
    pub names: Vec<Ident>,
    pub ty: TypeRef,
    pub range: Option<(Expr, Expr)>,
    pub span: Span,
}

#[derive(Clone, Debug, PartialEq)]
pub struct OutputDecl {
    pub name: Ident,
    pub ty: TypeRef,
    pub default: Option<Expr>,
    pub span: Span,
}

#[derive(Clone, Debug, PartialEq)]
pub struct ParamDecl {
    pub name: Ident,
    pub ty: TypeRef,
    pub value: Option<Expr>,
    /// `fit in [lo, hi]`: free for `emsc identify`.
    pub fit: Option<FitDecl>,
    pub span: Span,
}

/// `fit` or `fit in [lo, hi]` after a param's value or a table's unit.
#[derive(Clone, Debug, PartialEq)]
pub struct FitDecl {
    pub range: Option<(Expr, Expr)>,
    pub span: Span,
}

#[derive(Clone, Debug, PartialEq)]
pub struct Axis {
    pub name: Ident,
    pub unit: UnitRef,
}

#[derive(Clone, Debug, PartialEq)]
pub struct NumList {
    pub items: Vec<NumItem>,
    pub span: Span,
}

#[derive(Clone, Debug, PartialEq)]
pub enum NumItem {
    Num(f64, Span),
    List(NumList),
}

#[derive(Clone, Debug, PartialEq)]
pub struct TableRow {
    pub key: Ident,
    pub values: NumList,
}

#[derive(Clone, Debug, PartialEq)]
pub struct TableBody {
    pub rows: Vec<TableRow>,
    pub extrapolate: Option<Span>,
    pub span: Span,
}

#[derive(Clone, Debug, PartialEq)]
pub struct TableDecl {
    pub name: Ident,
    pub axes: Vec<Axis>,
    pub out_unit: UnitRef,
    /// `fit` (optionally with a range for every cell): free for `emsc identify`.
    pub fit: Option<FitDecl>,
    /// Inline data; `None` means the vehicle's calibration supplies it.
    pub body: Option<TableBody>,
    pub span: Span,
}

#[derive(Clone, Debug, PartialEq)]
pub struct SignalDecl {
    pub name: Ident,
    pub ty: Option<TypeRef>,
    pub expr: Expr,
    pub span: Span,
}

#[derive(Clone, Debug, PartialEq)]
pub struct AllowDecl {
    pub code: Ident,
    pub reason: String,
    pub span: Span,
}

#[derive(Clone, Debug, PartialEq)]
pub struct MachineDecl {
    pub name: Ident,
    pub initial: Ident,
    pub locals: Vec<LocalDecl>,
    pub states: Vec<StateDecl>,
    pub span: Span,
}

/// A machine-scoped variable: each state may assign it; otherwise the default holds.
#[derive(Clone, Debug, PartialEq)]
pub struct LocalDecl {
    pub name: Ident,
    pub ty: TypeRef,
    pub default: Expr,
    pub span: Span,
}

#[derive(Clone, Debug, PartialEq)]
pub struct StateDecl {
    pub name: Ident,
    pub is_final: bool,
    pub mems: Vec<MemDecl>,
    pub entry: Vec<Assign>,
    pub equations: Vec<Assign>,
    pub transitions: Vec<Transition>,
    pub span: Span,
}

#[derive(Clone, Debug, PartialEq)]
pub struct MemDecl {
    pub name: Ident,
    pub ty: TypeRef,
    pub init: Expr,
    pub span: Span,
}

#[derive(Clone, Debug, PartialEq)]
pub struct Assign {
    pub target: Ident,
    pub expr: Expr,
    pub span: Span,
}

#[derive(Clone, Debug, PartialEq)]
pub struct Transition {
    pub prio: Option<(u32, Span)>,
    pub guard: Expr,
    pub target: Ident,
    pub span: Span,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum UnOp {
    Neg,
    Not,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum BinOp {
    Add,
    Sub,
    Mul,
    Div,
    Lt,
    Le,
    Gt,
    Ge,
    Eq,
    Ne,
    And,
    Or,
}

impl BinOp {
    pub fn symbol(self) -> &'static str {
        match self {
            BinOp::Add => "+",
            BinOp::Sub => "-",
            BinOp::Mul => "*",
            BinOp::Div => "/",
            BinOp::Lt => "<",
            BinOp::Le => "<=",
            BinOp::Gt => ">",
            BinOp::Ge => ">=",
            BinOp::Eq => "==",
            BinOp::Ne => "!=",
            BinOp::And => "&&",
            BinOp::Or => "||",
        }
    }
    pub fn is_comparison(self) -> bool {
        matches!(
            self,
            BinOp::Lt | BinOp::Le | BinOp::Gt | BinOp::Ge | BinOp::Eq | BinOp::Ne
        )
    }
}

#[derive(Clone, Debug, PartialEq)]
pub struct Arg {
    pub label: Option<Ident>,
    pub expr: Expr,
}

#[derive(Clone, Debug, PartialEq)]
pub struct Expr {
    pub kind: ExprKind,
    pub span: Span,
}

#[derive(Clone, Debug, PartialEq)]
pub enum ExprKind {
    /// A number with an optional unit (`60 km/h`).
    Num(f64, Option<UnitRef>),
    Bool(bool),
    /// `#ev`
    ModeLit(String),
    Name(Ident),
    /// `Machine.local`
    Path(Ident, Ident),
    /// `in(Machine.State)`
    InState(Ident, Ident),
    Unary(UnOp, Box<Expr>),
    Binary(BinOp, Box<Expr>, Box<Expr>),
    If(Box<Expr>, Box<Expr>, Box<Expr>),
    Call(Ident, Vec<Arg>),
}

impl Expr {
    /// Visit this expression and all sub-expressions, parents first.
    pub fn walk<'a>(&'a self, f: &mut dyn FnMut(&'a Expr)) {
        f(self);
        match &self.kind {
            ExprKind::Unary(_, a) => a.walk(f),
            ExprKind::Binary(_, a, b) => {
                a.walk(f);
                b.walk(f);
            }
            ExprKind::If(c, a, b) => {
                c.walk(f);
                a.walk(f);
                b.walk(f);
            }
            ExprKind::Call(_, args) => {
                for a in args {
                    a.expr.walk(f);
                }
            }
            _ => {}
        }
    }
}
