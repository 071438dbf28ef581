//! Outputs (MODEL.md §11): transfer functions per unit wave amplitude on a frequency grid, for
//! any channel of a trial's channel map, and the response auto- and cross-spectra.

use num_complex::Complex64;
use rayon::prelude::*;

use super::consts::{AP, FP};
use super::quadrature::trapezoid;
use super::system::MU0;
use super::system::{Frozen, Input, Linearisation, Model, Wave};
use super::ModelError;

type C = Complex64;

/// One frequency's solve: the wave met and the state.
type Solved = (Wave, Vec<C>);

/// A model output.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub enum Output {
    /// Cushion excess pressure at x [Pa/m].
    Pressure {
        /// Position from the cushion centre [m].
        x: f64,
    },
    /// Bag excess pressure [Pa/m].
    BagPressure,
    /// Vertical acceleration at x, positive up [m/s² per m].
    Acceleration {
        /// Position from the cushion centre [m].
        x: f64,
    },
    /// Incident wave elevation at x [m/m].
    Wave {
        /// Position [m].
        x: f64,
    },
    /// Heave of the CG η3 [m/m].
    Heave,
    /// Pitch η5, bow down [rad/m].
    Pitch,
    /// Relative gap at a seal (0 = stern/AP, 1 = bow/FP) [m/m].
    Gap(usize),
}

impl Output {
    /// The SI quantity of the output.
    pub fn quantity(&self) -> crate::units::Quantity {
        use crate::units::Quantity::*;
        match self {
            Output::Pressure { .. } | Output::BagPressure => Pressure,
            Output::Acceleration { .. } => Acceleration,
            Output::Wave { .. } | Output::Heave | Output::Gap(_) => Length,
            Output::Pitch => Angle,
        }
    }
}

/// The system state on a frequency grid.
#[derive(Debug, Clone)]
pub struct Rao {
    /// Encounter frequencies [Hz].
    pub f_hz: Vec<f64>,
    /// The wave at each frequency.
    pub waves: Vec<Wave>,
    /// The state x per frequency (per unit of the input).
    pub states: Vec<Vec<C>>,
    /// The input that drives these states.
    pub input: Input,
}

impl Model {
    /// The value of `out` for state `x` at `wave`; `incident` says whether the incident wave is
    /// the input (it then appears in the wave and gap outputs).
    pub fn output(&self, out: &Output, x: &[C], wave: &Wave, incident: bool) -> C {
        let zeta = |xp: f64| {
            if incident {
                C::from_polar(1.0, wave.kx * xp)
            } else {
                C::new(0.0, 0.0)
            }
        };
        let k = &self.consts;
        let motion = |xp: f64| x[0] - (xp + k.x_c) * x[1];
        match *out {
            Output::Pressure { x: xp } => {
                (0..=k.n_modes).map(|j| x[MU0 + j] * k.r(j, xp)).sum::<C>() * k.p0
            }
            Output::BagPressure => self.i_bag().map_or(C::new(0.0, 0.0), |ib| x[ib] * k.p0),
            Output::Acceleration { x: xp } => motion(xp) * (-wave.we * wave.we),
            Output::Wave { x: xp } => zeta(xp),
            Output::Heave => x[0],
            Output::Pitch => x[1],
            Output::Gap(e) => {
                let xe = k.x_seal[e];
                // The seal sees the elevation averaged over the cushion beam, as its leakage does.
                let mut z = motion(xe) - zeta(xe) * wave.beam;
                if let (true, Some(bag), Some(ib)) = (e == AP, &k.bag, self.i_bag()) {
                    let p_aft: C = (0..=k.n_modes).map(|j| x[MU0 + j]).sum::<C>() * k.p0;
                    z += x[ib] * (bag.dh_dpb * k.p0) + p_aft * bag.dh_dpc;
                }
                z
            }
        }
    }

    /// Solves the wave-forced system on `f_hz` (parallel over frequencies).
    pub fn rao(&self, lin: &Linearisation, f_hz: &[f64]) -> Result<Rao, ModelError> {
        let fz = self.freeze(lin);
        self.rao_frozen(&fz, f_hz)
    }

    /// [`Model::rao`] for an already frozen linearisation.
    pub fn rao_frozen(&self, fz: &Frozen, f_hz: &[f64]) -> Result<Rao, ModelError> {
        self.response(fz, f_hz, Input::Wave)
    }

    /// The states on `f_hz` driven by `input` (parallel over frequencies).
    pub fn response(&self, fz: &Frozen, f_hz: &[f64], input: Input) -> Result<Rao, ModelError> {
        let solved: Result<Vec<(Wave, Vec<C>)>, ModelError> = f_hz
            .par_iter()
            .map_init(
                || self.workspace(),
                |ws, &f| {
                    let w = self.solve_input(fz, f, input, ws)?;
                    Ok((w, ws.sol.b.clone()))
                },
            )
            .collect();
        let (waves, states) = solved?.into_iter().unzip();
        Ok(Rao {
            f_hz: f_hz.to_vec(),
            waves,
            states,
            input,
        })
    }

    /// The states on `f_hz` for every independent input of the sea ([`Model::sea_inputs`]): one
    /// head-sea [`Rao`] for a long-crested sea, one per heading for a short-crested one. In calm
    /// water the head sea's, whose spectrum is zero, so that the sums keep the grid's length.
    /// Response spectra are the sums over them of [`Model::cross_spectrum`].
    pub fn sea_raos(&self, fz: &Frozen, f_hz: &[f64]) -> Result<Vec<Rao>, ModelError> {
        let mut inputs = self.sea_inputs();
        if inputs.is_empty() {
            inputs.push(Input::Wave);
        }
        if inputs.len() == 1 {
            return Ok(vec![self.response(fz, f_hz, inputs[0])?]);
        }
        // One assembly per frequency for all headings (they differ only in the forcing).
        let solved: Result<Vec<Vec<Solved>>, ModelError> = f_hz
            .par_iter()
            .map_init(
                || self.workspace(),
                |ws, &f| {
                    let mut out = Vec::with_capacity(inputs.len());
                    self.solve_waves_at(fz, f, &inputs, ws, &mut out)?;
                    Ok(out)
                },
            )
            .collect();
        let mut raos: Vec<Rao> = inputs
            .iter()
            .map(|&input| Rao {
                f_hz: f_hz.to_vec(),
                waves: Vec::with_capacity(f_hz.len()),
                states: Vec::with_capacity(f_hz.len()),
                input,
            })
            .collect();
        for per_f in solved? {
            for (rao, (wave, state)) in raos.iter_mut().zip(per_f) {
                rao.waves.push(wave);
                rao.states.push(state);
            }
        }
        Ok(raos)
    }

    /// S_xy of outputs `x`, `y` on `f_hz` driven by the sea, summed over its independent inputs
    /// (heading by heading in a short-crested sea), each channel's prefilter applied
    /// [unit_x·unit_y/Hz].
    pub fn sea_cross_spectrum(
        &self,
        raos: &[Rao],
        x: (&Output, Option<&crate::prefilter::Butterworth>),
        y: (&Output, Option<&crate::prefilter::Butterworth>),
    ) -> Vec<C> {
        let hx = self.sea_transfers(raos, x.0);
        if x.0 == y.0 {
            return self.sea_cross_of(raos, &hx, &hx, x.1, y.1);
        }
        let hy = self.sea_transfers(raos, y.0);
        self.sea_cross_of(raos, &hx, &hy, x.1, y.1)
    }

    /// The transfer function of `out` on each of `raos` (one per sea input).
    pub fn sea_transfers(&self, raos: &[Rao], out: &Output) -> Vec<Vec<C>> {
        raos.iter().map(|rao| self.transfer(rao, out)).collect()
    }

    /// [`Model::sea_cross_spectrum`] from transfer functions already formed on each of `raos`
    /// ([`Model::sea_transfers`]), for callers that pair every channel with every other.
    pub fn sea_cross_of(
        &self,
        raos: &[Rao],
        hx: &[Vec<C>],
        hy: &[Vec<C>],
        fx: Option<&crate::prefilter::Butterworth>,
        fy: Option<&crate::prefilter::Butterworth>,
    ) -> Vec<C> {
        let n = raos.first().map_or(0, |r| r.f_hz.len());
        let mut out = vec![C::new(0.0, 0.0); n];
        for ((rao, hx), hy) in raos.iter().zip(hx).zip(hy) {
            let s = self.cross_spectrum(rao, hx, hy, fx, fy);
            out.iter_mut().zip(s).for_each(|(o, v)| *o += v);
        }
        out
    }

    /// The transfer function of `out` on the grid of `rao`.
    pub fn transfer(&self, rao: &Rao, out: &Output) -> Vec<C> {
        rao.states
            .iter()
            .zip(&rao.waves)
            .map(|(x, w)| self.output(out, x, w, rao.input.is_wave()))
            .collect()
    }

    /// σ_e² = ∫|H_z,e|² S^{(f)} df_e on the grid of `rao` (trapezoid), for AP and FP [m²], with
    /// the spectrum of the sea input that drives `rao` (one heading's share in a short-crested
    /// sea: sum over [`Model::sea_raos`] for the whole).
    pub fn gap_variances(&self, rao: &Rao) -> [f64; 2] {
        let s: Vec<f64> = rao
            .f_hz
            .iter()
            .map(|&f| self.sea_spectrum(rao.input, f))
            .collect();
        let mut out = [0.0; 2];
        for e in [AP, FP] {
            let h = self.transfer(rao, &Output::Gap(e));
            out[e] = trapezoid(
                &rao.f_hz,
                &h.iter()
                    .zip(&s)
                    .map(|(h, s)| h.norm_sqr() * s)
                    .collect::<Vec<_>>(),
            );
        }
        out
    }
}
