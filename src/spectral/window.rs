//! Segment windows, as scipy.signal.get_window makes them for spectral analysis (periodic:
//! the symmetric window of length N + 1 with its last sample dropped, `fftbins=True`).

use std::f64::consts::PI;

/// A window family.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub enum Window {
    /// Hann (raised cosine), scipy's default.
    Hann,
    /// Hamming, 0.54 − 0.46 cos.
    Hamming,
    /// Blackman, 0.42 − 0.5 cos + 0.08 cos 2.
    Blackman,
    /// Rectangular (scipy's `boxcar`).
    Boxcar,
    /// Tukey (tapered cosine) with taper fraction α ∈ [0, 1]; α = 0 is boxcar, α = 1 Hann.
    Tukey(f64),
    /// Bartlett: triangular with zero end points.
    Bartlett,
    /// Triangular without zero end points (scipy's `triang`).
    Triang,
    /// Flat top (5-term cosine): the amplitude of a sine between bins to 0.01 dB.
    Flattop,
    /// Nuttall's 4-term minimum side lobe cosine (continuous first derivative).
    Nuttall,
    /// 4-term Blackman–Harris minimum side lobe cosine.
    BlackmanHarris,
    /// Kaiser with shape β ≥ 0 (β = 0 is boxcar; 8.6 is close to Blackman).
    Kaiser(f64),
    /// Gaussian with standard deviation σ > 0 [samples].
    Gaussian(f64),
    /// Cosine (sine) window, sin(π(n + ½)/M).
    Cosine,
    /// Parzen: the piecewise cubic de la Vallée Poussin window.
    Parzen,
    /// Bohman: the convolution of two half-period cosines.
    Bohman,
}

/// The window names, scipy's (the first for each family is the one cobble writes); `tukey` is
/// α = 0.5, scipy's default, and `tukey:ALPHA` gives the taper; `kaiser:BETA` and
/// `gaussian:STD` need their parameter, as in scipy.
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
    ("bartlett", Window::Bartlett),
    ("triang", Window::Triang),
    ("triangle", Window::Triang),
    ("flattop", Window::Flattop),
    ("flat", Window::Flattop),
    ("nuttall", Window::Nuttall),
    ("blackmanharris", Window::BlackmanHarris),
    ("cosine", Window::Cosine),
    ("parzen", Window::Parzen),
    ("bohman", Window::Bohman),
];

/// Families with a parameter: (name, what the parameter must be).
const PARAMETRIC: &[(&str, &str)] = &[
    ("tukey", "a taper fraction from 0 to 1"),
    ("kaiser", "a shape beta of at least 0"),
    ("gaussian", "a standard deviation above 0 samples"),
];

impl std::str::FromStr for Window {
    type Err = String;
    /// Parses a name of [`NAMES`], `tukey:ALPHA` (0 ≤ α ≤ 1), `kaiser:BETA` (β ≥ 0) or
    /// `gaussian:STD` (σ > 0 samples); `=` may stand for `:`; any case.
    fn from_str(text: &str) -> Result<Window, String> {
        let t = text.trim().to_ascii_lowercase();
        for (family, expected) in PARAMETRIC {
            let Some(v) = t
                .strip_prefix(family)
                .and_then(|r| r.strip_prefix(':').or_else(|| r.strip_prefix('=')))
            else {
                continue;
            };
            let x = v.trim().parse::<f64>().ok().filter(|x| x.is_finite());
            let w = match (*family, x) {
                ("tukey", Some(a)) if (0.0..=1.0).contains(&a) => Some(Window::Tukey(a)),
                ("kaiser", Some(b)) if b >= 0.0 => Some(Window::Kaiser(b)),
                ("gaussian", Some(s)) if s > 0.0 => Some(Window::Gaussian(s)),
                _ => None,
            };
            return w.ok_or_else(|| format!("{family} parameter '{v}': expected {expected}"));
        }
        if t == "kaiser" || t == "gaussian" {
            return Err(format!(
                "window '{text}' needs its parameter, as in scipy: {t}:{}",
                if t == "kaiser" { "BETA" } else { "STD" }
            ));
        }
        crate::text::parse_choice(&t, NAMES).map_err(|_| {
            let mut names = crate::text::canonical(NAMES);
            names.extend(["tukey:ALPHA", "kaiser:BETA", "gaussian:STD"]);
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
            Window::Kaiser(b) => f.pad(&format!("kaiser:{b}")),
            Window::Gaussian(s) => f.pad(&format!("gaussian:{s}")),
            w => f.pad(crate::text::name_of(w, NAMES)),
        }
    }
}

impl Window {
    /// The periodic window of length `n` (a window of at most one sample is all ones, as in
    /// scipy).
    pub fn periodic(&self, n: usize) -> Vec<f64> {
        if n <= 1 {
            return vec![1.0; n];
        }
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
            Window::Bartlett => (0..m)
                .map(|i| {
                    let n = i as f64;
                    if n <= denom / 2.0 {
                        2.0 * n / denom
                    } else {
                        2.0 - 2.0 * n / denom
                    }
                })
                .collect(),
            Window::Triang => {
                // the triangle through zero half a sample beyond each end point: 1 at the
                // centre, (2n + 1)/M (even M) or 2(n + 1)/(M + 1) (odd M) rising
                let half: Vec<f64> = (1..=m.div_ceil(2))
                    .map(|n| {
                        let n = n as f64;
                        if m.is_multiple_of(2) {
                            (2.0 * n - 1.0) / m as f64
                        } else {
                            2.0 * n / (m as f64 + 1.0)
                        }
                    })
                    .collect();
                let mirror = half.iter().rev().skip(m % 2).copied();
                half.iter().copied().chain(mirror).collect()
            }
            Window::Flattop => cosine(&[
                0.215_578_95,
                0.416_631_58,
                0.277_263_158,
                0.083_578_947,
                0.006_947_368,
            ]),
            Window::Nuttall => cosine(&[0.363_581_9, 0.489_177_5, 0.136_599_5, 0.010_641_1]),
            Window::BlackmanHarris => cosine(&[0.358_75, 0.488_29, 0.141_28, 0.011_68]),
            Window::Kaiser(beta) => {
                let alpha = denom / 2.0;
                let i0b = bessel_i0(beta);
                (0..m)
                    .map(|i| {
                        let r = (i as f64 - alpha) / alpha;
                        bessel_i0(beta * (1.0 - r * r).max(0.0).sqrt()) / i0b
                    })
                    .collect()
            }
            Window::Gaussian(std) => (0..m)
                .map(|i| {
                    let n = i as f64 - denom / 2.0;
                    (-n * n / (2.0 * std * std)).exp()
                })
                .collect(),
            Window::Cosine => (0..m)
                .map(|i| (PI * (i as f64 + 0.5) / m as f64).sin())
                .collect(),
            Window::Parzen => (0..m)
                .map(|i| {
                    let a = (i as f64 - denom / 2.0).abs() / (m as f64 / 2.0);
                    if (i as f64 - denom / 2.0).abs() <= denom / 4.0 {
                        1.0 - 6.0 * a * a + 6.0 * a * a * a
                    } else {
                        2.0 * (1.0 - a).powi(3)
                    }
                })
                .collect(),
            Window::Bohman => (0..m)
                .map(|i| {
                    if i == 0 || i == m - 1 {
                        return 0.0;
                    }
                    let x = (-1.0 + 2.0 * i as f64 / denom).abs();
                    (1.0 - x) * (PI * x).cos() + (PI * x).sin() / PI
                })
                .collect(),
        }
    }
}

/// The modified Bessel function of the first kind of order 0, I₀(x) = Σ ((x/2)^k / k!)², summed
/// until a term no longer changes the sum (every term is positive; for the Kaiser shapes in use,
/// β ≤ 50, under 100 terms). Written here rather than taken from a crate: it is the one special
/// function the windows need.
fn bessel_i0(x: f64) -> f64 {
    let q = 0.25 * x * x;
    let (mut sum, mut term, mut k) = (1.0, 1.0, 1.0);
    loop {
        term *= q / (k * k);
        sum += term;
        if term <= sum * 1e-17 {
            return sum;
        }
        k += 1.0;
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
        let e = "kaiserr".parse::<Window>().unwrap_err();
        assert!(
            e.contains("hann, hamming, blackman, boxcar, tukey, bartlett")
                && e.contains("kaiser:BETA or gaussian:STD"),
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
