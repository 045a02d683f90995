//! A trace in Parquet (trace.parquet): the columns of trace.csv, typed (f64, the flags g as
//! booleans), snappy-compressed, read by pandas, polars and pyarrow without a conversion. A
//! sweep's runs hold one each, beside trace.csv.

use esaa_cosim::trace::{columns, Trace};
use parquet::basic::Compression;
use parquet::data_type::{BoolType, DoubleType};
use parquet::file::properties::WriterProperties;
use parquet::file::writer::SerializedFileWriter;
use parquet::schema::parser::parse_message_type;
use std::path::Path;
use std::sync::Arc;

/// Bytes of values buffered for one row group (about: the flags count as 8).
const ROW_GROUP_BYTES: usize = 8 << 20;

/// Writes every row of `trace` to `path` as Parquet, in row groups of about 8 MB.
pub fn write(trace: &Trace, path: &Path) -> std::io::Result<()> {
    let n = trace.n;
    let names = columns(n);
    let fields: Vec<String> = (names.iter().enumerate())
        .map(|(i, name)| {
            let kind = if (5 + n..5 + 2 * n).contains(&i) {
                "boolean"
            } else {
                "double"
            };
            format!("required {kind} {name};")
        })
        .collect();
    let schema = parse_message_type(&format!("message trace {{ {} }}", fields.join(" ")))
        .map_err(std::io::Error::other)?;
    let props = WriterProperties::builder()
        .set_compression(Compression::SNAPPY)
        .build();
    let file = std::fs::File::create(path)?;
    let mut writer = SerializedFileWriter::new(file, Arc::new(schema), Arc::new(props))
        .map_err(std::io::Error::other)?;
    let rows = (ROW_GROUP_BYTES / (8 * names.len())).max(1);
    let mut reals: Vec<Vec<f64>> = vec![Vec::with_capacity(rows); 5 + 2 * n];
    let mut flags: Vec<Vec<bool>> = vec![Vec::with_capacity(rows); n];
    let mut flush = |reals: &mut Vec<Vec<f64>>, flags: &mut Vec<Vec<bool>>| {
        let mut group = writer.next_row_group().map_err(std::io::Error::other)?;
        let mut i = 0;
        while let Some(mut column) = group.next_column().map_err(std::io::Error::other)? {
            let written = if (5 + n..5 + 2 * n).contains(&i) {
                let values = &mut flags[i - 5 - n];
                let w = column.typed::<BoolType>().write_batch(values, None, None);
                values.clear();
                w
            } else {
                let values = &mut reals[if i < 5 + n { i } else { i - n }];
                let w = column.typed::<DoubleType>().write_batch(values, None, None);
                values.clear();
                w
            };
            written.map_err(std::io::Error::other)?;
            column.close().map_err(std::io::Error::other)?;
            i += 1;
        }
        group.close().map_err(std::io::Error::other)?;
        Ok::<(), std::io::Error>(())
    };
    let mut buffered = 0;
    trace.for_each_row(|row| {
        for (column, x) in reals.iter_mut().zip(row.head) {
            column.push(x);
        }
        for i in 0..n {
            reals[5 + i].push(row.u[i]);
            flags[i].push(row.g[i]);
            reals[5 + n + i].push(row.temps[i]);
        }
        buffered += 1;
        if buffered == rows {
            buffered = 0;
            flush(&mut reals, &mut flags)?;
        }
        Ok(())
    })?;
    if buffered > 0 {
        flush(&mut reals, &mut flags)?;
    }
    writer.close().map_err(std::io::Error::other)?;
    Ok(())
}
