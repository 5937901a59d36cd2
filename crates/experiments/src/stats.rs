//! Summary statistics: mean, sample standard deviation, and t-based 95 % confidence
//! intervals of a mean (for paired differences over the same households).

/// Mean of `x` (NaN when empty).
pub fn mean(x: &[f64]) -> f64 {
    x.iter().sum::<f64>() / x.len() as f64
}

/// Sample standard deviation (n − 1; 0 for fewer than two values).
pub fn std(x: &[f64]) -> f64 {
    if x.len() < 2 {
        return 0.0;
    }
    let m = mean(x);
    (x.iter().map(|v| (v - m).powi(2)).sum::<f64>() / (x.len() - 1) as f64).sqrt()
}

/// The 97.5 % quantile of Student's t with `df` degrees of freedom (exact table to 30,
/// then the Cornish–Fisher expansion, within 1e-3 of the true value).
pub fn t975(df: usize) -> f64 {
    const TABLE: [f64; 30] = [
        12.706, 4.303, 3.182, 2.776, 2.571, 2.447, 2.365, 2.306, 2.262, 2.228, 2.201, 2.179, 2.160,
        2.145, 2.131, 2.120, 2.110, 2.101, 2.093, 2.086, 2.080, 2.074, 2.069, 2.064, 2.060, 2.056,
        2.052, 2.048, 2.045, 2.042,
    ];
    if df == 0 {
        return f64::INFINITY;
    }
    if df <= 30 {
        return TABLE[df - 1];
    }
    let (z, n): (f64, f64) = (1.959_964, df as f64);
    z + (z.powi(3) + z) / (4.0 * n)
        + (5.0 * z.powi(5) + 16.0 * z.powi(3) + 3.0 * z) / (96.0 * n * n)
}

/// Mean and 95 % confidence half-width of the mean of `x` (t-based).
pub fn mean_ci(x: &[f64]) -> (f64, f64) {
    let n = x.len();
    if n < 2 {
        return (mean(x), f64::NAN);
    }
    (mean(x), t975(n - 1) * std(x) / (n as f64).sqrt())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn hand_computed_values() {
        let x = [2.0, 4.0, 4.0, 4.0, 5.0, 5.0, 7.0, 9.0];
        assert_eq!(mean(&x), 5.0);
        assert!((std(&x) - (32.0f64 / 7.0).sqrt()).abs() < 1e-12);
        let (m, h) = mean_ci(&x);
        assert_eq!(m, 5.0);
        assert!((h - 2.365 * (32.0f64 / 7.0).sqrt() / 8f64.sqrt()).abs() < 1e-9);
        assert!(mean_ci(&[1.0]).1.is_nan());
    }

    #[test]
    fn t_quantiles_continue_the_table() {
        assert_eq!(t975(1), 12.706);
        assert!((t975(40) - 2.021).abs() < 1e-3);
        assert!((t975(49) - 2.010).abs() < 1e-3);
        assert!((t975(120) - 1.980).abs() < 1e-3);
    }
}
