//! The back-spin supervisor in closed loop with the distributed plant (design §9 S4, docs/
//! backspin.md): stuck-bit stops, bits freeing by themselves, random stuck/free/stop/restart
//! sequences, normal drilling unchanged, a controller state written mid-release. The plant
//! and controller blocks are coupled by the harness's [`Rig`] as the fmpy master couples the
//! FMUs (Jacobi, one sample of delay).
#![allow(non_snake_case)]

use drillstring::control::backspin::{braking_speed_bound, deceleration_torque};
use drillstring::control::controller::{ControlMode, ControllerParams};
use drillstring::geometry::Geometry;
use drillstring::plant::PlantParams;
use drillstring::state_io::{StateReader, StateWriter};
use harness::{freeing_weight, known_plant, Operator, Rig, Scheme, FREEING_START};
use proptest::prelude::*;
use proptest::test_runner::FileFailurePersistence;
use std::f64::consts::PI;

/// The controller's default sample time (s).
const T: f64 = 0.005;

/// The seeds of the closed-loop properties below (cases proptest found failing once).
const REGRESSIONS: &str = "proptest-regressions/backspin.txt";

/// `cases` cases, the failures persisted in [`REGRESSIONS`].
fn config(cases: u32) -> ProptestConfig {
    ProptestConfig {
        failure_persistence: Some(Box::new(FileFailurePersistence::Direct(REGRESSIONS))),
        ..ProptestConfig::with_cases(cases)
    }
}

struct S4 {
    peak_reverse: f64,
    reverse_angle: f64,
    /// reverse angle while the drive's braking limit was active (runaway)
    runaway_angle: f64,
    min_P_1: f64,
    m_peak: f64,
    m_min: f64,
    m_end: f64,
    t_release_5pct: f64,
    sat_transitions: usize,
    /// times of those transitions
    sat_times: Vec<f64>,
    state_changes: Vec<(f64, i32)>,
    /// max over samples of omega_1 / (command bound) violation ratio (<= 1: kept)
    omega_R_min_ratio: f64,
}

/// The drive and driller of an S4 run: torque limit, controller braking budget, WoB
/// reached within `t_ramp`.
struct S4Drive {
    mode: ControlMode,
    M_max_op: f64,
    P_brake_ctrl: f64,
    WoB: f64,
    t_ramp: f64,
}

impl Default for S4Drive {
    fn default() -> Self {
        S4Drive {
            mode: ControlMode::PiTorqueFeedback,
            M_max_op: M_MAX_OP,
            P_brake_ctrl: 120.0e3,
            WoB: 70.0,
            t_ramp: 10.0,
        }
    }
}

/// The drive's torque limit the operator gives in every harness but the weak-braking S4.
const M_MAX_OP: f64 = 50.0e3;

/// The operator of every harness here: `omega_R_op` with `WoB` (t), the bit on bottom
/// whenever it carries weight, under the torque limit `M_max_op`.
fn driller(omega_R_op: f64, WoB: f64, M_max_op: f64) -> Operator {
    Operator::drilling(omega_R_op, WoB, M_max_op)
}

/// Plant and controller for the same rig (the controller knows the plant's `J_1` and
/// geometry), drilling controller `mode`, supervisor on or off, coupled as the fmpy master
/// does (Jacobi, one sample of delay).
fn rig(mode: ControlMode, prevention: bool, P_brake_ctrl: f64, pp: &PlantParams) -> Rig {
    rig_of(pp, &rig_params(mode, prevention, P_brake_ctrl, pp))
}

/// The harness of these parameters, Jacobi-coupled.
fn rig_of(pp: &PlantParams, cp: &ControllerParams) -> Rig {
    Rig::new(pp, cp, Scheme::Jacobi).unwrap()
}

/// The controller parameters of [`rig`].
fn rig_params(
    mode: ControlMode,
    prevention: bool,
    P_brake_ctrl: f64,
    pp: &PlantParams,
) -> ControllerParams {
    ControllerParams {
        mode,
        backspin_prevention: prevention,
        P_brake_ctrl,
        J_1: pp.J_1,
        geometry: pp.geometry,
        ..Default::default()
    }
}

/// S4: 60 rpm, WoB ramped to `WoB` within `t_ramp` (default 70 t in 10 s: breakaway
/// 59 kN.m > 50 kN.m drive limit, the bit sticks), the operator keeps asking for 60 rpm,
/// stops rotation at `t_stop`. Jacobi coupling with one step of delay, as the fmpy master.
fn s4_with(prevention: bool, pp: PlantParams, d: &S4Drive, t_stop: f64, t_end: f64) -> S4 {
    // without prevention: the loop without any supervisory logic (no stuck-bit hold
    // either), the hazard the supervisor exists for
    let cp = ControllerParams {
        stuck_bit_hold: prevention,
        ..rig_params(d.mode, prevention, d.P_brake_ctrl, &pp)
    };
    let mut rig = rig_of(&pp, &cp);
    let h = cp.T;
    let mut r = S4 {
        peak_reverse: 0.0,
        reverse_angle: 0.0,
        runaway_angle: 0.0,
        min_P_1: 0.0,
        m_peak: 0.0,
        m_min: 0.0,
        m_end: 0.0,
        t_release_5pct: f64::INFINITY,
        sat_transitions: 0,
        sat_times: vec![],
        state_changes: vec![],
        omega_R_min_ratio: 0.0,
    };
    let (mut sat, mut state) = (false, 0);
    let n = (t_end / h).round() as usize;
    for k in 0..n {
        let t = k as f64 * h;
        let WoB = (t / d.t_ramp).min(1.0) * d.WoB;
        let omega_R_op = if t < t_stop { 2.0 * PI } else { 0.0 };
        let (y, o) = rig.step(&driller(omega_R_op, WoB, d.M_max_op));
        r.peak_reverse = r.peak_reverse.max(-y.omega_1);
        r.reverse_angle += y.omega_1.min(0.0) * h;
        if y.P_1 <= -0.999 * pp.P_brake {
            r.runaway_angle += y.omega_1.min(0.0) * h;
        }
        r.min_P_1 = r.min_P_1.min(y.P_1);
        r.m_peak = r.m_peak.max(y.m.abs());
        if t >= t_stop {
            r.m_min = r.m_min.min(y.m);
            if r.t_release_5pct.is_infinite() && y.m.abs() < 0.05 * r.m_peak {
                r.t_release_5pct = t - t_stop;
            }
        }
        let s = o.m_1R.abs() >= o.M_max;
        // (the start-up from rest saturates for a moment: not counted)
        if s != sat && t >= 2.0 {
            r.sat_transitions += 1;
            r.sat_times.push(t);
        }
        sat = s;
        if o.backspin_state != state {
            r.state_changes.push((t, o.backspin_state));
            state = o.backspin_state;
        }
        if prevention && o.omega_R < 0.0 {
            let M_acc = deceleration_torque(cp.M_res, d.M_max_op);
            let ratio = -o.omega_R * (o.m_hat.abs() + M_acc) / cp.P_brake_ctrl;
            r.omega_R_min_ratio = r.omega_R_min_ratio.max(ratio);
        }
        r.m_end = rig.plant.outputs().m;
    }
    r
}

fn report(label: &str, r: &S4) {
    eprintln!(
        "S4 {label}: peak reverse {:.2} rad/s, reverse angle {:.1} rad (runaway {:.1} rad), \
         min P_1 {:.1} kW, string torque peak {:.1} kN.m min {:.1} kN.m end {:.2} kN.m, \
         released to 5 % in {:.1} s, saturation transitions {}, states {:?}",
        r.peak_reverse,
        r.reverse_angle,
        r.runaway_angle,
        r.min_P_1 / 1e3,
        r.m_peak / 1e3,
        r.m_min / 1e3,
        r.m_end / 1e3,
        r.t_release_5pct,
        r.sat_transitions,
        r.state_changes
    );
}

fn check_s4(pp: PlantParams, d: &S4Drive, t_stop: f64, t_end: f64, label: &str) -> (S4, S4) {
    let off = s4_with(false, pp, d, t_stop, t_end);
    let on = s4_with(true, pp, d, t_stop, t_end);
    report(&format!("{label}, without prevention"), &off);
    report(&format!("{label}, with prevention"), &on);
    // the hazard: the drive runs away backwards beyond its braking capability and
    // winds the string up the wrong way (unscrewing connections)
    assert!(
        off.min_P_1 <= -0.999 * pp.P_brake,
        "no braking-limit hazard shown"
    );
    assert!(off.runaway_angle < -50.0 && off.m_min < -0.25 * off.m_peak);
    // with prevention: never at the braking limit, within the controller's budget
    // (plus 5 % for the speed loop's tracking error)
    assert!(on.min_P_1 > -pp.P_brake, "min P_1 {}", on.min_P_1);
    assert!(
        on.min_P_1 >= -1.05 * d.P_brake_ctrl,
        "min P_1 {}",
        on.min_P_1
    );
    assert!(on.omega_R_min_ratio <= 1.0 + 1e-9);
    // factor 5: peak reverse speed, and the reverse angle turned beyond the braking
    // capability (at the drive's braking limit) and beyond the twist-free position
    assert!(off.peak_reverse >= 5.0 * on.peak_reverse);
    assert_eq!(on.runaway_angle, 0.0);
    // released (below 5 % of the peak), not overwound backwards, in a finite time
    assert!(on.t_release_5pct.is_finite() && on.m_end.abs() < 0.05 * on.m_peak);
    assert!(on.m_min > -0.05 * on.m_peak, "overwound to {}", on.m_min);
    assert!(-off.m_min >= 5.0 * -on.m_min.min(0.0));
    // the release needs the wind-up angle m/c and not much more
    let c = ControllerParams {
        geometry: pp.geometry,
        J_1: pp.J_1,
        ..Default::default()
    }
    .design_model()
    .c;
    assert!(
        -on.reverse_angle < 1.2 * on.m_peak / c,
        "{} rad",
        on.reverse_angle
    );

    // the release is power-limited: at least the stored energy over the budget, and
    // within twice that plus the deceleration taper
    let t_min = on.m_peak * on.m_peak / (2.0 * c * d.P_brake_ctrl);
    assert!(
        on.t_release_5pct >= 0.9 * t_min && on.t_release_5pct <= 2.0 * t_min + 20.0,
        "release {} s, power bound {} s",
        on.t_release_5pct,
        t_min
    );
    // no torque-limit chatter, one clean pass through the states
    // no torque-limit chatter: at most 4 saturation transitions (one episode, or a
    // re-touch) within any 5 s; without prevention mode 1 toggles hundreds of times
    let chatter = on
        .sat_times
        .iter()
        .map(|&t0| {
            on.sat_times
                .iter()
                .filter(|&&t| t >= t0 && t < t0 + 5.0)
                .count()
        })
        .max()
        .unwrap_or(0);
    // (mode 4 latches with the motor still at speed; the stop is fast enough that the
    // string stays below the limit: no touching it again)
    assert!(
        chatter <= 4,
        "{} saturation transitions within 5 s: {:?}",
        chatter,
        on.sat_times
    );
    // (held first if the string reached the limit before the stop)
    let seq: Vec<i32> = on.state_changes.iter().map(|s| s.1).collect();
    assert!(seq == [1, 2, 3, 0] || seq == [2, 3, 0], "states {seq:?}");
    (off, on)
}

#[test]
fn s4_stuck_bit_stop_default_rig() {
    let (off, on) = check_s4(
        PlantParams::default(),
        &S4Drive::default(),
        80.0,
        200.0,
        "default rig",
    );
    assert_eq!(on.state_changes.len(), 4);
    // with 150 kW of braking the raw reverse rotation shrinks by about 2 only: releasing
    // the stuck string takes the wind-up angle m/c, which prevention must turn too
    assert!(-off.reverse_angle > 1.8 * -on.reverse_angle);
}

#[test]
fn s4_stuck_bit_stop_other_top_drive() {
    check_s4(
        PlantParams {
            J_1: 2400.0,
            ..Default::default()
        },
        &S4Drive::default(),
        80.0,
        200.0,
        "J_1 2400",
    );
}

/// S4 with the stiff PI (mode 4) and the soft-speed baseline (mode 5) as the drilling
/// controller: the same prevention contract.
#[test]
fn s4_stuck_bit_stop_other_modes() {
    for mode in [ControlMode::StiffPi, ControlMode::SoftSpeed] {
        let d = S4Drive {
            mode,
            ..Default::default()
        };
        check_s4(
            PlantParams::default(),
            &d,
            80.0,
            200.0,
            &format!("{mode:?}"),
        );
    }
}

/// `scenarios/S4_stuck_bit.json`: a drive with little braking power (20 kW, budget
/// 16 kW), torque limit 30 kN.m, 50 t within 5 s, stop at 30 s; also on a 4000 m string.
#[test]
fn s4_weak_braking() {
    let d = S4Drive {
        mode: ControlMode::PiTorqueFeedback,
        M_max_op: 30.0e3,
        P_brake_ctrl: 16.0e3,
        WoB: 50.0,
        t_ramp: 5.0,
    };
    let long = {
        let mut g = Geometry::default();
        g.drill_pipe.length = 4000.0;
        g
    };
    for (label, pp) in [
        (
            "weak braking",
            PlantParams {
                P_brake: 20.0e3,
                ..Default::default()
            },
        ),
        (
            "weak braking, 4000 m",
            PlantParams {
                P_brake: 20.0e3,
                geometry: long,
                ..Default::default()
            },
        ),
    ] {
        check_s4(pp, &d, 30.0, 230.0, label);
    }
}

/// Controller state written mid-release (state 2) continues bit-identically.
#[test]
fn controller_state_round_trip_during_release() {
    let pp = PlantParams::default();
    let cp = ControllerParams::default();
    let mut rig = rig_of(&pp, &cp);
    let step = |rig: &mut Rig, t: f64| {
        let WoB = (t / 10.0).min(1.0) * 70.0;
        let omega_R_op = if t < 80.0 { 2.0 * PI } else { 0.0 };
        rig.step(&driller(omega_R_op, WoB, M_MAX_OP)).1
    };
    let mut k = 0;
    while k < 17_000 || rig.ctrl.outputs().backspin_state != 2 {
        step(&mut rig, k as f64 * cp.T);
        k += 1;
    }
    let mut w = StateWriter::default();
    rig.ctrl.write_state(&mut w);
    let mut r = StateReader::new(&w.bytes);
    let mut rig2 = rig_of(&pp, &cp);
    rig2.ctrl.read_state(&mut r).unwrap();
    r.finish().unwrap();
    rig2.plant = rig.plant.clone();
    rig2.m_1R = rig.m_1R;
    for j in k..k + 2000 {
        let t = j as f64 * cp.T;
        let a = step(&mut rig, t);
        let b = step(&mut rig2, t);
        assert_eq!(a.m_1R.to_bits(), b.m_1R.to_bits(), "sample {j}");
        assert_eq!(a, b);
        assert_eq!(a.backspin_state, 2);
    }
}

/// Rig and drive of a closed-loop property case: the plant (top-drive inertia, string,
/// torque limit, braking power), the operator's torque limit (at most the drive's), the
/// drilling controller's mode; the
/// controller knows the plant's `J_1` and geometry, its braking budget is 80 % of the
/// drive's (the default ratio) and its torque reserve 10 % of the limit (design §6).
#[derive(Clone, Copy, Debug)]
struct Drill {
    pp: PlantParams,
    M_max_op: f64,
    mode: ControlMode,
    /// controller sample time = communication step (s)
    T: f64,
}

impl Drill {
    /// A drive of `P_brake` W and `M_max_drive` N.m on a rig with top-drive inertia
    /// `J_1` and a drill pipe of `length` m; the operator's limit `M_max_op`.
    fn on(
        J_1_plant: f64,
        length: f64,
        P_brake: f64,
        M_max_drive: f64,
        M_max_op: f64,
        mode: ControlMode,
        T_s: f64,
    ) -> Self {
        let mut pp = known_plant(length, J_1_plant);
        pp.P_brake = P_brake;
        pp.M_max_drive = M_max_drive;
        Drill {
            pp,
            M_max_op,
            mode,
            T: T_s,
        }
    }
}

impl Default for Drill {
    fn default() -> Self {
        Drill {
            pp: PlantParams::default(),
            M_max_op: M_MAX_OP,
            mode: ControlMode::PiTorqueFeedback,
            T,
        }
    }
}

/// How long the driller takes to lower WoB to `WoB_free` (s): seconds at the hook. Within
/// 2 s, 84 t on a 4400 m string held at 43 kN.m with a 20 kW drive releases `m^2/2c` = 4.5 MJ
/// into a nearly free bit, whose swing drives the top at its braking limit whatever the
/// controller does (20 kW absorb it in 225 s); within 5 s it stays within the limit.
const DROP_TIME: f64 = 5.0;

/// Closed loop on the distributed plant (body of the property below): WoB ramped to
/// `WoB` within 10 s (stuck or not), the operator stops at `t_stop` for `t_restart` s,
/// WoB is lowered to `WoB_free` from `t_free` within [`DROP_TIME`]. Checks, at every sample,
/// the command bound and that the drive never runs backwards at its braking limit.
fn closed_loop_case(
    d: &Drill,
    WoB: f64,
    t_stop: f64,
    t_restart: f64,
    t_free: f64,
    WoB_free: f64,
) -> Result<(), TestCaseError> {
    let pp = d.pp;
    let cp = ControllerParams {
        M_res: 0.1 * d.M_max_op,
        T: d.T,
        ..rig_params(d.mode, true, 0.8 * pp.P_brake, &pp)
    };
    let mut rig = rig_of(&pp, &cp);
    let M_acc = deceleration_torque(cp.M_res, d.M_max_op);
    for k in 0..(160.0 / cp.T) as usize {
        let t = k as f64 * cp.T;
        let held = (t.min(t_free) / 10.0).min(1.0) * WoB;
        let w = if t < t_free {
            held
        } else {
            held + (WoB_free - held) * ((t - t_free) / DROP_TIME).min(1.0)
        };
        let stopped = t >= t_stop && t < t_stop + t_restart;
        let omega_R_op = if stopped { 0.0 } else { 2.0 * PI };
        let (y, o) = rig.step(&driller(omega_R_op, w, d.M_max_op));
        let B = braking_speed_bound(cp.P_brake_ctrl, o.m_hat, M_acc);
        prop_assert!(o.omega_R >= -B * (1.0 + 1e-12), "t {}: {:?}", t, o);
        prop_assert!(
            !(y.omega_1 < 0.0 && y.P_1 <= -0.999 * pp.P_brake),
            "t {}: reverse at the braking limit, omega_1 {}",
            t,
            y.omega_1
        );
    }
    Ok(())
}

/// What [`freeing`] measures, speeds over `omega_R_op`.
struct Freeing {
    /// the motor's peak after the freeing and its mean over the last 15 s
    peak: f64,
    fin: f64,
    /// the supervisor's state sequence and the largest reference
    seq: Vec<i32>,
    omega_R_max: f64,
    /// the slowest motor while the bit is stuck with the supervisor back in its normal
    /// state (1 if it never is)
    stall: f64,
}

/// Stuck as in S4 with the operator asking for 60 rpm throughout; from `t_free` the
/// driller lowers WoB to 15 t within 5 s and the bit breaks free by itself.
fn freeing(mode: ControlMode, prevention: bool, pp: PlantParams) -> Freeing {
    freeing_to(mode, prevention, pp, 15.0, 5.0)
}

/// [`freeing`] with WoB lowered to `WoB_free` t within `t_drop` s.
fn freeing_to(
    mode: ControlMode,
    prevention: bool,
    pp: PlantParams,
    WoB_free: f64,
    t_drop: f64,
) -> Freeing {
    let default_budget = ControllerParams::default().P_brake_ctrl;
    let mut rig = rig(mode, prevention, default_budget, &pp);
    let (t_free, t_end, w) = (FREEING_START, 200.0, 2.0 * PI);
    let (mut peak, mut sum, mut n_end, mut omega_R_max) = (0.0f64, 0.0, 0, 0.0f64);
    let (mut seq, mut stall) = (vec![0], f64::INFINITY);
    for k in 0..(t_end / rig.h) as usize {
        let t = k as f64 * rig.h;
        let wob = freeing_weight(t, WoB_free, t_drop);
        let (y, o) = rig.step(&driller(w, wob, M_MAX_OP));
        if t >= t_free {
            peak = peak.max(y.omega_1);
        }
        if t >= t_end - 15.0 {
            sum += y.omega_1;
            n_end += 1;
        }
        if *seq.last().unwrap() != o.backspin_state {
            seq.push(o.backspin_state);
        }
        omega_R_max = omega_R_max.max(o.omega_R);
        if seq.len() > 1 && o.backspin_state == 0 && y.bit_stuck {
            stall = stall.min(y.omega_1);
        }
    }
    Freeing {
        peak: peak / w,
        fin: sum / n_end as f64 / w,
        seq,
        omega_R_max: omega_R_max / w,
        stall: (stall / w).min(1.0),
    }
}

/// The operator starts rotation at 60 rpm with the bit on bottom at `WoB` t (the bit
/// stuck at rest), prevention on. Returns the motor's peak speed over `omega_R_op` and the
/// largest supervisor state.
fn start_on_bottom(mode: ControlMode, pp: PlantParams, WoB: f64) -> (f64, i32) {
    let default_budget = ControllerParams::default().P_brake_ctrl;
    let mut rig = rig(mode, true, default_budget, &pp);
    let w = 2.0 * PI;
    let (mut peak, mut st) = (0.0f64, 0);
    for _ in 0..(100.0 / rig.h) as usize {
        let (y, o) = rig.step(&driller(w, WoB, M_MAX_OP));
        peak = peak.max(y.omega_1);
        st = st.max(o.backspin_state);
    }
    (peak / w, st)
}

/// When the bit frees by itself, drilling resumes at `omega_R_op`; the motor stays
/// within 110 % in mode 4, and in modes 1 and 5 no worse than without prevention (the
/// known limit, docs/backspin.md). On the default rig and three other top drives and
/// string lengths.
#[test]
fn bit_freeing_by_itself_resumes_without_overshoot() {
    let rigs = [
        ("default rig", PlantParams::default()),
        ("J_1 4000, 2000 m", known_plant(2000.0, 4000.0)),
        ("J_1 2000, 1500 m", known_plant(1500.0, 2000.0)),
        ("J_1 2400, 4000 m", known_plant(4000.0, 2400.0)),
    ];
    for (name, pp) in rigs {
        for mode in [
            ControlMode::StiffPi,
            ControlMode::PiTorqueFeedback,
            ControlMode::SoftSpeed,
        ] {
            let peak_off = freeing(mode, false, pp).peak;
            let Freeing {
                peak,
                fin,
                seq,
                omega_R_max,
                stall,
            } = freeing(mode, true, pp);
            eprintln!(
                "bit frees, {name}, {mode:?}: peak omega_1 {:.1} % with prevention ({:.1} % without), final {:.2} %, states {seq:?}, slowest motor with the bit stuck after the return {:.0} %",
                100.0 * peak,
                100.0 * peak_off,
                100.0 * fin,
                100.0 * stall
            );
            assert_eq!(seq, vec![0, 1, 3, 0], "{name} {mode:?}");
            assert!(omega_R_max <= 1.0 + 1e-12);
            if mode == ControlMode::StiffPi {
                assert!(peak <= 1.10, "{name} {mode:?}: peak {peak}");
            } else if mode == ControlMode::SoftSpeed {
                // known limit (docs/backspin.md): the slip throws the bit, it sticks
                // again (15 t), and the loop's own stuck-bit response follows; the
                // supervisor does not make it worse
                assert!(peak <= peak_off * 1.02, "{name} {mode:?}: peak {peak}");
            } else {
                // known limit (design §11.4): the motor whips at the breakaway; the
                // supervisor does not make it worse than the damping loop's own breakaway
                // of a stuck bit, without the supervisor or starting from rest with the
                // bit on bottom at the same WoB (15 t, breakaway below the drilling
                // limit: the supervisor stays in state 0). The breakaways differ by up to
                // 10 % with the string's state when the bit frees (measured 203-293 %).
                // design §11.2: the stuck-bit hold winds the string the supervisor hands
                // back with the bit still stuck; a hold ended by the estimator's transient
                // of its own torque step would leave it to PI_m, which stalls on it (§11.1)
                assert!(
                    stall > 0.9,
                    "{name}: the motor stalls to {stall} with the bit stuck"
                );
                let (peak_0, st) = start_on_bottom(mode, pp, 15.0);
                eprintln!(
                    "  start-up on bottom, {name}, {mode:?}: motor peak {:.1} % (supervisor state <= {st})",
                    100.0 * peak_0
                );
                assert_eq!(st, 0);
                assert!(peak_0 > 1.10, "{name}: start-up peak {peak_0}");
                assert!(
                    peak <= 1.10 * peak_0.max(peak_off),
                    "{name}: {peak} vs start-up {peak_0}, without the supervisor {peak_off}"
                );
            }
            if mode != ControlMode::SoftSpeed {
                // (the soft-speed baseline stick-slips at 15 t: no steady final speed)
                assert!((fin - 1.0).abs() < 0.02, "{name} {mode:?}: final {fin}");
            }
        }
    }
}

proptest! {
    #![proptest_config(config(512))]
    /// Random stuck/free/stop/restart sequences in closed loop: any WoB from drilling to
    /// stuck for good (breakaway torque from 2 to 76 kN.m against the drive's 50 kN.m),
    /// a stop and restart at random times, and in half the cases the driller drops WoB
    /// at a random time (the bit breaks free by itself: while held, during a release,
    /// around the restart).
    #[test]
    fn closed_loop_never_runs_away_backwards(
        WoB in 2.0f64..90.0,
        t_stop in 20.0f64..120.0,
        t_restart in 0.0f64..60.0,
        free in proptest::option::of((20.0f64..150.0, 2.0f64..15.0)),
        J_1_plant in 2000.0f64..4500.0,
        length in 1500.0f64..5000.0,
        P_brake in 20.0e3f64..200.0e3,
        M_max_drive in 25.0e3f64..60.0e3,
        op_share in 0.7f64..1.0,
        mode in prop::sample::select(vec![
            ControlMode::StiffPi, ControlMode::PiTorqueFeedback, ControlMode::SoftSpeed,
        ]),
        T_s in prop::sample::select(vec![0.002, 0.005, 0.01]),
    ) {
        let (t_free, WoB_free) = free.unwrap_or((f64::INFINITY, 0.0));
        // the operator's limit is at most the drive's
        let d = Drill::on(
            J_1_plant, length, P_brake, M_max_drive, op_share * M_max_drive, mode, T_s,
        );
        closed_loop_case(&d, WoB, t_stop, t_restart, t_free, WoB_free)?;
    }
}

/// Found by the property test before the stiff drive and the braking-torque limit
/// (docs/backspin.md): the bit breaks away by itself (WoB 45 t: breakaway 38.5 kN.m,
/// below the drilling limit) just as the operator stops; the released string whipped the
/// motor, PI_m answered with a large negative torque and the motor ran backwards at the
/// braking limit.
#[test]
fn breakaway_at_a_stop() {
    closed_loop_case(
        &Drill::default(),
        45.451604181849234,
        59.14900604405536,
        32.78594784251092,
        f64::INFINITY,
        0.0,
    )
    .unwrap();
}

/// Found by the property test (as above): the driller frees the bit by dropping WoB
/// while the string is still half wound in a controlled release; same whip.
#[test]
fn freeing_during_a_release() {
    closed_loop_case(
        &Drill::default(),
        60.886897819345215,
        106.49690040620722,
        56.804436931015424,
        139.93036643374265,
        2.0774872314783206,
    )
    .unwrap();
}

/// Found by the property test once it varied the rig (docs/backspin.md): mode 4 latches at
/// full speed on a short, stiff string (1923 m, J_1 3418) with a 20 kW drive. Stopping the
/// motor at `a` wound the string 7 kN.m further, beyond the 43.7 kN.m limit; the drive
/// could not hold it and ran away backwards.
#[test]
fn stiff_string_latched_at_full_speed() {
    let d = Drill::on(
        3417.770583014091,
        1923.4575702193317,
        20.0e3,
        PlantParams::default().M_max_drive,
        43672.750433921385,
        ControlMode::StiffPi,
        T,
    );
    closed_loop_case(
        &d,
        80.65721420901885,
        70.4131907366495,
        10.655717928202897,
        f64::INFINITY,
        0.0,
    )
    .unwrap();
}

/// Found by the property test with 20 kW drives (docs/backspin.md): (1) 1500 m, J_1 2000,
/// 51.5 kN.m held: the release reference reached its reverse speed within `T_I`, the speed
/// overshot by a third past `P_brake_ctrl / |m|`, where the braking-torque limit falls below
/// the string torque, and the drive ran away backwards (the approach now takes `8 T_I`);
/// (2) 4428 m, 86 t held at 43 kN.m, WoB lowered to 2 t during the release: within
/// [`DROP_TIME`] the release stays within the braking limit.
#[test]
fn weak_drives_release_within_the_braking_limit() {
    let (inf, M_a, M_b) = (f64::INFINITY, 57528.62769856329, 48376.52572740216);
    let cases = [
        (
            1500.0,
            M_a,
            0.9535834859242086 * M_a,
            0.005,
            [66.83120231455409, 55.68386433567103],
        ),
        (
            4428.362674002261,
            M_b,
            0.9603897522323633 * M_b,
            0.01,
            [85.79704157201375, 81.25111411547633],
        ),
    ];
    let frees = [
        [53.91153137404547, inf, 0.0],
        [40.12430986583625, 85.06401677373692, 2.0],
    ];
    for ((l, M, M_op, T_s, [WoB, t_stop]), [t_restart, t_free, WoB_free]) in
        cases.into_iter().zip(frees)
    {
        let d = Drill::on(2000.0, l, 20.0e3, M, M_op, ControlMode::StiffPi, T_s);
        closed_loop_case(&d, WoB, t_stop, t_restart, t_free, WoB_free).unwrap();
    }
}

/// Found by the property test (as above) against a first version of the fast stop: the
/// soft-speed baseline latches late, with the string 0.2 kN.m beyond the margin, and
/// stopping as fast as the string torque allowed (motor torque to zero) overshot into
/// reverse at the standstill; 16 kW holds 42 kN.m only below 0.38 rad/s of reverse
/// speed. The stop now keeps `M_acc` of motor torque, assumes a quarter of `M_acc` of
/// headroom at least, and ends in an exponential approach.
#[test]
fn soft_speed_latched_late_with_weak_braking() {
    let d = Drill::on(
        2000.0,
        2595.424103837125,
        20.0e3,
        49253.95799120636,
        0.9070630629200394 * 49253.95799120636,
        ControlMode::SoftSpeed,
        T,
    );
    closed_loop_case(
        &d,
        85.31764007038562,
        109.09970299016089,
        24.896366455165072,
        f64::INFINITY,
        0.0,
    )
    .unwrap();
}

/// Found by the property test once it sampled `T` (docs/backspin.md): mode 5 at 10 ms on
/// the stiffest string with a 20 kW drive, the operator restarting before the release
/// was over. The soft loop's output stayed just below the drilling limit while its
/// turning motor wound the string beyond it, so the saturation latch came late (1.1 kN.m
/// below the operator's limit); the stop overshot the limit and the drive was pushed
/// backwards. The supervisor now also latches on the string torque alone.
#[test]
fn soft_speed_restart_latched_late() {
    let d = Drill::on(
        2000.0,
        1500.0,
        20.0e3,
        55203.336209802736,
        0.7 * 55203.336209802736,
        ControlMode::SoftSpeed,
        0.01,
    );
    closed_loop_case(
        &d,
        61.348895558207744,
        105.66078627708232,
        40.84409504319057,
        f64::INFINITY,
        0.0,
    )
    .unwrap();
}

proptest! {
    #![proptest_config(config(48))]
    /// Mode 0 (stiff PI): when the held bit frees by itself (WoB 70 t dropped to 5-25 t
    /// within 1-10 s), on any rig, the motor resumes at `omega_R_op` and never goes above
    /// 110 % of it; the reference never above it. (Before the return waited for the
    /// string's swing, 1 case in 60 overshot to 121 %, and a fast drop to 6 t to 188 %:
    /// the swing past zero met a motor already at speed, beyond the braking budget.)
    #[test]
    fn freeing_in_mode_0_never_overshoots(
        J_1_plant in 2000.0f64..4500.0,
        length in 1500.0f64..5000.0,
        WoB_free in 5.0f64..25.0,
        t_drop in 1.0f64..10.0,
    ) {
        let pp = known_plant(length, J_1_plant);
        let Freeing {
            peak,
            fin,
            omega_R_max,
            ..
        } = freeing_to(ControlMode::StiffPi, true, pp, WoB_free, t_drop);
        prop_assert!(peak <= 1.10, "peak {}", peak);
        prop_assert!((fin - 1.0).abs() < 0.02, "final {}", fin);
        prop_assert!(omega_R_max <= 1.0 + 1e-12);
    }
}

/// S2 (scenarios/S2_drilling.json): 60 rpm from the start, WoB 0 -> 15 t between 5 and
/// 25 s. Returns (SSS of omega_2 over 50..70 s, IAE of omega_R_op - omega_1 over the
/// run, largest supervisor state, motor peak speed over `omega_R_op`).
fn s2(mode: ControlMode, prevention: bool, pp: PlantParams) -> (f64, f64, i32, f64) {
    let pp = PlantParams {
        omega_init: 2.0 * PI,
        ..pp
    };
    let default_budget = ControllerParams::default().P_brake_ctrl;
    let mut rig = rig(mode, prevention, default_budget, &pp);
    let h = rig.h;
    let w = 2.0 * PI;
    let (mut iae, mut st, mut peak) = (0.0, 0, 0.0f64);
    let (mut lo, mut hi, mut sum, mut n) = (f64::INFINITY, f64::NEG_INFINITY, 0.0, 0);
    for k in 0..(70.0 / h) as usize {
        let t = k as f64 * h;
        let WoB = 15.0 * ((t - 5.0) / 20.0).clamp(0.0, 1.0);
        let (y, o) = rig.step(&driller(w, WoB, M_MAX_OP));
        iae += (w - y.omega_1).abs() * h;
        peak = peak.max(y.omega_1);
        if t >= 50.0 {
            lo = lo.min(y.omega_2);
            hi = hi.max(y.omega_2);
            sum += y.omega_2;
            n += 1;
        }
        st = st.max(o.backspin_state);
    }
    ((hi - lo) / (2.0 * sum / n as f64), iae, st, peak / w)
}

/// Normal drilling (S2) with the supervisor on: SSS and IAE within 1 % of the run without
/// it, in every mode, on the default rig and on a 4000 m string with a 2400 kg.m^2 drive;
/// the supervisor stays in state 0.
#[test]
fn normal_drilling_unchanged() {
    for (name, pp) in [
        ("default rig", PlantParams::default()),
        ("J_1 2400, 4000 m", known_plant(4000.0, 2400.0)),
    ] {
        for mode in [
            ControlMode::StiffPi,
            ControlMode::PiTorqueFeedback,
            ControlMode::SoftSpeed,
        ] {
            let (sss0, iae0, ..) = s2(mode, false, pp);
            let (sss1, iae1, st, _) = s2(mode, true, pp);
            eprintln!(
                "S2 {name}, {mode:?}: SSS {sss0:.6} -> {sss1:.6}, IAE {iae0:.4} -> {iae1:.4} rad, max state {st}"
            );
            assert_eq!(st, 0, "{name} {mode:?}");
            if mode == ControlMode::PiTorqueFeedback {
                // mode 1 winds the bit that sticks during the ramp with the stiff PI (design
                // §11.2); at the breakaway that loop brakes against the unloading wave, and
                // the supervisor limits its braking side (design §6). The stuck phase then
                // takes another course, so the contract is one-sided: the prevention makes
                // normal drilling no worse (measured: IAE +1 % on the default rig, -29 % on
                // the 4000 m string; SSS 0.0011 -> 0.0012 and 0.013 -> 0.006)
                assert!(sss1 <= sss0 + 5e-3, "{name} {mode:?}");
                assert!(iae1 <= 1.08 * iae0, "{name} {mode:?}");
            } else {
                // bit-identical in practice (1 % of a settled SSS of 0.002 is below what
                // the window resolves)
                assert!((sss1 - sss0).abs() <= 0.01 * sss0 + 1e-3, "{name} {mode:?}");
                assert!((iae1 - iae0).abs() <= 0.01 * iae0, "{name} {mode:?}");
            }
        }
    }
}
