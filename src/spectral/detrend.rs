//! Per-segment detrending, as scipy.signal.detrend (`type='constant'` / `'linear'`).

/// What to remove from each segment before windowing.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Detrend {
    /// No detrend (scipy's `False`).
    None,
    /// The segment mean (scipy's default).
    Constant,
    /// The least-squares straight line.
    Linear,
}

/// The names of [`Detrend`] (the first for each value is the one cobble writes).
const NAMES_DETREND: &[(&str, Detrend)] = &[
    ("none", Detrend::None),
    ("false", Detrend::None),
    ("off", Detrend::None),
    ("constant", Detrend::Constant),
    ("mean", Detrend::Constant),
    ("linear", Detrend::Linear),
];

crate::choice_names!(Detrend, NAMES_DETREND);

impl Detrend {
    /// Detrends `x` in place.
    pub fn apply(&self, x: &mut [f64]) {
        let n = x.len();
        if n == 0 {
            return;
        }
        match self {
            Detrend::None => {}
            Detrend::Constant => {
                let mean = x.iter().sum::<f64>() / n as f64;
                x.iter_mut().for_each(|v| *v -= mean);
            }
            Detrend::Linear => {
                if n == 1 {
                    x[0] = 0.0;
                    return;
                }
                // Centred abscissa: u_i = i − (n − 1)/2, Σu = 0, Σu² = n(n² − 1)/12.
                let c = (n - 1) as f64 / 2.0;
                let mean = x.iter().sum::<f64>() / n as f64;
                let suu = n as f64 * ((n * n) as f64 - 1.0) / 12.0;
                let sux: f64 = x.iter().enumerate().map(|(i, &v)| (i as f64 - c) * v).sum();
                let slope = sux / suu;
                x.iter_mut()
                    .enumerate()
                    .for_each(|(i, v)| *v -= mean + slope * (i as f64 - c));
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn linear_removes_a_line_exactly() {
        let mut x: Vec<f64> = (0..17).map(|i| 3.0 - 0.25 * i as f64).collect();
        Detrend::Linear.apply(&mut x);
        assert!(x.iter().all(|v| v.abs() < 1e-13), "{x:?}");
    }

    #[test]
    fn constant_removes_the_mean() {
        let mut x = vec![1.0, 2.0, 6.0];
        Detrend::Constant.apply(&mut x);
        assert_eq!(x, vec![-2.0, -1.0, 3.0]);
        let mut y = vec![1.0, 2.0];
        Detrend::None.apply(&mut y);
        assert_eq!(y, vec![1.0, 2.0]);
    }
}
