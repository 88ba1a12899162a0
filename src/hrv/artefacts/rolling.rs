//! The statistics NeuroKit2's artefact detection takes from numpy and pandas, computed the same
//! way bit for bit: numpy's pairwise mean, and pandas' centred rolling median and quantile
//! (`rolling(width, center=True, min_periods=1)`), whose windows shrink at both ends.
//!
//! Exactness matters here because the classification compares normalised differences with
//! fixed thresholds (1, 3, the c1/c2 lines): a last-bit difference in a threshold can flip a
//! beat's class, and then the two toolboxes would flag different beats.

/// numpy's `add.reduce` for a contiguous float64 array: blocks of 8 partial sums up to 128
/// elements, halves above (`pairwise_sum_DOUBLE` in numpy's loops), starting from 0.
pub(super) fn pairwise_sum(a: &[f64]) -> f64 {
    const BLOCK: usize = 128;
    let n = a.len();
    if n < 8 {
        a.iter().fold(0.0, |acc, x| acc + x)
    } else if n <= BLOCK {
        let mut r = [0.0; 8];
        r.copy_from_slice(&a[..8]);
        let whole = n - n % 8;
        let mut i = 8;
        while i < whole {
            for (j, rj) in r.iter_mut().enumerate() {
                *rj += a[i + j];
            }
            i += 8;
        }
        let mut res = ((r[0] + r[1]) + (r[2] + r[3])) + ((r[4] + r[5]) + (r[6] + r[7]));
        for x in &a[whole..] {
            res += x;
        }
        res
    } else {
        let mut n2 = n / 2;
        n2 -= n2 % 8;
        pairwise_sum(&a[..n2]) + pairwise_sum(&a[n2..])
    }
}

/// `np.mean` of a non-empty slice: the pairwise sum divided by the count.
pub(super) fn mean(a: &[f64]) -> f64 {
    pairwise_sum(a) / a.len() as f64
}

/// The values of a sliding window kept in ascending order (what pandas' skiplist holds):
/// insert and remove by value are a binary search plus a shift of at most the window.
#[derive(Debug, Default)]
struct Sorted {
    values: Vec<f64>,
}

impl Sorted {
    fn clear(&mut self) {
        self.values.clear();
    }

    fn insert(&mut self, x: f64) {
        let at = self.values.partition_point(|v| *v < x);
        self.values.insert(at, x);
    }

    fn remove(&mut self, x: f64) {
        let at = self.values.partition_point(|v| *v < x);
        debug_assert!(
            self.values.get(at) == Some(&x),
            "removing a value not in the window"
        );
        self.values.remove(at);
    }

    /// pandas' `roll_median_c`: the middle value, or the mean of the two middle ones.
    fn median(&self) -> f64 {
        let n = self.values.len();
        let mid = n / 2;
        if n % 2 == 1 {
            self.values[mid]
        } else {
            (self.values[mid - 1] + self.values[mid]) / 2.0
        }
    }

    /// pandas' `roll_quantile` with linear interpolation.
    fn quantile(&self, q: f64) -> f64 {
        let n = self.values.len();
        if n == 1 {
            return self.values[0];
        }
        let idx_with_fraction = q * (n - 1) as f64;
        let idx = idx_with_fraction as usize;
        if idx_with_fraction == idx as f64 {
            return self.values[idx];
        }
        let (low, high) = (self.values[idx], self.values[idx + 1]);
        low + (high - low) * (idx_with_fraction - idx as f64)
    }
}

/// Reusable buffers for the rolling statistics, so that repeated passes allocate nothing once
/// warm.
#[derive(Debug, Default)]
pub(super) struct Rolling {
    window: Sorted,
}

impl Rolling {
    /// Runs `f(i, window)` for every position `i` of `x` with the values of the centred window
    /// of odd `width`: `x[i - h .. i + h + 1]` clipped to the slice, `h = (width - 1) / 2`
    /// (pandas' fixed-window bounds with `center=True`).
    fn each(&mut self, x: &[f64], width: usize, mut f: impl FnMut(usize, &Sorted)) {
        debug_assert!(width % 2 == 1, "centred windows here are odd");
        let half = (width - 1) / 2;
        let n = x.len();
        self.window.clear();
        let (mut start, mut end) = (0usize, 0usize);
        for i in 0..n {
            let new_end = (i + half + 1).min(n);
            let new_start = i.saturating_sub(half);
            for &v in &x[end..new_end] {
                self.window.insert(v);
            }
            for &v in &x[start..new_start] {
                self.window.remove(v);
            }
            (start, end) = (new_start, new_end);
            f(i, &self.window);
        }
    }

    /// Centred rolling median of `x` into `out`.
    pub(super) fn median(&mut self, x: &[f64], width: usize, out: &mut Vec<f64>) {
        out.clear();
        out.resize(x.len(), 0.0);
        self.each(x, width, |i, w| out[i] = w.median());
    }

    /// NeuroKit2's `_compute_threshold`: `alpha * (q3 - q1) / 2` of `|x|` over the centred
    /// window, with pandas' quartiles. `abs_buf` is scratch for `|x|`.
    pub(super) fn threshold(
        &mut self,
        x: &[f64],
        alpha: f64,
        width: usize,
        abs_buf: &mut Vec<f64>,
        out: &mut Vec<f64>,
    ) {
        abs_buf.clear();
        abs_buf.extend(x.iter().map(|v| v.abs()));
        out.clear();
        out.resize(x.len(), 0.0);
        self.each(abs_buf, width, |i, w| {
            let (q1, q3) = (w.quantile(0.25), w.quantile(0.75));
            out[i] = alpha * ((q3 - q1) / 2.0);
        });
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn pairwise_sum_groups_like_numpy_not_left_to_right() {
        // 1e16 + 1 + 1 ... left to right loses every 1; numpy's eight partial sums keep them.
        let mut a = vec![1.0; 16];
        a[0] = 1e16;
        let naive = a.iter().fold(0.0, |acc, x| acc + x);
        assert_eq!(naive, 1e16);
        // r[0] = 1e16 + 1 (lost), r[1..8] = 2 each: 1e16 + 14.
        assert_eq!(pairwise_sum(&a), 1e16 + 14.0);
        assert_eq!(pairwise_sum(&[]), 0.0);
        assert_eq!(mean(&[1.0, 2.0, 4.0]), 7.0 / 3.0);
    }

    #[test]
    fn centred_windows_shrink_at_the_ends_like_pandas_min_periods_1() {
        let x = [5.0, 1.0, 4.0, 2.0, 3.0];
        let mut r = Rolling::default();
        let mut out = Vec::new();
        r.median(&x, 3, &mut out);
        // windows: [5,1] [5,1,4] [1,4,2] [4,2,3] [2,3]
        assert_eq!(out, vec![3.0, 4.0, 2.0, 3.0, 2.5]);
    }

    #[test]
    fn quartiles_interpolate_linearly() {
        let mut s = Sorted::default();
        for v in [4.0, 1.0, 3.0, 2.0] {
            s.insert(v);
        }
        // pandas: q * (n - 1) = 0.75 -> 1 + 0.75 * (2 - 1)
        assert_eq!(s.quantile(0.25), 1.75);
        assert_eq!(s.quantile(0.75), 3.25);
        s.remove(1.0);
        assert_eq!(s.quantile(0.25), 2.5);
        assert_eq!(s.median(), 3.0);
    }
}
