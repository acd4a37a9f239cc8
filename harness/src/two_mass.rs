//! The controller on the linear two-mass model of its own design (design §2), with the
//! drive's torque lag: the smallest closed loop, for tests of the controller's linear
//! design where the distributed plant's higher modes would only blur the figure.

use drillstring::control::controller::{Controller, ControllerInputs, ControllerOutputs};
use drillstring::control::design::TwoMass;

/// Linear two-mass plant with the `T_sigma` torque lag: states `[omega_1, omega_2, dalpha,
/// m_1]` (design (2.1)-(2.3), `dm_1/dt = (m_1R - m_1)/T_sigma`), RK4, off bottom
/// (`m_f2 = 0`).
#[derive(Clone, Debug)]
pub struct TwoMassSim {
    pub m: TwoMass,
    pub T_sigma: f64,
    pub x: [f64; 4],
}

impl TwoMassSim {
    /// At rest relative to a common speed `omega_0`, string relaxed, no drive torque.
    pub fn new(m: TwoMass, T_sigma: f64, omega_0: f64) -> Self {
        TwoMassSim {
            m,
            T_sigma,
            x: [omega_0, omega_0, 0.0, 0.0],
        }
    }

    fn f(&self, x: &[f64; 4], m_1R: f64) -> [f64; 4] {
        let TwoMass { J_1, J_2, c, d } = self.m;
        let m = c * x[2] + d * (x[0] - x[1]);
        [
            (x[3] - m) / J_1,
            m / J_2,
            x[0] - x[1],
            (m_1R - x[3]) / self.T_sigma,
        ]
    }

    /// Advances by `T` in `n` RK4 steps with the command `m_1R` held.
    pub fn advance(&mut self, m_1R: f64, T: f64, n: usize) {
        let h = T / n as f64;
        let add = |a: &[f64; 4], k: &[f64; 4], s: f64| std::array::from_fn(|i| a[i] + s * k[i]);
        for _ in 0..n {
            let x = self.x;
            let k1 = self.f(&x, m_1R);
            let k2 = self.f(&add(&x, &k1, h / 2.0), m_1R);
            let k3 = self.f(&add(&x, &k2, h / 2.0), m_1R);
            let k4 = self.f(&add(&x, &k3, h), m_1R);
            self.x = std::array::from_fn(|i| {
                x[i] + h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i])
            });
        }
    }

    /// String torque `m = c dalpha + d domega` (N.m).
    pub fn string_torque(&self) -> f64 {
        self.m.c * self.x[2] + self.m.d * (self.x[0] - self.x[1])
    }

    /// One sample of the loop with this model as the plant: the controller samples the
    /// motor speed and drive torque with the driller's speed reference, then the model
    /// advances by `T` under the command (4 RK4 steps). Returns the controller's outputs.
    pub fn couple(&mut self, ctrl: &mut Controller, omega_R_op: f64) -> ControllerOutputs {
        let T = ctrl.sample_time();
        let u = ControllerInputs {
            omega_R_op,
            omega_1: self.x[0],
            m_1: self.x[3],
            ..Default::default()
        };
        let o = *ctrl.sample(&u);
        self.advance(o.m_1R, T, 4);
        o
    }
}
