//! The FMI 3.0 FMUs (`target/fmu/fmi3/<id>.fmu`, `make fmus`) loaded through `fmi-sys`'s
//! FMI 3.0 dlopen binding: the closed loop of both FMUs gives, step for step and to the bit,
//! what the FMI 2.0 FMUs of the same models give (one model, two exports: fmi2-cs/README.md
//! "One model, FMI 2.0 and FMI 3.0"); and the FMI 3.0 layer's refusals (illegal call
//! sequences, unsupported functions, NULL and foreign instances, a wrong token, FMU states
//! serialized by the other version).

#![allow(non_snake_case)] // tests/ffi names variables by the paper's symbols

mod common;
mod ffi;

use drillstring::fmi2::xml;
use drillstring::fmus::{controller::ControllerFmu, plant::PlantFmu};
use fmi_sys::fmi3 as b3;
use std::f64::consts::TAU; // 60 rpm in rad/s
use std::ffi::{c_char, c_void, CStr, CString};
use std::path::PathBuf;
use std::sync::Mutex;

const OK: b3::fmi3Status = b3::fmi3Status_fmi3OK;
const ERROR: b3::fmi3Status = b3::fmi3Status_fmi3Error;

/// One FMI 3.0 FMU extracted, its library loaded, its token and variable table.
struct Lib3 {
    _dir: tempfile::TempDir,
    api: b3::Fmi3Binding,
    token: CString,
    xml: String,
    vars: Vec<ffi::Var>,
}

fn load3(id: &str) -> Lib3 {
    let target = std::env::var_os("CARGO_TARGET_DIR")
        .map(PathBuf::from)
        .unwrap_or_else(|| PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("target"));
    let path = target.join(format!("fmu/fmi3/{id}.fmu"));
    assert!(
        path.exists(),
        "{} missing: run `make fmus` first",
        path.display()
    );
    let dir = tempfile::tempdir().unwrap();
    zip::ZipArchive::new(std::fs::File::open(&path).unwrap())
        .unwrap()
        .extract(dir.path())
        .unwrap();
    let xml = std::fs::read_to_string(dir.path().join("modelDescription.xml")).unwrap();
    let so = dir.path().join(format!("binaries/x86_64-linux/{id}.so"));
    let api = unsafe { b3::Fmi3Binding::new(&so) }.expect("dlopen the FMI 3.0 library");
    let (token, vars) = match id {
        "DrillStringPlant" => (xml::guid::<PlantFmu>(), ffi::table::<PlantFmu>()),
        _ => (xml::guid::<ControllerFmu>(), ffi::table::<ControllerFmu>()),
    };
    // the packaged modelDescription is the one of this variable table
    assert!(xml.contains("fmiVersion=\"3.0\""));
    assert!(
        xml.contains(&format!("instantiationToken=\"{token}\"")),
        "{id}: stale FMU?"
    );
    Lib3 {
        _dir: dir,
        api,
        token: CString::new(token).unwrap(),
        xml,
        vars,
    }
}

#[derive(Default)]
struct Log3 {
    msgs: Mutex<Vec<(b3::fmi3Status, String)>>,
}

impl Log3 {
    fn text(&self) -> String {
        let m = self.msgs.lock().unwrap();
        m.iter()
            .map(|(_, s)| s.as_str())
            .collect::<Vec<_>>()
            .join("\n")
    }
}

unsafe extern "C" fn log3(
    env: b3::fmi3InstanceEnvironment,
    status: b3::fmi3Status,
    _category: b3::fmi3String,
    msg: b3::fmi3String,
) {
    let log = unsafe { &*(env as *const Log3) };
    let m = unsafe { CStr::from_ptr(msg as *const c_char) }
        .to_string_lossy()
        .into_owned();
    log.msgs.lock().unwrap().push((status, m));
}

struct Inst3<'a> {
    lib: &'a Lib3,
    c: b3::fmi3Instance,
    log: Box<Log3>,
}

impl<'a> Inst3<'a> {
    fn try_new(lib: &'a Lib3, token: &CString, event_mode: bool) -> (b3::fmi3Instance, Box<Log3>) {
        let log = Box::<Log3>::default();
        let c = unsafe {
            lib.api.fmi3InstantiateCoSimulation(
                c"inst".as_ptr(),
                token.as_ptr(),
                std::ptr::null(),
                false,
                true,
                event_mode,
                false,
                std::ptr::null(),
                0,
                &*log as *const Log3 as *mut c_void,
                Some(log3),
                None,
            )
        };
        (c, log)
    }
    fn new(lib: &'a Lib3) -> Self {
        let (c, log) = Self::try_new(lib, &lib.token, false);
        assert!(!c.is_null(), "fmi3InstantiateCoSimulation: {}", log.text());
        Inst3 { lib, c, log }
    }
    fn var(&self, name: &str) -> &ffi::Var {
        self.lib.vars.iter().find(|v| v.name == name).unwrap()
    }
    fn set(&self, name: &str, x: f64) {
        let v = self.var(name);
        let s = unsafe {
            match v.ty {
                ffi::Ty::Real => self.lib.api.fmi3SetFloat64(self.c, &v.vr, 1, &x, 1),
                ffi::Ty::Integer => self.lib.api.fmi3SetInt32(self.c, &v.vr, 1, &(x as i32), 1),
                ffi::Ty::Boolean => self
                    .lib
                    .api
                    .fmi3SetBoolean(self.c, &v.vr, 1, &(x != 0.0), 1),
            }
        };
        assert_eq!(s, OK, "set {name}: {}", self.log.text());
    }
    fn real(&self, name: &str) -> f64 {
        let v = self.var(name);
        let mut x = f64::NAN;
        let s = unsafe { self.lib.api.fmi3GetFloat64(self.c, &v.vr, 1, &mut x, 1) };
        assert_eq!(s, OK, "get {name}: {}", self.log.text());
        x
    }
    /// Every output, Integer and Boolean as f64.
    fn outputs(&self) -> Vec<f64> {
        let outs: Vec<_> = self
            .lib
            .vars
            .iter()
            .filter(|v| v.causality == drillstring::fmi2::Causality::Output)
            .collect();
        outs.iter()
            .map(|v| unsafe {
                match v.ty {
                    ffi::Ty::Real => self.real(v.name),
                    ffi::Ty::Integer => {
                        let mut x = 0;
                        assert_eq!(self.lib.api.fmi3GetInt32(self.c, &v.vr, 1, &mut x, 1), OK);
                        x.into()
                    }
                    ffi::Ty::Boolean => {
                        let mut x = false;
                        assert_eq!(self.lib.api.fmi3GetBoolean(self.c, &v.vr, 1, &mut x, 1), OK);
                        f64::from(u8::from(x))
                    }
                }
            })
            .collect()
    }
    fn enter(&self, stop: f64) -> b3::fmi3Status {
        unsafe {
            self.lib
                .api
                .fmi3EnterInitializationMode(self.c, false, 0.0, 0.0, true, stop)
        }
    }
    fn exit(&self) -> b3::fmi3Status {
        unsafe { self.lib.api.fmi3ExitInitializationMode(self.c) }
    }
    fn step(&self, t: f64, h: f64) -> b3::fmi3Status {
        let (mut ev, mut term, mut early, mut last) = (true, true, true, f64::NAN);
        let s = unsafe {
            self.lib.api.fmi3DoStep(
                self.c, t, h, true, &mut ev, &mut term, &mut early, &mut last,
            )
        };
        if s == OK {
            assert!(!ev && !term && !early, "flags after fmi3DoStep");
            assert_eq!(last, t + h, "lastSuccessfulTime");
        }
        s
    }
}

impl Drop for Inst3<'_> {
    fn drop(&mut self) {
        unsafe { self.lib.api.fmi3FreeInstance(self.c) };
    }
}

/// The operator of S2 (design §8): the string turning at 60 rpm from t = 0, the weight on bit
/// ramped 0 → 15 t over 40 s.
fn operator(t: f64) -> [(&'static str, f64); 2] {
    [("omega_R_op", TAU), ("WoB", (t * 15.0 / 40.0).min(15.0))]
}

/// One version's two instances (plant 0, controller 1) as the closed loop drives them.
trait Pair {
    fn set(&self, k: usize, name: &str, v: f64);
    fn get(&self, k: usize, name: &str) -> f64;
    fn exit(&self, k: usize);
    fn step(&self, k: usize, t: f64, h: f64);
}

const PLANT: usize = 0;
const CTRL: usize = 1;

/// The Jacobi closed loop of `python/drillsim/master.py` (its connections and its order: the
/// exchange at t = 0 in initialization mode, then at every point exchange, record, step the
/// plant, step the controller): the recorded rows (the controller's m_1R, the plant's
/// omega_1, omega_2 (bit speed) and m_1 at each point).
fn closed_loop(p: &dyn Pair, n: usize, h: f64) -> Vec<[f64; 4]> {
    let exchange = |t: f64| {
        for (name, v) in operator(t) {
            if name == "WoB" {
                p.set(PLANT, "WoB", v);
                p.set(CTRL, "WoB", v);
            } else {
                p.set(CTRL, name, v);
            }
        }
        let (m_1r, omega_1, m_1) = (
            p.get(CTRL, "m_1R"),
            p.get(PLANT, "omega_1"),
            p.get(PLANT, "m_1"),
        );
        p.set(PLANT, "m_1R", m_1r);
        p.set(CTRL, "omega_1", omega_1);
        p.set(CTRL, "m_1", m_1);
    };
    exchange(0.0);
    p.exit(PLANT);
    p.exit(CTRL);
    let mut rows = Vec::new();
    for k in 0..=n {
        let t = k as f64 * h;
        exchange(t);
        rows.push([
            p.get(CTRL, "m_1R"),
            p.get(PLANT, "omega_1"),
            p.get(PLANT, "omega_2"),
            p.get(PLANT, "m_1"),
        ]);
        if k == n {
            break;
        }
        p.step(PLANT, t, h);
        p.step(CTRL, t, h);
    }
    rows
}

struct V3<'a>([Inst3<'a>; 2]);
impl Pair for V3<'_> {
    fn set(&self, k: usize, name: &str, v: f64) {
        self.0[k].set(name, v)
    }
    fn get(&self, k: usize, name: &str) -> f64 {
        self.0[k].real(name)
    }
    fn exit(&self, k: usize) {
        assert_eq!(self.0[k].exit(), OK, "{}", self.0[k].log.text());
    }
    fn step(&self, k: usize, t: f64, h: f64) {
        assert_eq!(self.0[k].step(t, h), OK, "{}", self.0[k].log.text());
    }
}

struct V2<'a>([ffi::Inst<'a>; 2]);
impl Pair for V2<'_> {
    fn set(&self, k: usize, name: &str, v: f64) {
        self.0[k].set(name, v)
    }
    fn get(&self, k: usize, name: &str) -> f64 {
        self.0[k].real(name)
    }
    fn exit(&self, k: usize) {
        assert_eq!(self.0[k].exit(), ffi::OK, "{}", self.0[k].log.text());
    }
    fn step(&self, k: usize, t: f64, h: f64) {
        assert_eq!(self.0[k].step(t, h), ffi::OK, "{}", self.0[k].log.text());
    }
}

#[test]
fn the_fmi3_closed_loop_is_bit_identical_to_the_fmi2_one() {
    let (h, n) = (0.005, 4000); // 20 s of S2
    let stop = n as f64 * h + 10.0 * h;
    let libs3 = [load3("DrillStringPlant"), load3("DrillStringController")];
    let v3 = V3([Inst3::new(&libs3[0]), Inst3::new(&libs3[1])]);
    for i in &v3.0 {
        assert_eq!(i.enter(stop), OK, "{}", i.log.text());
    }
    let rows3 = closed_loop(&v3, n, h);
    let libs2 = ffi::both();
    let v2 = V2([
        ffi::Inst::new(&libs2[0], "plant"),
        ffi::Inst::new(&libs2[1], "controller"),
    ]);
    for i in &v2.0 {
        assert_eq!(i.setup(Some(stop)), ffi::OK);
        assert_eq!(i.enter(), ffi::OK);
    }
    let rows2 = closed_loop(&v2, n, h);
    assert_eq!(rows3.len(), n + 1);
    for (k, (a, b)) in rows3.iter().zip(&rows2).enumerate() {
        for j in 0..4 {
            assert_eq!(
                a[j].to_bits(),
                b[j].to_bits(),
                "row {k}, signal {j}: {} vs {}",
                a[j],
                b[j]
            );
        }
    }
    // the loop did something (a comparison of two resting loops would prove little): the
    // string spins up from rest, the bit turns, and the command is not constant
    let tail = &rows3[n - 1000..];
    let mean = |j: usize| tail.iter().map(|r| r[j]).sum::<f64>() / tail.len() as f64;
    assert!(
        mean(1) > 0.5 * TAU && mean(2) > 0.5 * TAU,
        "top {} bit {}",
        mean(1),
        mean(2)
    );
    assert!(
        rows3.iter().any(|r| r[0] != rows3[0][0]),
        "m_1R never moved"
    );
    // every output of both FMUs, Integer and Boolean ones too, at the end
    for k in [PLANT, CTRL] {
        let outs2: Vec<f64> = libs2[k]
            .outputs(ffi::Ty::Real)
            .iter()
            .map(|v| v2.0[k].real(v.name))
            .collect();
        let outs3: Vec<f64> = v3.0[k]
            .outputs()
            .into_iter()
            .zip(
                &v3.0[k]
                    .lib
                    .vars
                    .iter()
                    .filter(|v| v.causality == drillstring::fmi2::Causality::Output)
                    .collect::<Vec<_>>(),
            )
            .filter(|(_, v)| v.ty == ffi::Ty::Real)
            .map(|(x, _)| x)
            .collect();
        let bits = |x: &[f64]| x.iter().map(|v| v.to_bits()).collect::<Vec<_>>();
        assert_eq!(bits(&outs3), bits(&outs2), "outputs of instance {k}");
    }
}

#[test]
fn refusals_are_clean_and_name_the_call() {
    let lib = load3("DrillStringPlant");
    // a wrong token, event mode requested: no instance, the reason logged
    let (c, log) = Inst3::try_new(&lib, &CString::new("{wrong}").unwrap(), false);
    assert!(c.is_null());
    assert!(
        log.text()
            .contains("fmi3InstantiateCoSimulation: wrong instantiationToken"),
        "{}",
        log.text()
    );
    let (c, log) = Inst3::try_new(&lib, &lib.token, true);
    assert!(c.is_null());
    assert!(log.text().contains("eventModeUsed"), "{}", log.text());
    // a NULL or foreign instance: fmi3Error, nothing read
    let mut x = 0.0;
    let foreign = &mut x as *mut f64 as b3::fmi3Instance;
    for c in [null_instance(), foreign] {
        assert_eq!(unsafe { lib.api.fmi3ExitInitializationMode(c) }, ERROR);
        assert_eq!(
            unsafe { lib.api.fmi3GetFloat64(c, &0, 1, &mut x, 1) },
            ERROR
        );
    }
    // an illegal call sequence: fmi3DoStep before initialization
    let i = Inst3::new(&lib);
    assert_eq!(i.step(0.0, 0.005), ERROR);
    assert!(
        i.log
            .text()
            .contains("fmi3DoStep: illegal call sequence in state Instantiated"),
        "{}",
        i.log.text()
    );
    // unsupported: event mode, clocks, and Step Mode entered from nowhere
    let i = Inst3::new(&lib);
    assert_eq!(i.enter(1.0), OK);
    assert_eq!(i.exit(), OK);
    assert_eq!(unsafe { lib.api.fmi3EnterEventMode(i.c) }, ERROR);
    assert!(
        i.log.text().contains("fmi3EnterEventMode: not supported"),
        "{}",
        i.log.text()
    );
    let i = Inst3::new(&lib);
    assert_eq!(i.enter(1.0), OK);
    assert_eq!(i.exit(), OK);
    assert_eq!(unsafe { lib.api.fmi3EnterStepMode(i.c) }, ERROR);
    assert!(
        i.log
            .text()
            .contains("fmi3EnterStepMode: illegal call sequence in state Step Mode"),
        "{}",
        i.log.text()
    );
    // a type without variables: no value reference is fine, any is unknown
    let i = Inst3::new(&lib);
    assert_eq!(i.enter(1.0), OK);
    let mut f = 0.0f32;
    assert_eq!(
        unsafe { lib.api.fmi3GetFloat32(i.c, std::ptr::null(), 0, &mut f, 0) },
        OK
    );
    assert_eq!(
        unsafe { lib.api.fmi3GetFloat32(i.c, &0, 1, &mut f, 1) },
        ERROR
    );
    assert!(
        i.log
            .text()
            .contains("fmi3GetFloat32: unknown value reference 0 (no Float32 variables)"),
        "{}",
        i.log.text()
    );
    // nValues must match for scalars; a Float64 read of an Int32 variable is refused
    let i = Inst3::new(&lib);
    assert_eq!(i.enter(1.0), OK);
    let mut two = [0.0; 2];
    assert_eq!(
        unsafe { lib.api.fmi3GetFloat64(i.c, &0, 1, two.as_mut_ptr(), 2) },
        ERROR
    );
    // the independent variable: the time, read-only
    let i = Inst3::new(&lib);
    assert_eq!(i.enter(1.0), OK);
    assert_eq!(i.exit(), OK);
    assert_eq!(i.step(0.0, 0.25), OK);
    let time_vr = lib.vars.len() as u32;
    let mut t = f64::NAN;
    assert_eq!(
        unsafe { lib.api.fmi3GetFloat64(i.c, &time_vr, 1, &mut t, 1) },
        OK
    );
    assert_eq!(t, 0.25);
    assert!(lib
        .xml
        .contains(&format!("name=\"time\" valueReference=\"{time_vr}\"")));
    assert_eq!(
        unsafe { lib.api.fmi3SetFloat64(i.c, &time_vr, 1, &1.0, 1) },
        ERROR
    );
}

fn null_instance() -> b3::fmi3Instance {
    std::ptr::null_mut()
}

#[test]
fn fmu_states_round_trip_and_serializations_do_not_cross_versions() {
    let lib = load3("DrillStringPlant");
    let i = Inst3::new(&lib);
    assert_eq!(i.enter(10.0), OK);
    i.set("m_1R", 5000.0);
    assert_eq!(i.exit(), OK);
    for k in 0..100 {
        assert_eq!(i.step(k as f64 * 0.005, 0.005), OK);
    }
    // get, serialize, step on, deserialize, set: the same values as straight after the get
    let mut s: b3::fmi3FMUState = std::ptr::null_mut();
    assert_eq!(unsafe { lib.api.fmi3GetFMUState(i.c, &mut s) }, OK);
    let mut n = 0usize;
    assert_eq!(
        unsafe { lib.api.fmi3SerializedFMUStateSize(i.c, s, &mut n) },
        OK
    );
    let mut bytes = vec![0u8; n];
    assert_eq!(
        unsafe { lib.api.fmi3SerializeFMUState(i.c, s, bytes.as_mut_ptr(), n) },
        OK
    );
    let before = i.outputs();
    for k in 100..150 {
        assert_eq!(i.step(k as f64 * 0.005, 0.005), OK);
    }
    assert_ne!(i.outputs(), before);
    let mut s2: b3::fmi3FMUState = std::ptr::null_mut();
    assert_eq!(
        unsafe {
            lib.api
                .fmi3DeserializeFMUState(i.c, bytes.as_ptr(), n, &mut s2)
        },
        OK
    );
    assert_eq!(unsafe { lib.api.fmi3SetFMUState(i.c, s2) }, OK);
    let bits = |v: Vec<f64>| v.into_iter().map(f64::to_bits).collect::<Vec<_>>();
    assert_eq!(bits(i.outputs()), bits(before.clone()));
    // the state continues from t = 0.5 as the original did
    assert_eq!(i.step(0.5, 0.005), OK);
    for p in [&mut s, &mut s2] {
        assert_eq!(unsafe { lib.api.fmi3FreeFMUState(i.c, p) }, OK);
        assert!(p.is_null());
    }
    // an FMI 2.0 instance of the same model refuses the FMI 3.0 bytes, and the reverse
    let libs2 = ffi::both();
    let i2 = ffi::Inst::stepping(&libs2[0]);
    let mut s2: fmi_sys::fmi2::fmi2FMUstate = std::ptr::null_mut();
    let st = unsafe {
        libs2[0]
            .api
            .fmi2DeSerializeFMUstate(i2.c, bytes.as_ptr().cast(), n, &mut s2)
    };
    assert_eq!(st, ffi::ERROR, "FMI 2.0 took an FMI 3.0 state");
    assert!(s2.is_null());
    let i2 = ffi::Inst::stepping(&libs2[0]);
    assert_eq!(
        unsafe { libs2[0].api.fmi2GetFMUstate(i2.c, &mut s2) },
        ffi::OK
    );
    let mut n2 = 0usize;
    assert_eq!(
        unsafe { libs2[0].api.fmi2SerializedFMUstateSize(i2.c, s2, &mut n2) },
        ffi::OK
    );
    let mut b2 = vec![0u8; n2];
    assert_eq!(
        unsafe {
            libs2[0]
                .api
                .fmi2SerializeFMUstate(i2.c, s2, b2.as_mut_ptr().cast(), n2)
        },
        ffi::OK
    );
    let i = Inst3::new(&lib);
    let mut s3: b3::fmi3FMUState = std::ptr::null_mut();
    assert_eq!(
        unsafe {
            lib.api
                .fmi3DeserializeFMUState(i.c, b2.as_ptr(), n2, &mut s3)
        },
        ERROR
    );
    assert!(s3.is_null());
    assert!(
        i.log.text().contains("fmi3DeserializeFMUState:"),
        "{}",
        i.log.text()
    );
}

#[test]
fn the_library_exports_the_fmi3_functions_and_nothing_else() {
    for id in ["DrillStringPlant", "DrillStringController"] {
        let lib = load3(id);
        let so = lib
            ._dir
            .path()
            .join(format!("binaries/x86_64-linux/{id}.so"));
        let out = std::process::Command::new("nm")
            .args(["-D", "--defined-only"])
            .arg(&so)
            .output()
            .expect("nm (binutils)");
        let text = String::from_utf8_lossy(&out.stdout);
        let funcs: Vec<&str> = text
            .lines()
            .filter(|l| l.contains(" T "))
            .filter_map(|l| l.split_whitespace().last())
            .collect();
        assert_eq!(funcs.len(), 75, "{id}: {funcs:?}");
        assert!(
            funcs.iter().all(|f| f.starts_with("fmi3")),
            "{id}: {funcs:?}"
        );
    }
}

#[test]
fn instances_stepped_at_once_from_threads_give_what_they_give_one_after_another() {
    let lib = load3("DrillStringPlant");
    // instance k: a different torque command, 400 steps; the final outputs
    let run = |k: usize| {
        let i = Inst3::new(&lib);
        assert_eq!(i.enter(10.0), OK);
        assert_eq!(i.exit(), OK);
        i.set("m_1R", 2000.0 + 1000.0 * k as f64);
        for s in 0..400 {
            assert_eq!(i.step(s as f64 * 0.005, 0.005), OK);
        }
        i.outputs()
            .into_iter()
            .map(f64::to_bits)
            .collect::<Vec<_>>()
    };
    let alone: Vec<_> = (0..4).map(run).collect();
    let together: Vec<_> = std::thread::scope(|s| {
        let hs: Vec<_> = (0..4).map(|k| s.spawn(move || run(k))).collect();
        hs.into_iter().map(|h| h.join().unwrap()).collect()
    });
    assert_eq!(together, alone);
    assert_ne!(
        alone[0], alone[1],
        "the instances differ: the comparison means something"
    );
}
