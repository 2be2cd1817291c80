//! Summary statistics of returns: the population standard deviation of an evaluation's episodes
//! (as `progress.csv` and `d2pc eval` report them), and the sample standard deviation of a
//! handful of seeds (as `d2pc plot` draws and tabulates them).

/// Mean and population standard deviation (divisor n, as numpy's default `std`) of `values`;
/// NaN for an empty slice.
pub fn mean_and_std(values: &[f64]) -> (f64, f64) {
    let mean = mean(values);
    let std = (values.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / values.len() as f64).sqrt();
    (mean, std)
}

/// The mean of `values`; NaN for an empty slice.
pub fn mean(values: &[f64]) -> f64 {
    values.iter().sum::<f64>() / values.len() as f64
}

/// The sample standard deviation (divisor n − 1) of `values`; none for fewer than two.
pub fn sample_std(values: &[f64]) -> Option<f64> {
    let n = values.len();
    (n >= 2).then(|| {
        let mean = mean(values);
        (values.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / (n - 1) as f64).sqrt()
    })
}

#[cfg(test)]
mod tests {
    #[test]
    fn the_two_deviations_differ_by_their_divisor() {
        let v = [1.0, 2.0, 4.0];
        let (mean, population) = super::mean_and_std(&v);
        assert!((mean - 7.0 / 3.0).abs() < 1e-12);
        assert!((population - (14.0f64 / 9.0).sqrt()).abs() < 1e-12);
        assert!((super::sample_std(&v).unwrap() - (7.0f64 / 3.0).sqrt()).abs() < 1e-12);
        assert_eq!(super::sample_std(&[5.0]), None);
    }
}
