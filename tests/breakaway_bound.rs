//! The breakaway's whip against the lowest motor peak any top could reach (design §11.5):
//! on the four rigs of the back-spin freeing test (tests/backspin.rs), for a start-up with
//! the bit on bottom at 15 t and for the bit freeing after the back-spin hold, mode 1's
//! motor peak, the bit's margin to sticking again, and the bound of the linear programme of
//! `harness::breakaway` from the same state, for the same margin and settling time; with the
//! programme's exact-braking, exact-friction history played on the plant (it exists, and the
//! lowest peak lies between the two). With the weight on bit read and its bit torque known,
//! the breakaway schedule (design §11.7) comes within 10 % of the bound on all eight events.
#![allow(non_snake_case)]

use drillstring::control::controller::{ControlMode, ControllerParams};
use drillstring::plant::PlantParams;
use harness::breakaway::{compare, CompareOptions, Comparison, TopDriven, BIT_BAND};
use harness::{
    bit_torque_per_tonne, freeing_weight, known_rig, Operator, Rig, Scheme, FREEING_START,
};
use std::f64::consts::PI;

const OMEGA_R: f64 = 2.0 * PI;

/// The four rigs: top-drive inertia and drill-pipe length.
const RIGS: [(f64, f64); 4] = [
    (3000.0, 3000.0),
    (4000.0, 2000.0),
    (2000.0, 1500.0),
    (2400.0, 4000.0),
];

fn rig(J_1: f64, length: f64) -> (PlantParams, Rig) {
    let (pp, cp) = known_rig(length, J_1, ControlMode::PiTorqueFeedback);
    (pp, Rig::new(&pp, &cp, Scheme::Jacobi).unwrap())
}

/// Start-up at 60 rpm with the bit on bottom at 15 t.
fn start_up(_t: f64) -> Operator {
    Operator::drilling(OMEGA_R, 15.0, 50e3)
}

/// Stuck at 70 t (ramped in 10 s) under the back-spin hold; from 100 s the driller lowers
/// WoB to 15 t within 5 s and the bit breaks free by itself.
fn freeing(t: f64) -> Operator {
    freeing_at(OMEGA_R, t)
}

fn freeing_at(omega_R: f64, t: f64) -> Operator {
    Operator::drilling(omega_R, freeing_weight(t, 15.0, 5.0), 50e3)
}

/// An event: its name, the operator and the time the breakaway is looked for from (s).
type Event = (&'static str, fn(f64) -> Operator, f64);

/// The two events at 60 rpm.
const EVENTS: [Event; 2] = [
    ("start-up on bottom", start_up, 0.0),
    ("freeing after the hold", freeing, FREEING_START),
];

fn check(name: &str, c: &Comparison) {
    eprintln!(
        "{name}: motor peak {:.0} % (bit margin {:.0} %, settled {:.1} s after the breakaway); \
         lowest peak of any top {:.0} %{}; ours {:.2}x the bound; model error {:.3} rad/s",
        100.0 * c.peak,
        100.0 * c.margin,
        c.settle,
        100.0 * c.bound,
        c.achievable.map_or(String::new(), |a| format!(
            " ({:.0} % with the exact braking limit and friction)",
            100.0 * a
        )),
        c.peak / c.bound,
        c.model_error
    );
    if let Some(r) = &c.replayed {
        eprintln!(
            "  the exact history on the plant: motor peak {:.0} %, bit margin {:.0} %, bit within \
             {:.0} % in the window; the plant's motor follows it within {:.2} rad/s, its bit the \
             programme's within {:.2} rad/s",
            100.0 * r.peak,
            100.0 * r.margin,
            100.0 * r.window_bit,
            r.top_error,
            r.bit_error
        );
        // it exists: the plant's motor, made to follow it, reaches its peak, and the plant's
        // bit with the plant's own friction does what the programme says. (The plant's drive
        // lags the history's corners by its T_sigma, which costs a few per cent of margin and
        // of the window's band.)
        let a = c.achievable.unwrap();
        assert!((r.peak / a - 1.0).abs() < 0.02, "{name}: {r:?}");
        assert!(r.bit_error < 0.05 * OMEGA_R, "{name}: {r:?}");
        assert!(r.margin > 0.95 * c.margin, "{name}: {r:?}");
        assert!(r.window_bit < 1.5 * BIT_BAND, "{name}: {r:?}");
        // and the bound is tight: the lowest peak lies between the two, within 3 %
        assert!(a <= 1.03 * c.bound, "{name}: {a} against {}", c.bound);
    }
    // the programme's model is the plant's string: driven by the loop's own top speed and
    // friction it gives the plant's bit speed
    assert!(c.model_error < 0.01 * OMEGA_R, "{name}: {c:?}");
    // the loop's history is one of the programme's candidates: its peak is at or above the
    // bound (1 % for the modes left out and the held acceleration)
    assert!(c.peak >= 0.99 * c.bound, "{name}: {c:?}");
    assert!(
        c.bound >= 1.0 - 0.01,
        "{name}: the reference is reached in the window"
    );
}

#[test]
fn the_breakaway_whip_against_the_lowest_peak_of_any_top() {
    for (J_1, length) in RIGS {
        for (event, op, t_from) in EVENTS {
            let (_, r) = rig(J_1, length);
            let o = CompareOptions {
                achievable: true,
                ..Default::default()
            };
            let c = compare(r, op, t_from, &o).unwrap();
            check(&format!("{length} m, J_1 {J_1}, {event}"), &c);
        }
    }
}

/// The breakaway schedule (design §11.7), with the weight on bit read and its bit torque per
/// tonne known (the parameter `k_WoB`, as identified on an earlier stand): on the four rigs,
/// for both events, the motor peak is within 10 % of the lowest peak of any top at the loop's
/// own margin, and below PI_m's without the schedule (1.20-1.31 times the bound, the table of
/// design §11.5; 6-20 % lower).
#[test]
fn the_breakaway_schedule_comes_within_ten_per_cent_of_the_lowest_peak() {
    for (J_1, length) in RIGS {
        for (event, op, t_from) in EVENTS {
            let name = format!("{length} m, J_1 {J_1}, {event}");
            let (pp, cp) = known_rig(length, J_1, ControlMode::PiTorqueFeedback);
            let peak = |k_WoB: f64| {
                let cp = ControllerParams {
                    k_WoB,
                    ..cp.clone()
                };
                let r = Rig::new(&pp, &cp, Scheme::Jacobi).unwrap();
                compare(r, op, t_from, &CompareOptions::default()).unwrap()
            };
            let c = peak(bit_torque_per_tonne(&pp, OMEGA_R));
            let pi_m = peak(0.0);
            check(&name, &c);
            eprintln!("  PI_m without the schedule: {:.0} %", 100.0 * pi_m.peak);
            assert!(c.peak <= 1.10 * c.bound, "{name}: {c:?}");
            assert!(
                c.peak <= 0.97 * pi_m.peak,
                "{name}: {} against {}",
                c.peak,
                pi_m.peak
            );
        }
    }
}

/// The whip is the price of the bit's margin to sticking again: on the default rig's start-up,
/// the lowest peak of any top rises with the margin it keeps, and it is lower for a top that
/// may brake below the reference than for one that may not.
#[test]
fn the_lowest_peak_rises_with_the_margin() {
    let (J_1, length) = RIGS[0];
    let bound = |margin: f64, u_floor: f64| {
        let o = CompareOptions {
            margin: Some(margin),
            u_floor,
            ..Default::default()
        };
        let c = compare(rig(J_1, length).1, start_up, 0.0, &o).unwrap();
        eprintln!(
            "margin {:.0} %, top at or above {:.0} %: lowest peak {:.0} %",
            100.0 * margin,
            100.0 * u_floor,
            100.0 * c.bound
        );
        c.bound
    };
    let b: Vec<f64> = [0.25, 0.5, 0.75].iter().map(|&m| bound(m, 0.0)).collect();
    assert!(b[0] < b[1] && b[1] < b[2], "{b:?}");
    let no_braking = bound(0.5, 0.95);
    assert!(no_braking > b[1] + 0.03, "{no_braking} against {}", b[1]);
}

/// The programme's string: its first mode is the plant's fixed-top frequency `Omega_02`,
/// and the modes kept up to a frequency are those of the full chain.
#[test]
fn the_top_driven_string_has_the_fixed_top_frequencies() {
    for (J_1, length) in RIGS {
        let (pp, r) = rig(J_1, length);
        let full = TopDriven::new(&pp, f64::INFINITY).unwrap();
        let kept = TopDriven::new(&pp, 30.0).unwrap();
        let Omega_02 = r.plant.natural_frequencies().Omega_02;
        let first = full.omega.iter().copied().fold(f64::INFINITY, f64::min);
        assert!((first / Omega_02 - 1.0).abs() < 1e-9, "{first} {Omega_02}");
        assert_eq!(full.n_modes(), r.plant.n_nodes() - 1);
        assert!(kept.n_modes() < full.n_modes());
        assert!(kept.omega.iter().all(|&w| w <= 30.0));
        assert_eq!(
            kept.n_modes(),
            full.omega.iter().filter(|&&w| w <= 30.0).count()
        );
    }
}

/// The bound is the rig's, not that of the floating-point spelling of its reference: 60 rpm
/// as `2 pi` and as `60 pi / 30` (one rounding apart) give the same bound within 0.1 % on
/// every rig and event, and 80 rpm solves as well. (In N.m and raw modal coordinates the
/// programme's interior-point iteration stalled on two of the sixteen 60 rpm cases of one
/// spelling and on none of the other.)
#[test]
fn the_bound_does_not_depend_on_the_rounding_of_the_reference() {
    let bound = |J_1: f64, length: f64, omega_R: f64, free: bool| {
        let (_, r) = rig(J_1, length);
        let o = CompareOptions::default();
        let c = if free {
            compare(r, |t| freeing_at(omega_R, t), FREEING_START, &o)
        } else {
            compare(r, |_| Operator::drilling(omega_R, 15.0, 50e3), 0.0, &o)
        };
        c.unwrap_or_else(|e| panic!("{length} m, J_1 {J_1}, {omega_R} rad/s, free {free}: {e}"))
    };
    let rounded = 60.0 * PI / 30.0;
    assert_ne!(rounded, OMEGA_R);
    for (J_1, length) in RIGS {
        for free in [false, true] {
            let a = bound(J_1, length, OMEGA_R, free).bound;
            let b = bound(J_1, length, rounded, free).bound;
            assert!(
                (a - b).abs() < 1e-3 * a,
                "{length} m, J_1 {J_1}, free {free}: {a} against {b}"
            );
            let c = bound(J_1, length, 80.0 * PI / 30.0, free);
            check(&format!("{length} m, J_1 {J_1}, 80 rpm, free {free}"), &c);
        }
    }
}
