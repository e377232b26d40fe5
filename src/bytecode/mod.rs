//! Bytecode: three-address ops over the `f64` slot file (`docs/compiler.md`, "Bytecode design").

pub mod chunk;
pub mod disasm;
pub mod emit;
pub mod liveness;
pub mod op;
pub mod verify;

pub use chunk::Chunk;
pub use op::Op;
