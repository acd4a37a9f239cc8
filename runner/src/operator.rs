//! The driller: phases of input tables, each started by time or by a controller state (the
//! reactive driller who follows `autotune_state`). The arithmetic is that of
//! `drillsim.scenarios.Operator` to the bit (`numpy.interp`, the input grid
//! `floor(t / input_step + 1e-9) * input_step`), so that the fmpy master, which keeps that
//! class as the independent cross-check, computes the same closed loop.

use crate::scenario::{is_boolean, split_signal, Phase, Table};

/// The operator inputs and the instance each one goes to.
pub const INPUTS: [(&str, &str); 5] = [
    ("omega_R_op", "controller"),
    ("WoB", "plant"),
    ("M_max_op", "controller"),
    ("bit_on_bottom", "controller"),
    ("autotune", "controller"),
];

/// Operator inputs that another instance reads as well (`drillsim.master.OPERATOR_INPUTS_ALSO`):
/// the driller's weight reading, for the controller's weight-on-bit feedforward.
pub const INPUTS_ALSO: [(&str, &str, &str); 1] = [("WoB", "controller", "WoB")];

#[derive(Debug, Clone)]
enum Cond {
    /// dt after the previous phase started
    After(f64),
    /// the signal (index into `Operator::feedback`) takes one of the values, not before dt
    Signal {
        signal: usize,
        values: Vec<f64>,
        not_before: f64,
    },
}

#[derive(Debug, Clone)]
struct PhaseRt {
    name: String,
    cond: Cond,
    tables: Vec<(usize, Table)>,
}

/// The operator of one run (stateful: the phase it is in and when each phase started).
#[derive(Debug, Clone)]
pub struct Operator {
    phases: Vec<PhaseRt>,
    input_step: f64,
    /// the signals start conditions read, `"instance.variable"`, sorted
    pub feedback: Vec<String>,
    /// (phase name, start time) in the order the phases started
    pub starts: Vec<(String, f64)>,
    i: Option<usize>,
    /// per input (index into INPUTS): the table in use and the start time of its phase
    current: [Option<(usize, usize, f64)>; 5],
}

impl Operator {
    pub fn new(phases: &[Phase], input_step: f64) -> Result<Operator, String> {
        let mut feedback: Vec<String> = phases
            .iter()
            .filter_map(|p| p.start.as_ref().and_then(|s| s.signal.clone()))
            .collect();
        feedback.sort();
        feedback.dedup();
        let mut rt = Vec::with_capacity(phases.len());
        for (i, ph) in phases.iter().enumerate() {
            let name = ph.name.clone().unwrap_or_else(|| format!("phase{i}"));
            let st = ph.start.clone().unwrap_or_default();
            let cond = match (&st.signal, &st.values) {
                (Some(s), Some(v)) => {
                    split_signal(s)?;
                    Cond::Signal {
                        signal: feedback
                            .iter()
                            .position(|f| f == s)
                            .expect("collected above"),
                        values: v.clone(),
                        not_before: st.not_before.unwrap_or(0.0),
                    }
                }
                (None, None) => Cond::After(st.t.unwrap_or(0.0)),
                _ => return Err(format!("{name}: a signal start needs `signal` and `in`")),
            };
            let mut tables = Vec::new();
            for (k, spec) in ph.tables() {
                let idx = INPUTS
                    .iter()
                    .position(|(n, _)| *n == k)
                    .expect("known input");
                tables.push((
                    idx,
                    Table::new(spec, is_boolean(k)).map_err(|e| format!("{name}, {k}: {e}"))?,
                ));
            }
            rt.push(PhaseRt { name, cond, tables });
        }
        Ok(Operator {
            phases: rt,
            input_step,
            feedback,
            starts: Vec::new(),
            i: None,
            current: [None; 5],
        })
    }

    fn start_of(&self, name: &str) -> Option<f64> {
        // a phase name that repeats keeps its latest start, as a dict would
        self.starts
            .iter()
            .rev()
            .find(|(n, _)| n == name)
            .map(|s| s.1)
    }

    fn ready(&self, j: usize, t: f64, fb: &[f64]) -> bool {
        let prev = match self.i {
            Some(i) => self.start_of(&self.phases[i].name).unwrap_or(0.0),
            None => 0.0,
        };
        match &self.phases[j].cond {
            Cond::Signal {
                signal,
                values,
                not_before,
            } => values.contains(&fb[*signal]) && t >= prev + not_before - 1e-9,
            Cond::After(dt) => t >= prev + dt - 1e-9,
        }
    }

    /// The next phase starts when its condition holds; a later phase whose (signal)
    /// condition holds first is jumped to, skipping the ones in between (e.g. a driller who
    /// is never asked to put the bit on bottom goes straight on to drilling).
    fn maybe_advance(&mut self, t: f64, fb: &[f64]) {
        loop {
            let first = self.i.map_or(0, |i| i + 1);
            if first >= self.phases.len() {
                return;
            }
            let Some(j) = (first..self.phases.len()).find(|&j| {
                (j == first || matches!(self.phases[j].cond, Cond::Signal { .. }))
                    && self.ready(j, t, fb)
            }) else {
                return;
            };
            self.i = Some(j);
            self.starts.retain(|(n, _)| *n != self.phases[j].name);
            self.starts.push((self.phases[j].name.clone(), t));
            for (k, (idx, _)) in self.phases[j].tables.iter().enumerate() {
                self.current[*idx] = Some((j, k, t));
            }
        }
    }

    /// The inputs at communication point `t` given the feedback values (in the order of
    /// `feedback`): `(input index into INPUTS, value)` for every input some phase has set.
    pub fn inputs(&mut self, t: f64, fb: &[f64], out: &mut Vec<(usize, f64)>) {
        // inputs held on the controller's sample grid, so that a communication step h <= T
        // does not change what the FMUs see
        let tq = (t / self.input_step + 1e-9).floor() * self.input_step;
        self.maybe_advance(tq, fb);
        out.clear();
        for (idx, cur) in self.current.iter().enumerate() {
            if let Some((j, k, t0)) = cur {
                out.push((idx, self.phases[*j].tables[*k].1.at(tq - t0)));
            }
        }
    }
}
