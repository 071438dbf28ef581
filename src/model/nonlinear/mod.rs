//! The nonlinear time-domain model of heave, pitch and cushion pressure (Steen's Chapter 5,
//! extended to the acoustic modes and the bag of MODEL.md): the same craft file and the same
//! physics as the frequency-domain model, integrated in time without its linearisations.
//!
//! **What is nonlinear here and linear there.** The seal leakage is the orifice law with the
//! exact area, A_e(t) = max(0, A_const,e + b·max(0, z_e(t)) + A_flutter,e(t)) and
//! ṁ_e = ρ_a c_n,e A_e sgn(p_e)√(2|p_e|/ρ_a): no describing functions; a cushion below ambient
//! draws air in through the same orifice (a documented choice: the orifice law both ways). The
//! uniform pressure obeys the exact mass balance d(ρ_u V_c)/dt = inflow − outflow with the
//! adiabatic law ρ_u = ρ0((p_a + p_u)/(p_a + p0))^{1/γ} and the actual cushion volume V_c. The
//! fans follow their curve Q(p) (`fans.curve`, or the straight line of the frequency-domain
//! model), as mass flow ρ0 Q(p), quasi-static or, with `fans.N.bandwidth_hz`, through a
//! first-order lag of the delivered flow (one state per fan; the frequency-domain model has the
//! same lag, so both stay equal for small waves). The bag has its own mass balance with orifice
//! leaks. The ride-control vent's area is clamped exactly (below).
//!
//! **What stays linear.** The acoustic modes j ≥ 1 keep the linear acoustics of MODEL.md §4
//! (compliance K1/2, frequency ω_j) with the nonlinear sources projected on each mode; the
//! sidehull coefficients are frozen at 3 Hz as in `cobble modes` (MODEL.md §14), with a
//! band-limited low-frequency radiation damping added back ([`radiation`]); the bag
//! geometry is quasi-static and linear in the pressures (§10.2); the sea is linear (the drive,
//! [`forcing`]).
//!
//! **State** `y = [η3, η5, η̇3, η̇5, μ_0 … μ_N, ψ_1 … ψ_N, (μ_b), (radiation filter: 4), (louvre
//! lag), (per lagged fan: its delivered mass flow less ρ0 Q0)]`, with ψ_j = ∫μ_j dt, so that the
//! modal rows of §4, K1,j(μ̇_j + ω_j²ψ_j + 2ξ^x_j ω_j μ_j) + M_j = 0, need no time derivative of
//! the (non-smooth) flows. At rest ψ_j holds the steady flow from the fans to the seals
//! ([`plant::Plant::rest`]).
//!
//! **Equations, in the order [`plant::Plant::derivative`] evaluates them:**
//! 0. (first, as they read only the state) heave and pitch, M_h η̈ = F(t) + cushion force and
//!    moment − B η̇ − C η (+ the radiation filter), with the cushion force A_c p0 μ_0
//!    (+ A_bd p0 μ_b) and moment −x_c A_c p0 μ_0 − b p0 Σ I_j μ_j, as §6.1;
//! 1. local excess pressures p_e = p0(1 + Σ_k r_k(x_e)μ_k) at the seals, p_b = p_b0 + p0μ_b;
//! 2. gaps z_e = z_m,e + η3 − (x_e + x_c)η5 − ζ(x_e, t) (+ ∂h/∂p_c p̃_c,A + ∂h/∂p_b p̃_b under the
//!    bag), areas and orifice flows as above;
//! 3. bag flows: feed Q_cb = c_cb sgn(Δp)√|Δp|, bag fan Q_bf0 − G_bf(p_b − p_b0), bag leak
//!    c_bl sgn(p_b)√|p_b| (orifices whose slopes at the mean state are MODEL.md's G_cb and G_bl);
//!    the vent's area and flow; fans ṁ_i = ρ0 Q_i(p0(1 + Σ r_k(x_i)μ_k)), or with a bandwidth
//!    ṁ_i = ρ0 Q0,i + y_i, ẏ_i = 2π f_F,i (ρ0 Q_i(p) − ρ0 Q0,i − y_i);
//! 4. row right-hand sides: r_0 = Σṁ_i − Σṁ_e − ṁ_cb − ρ_u(b∫ṡ dx − b∫ζ̇ dx);
//!    r_j = −(Σ r_j(x_e)ṁ_e + ṁ_cb − Σ r_j(x_i)ṁ_i) − ρ0(b∫r_j ṡ dx − b∫r_j ζ̇ dx)
//!    − K1,j(ω_j²ψ_j + 2ξ^x ω_j μ_j); bag: r_b = Q_bf + ṁ_cb/ρ_b − Q_bl;
//! 5. the rows K_j μ̇_j + ρ_j p0(∂V_c/∂p_c S + ∂V_c/∂p_b μ̇_b) = r_j, S = Σ_k μ̇_k (the bag face
//!    at the stern, r_j = 1), and p0(V_b/(γ(p_a + p_b)) + ∂V_b/∂p_b)μ̇_b + p0 ∂V_b/∂p_c S = r_b,
//!    solved in O(N) by eliminating S; K_0 = ρ_u V_c p0/(γ(p_a + p_u)) (the exact compliance),
//!    K_j = K1/2, ρ_0 = ρ_u, ρ_j = ρ0.
//!
//! **Mean state.** The seals' mean gaps z_m,e and constant areas are those of the
//! frequency-domain model at the same condition (the bow's from the §9.1 closure), so both
//! models describe the same trimmed craft; in calm water the state at rest is then an exact
//! equilibrium of these equations (the §9.1 balance with σ = 0; tested to 1e-9). In a sea the
//! mean pressure settles near p0.
//!
//! **The ride-control vent** (`[rcs]`, `crate::model::rcs`): an outlet of the cushion at x_R
//! (or of the bag) of area A_R = clamp(A_R0 + ΔA, 0, A_max), the clamp exact (the area never goes
//! negative, with or without `max_area`), ΔA = g·y of the fed-back signal (the pressure at the
//! tap, the vertical velocity or the acceleration there) or its first-order louvre lag (one
//! state), and the orifice law at the vented volume's pressure. A bag vent's mean flow is held by
//! the bag fan, as in the frequency-domain model.

pub mod forcing;
pub mod harmonic;
pub mod integrate;
pub mod limit_cycle;
pub mod plant;
pub mod radiation;

pub use forcing::{Calm, Drive, Sines};
pub use integrate::{checked_step, linear_rates, max_step, step_for_rate, Integrator, MIN_STEP_S};
pub use plant::Plant;
