//! Readable disassembly (starlark-style): the source line above each
//! instruction group, `>` on jump targets, slot names instead of numbers.

use super::chunk::Chunk;
use super::op::Op;
use crate::diag::SourceFile;
use crate::lower::ir::SlotKind;
use std::collections::BTreeSet;
use std::fmt::Write;

fn fmt_num(x: f64) -> String {
    if x == x.trunc() && x.abs() < 1e15 {
        format!("{x:.1}")
    } else {
        // Six decimals at most, trailing zeros dropped, never a bare `12.`.
        let s = format!("{x:.6}");
        let s = s.trim_end_matches('0');
        if s.ends_with('.') {
            format!("{s}0")
        } else {
            s.to_string()
        }
    }
}

fn slot(c: &Chunk, s: u16) -> String {
    let i = s as usize;
    match c.slot_kinds.get(i) {
        Some(SlotKind::Const) => fmt_num(c.slot_init[i]),
        Some(_) => c.slot_names[i].clone(),
        None => format!("?{i}"),
    }
}

pub fn disassemble(c: &Chunk, src: Option<&SourceFile>) -> String {
    let mut out = String::new();
    let n_const = c.slot_kinds.iter().filter(|k| **k == SlotKind::Const).count();
    let _ = writeln!(
        out,
        "; strategy {} (dt = {} s): {} instructions, {} slots ({} constants), {} tables",
        c.name,
        c.dt_s,
        c.code.len(),
        c.slot_init.len(),
        n_const,
        c.tables.len()
    );
    for b in &c.inputs {
        let sig = crate::hcu::signals::INPUTS.get(b.signal).map(|s| s.name).unwrap_or("?");
        let range = if b.lo.is_finite() || b.hi.is_finite() {
            format!(" clamp [{}, {}]", fmt_num(b.lo), fmt_num(b.hi))
        } else {
            String::new()
        };
        let _ = writeln!(out, "; input  {} <- plant.{sig}{range}", c.slot_names[b.slot.ix()]);
    }
    for b in &c.outputs {
        let _ = writeln!(out, "; output {} -> {:?}", b.name, b.actuator);
    }
    for (m, reg, states) in &c.machines {
        let list: Vec<String> = states.iter().enumerate().map(|(i, s)| format!("{i}={s}")).collect();
        let _ = writeln!(
            out,
            "; machine {m} ({}): {}",
            c.slot_names[*reg as usize],
            list.join(" ")
        );
    }
    for (t, tab) in c.tables.iter().enumerate() {
        let dims: Vec<String> = tab.axes.iter().map(|a| a.len().to_string()).collect();
        let _ = writeln!(
            out,
            "; table {t} {}: {}{}",
            tab.name,
            dims.join("x"),
            if tab.extrapolate { " extrapolate" } else { "" }
        );
    }
    let targets: BTreeSet<u32> = c.code.iter().filter_map(|o| o.jump_target()).collect();
    let mut last_line = None;
    for (pc, op) in c.code.iter().enumerate() {
        if let Some(src) = src {
            let sp = c.spans[pc];
            if sp.end > 0 {
                let (line, col) = src.line_col(sp.start);
                if last_line != Some((line, col)) {
                    let text = src.text.lines().nth(line - 1).unwrap_or("").trim();
                    let _ = writeln!(out, "; {}:{line}:{col}: {text}", src.name);
                    last_line = Some((line, col));
                }
            }
        }
        let mark = if targets.contains(&(pc as u32)) { ">" } else { " " };
        let body = match *op {
            Op::Select { dst, c: cc, a, b } => {
                format!("{} = {} ? {} : {}", slot(c, dst), slot(c, cc), slot(c, a), slot(c, b))
            }
            Op::Lookup1D { dst, t, x } => format!(
                "{} = {}({})",
                slot(c, dst),
                c.tables.get(t as usize).map(|t| t.name.as_str()).unwrap_or("?"),
                slot(c, x)
            ),
            Op::Lookup2D { dst, t, x, y } => format!(
                "{} = {}({}, {})",
                slot(c, dst),
                c.tables.get(t as usize).map(|t| t.name.as_str()).unwrap_or("?"),
                slot(c, x),
                slot(c, y)
            ),
            Op::Jump { to } => format!("-> {to}"),
            Op::JumpIfFalse { c: cc, to } => format!("if !{} -> {to}", slot(c, cc)),
            Op::JumpIfNotState { reg, state, to } => {
                let name = state_name(c, reg, state);
                format!("if {} != {name} -> {to}", slot(c, reg))
            }
            Op::SwitchState { reg, timer, state } => {
                format!(
                    "{} = {}, {} = 0",
                    slot(c, reg),
                    state_name(c, reg, state),
                    slot(c, timer)
                )
            }
            Op::Tick { timer } => format!("{} += 1", slot(c, timer)),
            // Copy, unary and binary ops: `dst = a[, b]`, operands as `Op::slots` lists them.
            _ => {
                let s: Vec<String> = op.slots().into_iter().map(|x| slot(c, x)).collect();
                match s.split_first() {
                    Some((dst, args)) => format!("{dst} = {}", args.join(", ")),
                    None => String::new(),
                }
            }
        };
        let _ = writeln!(out, "{mark}{pc:>4}  {:<14} {body}", op.mnemonic());
    }
    out
}

fn state_name(c: &Chunk, reg: u16, state: u16) -> String {
    c.machines
        .iter()
        .find(|m| m.1 == reg)
        .and_then(|m| m.2.get(state as usize))
        .cloned()
        .unwrap_or_else(|| state.to_string())
}
