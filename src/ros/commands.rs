//! The model services (`set_delays`, `set_noise`, `reset`): checked without side effects first
//! (the model's setters check before they change anything), applied between integration steps
//! only when valid. A refused
//! request leaves the running simulation exactly as it was and says which field, which value
//! and what range.

use std::str::FromStr;

use crate::interfaces::{CommandResponse, ResetRequest, SetDelaysRequest, SetNoiseRequest};
use crate::model::{NoiseMode, ParamError, Simulation};

fn refused(error: impl std::fmt::Display) -> CommandResponse {
    CommandResponse {
        success: false,
        message: format!("refused: {error}"),
    }
}

/// `set_delays`: new nominal θ_cNa, θ_vNa.
pub fn set_delays(sim: &mut Simulation, request: &SetDelaysRequest) -> CommandResponse {
    // The model checks before it changes anything.
    match sim.set_delays(request.theta_cna_s, request.theta_vna_s) {
        Ok(()) => CommandResponse {
            success: true,
            message: format!(
                "theta_cna_s = {} s, theta_vna_s = {} s from t = {:.3} s",
                request.theta_cna_s,
                request.theta_vna_s,
                sim.time_s()
            ),
        },
        Err(e) => refused(e),
    }
}

/// Parses a noise mode; the empty string keeps `current`.
pub fn parse_noise_mode(text: &str, current: NoiseMode) -> Result<NoiseMode, ParamError> {
    if text.is_empty() {
        Ok(current)
    } else {
        NoiseMode::from_str(text)
    }
}

/// `set_noise`: new ξ̂ half-widths, mode, optional reseed.
pub fn set_noise(sim: &mut Simulation, request: &SetNoiseRequest) -> CommandResponse {
    let mode = match parse_noise_mode(&request.noise_mode, sim.params().noise_mode) {
        Ok(mode) => mode,
        Err(e) => return refused(format!("noise_mode: {e}")),
    };
    // The model checks before it changes anything.
    let reseed = request.reseed.then_some(request.seed);
    match sim.set_noise(request.xi_cna_s, request.xi_vna_s, mode, reseed) {
        Ok(()) => CommandResponse {
            success: true,
            message: format!(
                "xi_cna_s = {} s, xi_vna_s = {} s, noise_mode = {mode}{} from t = {:.3} s",
                request.xi_cna_s,
                request.xi_vna_s,
                match reseed {
                    Some(seed) => format!(", reseeded with {seed}"),
                    None => String::new(),
                },
                sim.time_s()
            ),
        },
        Err(e) => refused(e),
    }
}

/// `reset`: back to t = 0 with the current parameters.
pub fn reset(sim: &mut Simulation, request: &ResetRequest) -> CommandResponse {
    let reseed = request.reseed.then_some(request.seed);
    sim.reset(reseed);
    CommandResponse {
        success: true,
        message: format!("reset to t = 0 with seed {}", sim.seed()),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::{Params, Preset};

    fn sim() -> Simulation {
        Simulation::new(Params::preset(Preset::Printed), 1).unwrap()
    }

    fn advance(sim: &mut Simulation, steps: usize) {
        for _ in 0..steps {
            sim.step().unwrap();
        }
    }

    #[test]
    fn valid_delays_are_applied() {
        let mut sim = sim();
        let response = set_delays(
            &mut sim,
            &SetDelaysRequest {
                theta_cna_s: 3.0,
                theta_vna_s: 1.5,
            },
        );
        assert!(response.success, "{}", response.message);
        assert_eq!(sim.params().theta_cna_s, 3.0);
        assert_eq!(sim.params().theta_vna_s, 1.5);
    }

    #[test]
    fn a_negative_delay_is_refused_naming_field_value_and_range_and_changes_nothing() {
        let mut sim = sim();
        advance(&mut sim, 100);
        let before = sim.clone();
        let response = set_delays(
            &mut sim,
            &SetDelaysRequest {
                theta_cna_s: -1.0,
                theta_vna_s: 1.65,
            },
        );
        assert!(!response.success);
        assert!(
            response.message.contains("theta_cna_s"),
            "{}",
            response.message
        );
        assert!(response.message.contains("-1"), "{}", response.message);
        assert!(
            response.message.contains("0 ..= 30"),
            "{}",
            response.message
        );
        assert_eq!(sim.params(), before.params());
        assert_eq!(sim.sample(), before.sample());
    }

    #[test]
    fn non_finite_delays_and_noise_above_the_delay_are_refused() {
        let mut sim = sim();
        for theta in [f64::NAN, f64::INFINITY] {
            let r = set_delays(
                &mut sim,
                &SetDelaysRequest {
                    theta_cna_s: theta,
                    theta_vna_s: 1.65,
                },
            );
            assert!(!r.success);
        }
        let before = sim.params().clone();
        let r = set_noise(
            &mut sim,
            &SetNoiseRequest {
                xi_cna_s: 2.0,
                xi_vna_s: 0.0,
                noise_mode: String::new(),
                reseed: false,
                seed: 0,
            },
        );
        assert!(!r.success);
        assert!(r.message.contains("xi_cna_s"), "{}", r.message);
        assert_eq!(sim.params(), &before);
    }

    #[test]
    fn an_unknown_noise_mode_is_refused() {
        let mut sim = sim();
        let r = set_noise(
            &mut sim,
            &SetNoiseRequest {
                xi_cna_s: 0.5,
                xi_vna_s: 0.5,
                noise_mode: "sometimes".into(),
                reseed: false,
                seed: 0,
            },
        );
        assert!(!r.success);
        assert!(r.message.contains("noise_mode"), "{}", r.message);
        assert!(r.message.contains("sometimes"), "{}", r.message);
        assert_eq!(sim.params().xi_cna_s, 0.0);
    }

    #[test]
    fn noise_with_reseed_is_applied() {
        let mut sim = sim();
        let r = set_noise(
            &mut sim,
            &SetNoiseRequest {
                xi_cna_s: 0.5,
                xi_vna_s: 0.25,
                noise_mode: "per-step".into(),
                reseed: true,
                seed: 99,
            },
        );
        assert!(r.success, "{}", r.message);
        assert_eq!(sim.params().noise_mode, NoiseMode::PerStep);
        assert_eq!(sim.seed(), 99);
    }

    #[test]
    fn reset_returns_to_time_zero() {
        let mut sim = sim();
        advance(&mut sim, 500);
        let r = reset(&mut sim, &ResetRequest::default());
        assert!(r.success);
        assert_eq!(sim.steps(), 0);
    }
}
