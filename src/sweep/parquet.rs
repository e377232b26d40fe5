//! `cases.parquet`: a sweep's table (the columns and values of `cases.csv`)
//! as Parquet, for pandas / Polars / DuckDB / Spark users with millions of
//! rows: typed columns (case INT64, figures DOUBLE, labels UTF-8 strings,
//! `checks_pass` BOOLEAN; empty cells are nulls), Snappy-compressed pages,
//! row groups of [`ROW_GROUP`] rows written as they fill, so memory stays
//! bounded. Written from the JSON Lines rows like the CSV, so shards merged
//! give the same bytes as the unsharded sweep.

use super::row::{columns, Field, Kind};
use parquet::basic::{Compression, LogicalType, Repetition, Type as Physical};
use parquet::data_type::{BoolType, ByteArray, ByteArrayType, DoubleType, Int64Type};
use parquet::file::properties::WriterProperties;
use parquet::file::writer::SerializedFileWriter;
use parquet::schema::types::Type;
use std::io::Write;
use std::sync::Arc;

/// Rows per row group.
pub const ROW_GROUP: usize = 65_536;

/// A Parquet file being written row by row.
pub struct ParquetRows<W: Write + Send> {
    writer: SerializedFileWriter<W>,
    kinds: Vec<Kind>,
    pending: Vec<Vec<Field>>,
}

fn err(e: parquet::errors::ParquetError) -> String {
    format!("parquet: {e}")
}

impl<W: Write + Send> ParquetRows<W> {
    /// A file with the table's columns for the swept `params` and `tables`.
    pub fn new(w: W, params: &[String], tables: &[String]) -> Result<ParquetRows<W>, String> {
        let cols = columns(params, tables);
        let mut fields = Vec::with_capacity(cols.len());
        for (name, kind) in &cols {
            let (physical, repetition, string) = match kind {
                Kind::Int => (Physical::INT64, Repetition::REQUIRED, false),
                Kind::Num => (Physical::DOUBLE, Repetition::OPTIONAL, false),
                Kind::Label => (Physical::BYTE_ARRAY, Repetition::REQUIRED, true),
                Kind::Text => (Physical::BYTE_ARRAY, Repetition::OPTIONAL, true),
                Kind::Flag => (Physical::BOOLEAN, Repetition::OPTIONAL, false),
            };
            let t = Type::primitive_type_builder(name, physical)
                .with_repetition(repetition)
                .with_logical_type(string.then_some(LogicalType::String))
                .build()
                .map_err(err)?;
            fields.push(Arc::new(t));
        }
        let schema = Type::group_type_builder("sweep")
            .with_fields(fields)
            .build()
            .map_err(err)?;
        let props = WriterProperties::builder()
            .set_compression(Compression::SNAPPY)
            .set_created_by(format!("emsc {}", env!("CARGO_PKG_VERSION")))
            .build();
        let writer = SerializedFileWriter::new(w, Arc::new(schema), Arc::new(props)).map_err(err)?;
        Ok(ParquetRows {
            writer,
            kinds: cols.into_iter().map(|(_, k)| k).collect(),
            pending: Vec::new(),
        })
    }

    /// One row's [`super::row::fields`].
    pub fn push(&mut self, row: Vec<Field>) -> Result<(), String> {
        if row.len() != self.kinds.len() {
            return Err(format!(
                "parquet: a row of {} fields for {} columns",
                row.len(),
                self.kinds.len()
            ));
        }
        self.pending.push(row);
        if self.pending.len() >= ROW_GROUP {
            self.flush()?;
        }
        Ok(())
    }

    fn flush(&mut self) -> Result<(), String> {
        if self.pending.is_empty() {
            return Ok(());
        }
        let rows = std::mem::take(&mut self.pending);
        let mut rg = self.writer.next_row_group().map_err(err)?;
        let mut c = 0;
        while let Some(mut col) = rg.next_column().map_err(err)? {
            match self.kinds[c] {
                Kind::Int => {
                    let v: Vec<i64> = rows
                        .iter()
                        .map(|r| if let Field::Int(i) = r[c] { i } else { -1 })
                        .collect();
                    col.typed::<Int64Type>().write_batch(&v, None, None).map_err(err)?;
                }
                Kind::Num => {
                    let (v, def) = present(rows.iter().map(|r| if let Field::Num(x) = r[c] { x } else { None }));
                    col.typed::<DoubleType>()
                        .write_batch(&v, Some(&def), None)
                        .map_err(err)?;
                }
                Kind::Flag => {
                    let (v, def) = present(rows.iter().map(|r| if let Field::Flag(b) = r[c] { b } else { None }));
                    col.typed::<BoolType>().write_batch(&v, Some(&def), None).map_err(err)?;
                }
                kind @ (Kind::Label | Kind::Text) => {
                    let text = rows.iter().map(|r| match &r[c] {
                        Field::Text(s) => s.as_deref().map(ByteArray::from),
                        _ => None,
                    });
                    if kind == Kind::Label {
                        let v: Vec<ByteArray> = text.map(|s| s.unwrap_or_else(|| ByteArray::from(""))).collect();
                        col.typed::<ByteArrayType>().write_batch(&v, None, None).map_err(err)?;
                    } else {
                        let (v, def) = present(text);
                        col.typed::<ByteArrayType>()
                            .write_batch(&v, Some(&def), None)
                            .map_err(err)?;
                    }
                }
            }
            col.close().map_err(err)?;
            c += 1;
        }
        rg.close().map_err(err)?;
        Ok(())
    }

    /// Writes the last row group and the footer.
    pub fn finish(mut self) -> Result<W, String> {
        self.flush()?;
        self.writer.into_inner().map_err(err)
    }
}

/// The present values and the definition levels (1 present, 0 null) of an optional column.
fn present<T>(x: impl Iterator<Item = Option<T>>) -> (Vec<T>, Vec<i16>) {
    let (mut v, mut def) = (Vec::new(), Vec::new());
    for a in x {
        def.push(i16::from(a.is_some()));
        v.extend(a);
    }
    (v, def)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sweep::row::fields;
    use parquet::file::reader::{FileReader, SerializedFileReader};
    use parquet::record::Field as Pf;

    #[test]
    fn a_failed_case_is_nulls_and_its_error() {
        let (p, t) = (vec!["k_hys".to_string()], vec!["v_hyb_cs".to_string()]);
        let ok = serde_json::json!({"case": 0, "vehicle": "v3", "strategy": "s.ems", "cycle": "nedc",
            "user_mode": 0.0, "soc0_pct": 13.0, "params": {"k_hys": 0.8}, "table_scales": {"v_hyb_cs": 1.2},
            "error": null, "summary": {"co2_g_per_km": 141.5, "soc_start_pct": 13.0, "soc_end_pct": 13.5},
            "checks": {"findings": []}});
        let failed = serde_json::json!({"case": 1, "vehicle": "v3", "strategy": "s.ems", "cycle": "nedc",
            "user_mode": 0.0, "soc0_pct": null, "params": {"k_hys": 0.9}, "table_scales": {"v_hyb_cs": 1.2},
            "error": "the plant does not build, for a reason", "summary": null, "checks": null});
        let path = std::env::temp_dir().join(format!("emsc-parquet-{}.parquet", std::process::id()));
        let mut w = ParquetRows::new(std::fs::File::create(&path).unwrap(), &p, &t).unwrap();
        for r in [&ok, &failed] {
            w.push(fields(r, &p, &t)).unwrap();
        }
        w.finish().unwrap();
        let r = SerializedFileReader::new(std::fs::File::open(&path).unwrap()).unwrap();
        let rows: Vec<Vec<(String, Pf)>> = r
            .get_row_iter(None)
            .unwrap()
            .map(|x| x.unwrap().into_columns())
            .collect();
        let _ = std::fs::remove_file(&path);
        let get = |row: usize, name: &str| rows[row].iter().find(|(n, _)| n == name).unwrap().1.clone();
        assert_eq!(rows.len(), 2);
        assert_eq!(get(0, "case"), Pf::Long(0));
        assert_eq!(get(0, "co2_g_per_km"), Pf::Double(141.5));
        assert_eq!(get(0, "delta_soc_pct"), Pf::Double(0.5));
        assert_eq!(get(0, "checks_pass"), Pf::Bool(true));
        assert_eq!(get(0, "error"), Pf::Null);
        assert_eq!(get(1, "soc0_pct"), Pf::Null);
        assert_eq!(get(1, "co2_g_per_km"), Pf::Null);
        assert_eq!(get(1, "checks_pass"), Pf::Null);
        assert_eq!(get(1, "scale_v_hyb_cs"), Pf::Double(1.2));
        assert_eq!(
            get(1, "error"),
            Pf::Str("the plant does not build, for a reason".into())
        );
    }
}
