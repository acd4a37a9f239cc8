//! Human-readable variable tables generated from the same declaration as the XML (for the
//! README and the FMU's documentation page).

use crate::model::{Fmi2Model, Kind};

/// One row per variable: name, causality, type, start, unit (display unit), range, description.
pub fn variable_rows<M: Fmi2Model>() -> Vec<[String; 7]> {
    M::variables()
        .iter()
        .map(|v| {
            let (ty, start, unit, range) = match &v.kind {
                Kind::Real {
                    start,
                    min,
                    max,
                    unit,
                    display_unit,
                    ..
                } => (
                    "Real",
                    start.map(|x| format!("{x:?}")).unwrap_or_default(),
                    match (unit, display_unit) {
                        (Some(u), Some(d)) => format!("{u} ({d})"),
                        (Some(u), None) => u.to_string(),
                        _ => String::new(),
                    },
                    range(min.map(|x| format!("{x:?}")), max.map(|x| format!("{x:?}"))),
                ),
                Kind::Integer {
                    start, min, max, ..
                } => (
                    "Integer",
                    start.map(|x| x.to_string()).unwrap_or_default(),
                    String::new(),
                    range(min.map(|x| x.to_string()), max.map(|x| x.to_string())),
                ),
                Kind::Boolean { start, .. } => (
                    "Boolean",
                    start.map(|x| x.to_string()).unwrap_or_default(),
                    String::new(),
                    String::new(),
                ),
            };
            [
                v.name.to_string(),
                format!("{:?}", v.causality),
                ty.to_string(),
                start,
                unit,
                range,
                v.description.to_string(),
            ]
        })
        .collect()
}

fn range(lo: Option<String>, hi: Option<String>) -> String {
    match (lo, hi) {
        (None, None) => String::new(),
        (lo, hi) => format!("{} .. {}", lo.unwrap_or_default(), hi.unwrap_or_default()),
    }
}

/// A Markdown table of the variables.
pub fn variables_markdown<M: Fmi2Model>() -> String {
    let mut s = String::from(
        "| name | causality | type | start | unit (display) | range | description |\n\
         |---|---|---|---|---|---|---|\n",
    );
    for r in variable_rows::<M>() {
        s.push_str(&format!(
            "| `{}` | {} | {} | {} | {} | {} | {} |\n",
            r[0], r[1], r[2], r[3], r[4], r[5], r[6]
        ));
    }
    s
}
