//! Jointly filtered Gaussian noise: every channel is the sum over independent inputs i (the sea,
//! the flutter at each seal) of g_{c,i} ∗ w_i, with w_i unit white noise at the internal rate and
//! G_{c,i}(f) = H_{c,i}(f)·√(S_i(f)·fs/2), so that the one-sided output spectrum is
//! Σ_i |H_{c,i}|² S_i and all channels see the same realisation of each input.
//!
//! The impulse responses are designed on an N-point frequency grid (inverse real FFT, centred and
//! tapered) and applied by overlap-save with FFTs of 2N points, block after block: the noise is
//! continuous across blocks and memory does not grow with the duration.

use std::sync::Arc;

use num_complex::Complex64;
use realfft::{ComplexToReal, RealFftPlanner, RealToComplex};

/// Frequency responses of the filters of one channel, one per input, on the 2N-point grid.
#[derive(Debug, Clone)]
pub struct ChannelFilters {
    /// `h[i][k]`: filter of input i at bin k of the 2N-point FFT.
    pub h: Vec<Vec<Complex64>>,
}

/// Per-channel buffers of [`Plans::output`].
#[derive(Debug, Clone, Default)]
pub struct OutputScratch {
    acc: Vec<Complex64>,
    time: Vec<f64>,
    scratch: Vec<Complex64>,
}

impl OutputScratch {
    /// Buffers for `plans`.
    pub fn new(plans: &Plans) -> OutputScratch {
        OutputScratch {
            acc: Vec::new(),
            time: Vec::new(),
            scratch: vec![Complex64::new(0.0, 0.0); plans.inv.get_scratch_len()],
        }
    }
}

/// FFT plans of the overlap-save filter.
pub struct Plans {
    /// Design length N (taps).
    pub n: usize,
    fwd: Arc<dyn RealToComplex<f64>>,
    inv: Arc<dyn ComplexToReal<f64>>,
    inv_n: Arc<dyn ComplexToReal<f64>>,
}

impl Plans {
    /// Plans for N taps (FFT size 2N).
    pub fn new(n: usize) -> Plans {
        let mut p = RealFftPlanner::<f64>::new();
        Plans {
            n,
            fwd: p.plan_fft_forward(2 * n),
            inv: p.plan_fft_inverse(2 * n),
            inv_n: p.plan_fft_inverse(n),
        }
    }

    /// The filter of a desired response `g` sampled at k·fs/N, k = 0…N/2 (already including the
    /// √(S fs/2) factor): its impulse response centred in N taps with a Tukey taper on the outer
    /// 10 %, transformed to the 2N-point grid.
    pub fn design(&self, g: &[Complex64]) -> Vec<Complex64> {
        let n = self.n;
        let mut spec = g.to_vec();
        spec[0].im = 0.0;
        spec[n / 2].im = 0.0;
        let mut imp = vec![0.0; n];
        self.inv_n
            .process(&mut spec, &mut imp)
            .expect("sizes from the plan");
        // centre (shift by n/2) and taper
        let taper = crate::spectral::Window::Tukey(0.1).symmetric(n);
        let mut padded = vec![0.0; 2 * n];
        for (i, t) in taper.iter().enumerate() {
            padded[i] = imp[(i + n / 2) % n] / n as f64 * t;
        }
        let mut out = self.fwd.make_output_vec();
        self.fwd
            .process(&mut padded, &mut out)
            .expect("sizes from the plan");
        out
    }

    /// The spectrum (2N-point) of an input buffer of 2N samples.
    pub fn forward(&self, buf: &mut [f64], out: &mut [Complex64], scratch: &mut [Complex64]) {
        self.fwd
            .process_with_scratch(buf, out, scratch)
            .expect("sizes from the plan");
    }

    /// Scratch length for [`Plans::forward`].
    pub fn forward_scratch_len(&self) -> usize {
        self.fwd.get_scratch_len()
    }

    /// Filters: y = last N samples of IFFT(Σ_i H_i X_i)/2N into `out` (N samples).
    pub fn output(
        &self,
        filters: &ChannelFilters,
        inputs: &[Vec<Complex64>],
        work: &mut OutputScratch,
        out: &mut [f64],
    ) {
        let OutputScratch { acc, time, scratch } = work;
        let m = inputs[0].len();
        acc.clear();
        acc.resize(m, Complex64::new(0.0, 0.0));
        for (h, x) in filters.h.iter().zip(inputs) {
            for ((a, hk), xk) in acc.iter_mut().zip(h).zip(x) {
                *a += hk * xk;
            }
        }
        acc[0].im = 0.0;
        acc[m - 1].im = 0.0;
        time.resize(2 * self.n, 0.0);
        self.inv
            .process_with_scratch(acc, time, scratch)
            .expect("sizes from the plan");
        let scale = 1.0 / (2 * self.n) as f64;
        for (o, t) in out.iter_mut().zip(&time[self.n..]) {
            *o = t * scale;
        }
    }
}
