//! The classical fourth-order Runge-Kutta step for a fixed-size system, allocation-free: the
//! stage derivatives live on the stack and the right-hand side writes into `&mut` output.

/// A system of N first-order ODEs: writes dy/dt at (t, y) into `dy`. `stage` (0..4) lets a
/// system with precomputed per-stage inputs (here: delayed signals) look them up instead of
/// recomputing them. Closures `FnMut(stage, t, &y, &mut dy)` implement it.
pub trait Derivatives<const N: usize> {
    /// dy/dt at stage `stage`, time `t`, state `y`.
    fn derivatives(&mut self, stage: usize, t: f64, y: &[f64; N], dy: &mut [f64; N]);
}

impl<const N: usize, F> Derivatives<N> for F
where
    F: FnMut(usize, f64, &[f64; N], &mut [f64; N]),
{
    #[inline(always)]
    fn derivatives(&mut self, stage: usize, t: f64, y: &[f64; N], dy: &mut [f64; N]) {
        self(stage, t, y, dy)
    }
}

/// Advances `y` from `t` to `t + h` with the classical RK4 tableau (stages at t, t + h/2,
/// t + h/2, t + h; weights 1/6, 1/3, 1/3, 1/6). Always inlined, and meant for systems whose
/// `derivatives` is `#[inline(always)]`, so that the right-hand side's independent chains
/// interleave across a stage instead of waiting on four calls.
#[inline(always)]
pub fn rk4_step<const N: usize, F>(y: &mut [f64; N], t: f64, h: f64, mut rhs: F)
where
    F: Derivatives<N>,
{
    let mut k1 = [0.0; N];
    let mut k2 = [0.0; N];
    let mut k3 = [0.0; N];
    let mut k4 = [0.0; N];
    let mut tmp = [0.0; N];

    rhs.derivatives(0, t, y, &mut k1);
    for i in 0..N {
        tmp[i] = y[i] + 0.5 * h * k1[i];
    }
    rhs.derivatives(1, t + 0.5 * h, &tmp, &mut k2);
    for i in 0..N {
        tmp[i] = y[i] + 0.5 * h * k2[i];
    }
    rhs.derivatives(2, t + 0.5 * h, &tmp, &mut k3);
    for i in 0..N {
        tmp[i] = y[i] + h * k3[i];
    }
    rhs.derivatives(3, t + h, &tmp, &mut k4);
    for i in 0..N {
        y[i] += h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// y' = -y + sin t, y(0) = 1 has y(t) = 1.5 e^(-t) + (sin t - cos t)/2.
    fn exact(t: f64) -> f64 {
        1.5 * (-t).exp() + 0.5 * (t.sin() - t.cos())
    }

    fn error_at_t1(h: f64) -> f64 {
        let steps = (1.0 / h).round() as usize;
        let mut y = [1.0];
        for n in 0..steps {
            rk4_step(
                &mut y,
                n as f64 * h,
                h,
                |_, t: f64, y: &[f64; 1], dy: &mut [f64; 1]| dy[0] = -y[0] + t.sin(),
            );
        }
        (y[0] - exact(1.0)).abs()
    }

    #[test]
    fn global_error_shrinks_with_the_fourth_power_of_the_step() {
        let e1 = error_at_t1(0.1);
        let e2 = error_at_t1(0.05);
        let order = (e1 / e2).log2();
        assert!((3.8..4.2).contains(&order), "observed order {order}");
        assert!(error_at_t1(0.001) < 1e-13);
    }

    #[test]
    fn stages_are_called_at_the_tableau_times() {
        let mut seen = vec![];
        let mut y = [0.0];
        rk4_step(
            &mut y,
            2.0,
            0.5,
            |stage, t, _: &[f64; 1], dy: &mut [f64; 1]| {
                seen.push((stage, t));
                dy[0] = 1.0;
            },
        );
        assert_eq!(seen, vec![(0, 2.0), (1, 2.25), (2, 2.25), (3, 2.5)]);
        assert!((y[0] - 0.5).abs() < 1e-15);
    }
}
