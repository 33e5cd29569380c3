//! What is removed from each segment before it is windowed (`scipy.signal.detrend`).

/// Per-segment detrending, as `welch(detrend=...)`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Detrend {
    /// Subtract the segment's mean (`detrend='constant'`, scipy's default).
    Constant,
    /// Subtract the segment's least-squares line (`detrend='linear'`).
    Linear,
    /// Leave the segment as it is (`detrend=False`).
    None,
}

impl Detrend {
    /// The scipy spelling (`"constant"`, `"linear"`, `"none"` for `False`).
    pub fn name(&self) -> &'static str {
        match self {
            Detrend::Constant => "constant",
            Detrend::Linear => "linear",
            Detrend::None => "none",
        }
    }

    /// Detrends `seg` in place. A linear detrend of fewer than two samples is a constant one
    /// (scipy's least-squares fit leaves no residual there either).
    pub fn apply(&self, seg: &mut [f64]) {
        match self {
            Detrend::None => {}
            Detrend::Constant => remove_mean(seg),
            Detrend::Linear if seg.len() < 2 => remove_mean(seg),
            Detrend::Linear => remove_line(seg),
        }
    }
}

fn mean(seg: &[f64]) -> f64 {
    seg.iter().sum::<f64>() / seg.len() as f64
}

fn remove_mean(seg: &mut [f64]) {
    if seg.is_empty() {
        return;
    }
    let m = mean(seg);
    seg.iter_mut().for_each(|v| *v -= m);
}

/// Least-squares line over t = 0..n-1, in the centred form (numerically stable):
/// slope = sum((t - tm)(x - xm)) / sum((t - tm)^2).
fn remove_line(seg: &mut [f64]) {
    let n = seg.len();
    let xm = mean(seg);
    let tm = (n - 1) as f64 / 2.0;
    let (mut sxy, mut sxx) = (0.0, 0.0);
    for (i, &v) in seg.iter().enumerate() {
        let dt = i as f64 - tm;
        sxy += dt * (v - xm);
        sxx += dt * dt;
    }
    let slope = sxy / sxx;
    for (i, v) in seg.iter_mut().enumerate() {
        *v -= xm + slope * (i as f64 - tm);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn linear_removes_a_ramp() {
        let mut x: Vec<f64> = (0..50).map(|i| 3.0 - 0.25 * i as f64).collect();
        Detrend::Linear.apply(&mut x);
        assert!(x.iter().all(|v| v.abs() < 1e-12), "{x:?}");
    }

    #[test]
    fn linear_keeps_what_is_orthogonal_to_a_line() {
        // A ramp plus an even, zero-mean bump around the centre: only the ramp goes.
        let n = 21;
        let bump = |i: usize| {
            let d = i as f64 - 10.0;
            d * d - 110.0 / 3.0 // mean of d^2 over -10..=10 is 110/3
        };
        let mut x: Vec<f64> = (0..n).map(|i| 5.0 + 2.0 * i as f64 + bump(i)).collect();
        Detrend::Linear.apply(&mut x);
        for (i, v) in x.iter().enumerate() {
            assert!((v - bump(i)).abs() < 1e-10, "{i}: {v}");
        }
    }

    #[test]
    fn constant_removes_the_mean_and_none_nothing() {
        let mut x = vec![1.0, 2.0, 6.0];
        Detrend::Constant.apply(&mut x);
        assert_eq!(x, vec![-2.0, -1.0, 3.0]);
        let mut y = vec![1.0, 2.0];
        Detrend::None.apply(&mut y);
        assert_eq!(y, vec![1.0, 2.0]);
        let mut one = vec![4.0];
        Detrend::Linear.apply(&mut one);
        assert_eq!(one, vec![0.0]);
    }
}
