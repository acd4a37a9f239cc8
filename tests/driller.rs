//! Random drillers on random rigs (design §10.3, §11.8; `harness::driller`): a start from rest
//! by any profile, the weight on by ramps, steps or by hand, pick-ups, speed changes, stops
//! and restarts, changes of the torque limit, with every input wired or with speed and torque
//! only. Properties: the loop is healthy (10.1) over the last 20 s, once the driller has held
//! still; every off-bottom start identified the drive; the loop never drills on the
//! watchdog's fallback.
#![allow(non_snake_case)]

use drillstring::control::controller::ControlMode;
use drillstring::control::identify::IdentResult;
use harness::driller::{Lcg, Protocol};
use harness::{known_rig, ClosedLoop, Health, Scheme, Wiring};

/// The rigs the protocols run on: string length (m) and top-drive inertia (kg.m^2).
const RIGS: [(f64, f64); 4] = [
    (3000.0, 3000.0),
    (1500.0, 2000.0),
    (2000.0, 5000.0),
    (5000.0, 3000.0),
];

struct Outcome {
    health: Health,
    /// identification outcome after each start's window
    idents: Vec<i32>,
    /// the watchdog's level over the settled window
    watchdog: i32,
}

fn run(seed: u64) -> (String, Outcome) {
    let r = &mut Lcg::new(seed ^ 0xD811);
    let (length, J_1) = RIGS[r.pick(RIGS.len())];
    let err = r.range(-0.3, 0.3);
    let wiring = if r.unit() < 0.5 {
        Wiring::ALL
    } else {
        Wiring::SPEED_TORQUE
    };
    let scheme = if r.unit() < 0.5 {
        Scheme::GaussSeidel
    } else {
        Scheme::Jacobi
    };
    let (pp, mut cp) = known_rig(length, J_1, ControlMode::PiTorqueFeedback);
    cp.J_1 = J_1 * (1.0 + err);
    // within the weight mode 1 carries on these rigs at 40 rpm (design §11.3)
    let p = Protocol::random(seed, 10.0);
    let mut cl = ClosedLoop::new(&pp, &cp, cp.T, scheme).unwrap();
    cl.wiring = wiring;
    cl.omega_noise = 0.002;
    let starts = p.starts();
    let mut idents = Vec::new();
    let mut next = 0;
    let mut watchdog = 0;
    let mut rec = Vec::new();
    while cl.t < p.t_end {
        let t = cl.t;
        let o = p.operator(t);
        cl.step(&o).unwrap();
        let out = cl.ctrl_outputs();
        if next < starts.len() && t >= starts[next].1 {
            idents.push(out.J_1_ident);
            next += 1;
        }
        if t >= p.t_end - 20.0 {
            watchdog = watchdog.max(out.watchdog_state);
            rec.push(harness::Point {
                t,
                plant: cl.plant_outputs(),
                ctrl: out,
            });
        }
    }
    let health = Health::of(&rec, p.t_end - 20.0, p.t_end, p.omega);
    let what = format!(
        "seed {seed}: {length} m, J_1 {J_1} (told {:+.0} %), {wiring:?}, {scheme:?}, \
         {:.0} rpm {:.1} t at the end, segments {:?}",
        100.0 * err,
        p.omega * 30.0 / std::f64::consts::PI,
        p.W,
        p.segments
    );
    (
        what,
        Outcome {
            health,
            idents,
            watchdog,
        },
    )
}

#[test]
fn random_drillers_leave_a_healthy_identified_loop() {
    let n = 24;
    let mut misses = Vec::new();
    for seed in 0..n {
        let (what, o) = run(seed);
        println!(
            "{what}\n  -> healthy {} (SSS {:.3}, p2p {:.0} N.m), identifications {:?}, watchdog {}",
            o.health.stick_slip_free(),
            o.health.SSS,
            o.health.m_1R_p2p,
            o.idents,
            o.watchdog
        );
        let identified = o.idents.iter().all(|&r| r == IdentResult::Accepted as i32);
        if !(o.health.stick_slip_free() && identified && o.watchdog == 0) {
            misses.push(what);
        }
    }
    assert!(misses.len() * 20 <= n as usize, "{misses:#?}");
}
