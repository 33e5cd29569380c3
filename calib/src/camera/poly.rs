//! Small real polynomials: evaluation, the first positive root, and a safeguarded solver for
//! increasing functions. Used to find where a lens model stops being one-to-one.

/// Bisection steps at most (enough to reach adjacent floats on any interval).
const MAX_BISECTIONS: usize = 1100;
/// Safeguarded Newton steps at most in [`solve_increasing`].
const MAX_SOLVER_STEPS: usize = 100;

/// Value of `c[0] + c[1] s + c[2] s^2 + ...` (Horner).
pub(crate) fn eval(c: &[f64], s: f64) -> f64 {
    c.iter().rev().fold(0.0, |acc, &ci| acc * s + ci)
}

/// Coefficients of the derivative.
fn derivative(c: &[f64]) -> Vec<f64> {
    c.iter()
        .enumerate()
        .skip(1)
        .map(|(i, &ci)| i as f64 * ci)
        .collect()
}

/// The coefficients without trailing exact zeros.
fn trimmed(c: &[f64]) -> &[f64] {
    let len = c.iter().rposition(|&ci| ci != 0.0).map_or(0, |i| i + 1);
    &c[..len]
}

/// Roots of `c` in (a, b], sorted ascending; a root is given as a point where the sign
/// changes (the end of the bracket on the side of `c(a)`'s sign).
fn roots_in(c: &[f64], a: f64, b: f64) -> Vec<f64> {
    let c = trimmed(c);
    match c.len() {
        0 | 1 => return Vec::new(),
        2 => {
            let root = -c[0] / c[1];
            return if root > a && root <= b {
                vec![root]
            } else {
                Vec::new()
            };
        }
        _ => {}
    }
    // Between consecutive critical points the polynomial is monotonic: at most one root each.
    let mut points = vec![a];
    points.extend(roots_in(&derivative(c), a, b));
    points.push(b);
    let mut roots = Vec::new();
    for pair in points.windows(2) {
        let (lo, hi) = (pair[0], pair[1]);
        let (f_lo, f_hi) = (eval(c, lo), eval(c, hi));
        if f_hi == 0.0 {
            if hi > a && roots.last() != Some(&hi) {
                roots.push(hi);
            }
        } else if f_lo != 0.0 && (f_lo < 0.0) != (f_hi < 0.0) {
            roots.push(bisect(c, lo, hi, f_lo));
        }
    }
    roots
}

/// The point of a sign change of `c` in (lo, hi), approached from `lo`'s side.
fn bisect(c: &[f64], mut lo: f64, mut hi: f64, f_lo: f64) -> f64 {
    let lo_negative = f_lo < 0.0;
    for _ in 0..MAX_BISECTIONS {
        let mid = 0.5 * (lo + hi);
        if mid <= lo || mid >= hi {
            break;
        }
        let f_mid = eval(c, mid);
        if f_mid == 0.0 {
            return mid;
        }
        if (f_mid < 0.0) == lo_negative {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    lo
}

/// The smallest root of `c` in (0, cap], if any.
pub(crate) fn first_positive_root(c: &[f64], cap: f64) -> Option<f64> {
    roots_in(c, 0.0, cap).into_iter().next()
}

/// Solves `h(t) = target` for an increasing `h` on [0, hi] with `h(0) = 0`, by Newton steps
/// kept inside a shrinking bracket. `h_and_slope` returns (h(t), h'(t)). None when the target
/// is negative or beyond `h(hi)`.
pub(crate) fn solve_increasing(
    h_and_slope: impl Fn(f64) -> (f64, f64),
    target: f64,
    hi: f64,
) -> Option<f64> {
    if target.is_nan() || target < 0.0 || !hi.is_finite() {
        return None;
    }
    if target == 0.0 {
        return Some(0.0);
    }
    let (h_hi, _) = h_and_slope(hi);
    if target > h_hi {
        return None;
    }
    let (mut lo, mut hi) = (0.0_f64, hi);
    let mut t = target.clamp(lo, hi);
    for _ in 0..MAX_SOLVER_STEPS {
        let (h, slope) = h_and_slope(t);
        let error = h - target;
        if error == 0.0 {
            return Some(t);
        }
        if error > 0.0 {
            hi = t;
        } else {
            lo = t;
        }
        let newton = t - error / slope;
        let next = if slope > 0.0 && newton > lo && newton < hi {
            newton
        } else {
            0.5 * (lo + hi)
        };
        if next == t {
            break;
        }
        t = next;
    }
    Some(t)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn first_root_of_a_cubic_with_three_roots() {
        // (s - 1)(s - 2)(s - 3) = s^3 - 6 s^2 + 11 s - 6, negated so that c(0) > 0.
        let c = [6.0, -11.0, 6.0, -1.0];
        let root = first_positive_root(&c, 10.0).expect("root");
        assert!((root - 1.0).abs() < 1e-12, "{root}");
        let all = roots_in(&c, 0.0, 10.0);
        assert_eq!(all.len(), 3);
        assert!((all[2] - 3.0).abs() < 1e-12);
    }

    #[test]
    fn no_root_for_a_positive_polynomial() {
        assert_eq!(first_positive_root(&[1.0, -1.0, 1.0], 100.0), None);
        assert_eq!(first_positive_root(&[1.0, 0.0, 0.0, 0.0], 100.0), None);
    }

    #[test]
    fn solver_inverts_a_cubic() {
        let h = |t: f64| (t + 0.1 * t * t * t, 1.0 + 0.3 * t * t);
        let t = solve_increasing(h, 2.0, 5.0).expect("solution");
        assert!((h(t).0 - 2.0).abs() < 1e-14);
        assert_eq!(solve_increasing(h, 100.0, 1.0), None);
    }
}
