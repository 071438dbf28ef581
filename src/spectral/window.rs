//! Segment windows, as scipy.signal.get_window makes them for spectral analysis (periodic:
//! the symmetric window of length N + 1 with its last sample dropped, `fftbins=True`).

use std::f64::consts::PI;

/// A window family.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub enum Window {
    /// Hann (raised cosine), scipy's default.
    Hann,
    /// Hamming, 0.54 − 0.46 cos.
    Hamming,
    /// Blackman, 0.42 − 0.5 cos + 0.08 cos 2.
    Blackman,
    /// Rectangular.
    Boxcar,
    /// Tukey (tapered cosine) with taper fraction α ∈ [0, 1]; α = 0 is boxcar, α = 1 Hann.
    Tukey(f64),
}

/// The window names (the first for each family is the one cobble writes); `tukey` is α = 0.5,
/// scipy's default, and `tukey:ALPHA` gives the taper.
const NAMES: &[(&str, Window)] = &[
    ("hann", Window::Hann),
    ("hanning", Window::Hann),
    ("hamming", Window::Hamming),
    ("blackman", Window::Blackman),
    ("boxcar", Window::Boxcar),
    ("rect", Window::Boxcar),
    ("rectangular", Window::Boxcar),
    ("ones", Window::Boxcar),
    ("tukey", Window::Tukey(0.5)),
];

impl std::str::FromStr for Window {
    type Err = String;
    /// Parses a name of [`NAMES`] or `tukey:ALPHA` (`tukey=ALPHA`) with 0 ≤ α ≤ 1 (any case).
    fn from_str(text: &str) -> Result<Window, String> {
        let t = text.trim().to_ascii_lowercase();
        if let Some(a) = t
            .strip_prefix("tukey:")
            .or_else(|| t.strip_prefix("tukey="))
        {
            return match a.parse::<f64>() {
                Ok(a) if (0.0..=1.0).contains(&a) => Ok(Window::Tukey(a)),
                _ => Err(format!(
                    "tukey taper '{a}': expected a fraction from 0 to 1"
                )),
            };
        }
        crate::text::parse_choice(&t, NAMES).map_err(|_| {
            let mut names = crate::text::canonical(NAMES);
            names.push("tukey:ALPHA");
            format!(
                "unknown window '{text}'; expected {}",
                crate::text::or_list(&names)
            )
        })
    }
}

impl std::fmt::Display for Window {
    /// The name as cobble writes it (`tukey:0.5` with its taper).
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Window::Tukey(a) => f.pad(&format!("tukey:{a}")),
            w => f.pad(crate::text::name_of(w, NAMES)),
        }
    }
}

impl Window {
    /// The periodic window of length `n`.
    pub fn periodic(&self, n: usize) -> Vec<f64> {
        let mut w = self.symmetric(n + 1);
        w.truncate(n);
        w
    }

    /// The symmetric window of length `m` (as scipy with `sym=True`).
    pub fn symmetric(&self, m: usize) -> Vec<f64> {
        if m == 1 {
            return vec![1.0];
        }
        let denom = (m - 1) as f64;
        let cosine = |a: &[f64]| -> Vec<f64> {
            (0..m)
                .map(|i| {
                    let x = 2.0 * PI * i as f64 / denom;
                    a.iter()
                        .enumerate()
                        .map(|(k, &ak)| if k % 2 == 0 { ak } else { -ak } * (k as f64 * x).cos())
                        .sum()
                })
                .collect()
        };
        match *self {
            Window::Hann => cosine(&[0.5, 0.5]),
            Window::Hamming => cosine(&[0.54, 0.46]),
            Window::Blackman => cosine(&[0.42, 0.50, 0.08]),
            Window::Boxcar => vec![1.0; m],
            Window::Tukey(alpha) => {
                if alpha <= 0.0 {
                    return vec![1.0; m];
                }
                if alpha >= 1.0 {
                    return Window::Hann.symmetric(m);
                }
                let width = (alpha * denom / 2.0).floor() as usize;
                (0..m)
                    .map(|i| {
                        let n = i as f64;
                        if i <= width {
                            0.5 * (1.0 + (PI * (-1.0 + 2.0 * n / alpha / denom)).cos())
                        } else if i < m - width - 1 {
                            1.0
                        } else {
                            0.5 * (1.0
                                + (PI * (-2.0 / alpha + 1.0 + 2.0 * n / alpha / denom)).cos())
                        }
                    })
                    .collect()
            }
        }
    }
}

/// The spectral weight |W(δ)|² of window `w` at frequency offsets `offsets_hz` from a bin, for
/// sample rate `fs_hz`, normalised to sum to 1 over the offsets: the kernel with which a Welch
/// estimate smooths the true spectrum. Used to average a model spectrum over a bin before
/// comparing it with an estimate (MODEL.md §11.5).
pub fn spectral_weights(w: &[f64], fs_hz: f64, offsets_hz: &[f64]) -> Vec<f64> {
    let weights: Vec<f64> = offsets_hz
        .iter()
        .map(|&d| {
            let (mut re, mut im) = (0.0, 0.0);
            for (n, &wn) in w.iter().enumerate() {
                let (s, c) = (2.0 * PI * d * n as f64 / fs_hz).sin_cos();
                re += wn * c;
                im -= wn * s;
            }
            re * re + im * im
        })
        .collect();
    let total: f64 = weights.iter().sum();
    weights.into_iter().map(|x| x / total).collect()
}

/// Offsets of ±`half_width` bins around a bin at `per_bin` points per bin spacing `df_hz`.
pub fn bin_offsets(df_hz: f64, half_width: usize, per_bin: usize) -> Vec<f64> {
    let m = (half_width * per_bin) as i64;
    (-m..=m)
        .map(|i| i as f64 * df_hz / per_bin as f64)
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;

    #[test]
    fn hann_is_periodic() {
        let w = Window::Hann.periodic(4);
        let want = [0.0, 0.5, 1.0, 0.5];
        for (a, b) in w.iter().zip(want) {
            assert_relative_eq!(*a, b, epsilon = 1e-15);
        }
    }

    #[test]
    fn tukey_limits() {
        assert_eq!(Window::Tukey(0.0).periodic(8), vec![1.0; 8]);
        let a = Window::Tukey(1.0).periodic(9);
        let b = Window::Hann.periodic(9);
        for (x, y) in a.iter().zip(&b) {
            assert_relative_eq!(*x, *y, epsilon = 1e-15);
        }
        let t = Window::Tukey(0.5).symmetric(11);
        for i in 0..11 {
            assert_relative_eq!(t[i], t[10 - i], epsilon = 1e-15);
        }
        assert_eq!(t[5], 1.0);
    }

    #[test]
    fn names_parse_back() {
        for w in [
            Window::Hann,
            Window::Hamming,
            Window::Blackman,
            Window::Boxcar,
            Window::Tukey(0.25),
        ] {
            assert_eq!(w.to_string().parse::<Window>(), Ok(w));
        }
        assert_eq!("Tukey".parse::<Window>(), Ok(Window::Tukey(0.5)));
        assert_eq!("rect".parse::<Window>(), Ok(Window::Boxcar));
        assert!("tukey:2".parse::<Window>().is_err());
        let e = "kaiser".parse::<Window>().unwrap_err();
        assert!(
            e.contains("hann, hamming, blackman, boxcar, tukey or tukey:ALPHA"),
            "{e}"
        );
        // the other choices, through the same table each
        use crate::spectral::{Average, Detrend, Scaling};
        for d in [Detrend::None, Detrend::Constant, Detrend::Linear] {
            assert_eq!(d.to_string().parse::<Detrend>(), Ok(d));
        }
        assert_eq!("MEAN".parse::<Detrend>(), Ok(Detrend::Constant));
        assert_eq!("median".parse::<Average>(), Ok(Average::Median));
        assert_eq!(Scaling::Spectrum.to_string(), "spectrum");
        assert_eq!(
            "x".parse::<Scaling>().unwrap_err(),
            "expected density or spectrum, found 'x'"
        );
    }
}
