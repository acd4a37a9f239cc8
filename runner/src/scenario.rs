//! Scenario files (`scenarios/*.json`, and the one-case scenarios the sweep writes) as typed
//! structs. The format is the one `python/drillsim/scenarios.py` documents: `rig` parameters,
//! operator `phases` of input tables with a start condition, `cases` (and `variants` x
//! `modes`), `duration`, `comm_step`, `scheme`, `input_step`, `record_step`, and an optional
//! `record` list of the signals to record. Keys the runner does not use itself (`windows`,
//! `plots`, `envelope`, ...) belong to the Python metrics and report and are accepted as they
//! are; any other key is an error that names the file, line, column and the valid keys.

use serde::Deserialize;
use std::collections::BTreeMap;
use std::f64::consts::PI;
use std::path::Path;

/// rad/s per rpm
pub const RPM: f64 = PI / 30.0;

/// The signals recorded when a scenario gives no `record` list (those of
/// `drillsim.scenarios.RECORD`).
pub const DEFAULT_RECORD: [&str; 22] = [
    "plant.omega_1",
    "plant.omega_2",
    "plant.m",
    "plant.m_1",
    "plant.m_f2",
    "plant.P_1",
    "plant.delta_alpha",
    "plant.theta_1",
    "plant.bit_stuck",
    "controller.m_1R",
    "controller.m_hat",
    "controller.omega_R",
    "controller.M_max",
    "controller.backspin_state",
    "controller.autotune_state",
    "controller.Omega_01_hat",
    "controller.Omega_02_hat",
    "controller.J_2_hat",
    "controller.c_hat",
    "controller.K_R",
    "controller.T_I",
    "controller.K_m",
];

/// A number or a boolean (JSON tables and parameters hold both; `true` counts as 1).
#[derive(Debug, Clone, Copy, Deserialize, PartialEq)]
#[serde(untagged, expecting = "a number or true/false")]
pub enum Num {
    Bool(bool),
    Num(f64),
}

impl Num {
    pub fn as_f64(self) -> f64 {
        match self {
            Num::Bool(b) => f64::from(u8::from(b)),
            Num::Num(x) => x,
        }
    }
}

#[derive(Debug, Clone, Copy, Deserialize, PartialEq)]
pub enum Unit {
    #[serde(rename = "rpm")]
    Rpm,
    #[serde(rename = "rad/s")]
    RadPerS,
    #[serde(rename = "t")]
    Tonne,
    #[serde(rename = "N.m")]
    NewtonMetre,
}

/// `[[t, value], ...]`, or a single value (held from t = 0).
#[derive(Debug, Clone, Deserialize)]
#[serde(untagged, expecting = "a list of [t, value] points or a single value")]
pub enum Points {
    List(Vec<(f64, Num)>),
    Single(Num),
}

impl Points {
    pub fn points(&self) -> Vec<(f64, Num)> {
        match self {
            Points::List(p) => p.clone(),
            Points::Single(v) => vec![(0.0, *v)],
        }
    }
}

#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct UnitTable {
    #[serde(default)]
    pub unit: Option<Unit>,
    pub points: Points,
}

/// One operator input over a phase: piecewise linear (numbers) or piecewise constant
/// (booleans), t relative to the phase start.
#[derive(Debug, Clone, Deserialize)]
#[serde(
    untagged,
    expecting = "a table: [[t, value], ...], a single value, or {\"unit\": \"rpm\", \"points\": [[t, value], ...]}"
)]
pub enum TableSpec {
    WithUnit(UnitTable),
    Plain(Points),
}

/// When a phase starts: `{"t": dt}` (dt after the previous phase started) or
/// `{"signal": "controller.autotune_state", "in": [..], "not_before": dt}`.
#[derive(Debug, Clone, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Start {
    #[serde(default)]
    pub t: Option<f64>,
    #[serde(default)]
    pub signal: Option<String>,
    #[serde(default, rename = "in")]
    pub values: Option<Vec<f64>>,
    #[serde(default)]
    pub not_before: Option<f64>,
}

/// A phase of the operator (also the shape of a case's per-phase override: the keys it has
/// replace the phase's).
#[derive(Debug, Clone, Default, Deserialize)]
#[serde(deny_unknown_fields)]
#[allow(non_snake_case)]
pub struct Phase {
    #[serde(default)]
    pub name: Option<String>,
    #[serde(default)]
    pub start: Option<Start>,
    #[serde(default)]
    pub omega_R_op: Option<TableSpec>,
    #[serde(default)]
    pub WoB: Option<TableSpec>,
    #[serde(default)]
    pub M_max_op: Option<TableSpec>,
    #[serde(default)]
    pub bit_on_bottom: Option<TableSpec>,
    #[serde(default)]
    pub autotune: Option<TableSpec>,
}

impl Phase {
    /// The tables of the phase, by operator-input name.
    pub fn tables(&self) -> Vec<(&'static str, &TableSpec)> {
        [
            ("omega_R_op", &self.omega_R_op),
            ("WoB", &self.WoB),
            ("M_max_op", &self.M_max_op),
            ("bit_on_bottom", &self.bit_on_bottom),
            ("autotune", &self.autotune),
        ]
        .into_iter()
        .filter_map(|(k, v)| v.as_ref().map(|t| (k, t)))
        .collect()
    }

    /// `self` with the keys `over` has replaced.
    fn updated(&self, over: &Phase) -> Phase {
        fn pick<T: Clone>(a: &Option<T>, b: &Option<T>) -> Option<T> {
            b.clone().or_else(|| a.clone())
        }
        Phase {
            name: pick(&self.name, &over.name),
            start: pick(&self.start, &over.start),
            omega_R_op: pick(&self.omega_R_op, &over.omega_R_op),
            WoB: pick(&self.WoB, &over.WoB),
            M_max_op: pick(&self.M_max_op, &over.M_max_op),
            bit_on_bottom: pick(&self.bit_on_bottom, &over.bit_on_bottom),
            autotune: pick(&self.autotune, &over.autotune),
        }
    }
}

pub type Params = BTreeMap<String, Num>;

#[derive(Debug, Clone, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Rig {
    #[serde(default)]
    pub plant: Params,
    #[serde(default)]
    pub controller: Params,
}

#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct OperatorSpec {
    pub phases: Vec<Phase>,
}

/// A case (or a variant, which `modes` multiplies).
#[derive(Debug, Clone, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CaseSpec {
    pub label: String,
    #[serde(default)]
    pub plant: Params,
    #[serde(default)]
    pub controller: Params,
    #[serde(default)]
    pub operator: BTreeMap<String, Phase>,
    #[serde(default)]
    pub duration: Option<f64>,
    #[serde(default)]
    pub comm_step: Option<f64>,
    #[serde(default)]
    pub variant: Option<String>,
    #[serde(default)]
    pub mode: Option<i64>,
}

#[derive(Debug, Clone, Copy, Deserialize, PartialEq, Eq)]
pub enum Scheme {
    /// both FMUs step from the values exchanged at t
    #[serde(rename = "jacobi")]
    Jacobi,
    /// the controller steps first, the plant then steps with its fresh command
    #[serde(rename = "gauss-seidel")]
    GaussSeidel,
}

#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Scenario {
    pub id: String,
    #[serde(default)]
    pub title: Option<String>,
    #[serde(default)]
    pub description: Option<String>,
    #[serde(default)]
    pub rig: Rig,
    pub operator: OperatorSpec,
    #[serde(default)]
    pub cases: Vec<CaseSpec>,
    #[serde(default)]
    pub variants: Vec<CaseSpec>,
    #[serde(default)]
    pub modes: Option<Vec<i64>>,
    pub duration: f64,
    #[serde(default)]
    pub comm_step: Option<f64>,
    #[serde(default)]
    pub scheme: Option<Scheme>,
    #[serde(default)]
    pub input_step: Option<f64>,
    #[serde(default)]
    pub record_step: Option<f64>,
    /// signals to record, `"plant.<var>"` / `"controller.<var>"`
    #[serde(default)]
    pub record: Option<Vec<String>>,
    // used by the Python metrics and report only
    #[serde(default)]
    pub windows: Option<serde_json::Value>,
    #[serde(default)]
    pub plots: Option<serde_json::Value>,
    #[serde(default)]
    pub envelope: Option<serde_json::Value>,
    #[serde(default)]
    pub slow_ramp: Option<serde_json::Value>,
    #[serde(default)]
    pub next_stand: Option<serde_json::Value>,
    #[serde(default)]
    pub restart: Option<serde_json::Value>,
    #[serde(default)]
    pub modal_f_max: Option<serde_json::Value>,
}

/// The top-level keys of a scenario file (for error messages).
pub const SCENARIO_KEYS: &str = "id, title, description, rig {plant, controller}, operator \
     {phases: [{name, start {t | signal, in, not_before}, omega_R_op, WoB, M_max_op, \
     bit_on_bottom, autotune}]}, cases [{label, plant, controller, operator, duration, \
     comm_step}], variants, modes, duration, comm_step, scheme (jacobi | gauss-seidel), \
     input_step, record_step, record, windows, plots, envelope, slow_ramp, next_stand, restart, \
     modal_f_max";

/// Parse a scenario; an error names `origin`, the line and column, and the valid keys.
pub fn parse(text: &str, origin: &str) -> Result<Scenario, String> {
    let sc: Scenario = serde_json::from_str(text).map_err(|e| {
        format!(
            "{origin}:{}:{}: {e}\n(valid scenario keys: {SCENARIO_KEYS})",
            e.line(),
            e.column()
        )
    })?;
    sc.validate().map_err(|e| format!("{origin}: {e}"))?;
    Ok(sc)
}

pub fn load(path: &Path) -> Result<Scenario, String> {
    let text = std::fs::read_to_string(path).map_err(|e| format!("{}: {e}", path.display()))?;
    parse(&text, &path.display().to_string())
}

/// One case of a scenario with everything resolved: SI parameters (`*_rpm` converted),
/// the phases with the case's overrides, and the simulation settings.
#[derive(Debug, Clone)]
pub struct ResolvedCase {
    pub label: String,
    pub plant: Params,
    pub controller: Params,
    pub phases: Vec<Phase>,
    pub duration: f64,
    /// communication step h
    pub h: f64,
    /// the grid on which operator inputs are sampled
    pub input_step: f64,
    /// record every n-th communication point
    pub record_every: usize,
    pub scheme: Scheme,
    pub record: Vec<String>,
}

/// `{"omega_init_rpm": 60}` -> `{"omega_init": 6.283...}`; keys starting with `_` dropped.
pub fn si_params(p: &Params) -> Params {
    let mut out = Params::new();
    for (k, v) in p {
        if k.starts_with('_') {
            continue;
        }
        match k.strip_suffix("_rpm") {
            Some(base) => {
                out.insert(base.to_string(), Num::Num(v.as_f64() * RPM));
            }
            None => {
                out.insert(k.clone(), *v);
            }
        }
    }
    out
}

/// Overrides of the command line (or of a caller) for every case.
#[derive(Debug, Clone, Default)]
pub struct Overrides {
    pub comm_step: Option<f64>,
    pub scheme: Option<Scheme>,
    pub record_step: Option<f64>,
}

pub fn is_boolean(input: &str) -> bool {
    matches!(input, "bit_on_bottom" | "autotune")
}

/// Piecewise-linear (numbers) or piecewise-constant (booleans) table of one input.
#[derive(Debug, Clone)]
pub struct Table {
    t: Vec<f64>,
    v: Vec<f64>,
    boolean: bool,
}

impl Table {
    pub fn new(spec: &TableSpec, boolean: bool) -> Result<Table, String> {
        let (unit, pts) = match spec {
            TableSpec::WithUnit(u) => (u.unit, u.points.points()),
            TableSpec::Plain(p) => (None, p.points()),
        };
        if pts.is_empty() {
            return Err("a table needs at least one point".into());
        }
        let scale = if unit == Some(Unit::Rpm) && !boolean {
            RPM
        } else {
            1.0
        };
        // `true` counts as 1 (then scaled like a number)
        let t: Vec<f64> = pts.iter().map(|p| p.0).collect();
        if t.windows(2).any(|w| w[1] < w[0]) {
            return Err("table times must not decrease".into());
        }
        let v = pts.iter().map(|p| p.1.as_f64() * scale).collect();
        Ok(Table { t, v, boolean })
    }

    /// The value at `x` (relative to the phase start): `numpy.interp` for numbers (held
    /// before the first and after the last point; at a repeated time the last point's value),
    /// the last point at or before `x` for booleans (the first point before it).
    pub fn at(&self, x: f64) -> f64 {
        let n = self.t.len();
        // j: the last index with t[j] <= x (n when none)
        let after = self.t.partition_point(|&ti| ti <= x);
        if self.boolean {
            let j = after.saturating_sub(1);
            return if self.v[j] != 0.0 { 1.0 } else { 0.0 };
        }
        if x.is_nan() {
            return x;
        }
        if after == 0 {
            return self.v[0];
        }
        if x > self.t[n - 1] {
            return self.v[n - 1];
        }
        let j = after - 1;
        if j == n - 1 || self.t[j] == x {
            return self.v[j];
        }
        let slope = (self.v[j + 1] - self.v[j]) / (self.t[j + 1] - self.t[j]);
        let y = slope * (x - self.t[j]) + self.v[j];
        if y.is_nan() {
            let y2 = slope * (x - self.t[j + 1]) + self.v[j + 1];
            if y2.is_nan() && self.v[j] == self.v[j + 1] {
                return self.v[j];
            }
            return y2;
        }
        y
    }
}

impl Scenario {
    fn validate(&self) -> Result<(), String> {
        for (i, ph) in self.operator.phases.iter().enumerate() {
            let what = ph.name.clone().unwrap_or_else(|| format!("phase {i}"));
            if let Some(st) = &ph.start {
                if st.signal.is_some() != st.values.is_some() {
                    return Err(format!(
                        "{what}: a signal start needs both `signal` and `in`"
                    ));
                }
                if let Some(s) = &st.signal {
                    split_signal(s).map_err(|e| format!("{what}: {e}"))?;
                }
            }
            for (k, t) in ph.tables() {
                Table::new(t, is_boolean(k)).map_err(|e| format!("{what}, {k}: {e}"))?;
            }
        }
        if self.cases.is_empty() && self.variants.is_empty() {
            return Err("no `cases` and no `variants`".into());
        }
        if !(self.duration.is_finite() && self.duration > 0.0) {
            return Err(format!("duration must be > 0, got {}", self.duration));
        }
        for s in self.record.iter().flatten() {
            split_signal(s)?;
        }
        Ok(())
    }

    /// The explicit `cases`, then every `variants` x `modes`.
    pub fn case_specs(&self) -> Vec<CaseSpec> {
        let mut out = self.cases.clone();
        for v in &self.variants {
            match &self.modes {
                None => out.push(v.clone()),
                Some(modes) => {
                    for &m in modes {
                        let mut c = v.clone();
                        c.controller.insert("mode".into(), Num::Num(m as f64));
                        c.label = format!("{}, mode {m}", v.label);
                        c.variant = Some(v.label.clone());
                        c.mode = Some(m);
                        out.push(c);
                    }
                }
            }
        }
        out
    }

    pub fn resolve(&self, case: &CaseSpec, o: &Overrides) -> Result<ResolvedCase, String> {
        let merge = |a: &Params, b: &Params| {
            let mut m = a.clone();
            m.extend(b.iter().map(|(k, v)| (k.clone(), *v)));
            si_params(&m)
        };
        let plant = merge(&self.rig.plant, &case.plant);
        let controller = merge(&self.rig.controller, &case.controller);
        let mut phases = self.operator.phases.clone();
        for (name, over) in &case.operator {
            let p = phases
                .iter_mut()
                .find(|p| p.name.as_deref() == Some(name.as_str()))
                .ok_or_else(|| {
                    format!(
                        "case {:?}: operator override of an unknown phase {name:?}",
                        case.label
                    )
                })?;
            *p = p.updated(over);
        }
        let t_sample = controller.get("T").map(|v| v.as_f64()).unwrap_or(0.005);
        // the communication step never exceeds T: the controller must see a fresh
        // measurement at each of its samples
        let h = o.comm_step.unwrap_or_else(|| {
            case.comm_step
                .or(self.comm_step)
                .unwrap_or(t_sample)
                .min(t_sample)
        });
        if !(h.is_finite() && h > 0.0) {
            return Err(format!("case {:?}: communication step {h}", case.label));
        }
        let rec_dt = o
            .record_step
            .unwrap_or_else(|| h.max(self.record_step.unwrap_or(0.01)));
        let record_every = ((rec_dt / h).round_ties_even() as usize).max(1);
        Ok(ResolvedCase {
            label: case.label.clone(),
            plant,
            controller,
            phases,
            duration: case.duration.unwrap_or(self.duration),
            h,
            input_step: self.input_step.unwrap_or(t_sample),
            record_every,
            scheme: o.scheme.or(self.scheme).unwrap_or(Scheme::GaussSeidel),
            record: self
                .record
                .clone()
                .unwrap_or_else(|| DEFAULT_RECORD.iter().map(|s| s.to_string()).collect()),
        })
    }
}

/// `"controller.autotune_state"` -> `("controller", "autotune_state")`.
pub fn split_signal(s: &str) -> Result<(&str, &str), String> {
    match s.split_once('.') {
        Some((inst @ ("plant" | "controller"), var)) if !var.is_empty() => Ok((inst, var)),
        _ => Err(format!(
            "signal {s:?}: expected \"plant.<variable>\" or \"controller.<variable>\""
        )),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn scenario_dir() -> std::path::PathBuf {
        Path::new(env!("CARGO_MANIFEST_DIR")).join("../scenarios")
    }

    #[test]
    fn every_scenario_file_parses_and_resolves() {
        let mut n = 0;
        for e in std::fs::read_dir(scenario_dir()).unwrap() {
            let p = e.unwrap().path();
            if p.extension().and_then(|x| x.to_str()) != Some("json") {
                continue;
            }
            let sc = load(&p).unwrap_or_else(|e| panic!("{e}"));
            for c in sc.case_specs() {
                let rc = sc.resolve(&c, &Overrides::default()).unwrap();
                assert!(
                    rc.h > 0.0 && rc.h <= 0.005 + 1e-15,
                    "{}: h {}",
                    c.label,
                    rc.h
                );
                assert!(rc.duration > 0.0 && rc.record_every >= 1);
            }
            n += 1;
        }
        assert!(n >= 5, "the five reference scenarios");
    }

    #[test]
    fn rpm_parameters_and_mode_variants_resolve_in_si() {
        let text = r#"{"id": "X", "rig": {"plant": {"omega_init_rpm": 60, "_note": 1}},
            "operator": {"phases": [{"name": "a", "omega_R_op": 1.0}]},
            "variants": [{"label": "v", "controller": {"T": 0.01}}], "modes": [0, 2],
            "duration": 1.0, "comm_step": 0.02}"#;
        let sc = parse(text, "x.json").unwrap();
        let cases = sc.case_specs();
        assert_eq!(cases.len(), 2);
        assert_eq!(cases[1].label, "v, mode 2");
        let rc = sc.resolve(&cases[1], &Overrides::default()).unwrap();
        assert_eq!(rc.plant.get("omega_init"), Some(&Num::Num(60.0 * RPM)));
        assert!(!rc.plant.contains_key("_note") && !rc.plant.contains_key("omega_init_rpm"));
        assert_eq!(rc.controller.get("mode"), Some(&Num::Num(2.0)));
        // the communication step is capped at the controller's sample time
        assert_eq!(rc.h, 0.01);
    }

    #[test]
    fn errors_name_the_file_line_column_and_the_valid_keys() {
        let text = "{\"id\": \"X\",\n \"operator\": {\"phases\": []},\n \"duraton\": 3}";
        let e = parse(text, "bad.json").unwrap_err();
        assert!(e.starts_with("bad.json:3:"), "{e}");
        assert!(
            e.contains("unknown field `duraton`") && e.contains("`duration`"),
            "{e}"
        );
        let text = "{\"id\": \"X\", \"operator\": {\"phases\": [{\"WoB\": \"x\"}]},\n \
                    \"duration\": 1, \"cases\": [{\"label\": \"a\"}]}";
        let e = parse(text, "t.json").unwrap_err();
        assert!(e.starts_with("t.json:1:") && e.contains("a table:"), "{e}");
        let text = "{\"id\": \"X\", \"operator\": {\"phases\": [{\"start\": {\"signal\": \
                    \"controller.autotune_state\"}}]}, \"duration\": 1, \"cases\": [{\"label\": \"a\"}]}";
        let e = parse(text, "s.json").unwrap_err();
        assert!(e.contains("needs both `signal` and `in`"), "{e}");
    }

    fn table(p: &[(f64, f64)], boolean: bool) -> Table {
        let pts = p.iter().map(|&(t, v)| (t, Num::Num(v))).collect();
        Table::new(&TableSpec::Plain(Points::List(pts)), boolean).unwrap()
    }

    #[test]
    fn interpolation_holds_the_ends_and_takes_the_later_of_repeated_times() {
        let t = table(
            &[(0.0, 60.0), (20.0, 60.0), (20.0, 70.0), (30.0, 80.0)],
            false,
        );
        assert_eq!(t.at(-1.0), 60.0);
        assert_eq!(t.at(19.999), 60.0);
        assert_eq!(t.at(20.0), 70.0);
        assert_eq!(t.at(25.0), 75.0);
        assert_eq!(t.at(31.0), 80.0);
        let b = table(&[(0.0, 0.0), (2.0, 1.0)], true);
        assert_eq!(
            (b.at(-1.0), b.at(1.99), b.at(2.0), b.at(9.0)),
            (0.0, 0.0, 1.0, 1.0)
        );
    }

    #[test]
    fn rpm_tables_are_converted_to_rad_per_s() {
        let spec = TableSpec::WithUnit(UnitTable {
            unit: Some(Unit::Rpm),
            points: Points::Single(Num::Num(60.0)),
        });
        let t = Table::new(&spec, false).unwrap();
        assert_eq!(t.at(5.0), 60.0 * RPM);
    }
}
