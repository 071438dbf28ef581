//! Sidehull strip hydrodynamics (MODEL.md §7): added mass, damping, restoring and wave
//! excitation of n rectangular sidehulls, Salvesen–Tuck–Faltinsen without transom terms.
//!
//! 2D per hull: a33 = C_a ρ_w B_s², b33(ω) = 2ρ_w B_s² ω [1 − tanh(4ω√(B_s/2g) − π)] (Steen's
//! HyCoef with the peer code's exponent typo corrected, MODEL.md §19.2). Strip integrals in CG
//! coordinates ξ = x + x_c: M0 = n(ξ2 − ξ1), M1 = n(ξ2² − ξ1²)/2, M2 = n(ξ2³ − ξ1³)/3.

use num_complex::Complex64;

use crate::craft::Craft;

/// Heave/pitch coefficients at one frequency (SI per DOF pair).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Coeffs {
    /// Added mass A33, A35, A53, A55.
    pub a: [[f64; 2]; 2],
    /// Damping B33, B35, B53, B55.
    pub b: [[f64; 2]; 2],
    /// Restoring C33, C35, C53, C55.
    pub c: [[f64; 2]; 2],
}

/// The sidehull description in the form the formulas use.
#[derive(Debug, Clone, PartialEq)]
pub struct Hulls {
    n: f64,
    bs: f64,
    d: f64,
    x1: f64,
    x2: f64,
    xc: f64,
    ca: f64,
    rho_w: f64,
    g: f64,
    c55_extra: f64,
    excitation: bool,
    /// M0, M1, M2.
    m: [f64; 3],
    /// Rigid-body mass and pitch inertia [kg, kg m²].
    pub mass: f64,
    /// I55 [kg m²].
    pub inertia: f64,
}

impl Hulls {
    /// From a craft file.
    pub fn new(craft: &Craft) -> Hulls {
        let s = &craft.sidehulls;
        let xc = craft.cushion.x_centre_from_cg;
        let n = s.count as f64;
        let (e1, e2) = (s.x_aft + xc, s.x_fwd + xc);
        Hulls {
            n,
            bs: s.beam,
            d: s.draft,
            x1: s.x_aft,
            x2: s.x_fwd,
            xc,
            ca: s.added_mass_coefficient,
            rho_w: craft.environment.rho_water,
            g: craft.environment.g,
            c55_extra: s.c55_extra,
            excitation: s.excitation,
            m: [
                n * (e2 - e1),
                n * (e2 * e2 - e1 * e1) / 2.0,
                n * (e2.powi(3) - e1.powi(3)) / 3.0,
            ],
            mass: craft.mass.mass,
            inertia: craft.mass.pitch_inertia,
        }
    }

    fn a33_2d(&self) -> f64 {
        self.ca * self.rho_w * self.bs * self.bs
    }

    fn b33_2d(&self, w: f64) -> f64 {
        let arg = 4.0 * w * (self.bs / (2.0 * self.g)).sqrt() - std::f64::consts::PI;
        2.0 * self.rho_w * self.bs * self.bs * w * (1.0 - arg.tanh())
    }

    /// Coefficients at encounter frequency ω [rad/s] and speed U [m/s].
    pub fn coeffs(&self, w: f64, u: f64) -> Coeffs {
        let (a2, b2) = (self.a33_2d(), self.b33_2d(w));
        let [m0, m1, m2] = self.m;
        let (a33, b33) = (a2 * m0, b2 * m0);
        let w2 = w * w;
        let rgb = self.rho_w * self.g * self.bs;
        Coeffs {
            a: [
                [a33, -a2 * m1 - u / w2 * b33],
                [-a2 * m1 + u / w2 * b33, a2 * m2 + u * u / w2 * a33],
            ],
            b: [
                [b33, -b2 * m1 + u * a33],
                [-b2 * m1 - u * a33, b2 * m2 + u * u / w2 * b33],
            ],
            c: [
                [rgb * m0, -rgb * m1],
                [-rgb * m1, rgb * m2 + self.c55_extra],
            ],
        }
    }

    /// Wave excitation (F3, F5) per unit wave amplitude at encounter ω_e, wave ω0, wave
    /// number k and its component along the craft kx (k cos β; k in a head sea) (Froude–Krylov
    /// plus the relative-velocity diffraction term, attenuated to the keel):
    /// f3(x) = e^{−kd}[ρ_w g B_s − ω0 ω_e a33 + i ω0 b33] e^{i kx x} per hull. The hulls' lateral
    /// phase (cos(k y_h sin β), MODEL.md §11.7) is the caller's.
    pub fn excitation(&self, we: f64, w0: f64, k_wave: f64, k: f64) -> (Complex64, Complex64) {
        if !self.excitation {
            return (Complex64::new(0.0, 0.0), Complex64::new(0.0, 0.0));
        }
        let amp = Complex64::new(
            self.rho_w * self.g * self.bs - w0 * we * self.a33_2d(),
            w0 * self.b33_2d(we),
        ) * (-k_wave * self.d).exp()
            * self.n;
        let (x1, x2) = (self.x1, self.x2);
        let i = Complex64::new(0.0, 1.0);
        let (int0, int1) = if (k * (x2 - x1)).abs() < 1e-4 {
            // Series to second order: no cancellation at small k.
            (
                Complex64::new(x2 - x1, k * (x2 * x2 - x1 * x1) / 2.0)
                    - k * k * (x2.powi(3) - x1.powi(3)) / 6.0,
                Complex64::new(
                    (x2 * x2 - x1 * x1) / 2.0,
                    k * (x2.powi(3) - x1.powi(3)) / 3.0,
                ) - k * k * (x2.powi(4) - x1.powi(4)) / 8.0,
            )
        } else {
            let e = |x: f64| Complex64::from_polar(1.0, k * x);
            let ik = i * k;
            (
                (e(x2) - e(x1)) / ik,
                e(x2) * (x2 / ik + 1.0 / (k * k)) - e(x1) * (x1 / ik + 1.0 / (k * k)),
            )
        };
        (amp * int0, -amp * (int1 + self.xc * int0))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn reference_craft_numbers() {
        let craft = Craft::load(std::path::Path::new(concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/trials/crafts/ses35_panel.toml"
        )))
        .unwrap();
        let h = Hulls::new(&craft);
        let c = h.coeffs(2.0 * std::f64::consts::PI * 3.0, 23.15);
        assert!((c.a[0][0] / 1e3 - 10.8).abs() < 0.05, "A33 {}", c.a[0][0]);
        assert!((c.c[0][0] / 1e3 - 352.0).abs() < 0.5, "C33 {}", c.c[0][0]);
        assert!((c.c[1][1] / 1e6 - 34.6).abs() < 0.05, "C55 {}", c.c[1][1]);
        assert_eq!(c.c[0][1], 0.0);
        // The series and the closed form agree where both are accurate.
        // F5 ∝ k at small k (the hulls are symmetric), F3 → const.
        let (ka, kb) = (2.0e-6, 2.0e-5);
        let (f3a, f5a) = h.excitation(1.0, 0.9, ka, ka);
        let (f3b, f5b) = h.excitation(1.0, 0.9, kb, kb);
        // e^{-kd} alone changes F3 by (kb - ka) d = 1.4e-5 between the two.
        assert!((f3a - f3b).norm() < 3e-5 * f3a.norm());
        assert!((f5a / ka - f5b / kb).norm() < 1e-3 * (f5a / ka).norm());
    }
}
