//! The closed loop of the two packaged FMUs through the FMI 2.0 C API (the `fmi` crate:
//! the `.fmu` is unzipped once, every run instantiates both FMUs afresh). Variables are
//! resolved by name from each FMU's modelDescription; the call sequence is that of
//! `drillsim.master.simulate` (the fmpy master): parameters, initialization with one
//! exchange, then at every communication point operator inputs, connections, recording, and
//! the steps of the scheme.

use crate::operator::{Operator, INPUTS, INPUTS_ALSO};
use crate::scenario::{split_signal, Num, ResolvedCase, Scheme};
use fmi::fmi2::import::Fmi2Import;
use fmi::fmi2::instance::{CoSimulation, Common, InstanceCS};
use fmi::schema::fmi2::ScalarVariableElement;
use fmi::traits::FmiImport;
use std::collections::HashMap;
use std::path::{Path, PathBuf};

/// An instance's variable by name.
pub type Port = (Inst, &'static str);

/// (from instance, variable) -> (to instance, variable), as `drillsim.master.CONNECTIONS`
pub const CONNECTIONS: [(Port, Port); 3] = [
    ((Inst::Controller, "m_1R"), (Inst::Plant, "m_1R")),
    ((Inst::Plant, "omega_1"), (Inst::Controller, "omega_1")),
    ((Inst::Plant, "m_1"), (Inst::Controller, "m_1")),
];

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Inst {
    Plant,
    Controller,
}

impl Inst {
    fn parse(s: &str) -> Inst {
        if s == "plant" {
            Inst::Plant
        } else {
            Inst::Controller
        }
    }
    fn idx(self) -> usize {
        self as usize
    }
}

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Ty {
    Real,
    Integer,
    Boolean,
}

/// A variable: instance, value reference, type.
#[derive(Debug, Clone, Copy)]
pub struct Var {
    inst: Inst,
    vr: u32,
    ty: Ty,
}

/// Variables read or written together: one `fmi2Get*`/`fmi2Set*` call per instance and type
/// (the FMUs see the same values as with one call per variable, in fewer calls).
struct Batch {
    groups: Vec<Group>,
}

struct Group {
    inst: Inst,
    ty: Ty,
    vrs: Vec<u32>,
    /// position of each variable in the batch's value slice
    idx: Vec<usize>,
    reals: Vec<f64>,
    ints: Vec<i32>,
}

impl Batch {
    fn new(vars: &[Var]) -> Batch {
        let mut groups: Vec<Group> = Vec::new();
        for (k, v) in vars.iter().enumerate() {
            let g = match groups
                .iter_mut()
                .position(|g| g.inst == v.inst && g.ty == v.ty)
            {
                Some(i) => &mut groups[i],
                None => {
                    groups.push(Group {
                        inst: v.inst,
                        ty: v.ty,
                        vrs: Vec::new(),
                        idx: Vec::new(),
                        reals: Vec::new(),
                        ints: Vec::new(),
                    });
                    groups.last_mut().expect("just pushed")
                }
            };
            g.vrs.push(v.vr);
            g.idx.push(k);
            g.reals.push(0.0);
            g.ints.push(0);
        }
        Batch { groups }
    }

    /// Read every variable into `out` (in the order the batch was made with).
    fn get(&mut self, inst: &mut [InstanceCS], out: &mut [f64], t: f64) -> Result<(), String> {
        for g in &mut self.groups {
            let i = &mut inst[g.inst.idx()];
            match g.ty {
                Ty::Real => {
                    status(i.get_real(&g.vrs, &mut g.reals), "getReal", t)?;
                    for (&k, &x) in g.idx.iter().zip(&g.reals) {
                        out[k] = x;
                    }
                }
                Ty::Integer => {
                    status(i.get_integer(&g.vrs, &mut g.ints), "getInteger", t)?;
                    for (&k, &x) in g.idx.iter().zip(&g.ints) {
                        out[k] = f64::from(x);
                    }
                }
                Ty::Boolean => {
                    status(i.get_boolean(&g.vrs, &mut g.ints), "getBoolean", t)?;
                    for (&k, &x) in g.idx.iter().zip(&g.ints) {
                        out[k] = f64::from(u8::from(x != 0));
                    }
                }
            }
        }
        Ok(())
    }

    /// Write `values` (in the order the batch was made with); Integer values truncate,
    /// Booleans are true when nonzero.
    fn set(&mut self, inst: &mut [InstanceCS], values: &[f64], t: f64) -> Result<(), String> {
        for g in &mut self.groups {
            let i = &mut inst[g.inst.idx()];
            match g.ty {
                Ty::Real => {
                    for (r, &k) in g.reals.iter_mut().zip(&g.idx) {
                        *r = values[k];
                    }
                    status(i.set_real(&g.vrs, &g.reals), "setReal", t)?;
                }
                Ty::Integer => {
                    for (r, &k) in g.ints.iter_mut().zip(&g.idx) {
                        *r = values[k] as i32;
                    }
                    status(i.set_integer(&g.vrs, &g.ints), "setInteger", t)?;
                }
                Ty::Boolean => {
                    for (r, &k) in g.ints.iter_mut().zip(&g.idx) {
                        *r = i32::from(values[k] != 0.0);
                    }
                    status(i.set_boolean(&g.vrs, &g.ints), "setBoolean", t)?;
                }
            }
        }
        Ok(())
    }
}

struct Fmu {
    import: Fmi2Import,
    name: String,
    vars: HashMap<String, (u32, Ty)>,
}

impl Fmu {
    fn load(path: &Path) -> Result<Fmu, String> {
        let import: Fmi2Import = fmi::import::from_path(path)
            .map_err(|e| format!("{}: cannot import the FMU: {e}", path.display()))?;
        let md = import.model_description();
        let name = md.model_name.clone();
        let mut vars = HashMap::new();
        for v in &md.model_variables.variables {
            let ty = match v.elem {
                ScalarVariableElement::Real(_) => Ty::Real,
                ScalarVariableElement::Integer(_) => Ty::Integer,
                ScalarVariableElement::Boolean(_) => Ty::Boolean,
                _ => continue,
            };
            vars.insert(v.name.clone(), (v.value_reference, ty));
        }
        Ok(Fmu { import, name, vars })
    }
}

/// The two FMUs, imported once for any number of runs.
pub struct Fmus {
    fmus: [Fmu; 2],
    pub plant_path: PathBuf,
    pub controller_path: PathBuf,
}

/// The recorded signals of one run, `rows x (1 + names.len())` row-major with the time first.
#[derive(Debug, Clone)]
pub struct Run {
    pub label: String,
    pub names: Vec<String>,
    pub data: Vec<f64>,
    /// (phase, start time) of every phase that started
    pub starts: Vec<(String, f64)>,
    pub h: f64,
    pub scheme: Scheme,
}

impl Run {
    pub fn rows(&self) -> usize {
        self.data.len() / (self.names.len() + 1)
    }
}

fn status<T, E: std::fmt::Display>(r: Result<T, E>, what: &str, t: f64) -> Result<T, String> {
    r.map_err(|e| format!("{what} at t = {t} s: {e}"))
}

impl Fmus {
    pub fn load(plant: &Path, controller: &Path) -> Result<Fmus, String> {
        Ok(Fmus {
            fmus: [Fmu::load(plant)?, Fmu::load(controller)?],
            plant_path: plant.to_path_buf(),
            controller_path: controller.to_path_buf(),
        })
    }

    pub fn var(&self, inst: Inst, name: &str) -> Result<Var, String> {
        let f = &self.fmus[inst.idx()];
        let &(vr, ty) = f
            .vars
            .get(name)
            .ok_or_else(|| format!("{} has no variable {name:?}", f.name))?;
        Ok(Var { inst, vr, ty })
    }

    fn signal(&self, s: &str) -> Result<Var, String> {
        let (inst, var) = split_signal(s)?;
        self.var(Inst::parse(inst), var)
    }

    /// The variables of these signals (`instance.variable`).
    fn signals(&self, names: &[String]) -> Result<Vec<Var>, String> {
        names.iter().map(|s| self.signal(s)).collect()
    }

    /// Both FMUs instantiated (plant, controller), their experiment set up to `stop`, the
    /// case's parameters set, in initialization mode.
    fn start_instances(
        &self,
        case: &ResolvedCase,
        stop: Option<f64>,
    ) -> Result<Vec<InstanceCS>, String> {
        let mut inst: Vec<InstanceCS> = Vec::with_capacity(2);
        for (f, params, name) in [
            (&self.fmus[0], &case.plant, "plant"),
            (&self.fmus[1], &case.controller, "controller"),
        ] {
            let mut i = f
                .import
                .instantiate_cs(name, false, false)
                .map_err(|e| format!("{}: instantiate: {e}", f.name))?;
            status(i.setup_experiment(None, 0.0, stop), "setupExperiment", 0.0)?;
            let which = if name == "plant" {
                Inst::Plant
            } else {
                Inst::Controller
            };
            for (k, v) in params {
                let var = self.var(which, k)?;
                set_one(&mut i, var, param_value(var, *v))
                    .map_err(|e| format!("{name} parameter {k}: {e}"))?;
            }
            inst.push(i);
        }
        for i in inst.iter_mut() {
            status(
                i.enter_initialization_mode(),
                "enterInitializationMode",
                0.0,
            )?;
        }
        Ok(inst)
    }

    /// Simulate one resolved case.
    pub fn run(&self, case: &ResolvedCase) -> Result<Run, String> {
        let mut op = Operator::new(&case.phases, case.input_step)?;
        let fb_vars = self.signals(&op.feedback)?;
        // each operator input's variables: its own, and those that read it as well
        let in_vars: Vec<Vec<Var>> = INPUTS
            .iter()
            .map(|(n, i)| {
                let mut vars = vec![self.var(Inst::parse(i), n)?];
                for (_, inst, var) in INPUTS_ALSO.iter().filter(|(m, ..)| m == n) {
                    vars.push(self.var(Inst::parse(inst), var)?);
                }
                Ok(vars)
            })
            .collect::<Result<_, String>>()?;
        let conn: Vec<(Var, Var)> = CONNECTIONS
            .iter()
            .map(|((a, av), (b, bv))| Ok((self.var(*a, av)?, self.var(*b, bv)?)))
            .collect::<Result<_, String>>()?;
        let rec = self.signals(&case.record)?;

        let t_end = case.duration;
        let h = case.h;
        let stop = Some(t_end + 10.0 * h);
        let mut inst = self.start_instances(case, stop)?;
        let mut fb = vec![0.0; fb_vars.len()];
        let mut fb_batch = Batch::new(&fb_vars);
        let mut inputs = Vec::with_capacity(INPUTS.len());
        // one batch per set of inputs the operator gives (a bit mask over INPUTS)
        let mut in_batches: Vec<Option<Batch>> = (0..1 << INPUTS.len()).map(|_| None).collect();
        let mut in_values = Vec::with_capacity(INPUTS.len());
        let (conn_from, conn_to): (Vec<Var>, Vec<Var>) = conn.iter().copied().unzip();
        let mut conn_get = Batch::new(&conn_from);
        let mut conn_set = Batch::new(&conn_to);
        let mut conn_values = vec![0.0; conn.len()];
        let mut exchange = |inst: &mut [InstanceCS], t: f64| -> Result<(), String> {
            fb_batch.get(inst, &mut fb, t)?;
            op.inputs(t, &fb, &mut inputs);
            let mask = inputs.iter().fold(0usize, |m, (k, _)| m | 1 << k);
            let batch = in_batches[mask].get_or_insert_with(|| {
                let vars: Vec<Var> = inputs
                    .iter()
                    .flat_map(|(k, _)| in_vars[*k].iter().copied())
                    .collect();
                Batch::new(&vars)
            });
            in_values.clear();
            in_values.extend(
                inputs
                    .iter()
                    .flat_map(|(k, v)| std::iter::repeat_n(*v, in_vars[*k].len())),
            );
            batch.set(inst, &in_values, t)?;
            // connections: read every output at t, then set (the values of t everywhere)
            conn_get.get(inst, &mut conn_values, t)?;
            conn_set.set(inst, &conn_values, t)
        };
        exchange(&mut inst, 0.0)?;
        for i in inst.iter_mut() {
            status(i.exit_initialization_mode(), "exitInitializationMode", 0.0)?;
        }
        let n = (t_end / h).round_ties_even() as usize;
        let cols = rec.len() + 1;
        let mut data = Vec::with_capacity((n / case.record_every + 2) * cols);
        let mut rec_batch = Batch::new(&rec);
        let mut row = vec![0.0; rec.len()];
        let (c_from, c_to): (Vec<Var>, Vec<Var>) = conn
            .iter()
            .filter(|(a, _)| a.inst == Inst::Controller)
            .copied()
            .unzip();
        let mut gs_get = Batch::new(&c_from);
        let mut gs_set = Batch::new(&c_to);
        let mut gs_values = vec![0.0; c_from.len()];
        for k in 0..=n {
            let t = k as f64 * h;
            exchange(&mut inst, t)?;
            if k % case.record_every == 0 {
                rec_batch.get(&mut inst, &mut row, t)?;
                data.push(t);
                data.extend_from_slice(&row);
            }
            if k == n {
                break;
            }
            match case.scheme {
                Scheme::Jacobi => {
                    for i in inst.iter_mut() {
                        status(i.do_step(t, h, true), "doStep", t)?;
                    }
                }
                Scheme::GaussSeidel => {
                    status(inst[1].do_step(t, h, true), "controller doStep", t)?;
                    gs_get.get(&mut inst, &mut gs_values, t)?;
                    gs_set.set(&mut inst, &gs_values, t)?;
                    status(inst[0].do_step(t, h, true), "plant doStep", t)?;
                }
            }
        }
        for i in inst.iter_mut() {
            // as the fmpy master: a failing terminate does not spoil a completed run
            let _ = i.terminate();
        }
        Ok(Run {
            label: case.label.clone(),
            names: case.record.clone(),
            data,
            starts: op.starts.clone(),
            h,
            scheme: case.scheme,
        })
    }
}

/// A parameter in the variable's type: Integer parameters truncate (`int(x)`), Booleans are
/// true when nonzero.
fn param_value(var: Var, v: Num) -> f64 {
    let x = v.as_f64();
    match var.ty {
        Ty::Real => x,
        Ty::Integer => x.trunc(),
        Ty::Boolean => f64::from(u8::from(x != 0.0)),
    }
}

fn set_one(i: &mut InstanceCS, v: Var, x: f64) -> Result<(), String> {
    let r = match v.ty {
        Ty::Real => i.set_real(&[v.vr], &[x]),
        Ty::Integer => i.set_integer(&[v.vr], &[x as i32]),
        Ty::Boolean => i.set_boolean(&[v.vr], &[i32::from(x != 0.0)]),
    };
    status(r, "set", 0.0).map(|_| ())
}
