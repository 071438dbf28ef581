//! Low-pass filtering and decimation before the identification: the modes of interest lie
//! below 20 Hz, so a 100 Hz record is identified at 50 Hz, which halves the lags the
//! correlations need and keeps the block Toeplitz matrix small.
//!
//! The filter is scipy.signal.decimate's FIR choice (`firwin(20q + 1, 1/q)`, Hamming window):
//! linear phase, so every channel is delayed alike and the correlations between channels keep
//! their shape; a FIR adds no poles of its own to what the identification sees.

/// The decimation factor that keeps the rate at or above `min_rate_hz` (1 when `fs_hz` is
/// already below twice that).
pub fn factor(fs_hz: f64, min_rate_hz: f64) -> usize {
    ((fs_hz / min_rate_hz).floor() as usize).max(1)
}

/// The low-pass kernel for decimation by `q` [-]: a Hamming-windowed sinc with 20q + 1 taps,
/// cut off at the new Nyquist frequency and scaled to unit gain at 0 Hz. `[1.0]` for q = 1.
pub fn lowpass(q: usize) -> Vec<f64> {
    if q <= 1 {
        return vec![1.0];
    }
    let n = 20 * q + 1;
    let m = (n - 1) as f64 / 2.0;
    let cutoff = 1.0 / q as f64; // of the old Nyquist frequency
    let pi = std::f64::consts::PI;
    let mut h: Vec<f64> = (0..n)
        .map(|k| {
            let t = k as f64 - m;
            let sinc = if t == 0.0 {
                cutoff
            } else {
                (pi * cutoff * t).sin() / (pi * t)
            };
            let w = 0.54 - 0.46 * (2.0 * pi * k as f64 / (n - 1) as f64).cos();
            sinc * w
        })
        .collect();
    let s: f64 = h.iter().sum();
    h.iter_mut().for_each(|v| *v /= s);
    h
}

/// `x` filtered by the symmetric kernel `h` and kept at every `q`-th sample. Only outputs whose
/// kernel lies wholly inside the record are formed (no edge transients): output m is the
/// filtered value at input sample (len(h) − 1)/2 + m·q.
pub fn decimate(x: &[f64], h: &[f64], q: usize) -> Vec<f64> {
    let q = q.max(1);
    if x.len() < h.len() {
        return Vec::new();
    }
    let last = x.len() - h.len();
    (0..=last)
        .step_by(q)
        .map(|s| x[s..s + h.len()].iter().zip(h).map(|(a, b)| a * b).sum())
        .collect()
}

/// Outputs of [`decimate`] for a record of `n` samples and a kernel of `taps` taps.
pub fn output_len(n: usize, taps: usize, q: usize) -> usize {
    if n < taps {
        0
    } else {
        (n - taps) / q.max(1) + 1
    }
}

/// [`decimate`] fed block by block (a streamed record): the same outputs, bit for bit, with
/// only the last `len(h) − 1` inputs kept between blocks.
#[derive(Debug, Clone)]
pub struct Decimator {
    h: Vec<f64>,
    q: usize,
    /// Inputs not yet consumed; `pending[0]` is input sample `start`.
    pending: Vec<f64>,
    start: usize,
    /// The input sample the next output's kernel starts at.
    next: usize,
}

impl Decimator {
    /// A decimator by `q` with the symmetric kernel `h`.
    pub fn new(h: Vec<f64>, q: usize) -> Decimator {
        Decimator {
            h,
            q: q.max(1),
            pending: Vec::new(),
            start: 0,
            next: 0,
        }
    }

    /// Feeds the inputs `x` (each transformed by `map` first) and appends the outputs they
    /// complete to `out`.
    pub fn push(&mut self, x: &[f64], map: impl Fn(f64) -> f64, out: &mut Vec<f64>) {
        self.pending.extend(x.iter().map(|&v| map(v)));
        let taps = self.h.len();
        while self.next + taps <= self.start + self.pending.len() {
            let s = self.next - self.start;
            out.push(
                self.pending[s..s + taps]
                    .iter()
                    .zip(&self.h)
                    .map(|(a, b)| a * b)
                    .sum(),
            );
            self.next += self.q;
        }
        let keep_from = (self.next - self.start).min(self.pending.len());
        self.pending.drain(..keep_from);
        self.start += keep_from;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_kernel_passes_low_and_stops_high_frequencies() {
        let h = lowpass(2);
        assert_eq!(h.len(), 41);
        let gain = |f: f64| {
            // f as a fraction of the old sample rate
            let (mut re, mut im) = (0.0, 0.0);
            for (k, v) in h.iter().enumerate() {
                let a = 2.0 * std::f64::consts::PI * f * k as f64;
                re += v * a.cos();
                im -= v * a.sin();
            }
            (re * re + im * im).sqrt()
        };
        assert!((gain(0.0) - 1.0).abs() < 1e-12);
        assert!((gain(0.1) - 1.0).abs() < 0.01, "{}", gain(0.1)); // 10 Hz of 100 Hz
        assert!((gain(0.25) - 0.5).abs() < 0.02, "{}", gain(0.25)); // the new Nyquist
        assert!(gain(0.4) < 0.01, "{}", gain(0.4));
    }

    #[test]
    fn decimation_keeps_a_slow_sine_and_drops_the_edges() {
        let x: Vec<f64> = (0..1000).map(|k| (0.02 * k as f64).sin()).collect();
        let h = lowpass(3);
        let y = decimate(&x, &h, 3);
        assert_eq!(y.len(), (1000 - h.len()) / 3 + 1);
        let m = (h.len() - 1) / 2;
        for (j, v) in y.iter().enumerate() {
            let t = (m + 3 * j) as f64;
            assert!((v - (0.02 * t).sin()).abs() < 1e-3, "{j}: {v}");
        }
        assert_eq!(decimate(&x, &[1.0], 1), x);
    }

    #[test]
    fn block_by_block_decimation_is_the_whole_one_bit_for_bit() {
        let x: Vec<f64> = (0..1013)
            .map(|k| (0.037 * k as f64).sin() + 0.1 * ((k * 7) % 5) as f64)
            .collect();
        let h = lowpass(3);
        let whole = decimate(&x, &h, 3);
        assert_eq!(whole.len(), output_len(x.len(), h.len(), 3));
        for block in [1, 7, 60, 61, 500, 2000] {
            let mut d = Decimator::new(h.clone(), 3);
            let mut out = Vec::new();
            for c in x.chunks(block) {
                d.push(c, |v| v, &mut out);
            }
            assert_eq!(out, whole, "blocks of {block}");
        }
    }
}
