//! Writing runs: CSV (one file per case) and the binary frames of the `--serve` protocol.

use crate::master::Run;
use std::io::Write;

/// `time,<signals>` then one row per recorded point; floats in their shortest exact form.
pub fn write_csv<W: Write>(run: &Run, w: &mut W) -> std::io::Result<()> {
    let cols = run.names.len() + 1;
    writeln!(w, "time,{}", run.names.join(","))?;
    let mut line = String::with_capacity(cols * 24);
    for row in run.data.chunks(cols) {
        line.clear();
        for (i, x) in row.iter().enumerate() {
            if i > 0 {
                line.push(',');
            }
            line.push_str(&format!("{x:?}"));
        }
        line.push('\n');
        w.write_all(line.as_bytes())?;
    }
    Ok(())
}

/// A JSON string literal.
pub fn json_str(s: &str) -> String {
    serde_json::to_string(s).expect("a string serializes")
}

/// The header of a run in a frame: label, columns, rows, phase starts, h.
pub fn run_header(run: &Run) -> String {
    let starts: Vec<String> = run
        .starts
        .iter()
        .map(|(n, t)| format!("{}:{}", json_str(n), json_f64(*t)))
        .collect();
    let names: Vec<String> = run.names.iter().map(|n| json_str(n)).collect();
    format!(
        "{{\"label\":{},\"columns\":[{}],\"rows\":{},\"starts\":{{{}}},\"h\":{}}}",
        json_str(&run.label),
        names.join(","),
        run.rows(),
        starts.join(","),
        json_f64(run.h)
    )
}

fn json_f64(x: f64) -> String {
    if x.is_finite() {
        format!("{x:?}")
    } else {
        "null".into()
    }
}

/// A reply of `--serve`: one JSON line `{"ok": true, "runs": [headers]}`, then each run's
/// `rows x (1 + columns)` f64 values, little-endian, row-major, time first.
pub fn write_frame<W: Write>(runs: &[Run], w: &mut W) -> std::io::Result<()> {
    let headers: Vec<String> = runs.iter().map(run_header).collect();
    writeln!(w, "{{\"ok\":true,\"runs\":[{}]}}", headers.join(","))?;
    for r in runs {
        let mut buf = Vec::with_capacity(r.data.len() * 8);
        for x in &r.data {
            buf.extend_from_slice(&x.to_le_bytes());
        }
        w.write_all(&buf)?;
    }
    w.flush()
}

/// A failed request of `--serve`: one JSON line `{"ok": false, "error": "..."}`.
pub fn write_error<W: Write>(msg: &str, w: &mut W) -> std::io::Result<()> {
    writeln!(w, "{{\"ok\":false,\"error\":{}}}", json_str(msg))?;
    w.flush()
}
