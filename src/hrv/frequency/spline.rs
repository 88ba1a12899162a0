//! Interpolating B-splines through the beats, with SciPy's knot choice, so that resampling
//! matches `scipy.interpolate.interp1d(kind="quadratic")` (NeuroKit2) and `CubicSpline`'s
//! not-a-knot ends (Kubios) to rounding; and the banded solver the collocation (and the
//! smoothness-priors detrending) use.

/// An interpolating spline of degree `k` through `(x_i, y_i)`.
#[derive(Debug, Clone)]
pub struct Spline {
    knots: Vec<f64>,
    coefficients: Vec<f64>,
    degree: usize,
    /// The first and last data values, held outside the data.
    ends: (f64, f64),
}

/// SciPy's `_not_a_knot(x, k)`: for odd `k` the data sites without the first and last
/// `(k+1)/2`; for even `k` the midpoints between sites without the first and last `k/2`;
/// each end repeated `k + 1` times.
fn knots(x: &[f64], k: usize) -> Vec<f64> {
    let n = x.len();
    let inner: Vec<f64> = if k % 2 == 1 {
        let k2 = k.div_ceil(2);
        x[k2..n - k2].to_vec()
    } else {
        let k2 = k / 2;
        let mid: Vec<f64> = x.windows(2).map(|w| (w[0] + w[1]) / 2.0).collect();
        mid[k2..mid.len() - k2].to_vec()
    };
    let mut t = vec![x[0]; k + 1];
    t.extend(inner);
    t.extend(std::iter::repeat_n(x[n - 1], k + 1));
    t
}

/// The `k + 1` B-splines that are nonzero on knot span `j` (`t_j ≤ x < t_(j+1)`), at `x`:
/// `out[r]` is `B_(j−k+r)(x)` (Cox-de Boor, as in Piegl & Tiller's `BasisFuns`).
fn basis(t: &[f64], k: usize, j: usize, x: f64, out: &mut [f64; 4]) {
    let mut left = [0.0; 4];
    let mut right = [0.0; 4];
    out[0] = 1.0;
    for d in 1..=k {
        left[d] = x - t[j + 1 - d];
        right[d] = t[j + d] - x;
        let mut saved = 0.0;
        for r in 0..d {
            let temp = out[r] / (right[r + 1] + left[d - r]);
            out[r] = saved + right[r + 1] * temp;
            saved = left[d - r] * temp;
        }
        out[d] = saved;
    }
}

impl Spline {
    /// The spline of degree `degree` (2 or 3) through the points, or `None` when there are
    /// fewer than `degree + 1` of them. `x` must strictly increase.
    pub fn through(x: &[f64], y: &[f64], degree: usize) -> Option<Spline> {
        let n = x.len();
        if n < degree + 1 || y.len() != n || !(2..=3).contains(&degree) {
            return None;
        }
        let t = knots(x, degree);
        let w = degree;
        let mut band = Band::new(n, w);
        let mut b = [0.0; 4];
        let mut span = degree;
        for (i, &xi) in x.iter().enumerate() {
            while span < n - 1 && xi >= t[span + 1] {
                span += 1;
            }
            basis(&t, degree, span, xi, &mut b);
            for (r, &v) in b.iter().take(degree + 1).enumerate() {
                band.set(i, span - degree + r, v);
            }
        }
        let coefficients = band.solve(y.to_vec())?;
        Some(Spline {
            knots: t,
            coefficients,
            degree,
            ends: (y[0], y[n - 1]),
        })
    }

    /// The spline on knot span `span` at `x`.
    fn at(&self, span: usize, x: f64) -> f64 {
        let k = self.degree;
        let mut b = [0.0; 4];
        basis(&self.knots, k, span, x, &mut b);
        let c = &self.coefficients[span - k..=span];
        (0..=k).map(|r| b[r] * c[r]).sum()
    }

    /// The spline at each of the increasing points `xs`, written into `out` (cleared first).
    /// Outside the data the end values are held (NeuroKit2's `fill_value`). On each knot span
    /// the spline is one polynomial of its degree: it is put in Newton form from `degree + 1`
    /// equispaced values once per span, and a dense grid (100 Hz between beats) costs a few
    /// multiplications per point.
    pub fn eval_sorted(&self, xs: impl Iterator<Item = f64>, out: &mut Vec<f64>) {
        out.clear();
        let k = self.degree;
        let n = self.coefficients.len();
        let t = &self.knots;
        let (x0, x_last) = (t[0], t[t.len() - 1]);
        let (y0, y_last) = self.ends;
        let mut span = k;
        let mut newton: Option<([f64; 4], [f64; 4])> = None;
        for x in xs {
            if x < x0 {
                out.push(y0);
                continue;
            }
            if x > x_last {
                out.push(y_last);
                continue;
            }
            while span < n - 1 && x >= t[span + 1] {
                span += 1;
                newton = None;
            }
            let (nodes, d) = *newton.get_or_insert_with(|| self.newton(span));
            let mut v = d[k];
            for q in (0..k).rev() {
                v = d[q] + (x - nodes[q]) * v;
            }
            out.push(v);
        }
    }

    /// The spline at the grid `t0 + i · step_s`, `i < count`, written into `out` (cleared
    /// first): the same values as [`Spline::eval_sorted`] of those points, bit for bit, but
    /// each knot span's points found by bisection and evaluated in one branch-free run, since
    /// a 100 Hz grid puts tens of points in every span.
    pub fn eval_grid(&self, t0: f64, step_s: f64, count: usize, out: &mut Vec<f64>) {
        out.clear();
        out.reserve(count);
        let k = self.degree;
        let n = self.coefficients.len();
        let t = &self.knots;
        let (x0, x_last) = (t[0], t[t.len() - 1]);
        let at = |i: usize| t0 + i as f64 * step_s;
        // the first index from `from` on whose point satisfies `past` (increasing along the grid)
        let first = |from: usize, past: &dyn Fn(f64) -> bool| {
            let (mut lo, mut hi) = (from, count);
            while lo < hi {
                let mid = lo + (hi - lo) / 2;
                if past(at(mid)) {
                    hi = mid;
                } else {
                    lo = mid + 1;
                }
            }
            lo
        };
        let mut i = first(0, &|x| x >= x0);
        out.resize(i, self.ends.0);
        for span in k..n {
            let end = if span < n - 1 {
                first(i, &|x| x >= t[span + 1])
            } else {
                first(i, &|x| x > x_last)
            };
            if end > i {
                let (nodes, d) = self.newton(span);
                let start = out.len();
                out.resize(end, 0.0);
                // the same points as `at(j)`: j < 2⁵³ converts exactly either way, and from
                // i64 in one instruction
                let points = (start..end).map(|j| t0 + j as i64 as f64 * step_s);
                let slots = out[start..].iter_mut().zip(points);
                match k {
                    2 => slots.for_each(|(v, x)| *v = horner::<2>(&nodes, &d, x)),
                    _ => slots.for_each(|(v, x)| *v = horner::<3>(&nodes, &d, x)),
                }
            }
            i = end;
        }
        out.resize(count, self.ends.1);
    }

    /// Nodes and divided differences of the spline's polynomial on `span`.
    fn newton(&self, span: usize) -> ([f64; 4], [f64; 4]) {
        let k = self.degree;
        let (lo, hi) = (self.knots[span], self.knots[span + 1]);
        let mut nodes = [0.0; 4];
        let mut d = [0.0; 4];
        for q in 0..=k {
            nodes[q] = lo + (hi - lo) * q as f64 / k as f64;
            d[q] = self.at(span, nodes[q]);
        }
        for level in 1..=k {
            for q in (level..=k).rev() {
                d[q] = (d[q] - d[q - 1]) / (nodes[q] - nodes[q - level]);
            }
        }
        (nodes, d)
    }
}

/// The Newton form `d₀ + (x − n₀)(d₁ + (x − n₁)(…))` of degree `K` at `x`, in the order
/// [`Spline::eval_sorted`] sums it.
fn horner<const K: usize>(nodes: &[f64; 4], d: &[f64; 4], x: f64) -> f64 {
    let mut v = d[K];
    for q in (0..K).rev() {
        v = d[q] + (x - nodes[q]) * v;
    }
    v
}

/// A square band matrix, `w` diagonals either side, solved by Gaussian elimination without
/// pivoting: enough for B-spline collocation (totally positive, de Boor) and symmetric
/// positive-definite systems.
pub(crate) struct Band {
    n: usize,
    w: usize,
    a: Vec<f64>,
}

impl Band {
    pub(crate) fn new(n: usize, w: usize) -> Band {
        Band {
            n,
            w,
            a: vec![0.0; n * (2 * w + 1)],
        }
    }

    fn index(&self, i: usize, c: usize) -> usize {
        debug_assert!(
            c + self.w >= i && c <= i + self.w,
            "({i}, {c}) outside the band"
        );
        i * (2 * self.w + 1) + (c + self.w - i)
    }

    pub(crate) fn set(&mut self, i: usize, c: usize, v: f64) {
        let at = self.index(i, c);
        self.a[at] = v;
    }

    pub(crate) fn add(&mut self, i: usize, c: usize, v: f64) {
        let at = self.index(i, c);
        self.a[at] += v;
    }

    fn get(&self, i: usize, c: usize) -> f64 {
        self.a[self.index(i, c)]
    }

    /// `x` with `A x = b`, or `None` on a zero pivot.
    pub(crate) fn solve(mut self, mut b: Vec<f64>) -> Option<Vec<f64>> {
        let (n, w) = (self.n, self.w);
        for k in 0..n {
            let pivot = self.get(k, k);
            if pivot == 0.0 || !pivot.is_finite() {
                return None;
            }
            let end = (k + w + 1).min(n);
            for i in k + 1..end {
                let f = self.get(i, k) / pivot;
                if f == 0.0 {
                    continue;
                }
                for c in k..end.min(i + w + 1) {
                    let v = self.get(k, c);
                    self.add(i, c, -f * v);
                }
                b[i] -= f * b[k];
            }
        }
        for k in (0..n).rev() {
            let end = (k + w + 1).min(n);
            let s: f64 = (k + 1..end).map(|c| self.get(k, c) * b[c]).sum();
            b[k] = (b[k] - s) / self.get(k, k);
        }
        Some(b)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_spline_passes_through_its_points_and_reproduces_a_polynomial_of_its_degree() {
        let x: Vec<f64> = (0..12)
            .map(|i| i as f64 + 0.3 * ((i * 7) % 5) as f64)
            .collect();
        for degree in [2, 3] {
            let p = |x: f64| {
                2.0 - 0.5 * x + 0.1 * x * x + if degree == 3 { 0.01 * x * x * x } else { 0.0 }
            };
            let y: Vec<f64> = x.iter().map(|&v| p(v)).collect();
            let s = Spline::through(&x, &y, degree).unwrap();
            let mut at_sites = Vec::new();
            s.eval_sorted(x.iter().copied(), &mut at_sites);
            for (a, b) in at_sites.iter().zip(&y) {
                assert!((a - b).abs() < 1e-9, "degree {degree}: {a} vs {b}");
            }
            let grid: Vec<f64> = (0..100).map(|i| x[0] + i as f64 * 0.1).collect();
            let mut on_grid = Vec::new();
            s.eval_sorted(grid.iter().copied(), &mut on_grid);
            for (g, v) in grid.iter().zip(&on_grid) {
                assert!(
                    (v - p(*g)).abs() < 1e-9,
                    "degree {degree} at {g}: {v} vs {}",
                    p(*g)
                );
            }
        }
    }

    #[test]
    fn the_grid_evaluation_gives_the_sorted_evaluations_bit_for_bit() {
        let x: Vec<f64> = (0..40)
            .map(|i| i as f64 * 0.8 + 0.25 * ((i * 5) % 7) as f64)
            .collect();
        let y: Vec<f64> = x.iter().map(|v| 900.0 + 40.0 * (0.7 * v).sin()).collect();
        for degree in [2, 3] {
            let s = Spline::through(&x, &y, degree).unwrap();
            // starts before the data and runs past it; one grid point on a data site
            for (t0, step_s, count) in [(x[0], 0.01, 3300), (x[0] - 0.5, 0.037, 1000)] {
                let mut grid = Vec::new();
                s.eval_grid(t0, step_s, count, &mut grid);
                let mut sorted = Vec::new();
                s.eval_sorted((0..count).map(|i| t0 + i as f64 * step_s), &mut sorted);
                assert_eq!(grid.len(), count);
                assert!(
                    grid.iter()
                        .zip(&sorted)
                        .all(|(a, b)| a.to_bits() == b.to_bits()),
                    "degree {degree}, t0 {t0}"
                );
            }
        }
    }

    #[test]
    fn outside_the_data_the_end_values_are_held_and_too_few_points_give_no_spline() {
        let x = [0.0, 1.0, 2.0, 3.0];
        let y = [5.0, 6.0, 4.0, 7.0];
        let s = Spline::through(&x, &y, 2).unwrap();
        let mut out = Vec::new();
        s.eval_sorted([-1.0, 3.5].into_iter(), &mut out);
        assert_eq!(out, vec![5.0, 7.0]);
        assert!(Spline::through(&x[..3], &y[..3], 3).is_none());
    }
}
