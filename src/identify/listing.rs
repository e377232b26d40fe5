//! The free values as the text and HTML reports list them. A real table has
//! dozens of cells and most runs reach few of them, so the cells of a table
//! that the runs leave unidentified are gathered into one entry per table
//! instead of a line each; params and the other cells keep their own line.
//! (The JSON lists every value.)

use super::search::Role;
use super::ValueReport;

/// One entry of the listing.
#[derive(Debug)]
pub enum Listed<'a> {
    One(&'a ValueReport),
    /// Two or more unidentified cells of `table`, each keeping its prior.
    Kept {
        table: &'a str,
        cells: Vec<&'a ValueReport>,
    },
}

/// The table a value is a cell of (`name[coordinates]`), `None` for a param.
fn table_of(name: &str) -> Option<&str> {
    name.find('[').map(|i| &name[..i])
}

/// The coordinates of a cell (`g=1, trq=0`), the whole name for a param.
pub fn coordinates(name: &str) -> &str {
    match name.find('[') {
        Some(i) => name[i + 1..].trim_end_matches(']'),
        None => name,
    }
}

/// The gathered cells as the reports print them: coordinates and prior.
pub fn cell_labels(cells: &[&ValueReport]) -> Vec<String> {
    cells
        .iter()
        .map(|c| format!("{} ({})", coordinates(&c.name), super::emit::short(c.prior)))
        .collect()
}

/// `values` in their order, each table's unidentified cells gathered after
/// its last cell (left as single lines where a table has only one).
pub fn listing(values: &[ValueReport]) -> Vec<Listed<'_>> {
    let mut out = Vec::new();
    let mut k = 0;
    while k < values.len() {
        let Some(table) = table_of(&values[k].name) else {
            out.push(Listed::One(&values[k]));
            k += 1;
            continue;
        };
        let end = k + values[k..]
            .iter()
            .take_while(|v| table_of(&v.name) == Some(table))
            .count();
        let (kept, shown): (Vec<_>, Vec<_>) = values[k..end].iter().partition(|v| v.role == Role::Unidentified);
        if kept.len() < 2 {
            out.extend(values[k..end].iter().map(Listed::One));
        } else {
            out.extend(shown.into_iter().map(Listed::One));
            out.push(Listed::Kept { table, cells: kept });
        }
        k = end;
    }
    out
}

/// A first guess's numbers as the reports give them: `41.2 kWh` for a
/// param, `trq=0: 40, trq=500: 33.1 km/h` for table cells.
pub fn guess_values(g: &super::FirstGuess) -> String {
    let shown: Vec<String> = g
        .values
        .iter()
        .zip(&g.cells)
        .map(|(v, c)| {
            let v = super::emit::short(*v);
            if table_of(c).is_some() {
                format!("{}: {v}", coordinates(c))
            } else {
                v
            }
        })
        .collect();
    match g.unit.as_str() {
        "1" | "" => shown.join(", "),
        u => format!("{} {u}", shown.join(", ")),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn v(name: &str, role: Role) -> ValueReport {
        ValueReport {
            name: name.into(),
            unit: "Nm".into(),
            prior: 1.0,
            fitted: 1.0,
            lo: None,
            hi: None,
            role,
            at_bound: false,
            plausible: None,
            trades_with: Vec::new(),
            run_spread: None,
        }
    }

    #[test]
    fn unidentified_cells_are_gathered_per_table_and_nothing_is_lost() {
        let vals = [
            v("k", Role::Unidentified),
            v("t[x=0]", Role::Unidentified),
            v("t[x=1]", Role::Split),
            v("t[x=2]", Role::Unidentified),
            v("u[x=0]", Role::Unidentified),
            v("u[x=1]", Role::Decision),
            v("w[x=0]", Role::Unidentified),
            v("w[x=1]", Role::Unidentified),
        ];
        let l = listing(&vals);
        let names = |e: &Listed| match e {
            Listed::One(v) => vec![v.name.clone()],
            Listed::Kept { table, cells } => cells
                .iter()
                .map(|c| format!("{table}:{}", coordinates(&c.name)))
                .collect(),
        };
        let all: Vec<Vec<String>> = l.iter().map(names).collect();
        assert_eq!(
            all,
            vec![
                vec!["k".to_string()],
                vec!["t[x=1]".into()],
                vec!["t:x=0".into(), "t:x=2".into()],
                // One unidentified cell stays a line of its own.
                vec!["u[x=0]".into()],
                vec!["u[x=1]".into()],
                vec!["w:x=0".into(), "w:x=1".into()],
            ]
        );
    }
}
