//! Tests of the frequency estimator: convergence on damped oscillations in noise, a
//! frequency step, damping without noise, no oscillation in noise and constants, state
//! round trip, invalid configurations.

use super::*;

/// Tiny deterministic PRNG (xorshift64*) with Box-Muller normals.
struct Rng(u64);
impl Rng {
    fn new(seed: u64) -> Self {
        Rng(0x9E37_79B9_7F4A_7C15 ^ seed.wrapping_mul(0xD1B5_4A32_D192_ED03) | 1)
    }
    fn uniform(&mut self) -> f64 {
        self.0 ^= self.0 >> 12;
        self.0 ^= self.0 << 25;
        self.0 ^= self.0 >> 27;
        let x = self.0.wrapping_mul(0x2545_F491_4F6C_DD1D);
        ((x >> 11) as f64 + 0.5) / (1u64 << 53) as f64
    }
    fn normal(&mut self) -> f64 {
        let (u1, u2) = (self.uniform(), self.uniform());
        (-2.0 * u1.ln()).sqrt() * (2.0 * PI * u2).cos()
    }
}

const T_S: f64 = 0.005;
const OFFSET: f64 = 2.0;

/// Noise sigma for an SNR (dB) relative to the *initial* amplitude 1:
/// `sigma^2 = (1/2) 10^(-SNR/10)` (the decay over the first 5 periods is mild:
/// `exp(-2 pi 5 zeta)` = 0.73 for zeta = 0.01, 0.39 for zeta = 0.03).
fn sigma_for(snr_db: f64) -> f64 {
    (0.5 * 10f64.powf(-snr_db / 10.0)).sqrt()
}

/// Damped sinusoid `e^(-zeta Omega_n t) sin(Omega_d t + phase) + OFFSET` + white noise.
fn damped(Omega_n: f64, zeta: f64, sigma: f64, rng: &mut Rng) -> impl FnMut(f64) -> f64 {
    let phase = 2.0 * PI * rng.uniform();
    let Omega_d = Omega_n * (1.0 - zeta * zeta).sqrt();
    let mut rng = Rng(rng.0);
    move |t| {
        (-zeta * Omega_n * t).exp() * (Omega_d * t + phase).sin() + OFFSET + sigma * rng.normal()
    }
}

/// Time after `t_0` (in periods of `Omega_true`) after which `Omega_d` enters and stays
/// within `tol` of `Omega_true` until the end of `track`; `None` if outside at the end.
fn settle_periods(track: &[(f64, f64)], t_0: f64, Omega_true: f64, tol: f64) -> Option<f64> {
    let inside = |w: f64| (w / Omega_true - 1.0).abs() <= tol;
    let track: Vec<_> = track.iter().filter(|p| p.0 > t_0).collect();
    if !inside(track.last()?.1) {
        return None;
    }
    let t = track
        .iter()
        .rposition(|p| !inside(p.1))
        .map_or(track[0].0, |i| track[i + 1].0);
    Some((t - t_0) * Omega_true / (2.0 * PI))
}

struct Run {
    settle: Option<f64>,
    first_converged: Option<f64>,
    err_after_converged: f64,
    last: FreqEstimate,
}

/// 8 periods of a damped sinusoid at 20 dB; `factor` = Omega_expected / Omega_n.
fn run_damped(Omega_n: f64, zeta: f64, factor: f64, seed: u64) -> Run {
    let mut rng = Rng::new(seed);
    let mut y = damped(Omega_n, zeta, sigma_for(20.0), &mut rng);
    let Omega_d = Omega_n * (1.0 - zeta * zeta).sqrt();
    let cfg = FreqEstimatorConfig::new(T_S, Omega_n * factor);
    let mut est = FreqEstimator::new(&cfg).unwrap();
    let n = (8.0 * 2.0 * PI / Omega_d / T_S) as usize;
    let (mut track, mut first_converged, mut err_after) = (Vec::new(), None, 0.0f64);
    for i in 0..n {
        let t = i as f64 * T_S;
        if let Some(e) = est.update(y(t)) {
            let t_end = t + T_S;
            track.push((t_end, e.Omega_d));
            if e.converged && first_converged.is_none() {
                first_converged = Some(t_end * Omega_d / (2.0 * PI));
            }
            if first_converged.is_some() {
                err_after = err_after.max((e.Omega_d / Omega_d - 1.0).abs());
            }
        }
    }
    Run {
        settle: settle_periods(&track, 0.0, Omega_d, 0.005),
        first_converged,
        err_after_converged: err_after,
        last: est.estimate().unwrap(),
    }
}

const FREQS: [f64; 4] = [0.1, 0.3, 1.0, 3.0];
const FACTORS: [f64; 3] = [0.5, 1.0, 2.0];
const ZETAS: [f64; 2] = [0.01, 0.03];

#[test]
fn converges_to_half_percent_within_5_periods_at_20dB() {
    for &W in &FREQS {
        for &f in &FACTORS {
            for &z in &ZETAS {
                for seed in 0..3 {
                    let r = run_damped(W, z, f, seed);
                    let case = format!("Omega {W} factor {f} zeta {z} seed {seed}");
                    let s = r
                        .settle
                        .unwrap_or_else(|| panic!("{case}: not within 0.5 %"));
                    assert!(s <= 5.0, "{case}: {s:.2} periods to the 0.5 % band");
                    let c = r
                        .first_converged
                        .unwrap_or_else(|| panic!("{case}: never converged"));
                    assert!(c <= 8.0, "{case}");
                    assert!(
                        r.err_after_converged < 0.005,
                        "{case}: error {} after converged",
                        r.err_after_converged
                    );
                    assert!(r.last.oscillating && r.last.converged, "{case}");
                    let Wn_err = (r.last.Omega_n / W - 1.0).abs();
                    assert!(Wn_err < 0.005, "{case}: Omega_n error {Wn_err}");
                }
            }
        }
    }
}

/// Prints the convergence figures of the report:
/// `cargo test --lib freq_estimator::tests::print_convergence_table -- --ignored --nocapture`
#[test]
#[ignore]
fn print_convergence_table() {
    println!("Omega  factor  zeta  periods to 0.5% (worst of 8 seeds)  converged flag at (worst)  max err after flag  zeta_hat");
    for &W in &FREQS {
        for &f in &[1.0 / 3.0, 0.5, 1.0, 2.0, 3.0] {
            for &z in &ZETAS {
                let (mut ws, mut wc, mut we) = (0.0f64, 0.0f64, 0.0f64);
                let mut zs = String::new();
                for seed in 0..8 {
                    let r = run_damped(W, z, f, seed);
                    ws = ws.max(r.settle.unwrap_or(f64::INFINITY));
                    wc = wc.max(r.first_converged.unwrap_or(f64::INFINITY));
                    we = we.max(r.err_after_converged);
                    if seed < 3 {
                        zs += &format!(" {:.4}", r.last.zeta);
                    }
                }
                println!(
                    "{W:5} {f:7.3} {z:5}  {ws:6.2}  {wc:6.2}  {:6.3} %  {zs}",
                    we * 100.0
                );
            }
        }
    }
    for &(W_0, W_1) in &[(1.0, 1.3), (1.0, 0.8), (0.3, 0.39), (3.0, 2.4)] {
        let mut line = String::new();
        for seed in 0..8 {
            let (settle, before, after) = run_step(W_0, W_1, seed);
            line += &format!(
                " {:.2}({})",
                settle.unwrap_or(f64::INFINITY),
                after - before
            );
        }
        println!("step {W_0} -> {W_1}: periods of the new frequency (inflations):{line}");
    }
}

/// Constant-amplitude sinusoid whose frequency steps at `t_step` (continuous phase);
/// returns (periods of the new frequency to re-enter 0.5 %, inflations before, after).
fn run_step(W_0: f64, W_1: f64, seed: u64) -> (Option<f64>, u64, u64) {
    let mut rng = Rng::new(seed);
    let sigma = sigma_for(20.0);
    let cfg = FreqEstimatorConfig::new(T_S, W_0);
    let mut est = FreqEstimator::new(&cfg).unwrap();
    let t_step = 10.0 * 2.0 * PI / W_0;
    let t_end = t_step + 8.0 * 2.0 * PI / W_1;
    let (mut phase, mut track, mut infl_before) = (rng.uniform() * 2.0 * PI, Vec::new(), 0);
    let n = (t_end / T_S) as usize;
    for i in 0..n {
        let t = i as f64 * T_S;
        let W = if t < t_step { W_0 } else { W_1 };
        if t < t_step {
            infl_before = est.inflation_count();
        }
        if let Some(e) = est.update(phase.sin() + OFFSET + sigma * rng.normal()) {
            track.push((t + T_S, e.Omega_d));
        }
        phase += W * T_S;
    }
    let settle = settle_periods(&track, t_step, W_1, 0.005);
    (settle, infl_before, est.inflation_count())
}

#[test]
fn reconverges_after_frequency_step_with_covariance_inflation() {
    for &(W_0, W_1) in &[(1.0, 1.3), (1.0, 0.8)] {
        for seed in 0..3 {
            let (settle, before, after) = run_step(W_0, W_1, seed);
            let case = format!("{W_0} -> {W_1} seed {seed}");
            assert_eq!(before, 0, "{case}: spurious inflation before the step");
            assert!(
                after > before,
                "{case}: no covariance inflation at the step"
            );
            let s = settle.unwrap_or_else(|| panic!("{case}: not within 0.5 %"));
            assert!(s <= 5.0, "{case}: {s:.2} periods to re-converge");
        }
    }
}

#[test]
fn damping_and_natural_frequency_without_noise() {
    for &(W, f) in &[(1.0, 1.5), (0.3, 0.6), (3.0, 2.0)] {
        let zeta = 0.05;
        let mut rng = Rng::new(7);
        let mut y = damped(W, zeta, 0.0, &mut rng);
        let mut est = FreqEstimator::new(&FreqEstimatorConfig::new(T_S, W * f)).unwrap();
        let n = (5.0 * 2.0 * PI / W / T_S) as usize;
        for i in 0..n {
            est.update(y(i as f64 * T_S));
        }
        let e = est.estimate().unwrap();
        assert!(e.oscillating && e.converged, "{e:?}");
        assert!(
            (e.zeta / zeta - 1.0).abs() < 0.2,
            "zeta {} vs {zeta}",
            e.zeta
        );
        assert!((e.Omega_n / W - 1.0).abs() < 1e-3, "Omega_n {}", e.Omega_n);
        let Wd = W * (1.0 - zeta * zeta).sqrt();
        assert!((e.Omega_d / Wd - 1.0).abs() < 1e-3, "Omega_d {}", e.Omega_d);
        // the model identity -a_2 = exp(-2 zeta Omega_n T_f) (design §7.1)
        let a_2 = est.ar_parameters()[1];
        let lhs = -a_2;
        let rhs = (-2.0 * e.zeta * e.Omega_n * est.T_f()).exp();
        assert!((lhs - rhs).abs() < 1e-12, "{lhs} {rhs}");
    }
}

#[test]
fn no_oscillation_is_reported_for_noise_and_constants() {
    let cfg = FreqEstimatorConfig::new(T_S, 1.0);
    // white noise around an offset, and a constant, and zero
    let mut rng = Rng::new(3);
    let inputs: [&mut dyn FnMut() -> f64; 3] = [
        &mut || OFFSET + 0.1 * rng.normal(),
        &mut || 3.0,
        &mut || 0.0,
    ];
    for (k, input) in inputs.into_iter().enumerate() {
        let mut est = FreqEstimator::new(&cfg).unwrap();
        let (mut updates, mut osc) = (0, 0);
        for _ in 0..(200.0 / T_S) as usize {
            if let Some(e) = est.update(input()) {
                updates += 1;
                assert!(!e.converged, "input {k}: converged on no oscillation");
                osc += e.oscillating as usize;
            }
        }
        assert!(updates > 100, "input {k}");
        assert!(
            osc * 20 <= updates,
            "input {k}: oscillating {osc} of {updates}"
        );
        assert!(!est.oscillation_present() && !est.converged(), "input {k}");
    }
    // a clean oscillation does report one (the indicator is not stuck at false)
    let mut est = FreqEstimator::new(&cfg).unwrap();
    for i in 0..(40.0 / T_S) as usize {
        est.update((1.0 * i as f64 * T_S).sin());
    }
    assert!(est.oscillation_present() && est.converged());
}

#[test]
fn state_round_trip_continues_bit_identically() {
    let cfg = FreqEstimatorConfig::new(T_S, 2.0);
    let mut rng = Rng::new(11);
    let mut y = damped(1.0, 0.01, sigma_for(20.0), &mut rng);
    let mut a = FreqEstimator::new(&cfg).unwrap();
    // stop mid-block, after a re-decimation
    let n_1 = (25.0 / T_S) as usize + 17;
    for i in 0..n_1 {
        a.update(y(i as f64 * T_S));
    }
    assert!(a.redecimation_count() >= 1 && a.estimate().is_some());
    let mut w = StateWriter::default();
    a.write_state(&mut w);
    let mut b = FreqEstimator::new(&cfg).unwrap();
    let mut r = StateReader::new(&w.bytes);
    b.read_state(&mut r).unwrap();
    r.finish().unwrap();
    let bits = |e: Option<FreqEstimate>| {
        e.map(|e| [e.Omega_d, e.Omega_n, e.zeta, e.sigma_Omega, e.periods_seen].map(f64::to_bits))
    };
    for i in n_1..n_1 + (30.0 / T_S) as usize {
        let v = y(i as f64 * T_S);
        let (ea, eb) = (a.update(v), b.update(v));
        assert_eq!(bits(ea), bits(eb));
        assert_eq!(
            ea.map(|e| (e.oscillating, e.converged)),
            eb.map(|e| (e.oscillating, e.converged))
        );
    }
    assert_eq!(
        a.ar_parameters().map(f64::to_bits),
        b.ar_parameters().map(f64::to_bits)
    );
    // a second write gives the same bytes
    let (mut wa, mut wb) = (StateWriter::default(), StateWriter::default());
    a.write_state(&mut wa);
    b.write_state(&mut wb);
    assert_eq!(wa.bytes, wb.bytes);
    // truncated bytes and another configuration are refused, leaving the state unchanged
    let mut c = FreqEstimator::new(&cfg).unwrap();
    assert!(c
        .read_state(&mut StateReader::new(&wa.bytes[..wa.bytes.len() - 3]))
        .is_err());
    assert!(c.estimate().is_none());
    let mut other = FreqEstimator::new(&FreqEstimatorConfig::new(T_S, 5.0)).unwrap();
    assert!(other.read_state(&mut StateReader::new(&wa.bytes)).is_err());
    // reset returns to the initial state
    a.reset();
    let mut w0 = StateWriter::default();
    a.write_state(&mut w0);
    let mut wn = StateWriter::default();
    FreqEstimator::new(&cfg).unwrap().write_state(&mut wn);
    assert_eq!(w0.bytes, wn.bytes);
}

#[test]
fn invalid_configurations_are_errors() {
    let ok = FreqEstimatorConfig::new(T_S, 1.0);
    assert!(FreqEstimator::new(&ok).is_ok());
    let bad = [
        FreqEstimatorConfig { T_s: 0.0, ..ok },
        FreqEstimatorConfig {
            Omega_expected: -1.0,
            ..ok
        },
        FreqEstimatorConfig {
            Omega_expected: f64::NAN,
            ..ok
        },
        FreqEstimatorConfig {
            conv_window: 1,
            ..ok
        },
        FreqEstimatorConfig {
            conv_window: CONV_WINDOW_MAX + 1,
            ..ok
        },
        FreqEstimatorConfig { q: -1.0, ..ok },
        FreqEstimatorConfig {
            refined_samples_per_period: 2.0,
            ..ok
        },
        // input sampled too coarsely for the expected frequency
        FreqEstimatorConfig {
            T_s: 1.0,
            Omega_expected: 3.0,
            ..ok
        },
    ];
    for c in bad {
        assert!(FreqEstimator::new(&c).is_err(), "{c:?}");
    }
    // non-finite samples are ignored
    let mut e = FreqEstimator::new(&ok).unwrap();
    assert!(e.update(f64::NAN).is_none());
}
