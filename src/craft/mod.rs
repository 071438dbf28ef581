//! The craft description (`cobble-craft/1` TOML), read strictly and checked for physical sense.
//!
//! Keys and meanings follow MODEL.md §15 and the reference crafts in `trials/crafts/`. An unknown
//! key, a missing required value or a non-physical value is a one-line [`CraftError`] naming the
//! file and the key. SI units throughout; x is measured from the cushion centre, positive forward.
//!
//! Fed by the file system; read by [`crate::sea`] (the sea state of the trial) and
//! [`crate::model`].

mod check;
pub mod fan_curve;
mod paths;
mod setter;
pub mod weight;

pub use check::MAX_N_MODES;
pub use paths::{get_number, is_integer, numeric_leaves, set_number, with_values};
#[cfg(test)]
pub(crate) use setter::is_typed;
pub use setter::set_in_place;

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};

/// The one schema version cobble reads.
pub const SCHEMA: &str = "cobble-craft/1";

/// Errors reading or checking a craft file.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum CraftError {
    /// The file could not be read.
    #[error("{}: cannot read: {detail}", path.display())]
    Io {
        /// The file.
        path: PathBuf,
        /// The OS error.
        detail: String,
    },
    /// TOML syntax, an unknown key, a missing key or a value of the wrong type.
    #[error("{}: {detail}", path.display())]
    Parse {
        /// The file.
        path: PathBuf,
        /// The TOML reader's message (it names the key), on one line.
        detail: String,
    },
    /// A value outside what is physically meaningful.
    #[error("{}: {key} = {value}: {reason}", path.display())]
    Invalid {
        /// The file.
        path: PathBuf,
        /// The key path, e.g. `cushion.length`.
        key: String,
        /// The value found.
        value: String,
        /// Why it is rejected.
        reason: String,
    },
}

/// Physical constants of the environment.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Environment {
    /// Gravitational acceleration [m/s²].
    pub g: f64,
    /// Water density [kg/m³].
    pub rho_water: f64,
    /// Air density at atmospheric pressure [kg/m³].
    pub rho_air_atm: f64,
    /// Atmospheric pressure [Pa].
    pub p_atm: f64,
    /// Ratio of specific heats of air.
    pub gamma_air: f64,
    /// Speed of sound in the cushion [m/s]; when given, ρ0 = γ(p_a + p0)/c² (MODEL.md §3).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub c_air: Option<f64>,
}

/// Spatial coupling of the acoustic modes (MODEL.md §6.6).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ModalCoupling {
    /// Every mode coupled through the seals, fan and bag (default).
    Full,
    /// Steen-compatible: modal rows keep only their diagonal and the uniform/bag columns.
    Diagonal,
}

/// The air cushion.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Cushion {
    /// Cushion length L [m].
    pub length: f64,
    /// Cushion beam b [m].
    pub beam: f64,
    /// Mean air height h0 [m].
    pub height: f64,
    /// x_c: CG-frame coordinate of the cushion centre [m].
    pub x_centre_from_cg: f64,
    /// Mean excess cushion pressure p0 [Pa].
    pub p0: f64,
    /// Number of acoustic modes N.
    pub n_modes: usize,
    /// Extra modal damping ratio ξ^x added to every acoustic mode.
    pub extra_modal_damping: f64,
    /// Modal coupling.
    pub modal_coupling: ModalCoupling,
}

/// Rigid-body mass properties.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Mass {
    /// Craft mass m [kg].
    pub mass: f64,
    /// Pitch moment of inertia about the CG, I55 [kg m²].
    pub pitch_inertia: f64,
}

/// The sidehulls (strip model, MODEL.md §7).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Sidehulls {
    /// Number of hulls n.
    pub count: u32,
    /// Beam per hull B_s [m].
    pub beam: f64,
    /// Draft d [m].
    pub draft: f64,
    /// Aft end, cushion coordinates [m].
    pub x_aft: f64,
    /// Forward end, cushion coordinates [m].
    pub x_fwd: f64,
    /// C_a in a33 = C_a ρ_w B_s².
    pub added_mass_coefficient: f64,
    /// C55,extra [N m/rad].
    pub c55_extra: f64,
    /// Whether the sidehull wave excitation is included.
    pub excitation: bool,
}

/// One lift fan (quasi-static).
///
/// The frequency-domain model uses the straight line through (p0, Q0) with slope ∂Q/∂p; the
/// time-domain model ([`crate::model::nonlinear`]) uses `curve` when it is given, that line
/// otherwise. A curve must agree with `q0` and `dq_dp` at p0 (checked), so both models see the
/// same fan where they overlap.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Fan {
    /// Outlet position x_F [m].
    pub x: f64,
    /// Mean volume flow Q0 at p0 [m³/s].
    pub q0: f64,
    /// Fan-curve slope ∂Q/∂p at p0 [m³/(s Pa)]: negative on the working side of the curve,
    /// zero or positive on its stall side (which destabilises the heave–uniform mode).
    pub dq_dp: f64,
    /// The fan curve as points (excess pressure [Pa], volume flow [m³/s]) in increasing
    /// pressure, interpolated monotonically between the points (PCHIP) and extended by the end
    /// slopes beyond them; it must cover p0.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub curve: Option<Vec<[f64; 2]>>,
    /// Bandwidth f_F of the fan's flow response [Hz], optional: the delivered flow follows the
    /// curve through a first-order lag, Q_d + Q̇_d/(2π f_F) = Q(p), so ∂Q/∂p acts as
    /// ∂Q/∂p/(1 + s/(2π f_F)) (the impeller's and the duct's air inertia in their simplest form).
    /// Absent: quasi-static, as MODEL.md. A quasi-static fan on its stall side feeds every
    /// acoustic mode up to 100 Hz, which no real fan does.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub bandwidth_hz: Option<f64>,
}

/// A seal's mean gap: a number [m] or solved from the mean-flow balance.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(untagged)]
pub enum MeanGap {
    /// Given z_m [m] (positive = open).
    Value(f64),
    /// The string `"balance"`: solved by the `bow_gap` closure.
    Keyword(String),
}

/// An end seal.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Seal {
    /// Position [m]: +L/2 (bow) or −L/2 (stern).
    pub x: f64,
    /// Orifice coefficient c_n.
    pub discharge_coefficient: f64,
    /// Mean relative gap z_m [m], or `"balance"`.
    pub mean_gap: MeanGap,
    /// Leakage area not modulated by the relative motion A_const [m²].
    pub constant_area: f64,
}

/// The two end seals.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Seals {
    /// Bow seal (FP).
    pub bow: Seal,
    /// Stern seal (AP), under the bag for a bag craft.
    pub stern: Seal,
}

/// Mean-flow closure (MODEL.md §9.1).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Closure {
    /// Solve the bow mean gap.
    BowGap,
    /// Solve the bow constant area.
    BowConstantArea,
    /// Everything given; report the imbalance.
    None,
    /// Not implemented (MODEL.md leaves it unspecified); rejected with a reason.
    SteenMean,
}

/// The mean-flow section.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MeanFlow {
    /// The closure.
    pub closure: Closure,
}

/// The flexible bag aft seal (MODEL.md §10).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Bag {
    /// Bag face position, −L/2 [m].
    pub x: f64,
    /// A_ch = b h_c [m²].
    pub face_area: f64,
    /// V_b0 [m³].
    pub volume: f64,
    /// p_b0 [Pa].
    pub mean_pressure: f64,
    /// ∂V_b/∂p_b [m³/Pa].
    pub dvb_dpb: f64,
    /// ∂V_b/∂p_c [m³/Pa].
    pub dvb_dpc: f64,
    /// ∂V_c/∂p_c [m³/Pa].
    pub dvc_dpc: f64,
    /// ∂V_c/∂p_b [m³/Pa].
    pub dvc_dpb: f64,
    /// ∂h/∂p_c [m/Pa].
    pub dh_dpc: f64,
    /// ∂h/∂p_b [m/Pa].
    pub dh_dpb: f64,
    /// G_bf [m³/(s Pa)].
    pub g_bag_fan: f64,
    /// G_bl [m³/(s Pa)].
    pub g_bag_leak: f64,
    /// G_cb [m³/(s Pa)].
    pub g_cushion_bag: f64,
    /// A_bd: optional direct bag-pressure area on the wet deck [m²].
    pub deck_area: f64,
}

/// Ride-control vent (MODEL.md §5.5).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Rcs {
    /// Whether the vent is active (off: no bias area, no feedback).
    pub enabled: bool,
    /// Vent position x_R [m].
    pub x: f64,
    /// Bias area A_R0 [m²].
    pub bias_area: f64,
    /// c_n,R.
    pub discharge_coefficient: f64,
    /// Feedback gain: vent area opened per pascal of cushion pressure at the tap [m²/Pa]
    /// (positive damps; MODEL.md's g_i with the opposite sign). 0 = no feedback.
    #[serde(default)]
    pub gain: f64,
    /// Where the feedback signal is measured [m]: the pressure tap, or the accelerometer for
    /// `velocity`/`acceleration` feedback (default: the vent position).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub tap_x: Option<f64>,
    /// What the controller feeds back (default `pressure`; see [`RcsSignal`]).
    #[serde(default, skip_serializing_if = "RcsSignal::is_default")]
    pub signal: RcsSignal,
    /// Louvre bandwidth [Hz]: a first-order actuator lag 1/(1 + s/(2π f_a)) between the command
    /// and the vent area. Absent: an ideal louvre.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub bandwidth_hz: Option<f64>,
    /// Largest vent area [m²]: the louvre's area is then held between 0 and this value (a
    /// saturation, linearised by its random-input describing function). Absent: the linear
    /// vent of MODEL.md §5.5, whose area variation is not limited.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub max_area: Option<f64>,
    /// Which volume the vent lets air out of: the cushion (default) or the bag (bag craft).
    #[serde(default, skip_serializing_if = "VentLocation::is_default")]
    pub location: VentLocation,
}

/// The signal a ride-control vent feeds back (`[rcs] signal`). The vent area opened is
/// `gain` × the signal, so `gain` is in m²/Pa, m²/(m/s) or m²/(m/s²).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum RcsSignal {
    /// Cushion excess pressure at `tap_x` [Pa] (positive gain: the vent opens as the pressure
    /// rises, which damps the pressure oscillations).
    #[default]
    Pressure,
    /// Vertical velocity at `tap_x`, positive up [m/s]: an integrated accelerometer.
    Velocity,
    /// Vertical acceleration at `tap_x`, positive up [m/s²].
    Acceleration,
}

impl RcsSignal {
    fn is_default(&self) -> bool {
        *self == RcsSignal::Pressure
    }

    /// The unit of the feedback gain.
    pub fn gain_unit(self) -> &'static str {
        match self {
            RcsSignal::Pressure => "m2/Pa",
            RcsSignal::Velocity => "m2/(m/s)",
            RcsSignal::Acceleration => "m2/(m/s2)",
        }
    }
}

/// The volume a ride-control vent opens (`[rcs] location`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum VentLocation {
    /// The air cushion, at `x` (MODEL.md §5.5).
    #[default]
    Cushion,
    /// The bag of the aft seal: an extra outlet in the bag continuity (MODEL.md §10.5).
    Bag,
}

impl VentLocation {
    fn is_default(&self) -> bool {
        *self == VentLocation::Cushion
    }
}

/// Operating condition.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Operation {
    /// Speed [kn].
    pub speed_kn: f64,
    /// Heading [deg], 0 = head seas (the only one the model handles).
    pub heading_deg: f64,
}

/// Sea spectrum family.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum SpectrumKind {
    /// Pierson–Moskowitz / ITTC two-parameter.
    Pm,
    /// JONSWAP (peak enhancement `sea.jonswap_gamma`).
    Jonswap,
}

/// The sea state.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SeaState {
    /// Spectrum family.
    pub spectrum: SpectrumKind,
    /// Significant wave height H_s [m].
    pub hs: f64,
    /// Peak period T_p [s].
    pub tp: f64,
    /// JONSWAP peak enhancement γ.
    pub jonswap_gamma: f64,
    /// cos^{2s} spreading exponent (0 = long-crested).
    pub spreading_s: f64,
}

/// A default sensor position: a number x [m], or `"bag"` for the bag pressure tap.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(untagged)]
pub enum SensorPos {
    /// x [m].
    At(f64),
    /// The keyword `"bag"`.
    Keyword(String),
}

/// Recording chain.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Prefilter {
    /// Butterworth order.
    pub order: u32,
    /// Cutoff [Hz].
    pub cutoff_hz: f64,
    /// Sample rate of the recorder [Hz].
    pub sample_rate_hz: f64,
}

/// Numerical settings of the describing-function iteration (MODEL.md §9.2).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Solver {
    /// Lowest encounter frequency [Hz].
    pub f_min_hz: f64,
    /// Upper limit of the σ integrals [Hz].
    pub f_max_hz: f64,
    /// Grid step [Hz].
    pub df_hz: f64,
    /// Relative σ change that counts as converged.
    pub df_tolerance: f64,
    /// Under-relaxation λ.
    pub relaxation: f64,
    /// Iteration limit.
    pub max_iterations: usize,
}

/// Settings of the synthetic recording (`cobble synth`): the seal-flutter excitation, sensor
/// noise and the A/D converter. Optional; every key has a default.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct SynthSettings {
    /// rms of the broadband leakage-area variation ("seal flutter") at the stern and the bow
    /// [m²]; an excitation independent of the waves.
    pub flutter_area_rms: [f64; 2],
    /// Upper edge of the flutter band [Hz] (8th-order roll-off).
    pub flutter_band_hz: f64,
    /// Sensor noise rms of pressure channels [Pa].
    pub noise_pressure_pa: f64,
    /// Sensor noise rms of accelerometers [m/s²].
    pub noise_acceleration: f64,
    /// A/D converter resolution [bits].
    pub adc_bits: u32,
    /// A/D full scale of pressure channels, ± [mmWc] (a power of two keeps the LSB exact).
    pub range_pressure_mmwc: f64,
    /// A/D full scale of accelerometers, ± [m/s²].
    pub range_acceleration: f64,
    /// Internal simulation rate of the analog chain [Hz] (≥ 1000, a multiple of the recorder's).
    pub internal_rate_hz: f64,
}

impl Default for SynthSettings {
    fn default() -> Self {
        SynthSettings {
            flutter_area_rms: [0.0, 0.0],
            flutter_band_hz: 25.0,
            noise_pressure_pa: 2.0,
            noise_acceleration: 0.01,
            adc_bits: 16,
            range_pressure_mmwc: 1024.0,
            range_acceleration: 64.0,
            internal_rate_hz: 1000.0,
        }
    }
}

impl SynthSettings {
    /// The one-sided noise floor of a recorded channel of `quantity` at sample rate `fs_hz`
    /// [SI²/Hz]: white sensor noise plus the A/D quantisation (LSB²/12), both spread evenly over
    /// 0 … fs/2. Zero for quantities without a noise setting.
    pub fn noise_floor_psd(&self, quantity: crate::units::Quantity, fs_hz: f64) -> f64 {
        use crate::units::Quantity;
        let (noise, lsb) = match quantity {
            Quantity::Pressure => (
                self.noise_pressure_pa,
                2.0 * self.range_pressure_mmwc / 2f64.powi(self.adc_bits as i32)
                    * crate::units::PA_PER_MMWC,
            ),
            Quantity::Acceleration => (
                self.noise_acceleration,
                2.0 * self.range_acceleration / 2f64.powi(self.adc_bits as i32),
            ),
            _ => (0.0, 0.0),
        };
        2.0 * (noise * noise + lsb * lsb / 12.0) / fs_hz
    }
}

/// A craft file.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Craft {
    /// Must be `cobble-craft/1`.
    pub schema: String,
    /// Craft name.
    pub name: String,
    /// What the craft is and where its numbers come from.
    pub description: String,
    /// `panel` or `bag`.
    pub seal_type: String,
    /// Air and water (`[environment]`).
    pub environment: Environment,
    /// The air cushion: its geometry and acoustic modes (`[cushion]`).
    pub cushion: Cushion,
    /// Mass and pitch inertia (`[mass]`).
    pub mass: Mass,
    /// The sidehulls' hydrodynamics (`[sidehulls]`).
    pub sidehulls: Sidehulls,
    /// The cushion fans, each with its mean point and slope (`[[fans]]`).
    pub fans: Vec<Fan>,
    /// The bow and stern seals (`[seals]`).
    pub seals: Seals,
    /// Mean-flow closure.
    pub mean_flow: MeanFlow,
    /// Bag (bag craft only).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub bag: Option<Bag>,
    /// Ride control.
    pub rcs: Rcs,
    /// Operating condition.
    pub operation: Operation,
    /// Sea state.
    pub sea: SeaState,
    /// Default sensor positions.
    pub sensors: BTreeMap<String, SensorPos>,
    /// Recording chain.
    pub prefilter: Prefilter,
    /// Solver settings.
    pub solver: Solver,
    /// Synthetic-recording settings (defaults when absent).
    #[serde(default)]
    pub synth: SynthSettings,
}

impl Craft {
    /// Reads and checks a craft file.
    pub fn load(path: &Path) -> Result<Craft, CraftError> {
        let text = std::fs::read_to_string(path).map_err(|e| CraftError::Io {
            path: path.to_path_buf(),
            detail: e.to_string(),
        })?;
        Craft::parse(&text, path)
    }

    /// Parses and checks craft TOML; `path` names it in errors.
    pub fn parse(text: &str, path: &Path) -> Result<Craft, CraftError> {
        let craft: Craft = toml::from_str(text).map_err(|e| CraftError::Parse {
            path: path.to_path_buf(),
            detail: crate::text::toml_error(text, &e),
        })?;
        check::check(&craft, path)?;
        Ok(craft)
    }

    /// Checks the craft (after programmatic changes such as a fit's parameter update).
    pub fn check(&self, path: &Path) -> Result<(), CraftError> {
        check::check(self, path)
    }

    /// Whether this is a bag craft.
    pub fn has_bag(&self) -> bool {
        self.bag.is_some()
    }

    /// The craft as TOML text (what `fit` writes as `fitted.toml`).
    pub fn to_toml(&self) -> String {
        toml::to_string(self).expect("a craft serialises")
    }
}
