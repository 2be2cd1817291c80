//! Summary statistics of returns: the mean and the population standard deviation.

/// Mean and population standard deviation (divisor n, as numpy's default `std`) of `values`;
/// NaN for an empty slice.
pub fn mean_and_std(values: &[f64]) -> (f64, f64) {
    let n = values.len() as f64;
    let mean = values.iter().sum::<f64>() / n;
    let std = (values.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / n).sqrt();
    (mean, std)
}
