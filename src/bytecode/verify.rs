//! Bytecode verifier: run after every emit. A chunk that verifies cannot
//! make the VM index out of bounds or loop: every slot, table and input
//! index is in range, only writable slots are written, lookups match their
//! table's arity and shape, and every jump goes forward within the code.

use super::chunk::Chunk;
use super::op::Op;
use crate::hcu::signals::INPUTS;
use crate::lower::ir::SlotKind;

#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum VerifyError {
    #[error("pc {pc}: slot {slot} out of range ({n} slots)")]
    SlotOutOfRange { pc: usize, slot: usize, n: usize },
    #[error("pc {pc}: writes read-only slot {slot} ({kind:?})")]
    WritesReadOnly { pc: usize, slot: usize, kind: SlotKind },
    #[error("pc {pc}: jump to {to} is not forward within the code (len {len})")]
    BadJump { pc: usize, to: usize, len: usize },
    #[error("pc {pc}: table {t} does not exist or does not have the right number of axes")]
    BadTable { pc: usize, t: usize },
    #[error("table {t}: data length {len} does not match its axes")]
    BadTableShape { t: usize, len: usize },
    #[error("span table has {spans} entries for {code} instructions")]
    SpanTable { spans: usize, code: usize },
    #[error("slot tables disagree in length")]
    SlotTables,
    #[error("input binding {i}: bad slot or signal")]
    BadInput { i: usize },
    #[error("output binding {i}: bad slot")]
    BadOutput { i: usize },
}

pub fn verify(c: &Chunk) -> Result<(), VerifyError> {
    let n = c.slot_init.len();
    if c.slot_names.len() != n || c.slot_kinds.len() != n {
        return Err(VerifyError::SlotTables);
    }
    if c.spans.len() != c.code.len() {
        return Err(VerifyError::SpanTable {
            spans: c.spans.len(),
            code: c.code.len(),
        });
    }
    for (t, tab) in c.tables.iter().enumerate() {
        let want: usize = tab.axes.iter().map(|a| a.len()).product();
        if tab.axes.is_empty() || tab.axes.len() > 2 || tab.data.len() != want || want == 0 {
            return Err(VerifyError::BadTableShape { t, len: tab.data.len() });
        }
    }
    for (pc, op) in c.code.iter().enumerate() {
        for s in op.slots() {
            if s as usize >= n {
                return Err(VerifyError::SlotOutOfRange {
                    pc,
                    slot: s as usize,
                    n,
                });
            }
        }
        if let Some(d) = op.dst() {
            let kind = c.slot_kinds[d as usize];
            if matches!(kind, SlotKind::Const | SlotKind::Input | SlotKind::Param) {
                return Err(VerifyError::WritesReadOnly {
                    pc,
                    slot: d as usize,
                    kind,
                });
            }
        }
        if let Some(to) = op.jump_target() {
            let to = to as usize;
            if to <= pc || to > c.code.len() {
                return Err(VerifyError::BadJump {
                    pc,
                    to,
                    len: c.code.len(),
                });
            }
        }
        match *op {
            Op::Lookup1D { t, .. } if c.tables.get(t as usize).is_none_or(|x| x.axes.len() != 1) => {
                return Err(VerifyError::BadTable { pc, t: t as usize })
            }
            Op::Lookup2D { t, .. } if c.tables.get(t as usize).is_none_or(|x| x.axes.len() != 2) => {
                return Err(VerifyError::BadTable { pc, t: t as usize })
            }
            _ => {}
        }
    }
    for (i, b) in c.inputs.iter().enumerate() {
        if b.slot.ix() >= n || b.signal >= INPUTS.len() || c.slot_kinds[b.slot.ix()] != SlotKind::Input {
            return Err(VerifyError::BadInput { i });
        }
    }
    for (i, b) in c.outputs.iter().enumerate() {
        if b.slot.ix() >= n {
            return Err(VerifyError::BadOutput { i });
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::diag::Span;

    fn chunk(code: Vec<Op>) -> Chunk {
        Chunk {
            name: "t".into(),
            dt_s: 0.1,
            spans: vec![Span::default(); code.len()],
            code,
            slot_names: vec!["a".into(), "k".into()],
            slot_kinds: vec![SlotKind::Signal, SlotKind::Const],
            slot_init: vec![0.0, 1.0],
            tables: vec![],
            inputs: vec![],
            outputs: vec![],
            machines: vec![],
        }
    }

    #[test]
    fn rejects_backward_jump_and_bad_slots() {
        assert!(verify(&chunk(vec![Op::Copy { dst: 0, src: 1 }])).is_ok());
        assert!(matches!(
            verify(&chunk(vec![Op::Copy { dst: 0, src: 1 }, Op::Jump { to: 0 }])),
            Err(VerifyError::BadJump { .. })
        ));
        assert!(matches!(
            verify(&chunk(vec![Op::Jump { to: 0 }])),
            Err(VerifyError::BadJump { .. })
        ));
        assert!(matches!(
            verify(&chunk(vec![Op::Copy { dst: 5, src: 1 }])),
            Err(VerifyError::SlotOutOfRange { .. })
        ));
        assert!(matches!(
            verify(&chunk(vec![Op::Copy { dst: 1, src: 0 }])),
            Err(VerifyError::WritesReadOnly { .. })
        ));
        assert!(matches!(
            verify(&chunk(vec![Op::Lookup1D { dst: 0, t: 0, x: 0 }])),
            Err(VerifyError::BadTable { .. })
        ));
    }
}
