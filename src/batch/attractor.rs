//! The beats of one run after its transient — RR interval, systolic and diastolic pressure of
//! each — which is what one point of a sweep or of a regime map keeps. Both call
//! [`after_transient`], so a map point and a sweep value with the same parameters and seed are
//! the same run, bit for bit.

use crate::model::{Params, Simulation};

use super::BatchError;

/// What a run visits after its transient, one entry per beat, in beat order.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Attractor {
    /// RR intervals, s.
    pub rr_s: Vec<f64>,
    /// Systolic (peak) pressure of each beat's pulse, mmHg.
    pub systolic_mmhg: Vec<f64>,
    /// Diastolic pressure at each beat's onset, mmHg.
    pub diastolic_mmhg: Vec<f64>,
}

/// Runs `params` with delay-noise `seed` for `duration_s` of simulated time and keeps the
/// beats at `t ≥ transient_s`. Memory grows with the beats actually made (nothing is reserved
/// from the requested duration).
///
/// # Errors
/// [`BatchError::Params`] when `params` are refused (nothing ran); [`BatchError::Model`] when
/// the model leaves its domain during the run.
pub fn after_transient(
    params: &Params,
    seed: u64,
    duration_s: f64,
    transient_s: f64,
) -> Result<Attractor, BatchError> {
    let mut sim = Simulation::new(params.clone(), seed)?;
    let total_steps = (duration_s / params.step_s).round() as u64;
    let mut out = Attractor::default();
    while sim.steps() < total_steps {
        if let Some(beat) = sim.step()? {
            if beat.t_s >= transient_s {
                out.rr_s.push(beat.rr_interval_s);
                out.systolic_mmhg.push(beat.systolic_mmhg);
                out.diastolic_mmhg.push(beat.diastolic_mmhg);
            }
        }
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_attractor_is_the_beats_of_a_full_run_after_the_transient() {
        let params = Params::default();
        let a = after_transient(&params, 3, 60.0, 20.0).unwrap();
        let rr = super::super::run::rr_intervals(&params, 3, 60.0, 20.0).unwrap();
        assert_eq!(a.rr_s, rr);
        assert_eq!(a.systolic_mmhg.len(), rr.len());
        assert!(a
            .systolic_mmhg
            .iter()
            .zip(&a.diastolic_mmhg)
            .all(|(s, d)| s > d));
        let bad = Params {
            theta_cna_s: -1.0,
            ..Params::default()
        };
        assert!(matches!(
            after_transient(&bad, 3, 60.0, 20.0),
            Err(BatchError::Params(_))
        ));
    }
}
