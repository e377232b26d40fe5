//! A strategy compiled with some params kept as slots
//! (`CompileInput::tunable`) runs other values of them without a new
//! compile: [`Compiled::tuned_vm`] writes the values where a compile with
//! them in the calibration would have put them, to the bit - the param
//! slots, the reset values the lowering derives from them, the tables.
//! [`Compiled::same_but_tunables`] checks that nothing else depends on them.

use super::Compiled;
use crate::hcu::TableCal;
use crate::lower::ir::SlotKind;
use crate::sema::hir::{HExpr, HKind};
use crate::vm::Vm;

impl Compiled {
    /// A param's value in its declared unit.
    pub fn param_declared(&self, name: &str) -> Option<f64> {
        let p = self.program.params.iter().find(|p| p.name == name)?;
        Some(p.value / p.unit.as_ref().map(|u| u.scale).unwrap_or(1.0))
    }

    /// A table as calibration values (declared units), as a vehicle file would give it.
    pub fn table_calibration(&self, name: &str) -> Option<TableCal> {
        let t = self.program.tables.iter().find(|t| t.name == name)?;
        Some(TableCal {
            axes: t
                .axes
                .iter()
                .map(|a| a.points.iter().map(|p| p / a.unit.scale).collect())
                .collect(),
            data: t.data.iter().map(|d| d / t.out_unit.scale).collect(),
            extrapolate: t.extrapolate,
        })
    }

    /// The VM of this program with `params` (declared units, each compiled
    /// tunable) and `tables` (calibration values) set as the binder and the
    /// lowering would set them.
    pub fn tuned_vm(&self, params: &[(String, f64)], tables: &[(String, TableCal)]) -> Result<Vm, String> {
        let mut chunk = self.chunk.clone();
        let mut values = self.program.params.clone();
        for (name, x) in params {
            let p = values
                .iter_mut()
                .find(|p| &p.name == name)
                .ok_or_else(|| format!("`{name}` is not a param"))?;
            // As the binder: the calibration value times the unit's scale.
            p.value = x * p.unit.as_ref().map(|u| u.scale).unwrap_or(1.0);
            let slot = self
                .param_slot(name)
                .ok_or_else(|| format!("`{name}` was not compiled tunable"))?;
            chunk.slot_init[slot] = p.value;
        }
        let names: Vec<String> = params.iter().map(|(n, _)| n.clone()).collect();
        for (slot, e) in self.derived_inits(&names) {
            // As the lowering's reset value: the constant, or 0 when it is none.
            chunk.slot_init[slot] = crate::sema::types::const_eval(e, &values).unwrap_or(0.0);
        }
        for (name, cal) in tables {
            let info = self
                .program
                .tables
                .iter()
                .find(|t| &t.name == name)
                .ok_or_else(|| format!("`{name}` is not a table"))?;
            let tb = chunk
                .tables
                .iter_mut()
                .find(|t| &t.name == name)
                .ok_or_else(|| format!("`{name}` is not a table"))?;
            if cal.axes.len() != info.axes.len()
                || cal.axes.iter().zip(&info.axes).any(|(c, a)| c.len() != a.points.len())
                || cal.data.len() != info.data.len()
            {
                return Err(format!("table `{name}`: another shape needs a compile"));
            }
            tb.axes = cal
                .axes
                .iter()
                .zip(&info.axes)
                .map(|(ax, a)| ax.iter().map(|x| x * a.unit.scale).collect())
                .collect();
            tb.data = cal.data.iter().map(|x| x * info.out_unit.scale).collect();
            tb.extrapolate = cal.extrapolate;
        }
        Vm::new(chunk).map_err(|e| e.to_string())
    }

    /// Whether `other` - the same strategy compiled with other values of
    /// this program's tunable params and of the `tables` - is this program
    /// but for those values: then [`Compiled::tuned_vm`] stands for a
    /// compile. A param the compiler needs as a number (a timer's duration,
    /// a `prev` initial value, another param's value) makes them differ.
    pub fn same_but_tunables(&self, other: &Compiled, tables: &[String]) -> bool {
        let names: Vec<String> = (0..self.chunk.n_slots())
            .filter(|&i| self.chunk.slot_kinds[i] == SlotKind::Param)
            .map(|i| self.chunk.slot_names[i].clone())
            .collect();
        let recomputed: Vec<usize> = self.derived_inits(&names).into_iter().map(|(s, _)| s).collect();
        let (mut a, mut b) = (self.chunk.clone(), other.chunk.clone());
        for c in [&mut a, &mut b] {
            for i in 0..c.slot_init.len() {
                if c.slot_kinds.get(i) == Some(&SlotKind::Param) || recomputed.contains(&i) {
                    c.slot_init[i] = 0.0;
                }
            }
            for tb in c.tables.iter_mut().filter(|t| tables.contains(&t.name)) {
                tb.data.clear();
                tb.axes.clear();
            }
        }
        a == b
    }

    /// The slots whose reset value the lowering computes from one of the
    /// `swept` params (an output's default, a machine local's initial
    /// value), with the expression it computes it from.
    fn derived_inits(&self, swept: &[String]) -> Vec<(usize, &HExpr)> {
        let prog = &self.program;
        let mentions = |e: &HExpr| {
            let mut found = false;
            e.walk(&mut |x| {
                if let HKind::Param(i) = &x.kind {
                    found |= prog.params.get(i.ix()).is_some_and(|p| swept.contains(&p.name));
                }
            });
            found
        };
        let slot = |name: &str, kind: SlotKind| {
            (0..self.chunk.n_slots()).find(|&i| self.chunk.slot_kinds[i] == kind && self.chunk.slot_names[i] == name)
        };
        let mut out = Vec::new();
        for o in &prog.outputs {
            if let Some(d) = o.default.as_ref().filter(|d| mentions(d)) {
                out.extend(slot(&o.name, SlotKind::Output).map(|s| (s, d)));
            }
        }
        for m in &prog.machines {
            for x in m.locals.iter().filter(|x| mentions(&x.default)) {
                out.extend(slot(&format!("{}.{}", m.name, x.name), SlotKind::Local).map(|s| (s, &x.default)));
            }
        }
        out
    }
}
