//! One model instance: its state, the fixed-step RK4 advance, and the two events of a cardiac
//! cycle (beat, end of systole).
//!
//! The continuous state is `y = (c_cNa, c_vNa, φ, p_dia)`. During systole the pressure is the
//! analytic pulse of eq. (13) and `p_dia` is frozen; at the end of systole the diastolic decay
//! `dp/dt = -p/τ_v` takes over from the pulse's peak `d + S`. ν_s and ν_p are not state: they are
//! algebraic in p and dp/dt, computed at every grid time and pushed into the delay lines, from
//! which the RK4 stages read `ν_s(t - θ - ξ)` and `ν_p(t - θ_p)` by linear interpolation.

use super::delay_line::DelayLine;
use super::delay_noise::{DelayNoise, NoiseMode};
use super::equations::{self, Hill};
use super::error::{ModelError, ParamError};
use super::params::Params;
use super::rk4::{rk4_step, Derivatives};

const C_CNA: usize = 0;
const C_VNA: usize = 1;
const PHI: usize = 2;
const P_DIA: usize = 3;

/// Pressures outside this range (mmHg) mean the model has left physiology (a diverging
/// Windkessel, say) and the run is stopped with [`ModelError::NonPhysiological`].
pub const PRESSURE_RANGE_MMHG: (f64, f64) = (1.0, 500.0);

/// Index of each RK4 stage's time offset in the three distinct offsets (0, h/2, h) that
/// [`DelayLine::at_stages`] reads.
const STAGE_SLOT: [usize; 4] = [0, 1, 1, 2];

/// One heartbeat, reported when the sinus-node phase reaches 1.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Beat {
    /// 0 for the first beat after t = 0 (or after a reset), then 1, 2, ...
    pub index: u64,
    /// Beat (contraction onset) instant t_i, s of simulated time, located by linear interpolation
    /// of φ within the step.
    pub t_s: f64,
    /// `T = t_i - t_(i-1)`, the RR interval that this beat ends, s. For the first beat it is
    /// measured from t = 0, where φ starts.
    pub rr_interval_s: f64,
    /// Peak pressure of the pulse this beat starts, `d + S`, mmHg.
    pub systolic_mmhg: f64,
    /// Pressure at contraction onset, `d = p(t_i)`, mmHg.
    pub diastolic_mmhg: f64,
    /// Contractility S of this beat, eq. (10), mmHg.
    pub contractility_mmhg: f64,
    /// Effective cardiac delay over the RR interval that ends here, s: exactly
    /// `theta_cna_nominal_s + xi_cna_s`. Every delay figure of a beat describes that one
    /// interval, averaged over its steps (which matters only in per-step mode or after a
    /// command changed the delays or the noise inside the interval).
    pub theta_cna_s: f64,
    /// Effective vascular delay over the same interval, s: `theta_vna_nominal_s + xi_vna_s`.
    pub theta_vna_s: f64,
    /// Noise ξ_cNa in force over the interval, s (per-beat mode: the value drawn at the
    /// previous beat, or at t = 0, for this interval).
    pub xi_cna_s: f64,
    /// Noise ξ_vNa in force over the interval, s.
    pub xi_vna_s: f64,
    /// Nominal cardiac delay θ_cNa (the parameter, without noise) over the interval, s.
    pub theta_cna_nominal_s: f64,
    /// Nominal vascular delay θ_vNa over the interval, s.
    pub theta_vna_nominal_s: f64,
}

/// Every signal of the model at the current grid time.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Sample {
    /// Simulated time, s.
    pub t_s: f64,
    /// Arterial pressure p, mmHg.
    pub pressure_mmhg: f64,
    /// dp/dt, mmHg/s (analytic in systole, -p/τ_v in diastole).
    pub dp_dt_mmhg_per_s: f64,
    /// Baroreceptor activity ν_b.
    pub nu_b: f64,
    /// Sympathetic activity ν_s.
    pub nu_s: f64,
    /// Parasympathetic activity ν_p.
    pub nu_p: f64,
    /// ν_s(t - θ_cNa - ξ_cNa), the sympathetic activity reaching the heart now.
    pub nu_s_delayed_cna: f64,
    /// ν_s(t - θ_vNa - ξ_vNa), the sympathetic activity reaching the vessels now.
    pub nu_s_delayed_vna: f64,
    /// ν_p(t - θ_p), the vagal activity reaching the sinus node now.
    pub nu_p_delayed: f64,
    /// Cardiac noradrenaline c_cNa.
    pub c_cna: f64,
    /// Vascular noradrenaline c_vNa.
    pub c_vna: f64,
    /// Sinus-node phase φ in [0, 1).
    pub phi: f64,
    /// Windkessel time constant τ_v, s.
    pub tau_v_s: f64,
    /// Effective cardiac delay now, θ_cNa + ξ_cNa, s.
    pub theta_cna_s: f64,
    /// Effective vascular delay now, θ_vNa + ξ_vNa, s.
    pub theta_vna_s: f64,
    /// Whether the systolic pulse is in progress.
    pub in_systole: bool,
}

/// The mean of a quantity over the steps of the current cardiac cycle, kept as its value at
/// the cycle's first step plus the sum of each step's deviation from it: exact (no rounding) as
/// long as the quantity stays constant, which it does unless the noise is per step or a command
/// changed it inside the cycle.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
struct CycleMean {
    first: f64,
    deviation_sum: f64,
}

impl CycleMean {
    /// Adds one step's value; `first_step` starts a new cycle.
    #[inline(always)]
    fn add(&mut self, value: f64, first_step: bool) {
        if first_step {
            *self = CycleMean {
                first: value,
                deviation_sum: 0.0,
            };
        }
        self.deviation_sum += value - self.first;
    }

    /// The mean over `steps` steps (at least one).
    fn mean(&self, steps: u64) -> f64 {
        self.first + self.deviation_sum / steps.max(1) as f64
    }
}

/// The systolic pulse in progress.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Pulse {
    onset_s: f64,
    d_mmhg: f64,
    s_mmhg: f64,
}

/// Reciprocals used every step, computed once (a division costs as much as a dozen
/// multiplications). Only parameters that commands never change enter here.
#[derive(Debug, Clone, Copy)]
struct Rates {
    /// 1/h, steps per second.
    per_step: f64,
    /// 1/τ_cNa, s⁻¹.
    cna_decay: f64,
    /// 1/τ_vNa, s⁻¹.
    vna_decay: f64,
    /// 1/T0, s⁻¹.
    intrinsic_rate: f64,
}

impl Rates {
    fn of(p: &Params) -> Rates {
        Rates {
            per_step: 1.0 / p.step_s,
            cna_decay: 1.0 / p.tau_cna_s,
            vna_decay: 1.0 / p.tau_vna_s,
            intrinsic_rate: 1.0 / p.t0_s,
        }
    }
}

/// The right-hand side of the integrated state (c_cNa, c_vNa, φ, p_dia) over one step, with the
/// delayed inputs already read for the three distinct stage times.
struct SlowSubsystem {
    /// k_cNa ν_s(t - θ_cNa - ξ_cNa) at stage slots 0, ½, 1, s⁻¹.
    drive_c: [f64; 3],
    /// k_vNa ν_s(t - θ_vNa - ξ_vNa) at the same slots, s⁻¹.
    drive_v: [f64; 3],
    /// k_φ^p sat(ν_p(t - θ_p)) at the same slots.
    vagal: [f64; 3],
    /// During systole p is analytic and p_dia is frozen.
    in_systole: bool,
    cna_decay: f64,
    vna_decay: f64,
    intrinsic_rate: f64,
    k_phi_cna: f64,
    tau_v0_s: f64,
    tau_v_bar_s: f64,
    sat_cna: Hill,
    sat_vna: Hill,
}

impl Derivatives<4> for SlowSubsystem {
    #[inline(always)]
    fn derivatives(&mut self, stage: usize, _t: f64, y: &[f64; 4], dy: &mut [f64; 4]) {
        let slot = STAGE_SLOT[stage];
        // eqs. (4) and (12)
        dy[C_CNA] = -y[C_CNA] * self.cna_decay + self.drive_c[slot];
        dy[C_VNA] = -y[C_VNA] * self.vna_decay + self.drive_v[slot];
        // eqs. (5)-(8)
        let f_s = 1.0 + self.k_phi_cna * self.sat_cna.sat(y[C_CNA]);
        let f_p = 1.0 - self.vagal[slot] * equations::phase_effectiveness(y[PHI]);
        dy[PHI] = f_s * f_p * self.intrinsic_rate;
        // eq. (14) with τ_v from eq. (11): -p/τ_v, τ_v = τ_v0 - τ̄_v·num/den, one division
        dy[P_DIA] = if self.in_systole {
            0.0
        } else {
            let (num, den) = self.sat_vna.sat_fraction(y[C_VNA]);
            -y[P_DIA] * den / (self.tau_v0_s * den - self.tau_v_bar_s * num)
        };
    }
}

/// A running instance of the model. See the [module docs](super) for how drivers use it.
#[derive(Debug, Clone)]
pub struct Simulation {
    params: Params,
    rates: Rates,
    seed: u64,
    sat_cna: Hill,
    sat_p: Hill,
    sat_s: Hill,
    sat_vna: Hill,
    noise: DelayNoise,
    xi_cna_s: f64,
    xi_vna_s: f64,
    nu_s_line: DelayLine,
    nu_p_line: DelayLine,
    y: [f64; 4],
    steps: u64,
    pulse: Option<Pulse>,
    beats: u64,
    last_beat_s: f64,
    /// Nominal delays (θ_cNa, θ_vNa) and their noise (ξ_cNa, ξ_vNa) over the steps of the
    /// current cycle, s: what the beat that ends the cycle reports.
    cycle_theta_nominal_s: (CycleMean, CycleMean),
    cycle_xi_s: (CycleMean, CycleMean),
    cycle_steps: u64,
    failed: Option<ModelError>,
}

impl Simulation {
    /// A model at t = 0 in its initial state, with the delay-noise generator seeded by `seed`.
    pub fn new(params: Params, seed: u64) -> Result<Simulation, ParamError> {
        params.validate()?;
        Ok(Simulation::from_valid(params, seed))
    }

    fn from_valid(params: Params, seed: u64) -> Simulation {
        let init = params.initial.clone();
        let inv_h = 1.0 / params.step_s;
        let mut sim = Simulation {
            rates: Rates::of(&params),
            sat_cna: Hill::new(params.c_hat_cna, params.n_cna),
            sat_p: Hill::new(params.nu_hat_p, params.n_p),
            sat_s: Hill::new(params.s_hat_mmhg, params.n_s),
            sat_vna: Hill::new(params.c_hat_vna, params.n_vna),
            noise: DelayNoise::new(seed, params.xi_cna_s, params.xi_vna_s),
            xi_cna_s: 0.0,
            xi_vna_s: 0.0,
            nu_s_line: DelayLine::new(0.0, 0.0),
            nu_p_line: DelayLine::new(params.theta_p_s * inv_h, 0.0),
            y: [init.c_cna, init.c_vna, init.phi, init.p_mmhg],
            steps: 0,
            pulse: None,
            beats: 0,
            last_beat_s: 0.0,
            cycle_theta_nominal_s: Default::default(),
            cycle_xi_s: Default::default(),
            cycle_steps: 0,
            failed: None,
            seed,
            params,
        };
        // History before t = 0: constant at what the initial state produces.
        let (nu_s, nu_p) = sim.neural_at_grid();
        sim.nu_s_line = DelayLine::new(sim.sympathetic_reach_steps(), nu_s);
        sim.nu_p_line = DelayLine::new(sim.params.theta_p_s * inv_h, nu_p);
        sim.nu_s_line.push(nu_s);
        sim.nu_p_line.push(nu_p);
        if sim.noise.is_active() {
            (sim.xi_cna_s, sim.xi_vna_s) = sim.noise.draw();
        }
        sim
    }

    fn sympathetic_reach_steps(&self) -> f64 {
        let p = &self.params;
        (p.theta_cna_s + p.xi_cna_s).max(p.theta_vna_s + p.xi_vna_s) / p.step_s
    }

    /// The parameters in force (commands update them).
    pub fn params(&self) -> &Params {
        &self.params
    }

    /// The seed the delay-noise generator was last seeded with.
    pub fn seed(&self) -> u64 {
        self.seed
    }

    /// Simulated time, s (`steps · h`, never a running sum).
    pub fn time_s(&self) -> f64 {
        self.steps as f64 * self.params.step_s
    }

    /// Integration steps taken since t = 0.
    pub fn steps(&self) -> u64 {
        self.steps
    }

    /// Beats reported since t = 0.
    pub fn beats(&self) -> u64 {
        self.beats
    }

    /// The error that stopped this run, if any.
    pub fn failure(&self) -> Option<&ModelError> {
        self.failed.as_ref()
    }

    #[inline]
    fn tau_v_s(&self, c_vna: f64) -> f64 {
        self.params.tau_v0_s - self.params.tau_v_bar_s * self.sat_vna.sat(c_vna)
    }

    /// Pressure and its derivative at the current grid time, (mmHg, mmHg/s).
    #[inline]
    fn pressure(&self) -> (f64, f64) {
        self.pressure_with(self.tau_v_s(self.y[C_VNA]))
    }

    /// [`Simulation::pressure`] with τ_v (s) already computed.
    #[inline(always)]
    fn pressure_with(&self, tau_v_s: f64) -> (f64, f64) {
        match self.pulse {
            Some(pulse) => {
                let x = (self.time_s() - pulse.onset_s) / self.params.tau_sys_s;
                equations::systolic_pulse(pulse.d_mmhg, pulse.s_mmhg, self.params.tau_sys_s, x)
            }
            None => {
                let p = self.y[P_DIA];
                (p, -p / tau_v_s)
            }
        }
    }

    /// (ν_b, ν_s, ν_p) at the current grid time.
    #[inline]
    fn neural(&self) -> (f64, f64, f64) {
        let (press, dp) = self.pressure();
        self.neural_from(press, dp)
    }

    /// (ν_b, ν_s, ν_p) at the current grid time from the pressure (mmHg) and dp/dt (mmHg/s).
    #[inline]
    fn neural_from(&self, press: f64, dp: f64) -> (f64, f64, f64) {
        let p = &self.params;
        let nu_b = equations::baroreceptor(p.k1_per_mmhg, p.k2_s_per_mmhg, p.p0_mmhg, press, dp);
        let t = self.time_s();
        let r_s = equations::respiration(p.respiration, t, p.respiration_hz, p.delta_phi_s_rad);
        let r_p = equations::respiration(p.respiration, t, p.respiration_hz, p.delta_phi_p_rad);
        (
            nu_b,
            equations::sympathetic(p.nu_s0, p.k_s_b, p.k_s_r, nu_b, r_s),
            equations::parasympathetic(p.nu_p0, p.k_p_b, p.k_p_r, nu_b, r_p),
        )
    }

    #[inline]
    fn neural_at_grid(&self) -> (f64, f64) {
        let (_, nu_s, nu_p) = self.neural();
        (nu_s, nu_p)
    }

    /// Every signal at the current grid time.
    pub fn sample(&self) -> Sample {
        let p = &self.params;
        let n = self.steps as f64;
        let inv_h = 1.0 / p.step_s;
        let theta_cna_s = p.theta_cna_s + self.xi_cna_s;
        let theta_vna_s = p.theta_vna_s + self.xi_vna_s;
        let (pressure_mmhg, dp_dt_mmhg_per_s) = self.pressure();
        let (nu_b, nu_s, nu_p) = self.neural();
        Sample {
            t_s: self.time_s(),
            pressure_mmhg,
            dp_dt_mmhg_per_s,
            nu_b,
            nu_s,
            nu_p,
            nu_s_delayed_cna: self.nu_s_line.at(n - theta_cna_s * inv_h),
            nu_s_delayed_vna: self.nu_s_line.at(n - theta_vna_s * inv_h),
            nu_p_delayed: self.nu_p_line.at(n - p.theta_p_s * inv_h),
            c_cna: self.y[C_CNA],
            c_vna: self.y[C_VNA],
            phi: self.y[PHI],
            tau_v_s: self.tau_v_s(self.y[C_VNA]),
            theta_cna_s,
            theta_vna_s,
            in_systole: self.pulse.is_some(),
        }
    }

    /// Advances the model by one step h and returns the beat if one happened inside it.
    ///
    /// Once the model has failed (non-finite state, τ_v ≤ 0, pressure out of
    /// [`PRESSURE_RANGE_MMHG`]), every further call returns the same error; [`Simulation::reset`]
    /// starts over.
    pub fn step(&mut self) -> Result<Option<Beat>, ModelError> {
        if let Some(err) = &self.failed {
            return Err(err.clone());
        }
        let p = &self.params;
        let h = p.step_s;
        let inv_h = self.rates.per_step;
        let n = self.steps as f64;
        let t = n * h;

        if p.noise_mode == NoiseMode::PerStep && self.noise.is_active() {
            (self.xi_cna_s, self.xi_vna_s) = self.noise.draw();
        }
        let theta_cna_s = p.theta_cna_s + self.xi_cna_s;
        let theta_vna_s = p.theta_vna_s + self.xi_vna_s;

        // Delayed inputs at the three distinct stage times, read once.
        let nu_s_c = self.nu_s_line.at_stages(n - theta_cna_s * inv_h);
        let nu_s_v = self.nu_s_line.at_stages(n - theta_vna_s * inv_h);
        let nu_p_d = self.nu_p_line.at_stages(n - p.theta_p_s * inv_h);
        let mut drive_c = [0.0; 3];
        let mut drive_v = [0.0; 3];
        let mut vagal = [0.0; 3];
        for slot in 0..3 {
            drive_c[slot] = p.k_cna * nu_s_c[slot];
            drive_v[slot] = p.k_vna * nu_s_v[slot];
            vagal[slot] = p.k_phi_p * self.sat_p.sat(nu_p_d[slot]);
        }

        let system = SlowSubsystem {
            drive_c,
            drive_v,
            vagal,
            in_systole: self.pulse.is_some(),
            cna_decay: self.rates.cna_decay,
            vna_decay: self.rates.vna_decay,
            intrinsic_rate: self.rates.intrinsic_rate,
            k_phi_cna: p.k_phi_cna,
            tau_v0_s: p.tau_v0_s,
            tau_v_bar_s: p.tau_v_bar_s,
            sat_cna: self.sat_cna,
            sat_vna: self.sat_vna,
        };
        let y_old = self.y;
        rk4_step(&mut self.y, t, h, system);

        self.steps += 1;
        let t_new = self.steps as f64 * h;
        let first_step = self.cycle_steps == 0;
        self.cycle_theta_nominal_s.0.add(p.theta_cna_s, first_step);
        self.cycle_theta_nominal_s.1.add(p.theta_vna_s, first_step);
        self.cycle_xi_s.0.add(self.xi_cna_s, first_step);
        self.cycle_xi_s.1.add(self.xi_vna_s, first_step);
        self.cycle_steps += 1;

        let mut beat = None;
        if self.y[PHI] >= 1.0 {
            beat = Some(self.beat(t, t_new, &y_old));
        }
        if let Some(pulse) = self.pulse {
            let end_s = pulse.onset_s + self.params.tau_sys_s;
            if t_new >= end_s {
                // Diastole starts from the pulse's peak d + S at t_end, decayed over the part
                // of the step after it.
                let tau_v = self.tau_v_s(self.y[C_VNA]);
                self.y[P_DIA] =
                    (pulse.d_mmhg + pulse.s_mmhg) * equations::exp(-(t_new - end_s) / tau_v);
                self.pulse = None;
            }
        }

        let tau_v_s = self.tau_v_s(self.y[C_VNA]);
        let (press, dp) = self.pressure_with(tau_v_s);
        self.check_state(t_new, tau_v_s, press)?;
        let (_, nu_s, nu_p) = self.neural_from(press, dp);
        self.nu_s_line.push(nu_s);
        self.nu_p_line.push(nu_p);
        Ok(beat)
    }

    /// Handles φ reaching 1 between `t` and `t_new`: locates t_i, starts the pulse, reports
    /// the beat, draws the next cycle's noise.
    fn beat(&mut self, t: f64, t_new: f64, y_old: &[f64; 4]) -> Beat {
        let p = &self.params;
        let frac = ((1.0 - y_old[PHI]) / (self.y[PHI] - y_old[PHI])).clamp(0.0, 1.0);
        let t_i = t + frac * p.step_s;
        let (p_before, p_after) = match self.pulse {
            Some(pulse) => {
                let at = |time: f64| {
                    let x = (time - pulse.onset_s) / p.tau_sys_s;
                    equations::systolic_pulse(pulse.d_mmhg, pulse.s_mmhg, p.tau_sys_s, x).0
                };
                (at(t), at(t_new))
            }
            None => (y_old[P_DIA], self.y[P_DIA]),
        };
        let d_mmhg = p_before + frac * (p_after - p_before);
        let c_cna_at_beat = y_old[C_CNA] + frac * (self.y[C_CNA] - y_old[C_CNA]);
        let rr_interval_s = t_i - self.last_beat_s;
        let s_mmhg = equations::contractility_mmhg(
            p.s0_mmhg,
            p.k_s_c_mmhg,
            p.k_s_t_mmhg_per_s,
            &self.sat_s,
            c_cna_at_beat,
            rr_interval_s,
        );
        // The interval that ends here, read before the next cycle's noise is drawn below.
        let theta_cna_nominal_s = self.cycle_theta_nominal_s.0.mean(self.cycle_steps);
        let theta_vna_nominal_s = self.cycle_theta_nominal_s.1.mean(self.cycle_steps);
        let xi_cna_s = self.cycle_xi_s.0.mean(self.cycle_steps);
        let xi_vna_s = self.cycle_xi_s.1.mean(self.cycle_steps);
        if p.noise_mode == NoiseMode::PerBeat && self.noise.is_active() {
            (self.xi_cna_s, self.xi_vna_s) = self.noise.draw();
        }
        let beat = Beat {
            index: self.beats,
            t_s: t_i,
            rr_interval_s,
            systolic_mmhg: d_mmhg + s_mmhg,
            diastolic_mmhg: d_mmhg,
            contractility_mmhg: s_mmhg,
            theta_cna_s: theta_cna_nominal_s + xi_cna_s,
            theta_vna_s: theta_vna_nominal_s + xi_vna_s,
            xi_cna_s,
            xi_vna_s,
            theta_cna_nominal_s,
            theta_vna_nominal_s,
        };
        self.beats += 1;
        self.last_beat_s = t_i;
        self.y[PHI] -= 1.0;
        self.pulse = Some(Pulse {
            onset_s: t_i,
            d_mmhg,
            s_mmhg,
        });
        self.cycle_steps = 0;
        beat
    }

    /// Stops the run, with the reason recorded, if the state left the model's domain.
    fn check_state(&mut self, t_s: f64, tau_v: f64, press: f64) -> Result<(), ModelError> {
        const NAMES: [&str; 4] = ["c_cna", "c_vna", "phi", "p_dia_mmhg"];
        let err = if let Some(i) = (0..4).find(|&i| !self.y[i].is_finite()) {
            Some(ModelError::NonFinite {
                quantity: NAMES[i],
                value: self.y[i],
                t_s,
            })
        } else {
            let (lo, hi) = PRESSURE_RANGE_MMHG;
            if tau_v <= 0.0 || !tau_v.is_finite() {
                Some(ModelError::NonPhysiological {
                    quantity: "tau_v_s",
                    value: tau_v,
                    min: 0.0,
                    max: self.params.tau_v0_s,
                    t_s,
                })
            } else if !(lo..=hi).contains(&press) {
                Some(ModelError::NonPhysiological {
                    quantity: "pressure_mmhg",
                    value: press,
                    min: lo,
                    max: hi,
                    t_s,
                })
            } else {
                None
            }
        };
        match err {
            Some(err) => {
                self.failed = Some(err.clone());
                Err(err)
            }
            None => Ok(()),
        }
    }

    /// Sets new mean delays θ_cNa, θ_vNa (s), applied from the next step. Validated first;
    /// on error nothing changes. Grows the delay history if the new delays reach further back
    /// (the only allocation a command can cause).
    pub fn set_delays(&mut self, theta_cna_s: f64, theta_vna_s: f64) -> Result<(), ParamError> {
        self.params.check_delays(theta_cna_s, theta_vna_s)?;
        self.params.theta_cna_s = theta_cna_s;
        self.params.theta_vna_s = theta_vna_s;
        self.nu_s_line.ensure_reach(self.sympathetic_reach_steps());
        Ok(())
    }

    /// Sets new noise amplitudes ξ̂ (s) and mode, optionally reseeding the generator. Validated
    /// first; on error nothing changes. The new noise applies from the next step: in per-beat
    /// mode a fresh ξ is drawn at once and held until the next beat; with both amplitudes 0
    /// the delays are deterministic again.
    pub fn set_noise(
        &mut self,
        xi_cna_s: f64,
        xi_vna_s: f64,
        mode: NoiseMode,
        reseed: Option<u64>,
    ) -> Result<(), ParamError> {
        self.params.check_noise(xi_cna_s, xi_vna_s)?;
        self.params.xi_cna_s = xi_cna_s;
        self.params.xi_vna_s = xi_vna_s;
        self.params.noise_mode = mode;
        self.noise.amplitude_cna_s = xi_cna_s;
        self.noise.amplitude_vna_s = xi_vna_s;
        if let Some(seed) = reseed {
            self.noise.reseed(seed);
            self.seed = seed;
        }
        self.nu_s_line.ensure_reach(self.sympathetic_reach_steps());
        (self.xi_cna_s, self.xi_vna_s) = if self.noise.is_active() {
            self.noise.draw()
        } else {
            (0.0, 0.0)
        };
        Ok(())
    }

    /// Switches the respiratory modulation on or off (off: replaced by its mean 2/π), from the
    /// next step.
    pub fn set_respiration(&mut self, on: bool) {
        self.params.respiration = on;
    }

    /// Starts over at t = 0 from the initial state with the current parameters, reseeding the
    /// generator with `reseed` or the last seed. Clears a failure.
    pub fn reset(&mut self, reseed: Option<u64>) {
        let seed = reseed.unwrap_or(self.seed);
        *self = Simulation::from_valid(self.params.clone(), seed);
    }
}
