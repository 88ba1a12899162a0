//! Smoothness-priors detrending (Tarvainen, Ranta-aho & Karjalainen 2002): the trend is
//! `(I + λ² D₂ᵀD₂)⁻¹ z`, D₂ the second-difference matrix; what is left is `z − trend`. Kubios
//! uses λ = 500, a high-pass with its cutoff near 0.03 Hz at 4 Hz sampling.

use super::spline::Band;

/// `z` with its smoothness-priors trend removed, or `None` if the system is singular
/// (cannot happen for λ ≥ 0 and three or more samples; fewer are returned unchanged).
pub fn smoothness_priors(z: &[f64], lambda: f64) -> Option<Vec<f64>> {
    let n = z.len();
    if n < 3 {
        return Some(z.to_vec());
    }
    let l2 = lambda * lambda;
    let mut m = Band::new(n, 2);
    for i in 0..n {
        m.add(i, i, 1.0);
    }
    let d = [1.0, -2.0, 1.0];
    for r in 0..n - 2 {
        for (a, da) in d.iter().enumerate() {
            for (b, db) in d.iter().enumerate() {
                m.add(r + a, r + b, l2 * da * db);
            }
        }
    }
    let trend = m.solve(z.to_vec())?;
    Some(z.iter().zip(&trend).map(|(v, t)| v - t).collect())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_straight_line_is_all_trend_and_a_fast_oscillation_survives() {
        let line: Vec<f64> = (0..400).map(|i| 800.0 + 0.5 * i as f64).collect();
        let rest = smoothness_priors(&line, 500.0).unwrap();
        assert!(rest.iter().all(|v| v.abs() < 1e-6), "{:?}", &rest[..4]);
        // 0.25 Hz at 4 Hz sampling: far above the cutoff
        let fast: Vec<f64> = (0..400)
            .map(|i| (2.0 * std::f64::consts::PI * 0.25 * i as f64 / 4.0).sin())
            .collect();
        let kept = smoothness_priors(&fast, 500.0).unwrap();
        let middle = 100..300;
        let err: f64 = middle
            .map(|i| (kept[i] - fast[i]).abs())
            .fold(0.0, f64::max);
        // a dense NumPy solve of the same system leaves 0.0065 here
        assert!(err < 0.01, "{err}");
    }
}
