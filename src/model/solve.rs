//! The per-frequency solve: the system assembled by [`super::system`] solved by the structured
//! (diagonal + low-rank) method of [`super::structured`], or by the dense LU where that declines,
//! with reusable buffers so that no frequency allocates.

use num_complex::Complex64;

use super::lu::Solver;
use super::system::MU0;
use super::system::{Frozen, Input, Model, Wave};
use super::ModelError;

type C = Complex64;

/// Reusable buffers of the per-frequency solve: the dense system and the structured solve's.
#[derive(Debug, Clone)]
pub struct Workspace {
    /// The assembled system; after a solve, `sol.b` holds the state.
    pub sol: Solver,
    /// Buffers of the structured solve.
    pub scratch: super::structured::Scratch,
}

impl Model {
    /// Assembles and solves the wave-forced system at encounter frequency `f_hz`; the state
    /// (per metre of wave amplitude) is left in `ws.sol.b`. Uses the structured solve
    /// ([`super::structured`]) and falls back to the dense LU where that declines.
    pub fn solve_at(&self, fz: &Frozen, f_hz: f64, ws: &mut Workspace) -> Result<Wave, ModelError> {
        self.solve_input(fz, f_hz, Input::Wave, ws)
    }

    /// Solves for the response to `input` at `f_hz` (per metre of wave amplitude, or per m² of
    /// leakage area); the state is left in `ws.sol.b`.
    pub fn solve_input(
        &self,
        fz: &Frozen,
        f_hz: f64,
        input: Input,
        ws: &mut Workspace,
    ) -> Result<Wave, ModelError> {
        let wave = self.wave_of(input, f_hz);
        let w_hydro = self
            .hydro_frozen_hz
            .map_or(wave.we, |f| 2.0 * std::f64::consts::PI * f);
        let hy = self.hulls.coeffs(w_hydro, self.consts.encounter.u_mps);
        let s = C::new(0.0, wave.we);
        match input {
            Input::Wave | Input::WaveFrom(_) => {
                let (f3, f5) = self.hulls.excitation(wave.we, wave.w0, wave.k, wave.kx);
                let (f3, f5) = (f3 * wave.hull, f5 * wave.hull);
                self.assemble(fz, s, &hy, Some((wave, f3, f5)), &mut ws.sol);
            }
            Input::Leak(e) => {
                // An outflow ρ_a K2,e ΔA at the seal is +r_j(x_e) ṁ in every M_j (LHS); on the
                // right-hand side, in row form (× s): −s r_j(x_e) ρ_a K2,e per m² of area.
                self.assemble(fz, s, &hy, None, &mut ws.sol);
                let k = &self.consts;
                for j in 0..=k.n_modes {
                    ws.sol.b[MU0 + j] = -s * (k.r(j, k.x_seal[e]) * k.rho_a * k.k2[e]);
                }
            }
        }
        if !super::structured::solve(self, fz, s, &mut ws.sol, &mut ws.scratch) {
            ws.sol.solve().map_err(|e| ModelError::Singular {
                f_hz,
                column: e.column,
            })?;
        }
        Ok(wave)
    }

    /// The states at `f_hz` driven by each of `inputs` (waves: the head sea or headings),
    /// appended to `out` with their waves. The system is assembled once and the structured
    /// solve run once per input on its right-hand side ([`Model::wave_rhs`]); where it declines,
    /// that input is re-assembled and solved densely.
    pub fn solve_waves_at(
        &self,
        fz: &Frozen,
        f_hz: f64,
        inputs: &[Input],
        ws: &mut Workspace,
        out: &mut Vec<(Wave, Vec<C>)>,
    ) -> Result<(), ModelError> {
        let we = 2.0 * std::f64::consts::PI * f_hz;
        let w_hydro = self
            .hydro_frozen_hz
            .map_or(we, |f| 2.0 * std::f64::consts::PI * f);
        let hy = self.hulls.coeffs(w_hydro, self.consts.encounter.u_mps);
        let s = C::new(0.0, we);
        self.assemble(fz, s, &hy, None, &mut ws.sol);
        for &input in inputs {
            debug_assert!(input.is_wave());
            let wave = self.wave_of(input, f_hz);
            let (f3, f5) = self.hulls.excitation(wave.we, wave.w0, wave.k, wave.kx);
            let f35 = (f3 * wave.hull, f5 * wave.hull);
            self.wave_rhs(fz, s, &wave, f35, &mut ws.sol.b);
            if !super::structured::solve(self, fz, s, &mut ws.sol, &mut ws.scratch) {
                self.solve_input(fz, f_hz, input, ws)?;
                out.push((wave, ws.sol.b.clone()));
                // the dense solve factorised the matrix in place: assemble it again
                self.assemble(fz, s, &hy, None, &mut ws.sol);
                continue;
            }
            out.push((wave, ws.sol.b.clone()));
        }
        Ok(())
    }

    /// Buffers for [`Model::solve_at`].
    pub fn workspace(&self) -> Workspace {
        Workspace {
            sol: Solver::new(self.n_unknowns()),
            scratch: super::structured::Scratch::new(self),
        }
    }
}
