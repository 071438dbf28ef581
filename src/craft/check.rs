//! Physical sense of a craft: positive sizes, seals at the cushion ends, closures that fit the
//! keys (MODEL.md §9.1, §15).

use std::path::Path;

use super::{Closure, Craft, CraftError, MeanGap, SensorPos, SCHEMA};

/// The most acoustic modes a craft may ask for (`cushion.n_modes`).
pub const MAX_N_MODES: usize = 200;
/// The most frequencies of the describing-function grid (`solver`).
pub const MAX_SOLVER_POINTS: usize = 100_000;
/// The most describing-function iterations (`solver.max_iterations`).
pub const MAX_ITERATIONS: usize = 10_000;

struct Checker<'a> {
    path: &'a Path,
}

impl Checker<'_> {
    fn fail(&self, key: &str, value: impl std::fmt::Display, reason: &str) -> CraftError {
        CraftError::Invalid {
            path: self.path.to_path_buf(),
            key: key.into(),
            value: value.to_string(),
            reason: reason.into(),
        }
    }

    /// `Ok` when `ok`, else the failure of `key` at `value` for `reason`.
    fn ensure(
        &self,
        ok: bool,
        key: &str,
        value: impl std::fmt::Display,
        reason: &str,
    ) -> Result<(), CraftError> {
        if ok {
            Ok(())
        } else {
            Err(self.fail(key, value, reason))
        }
    }

    fn positive(&self, key: &str, v: f64) -> Result<(), CraftError> {
        if v.is_finite() && v > 0.0 {
            Ok(())
        } else {
            Err(self.fail(key, v, "must be positive"))
        }
    }

    fn non_negative(&self, key: &str, v: f64) -> Result<(), CraftError> {
        if v.is_finite() && v >= 0.0 {
            Ok(())
        } else {
            Err(self.fail(key, v, "must be zero or positive"))
        }
    }

    fn finite(&self, key: &str, v: f64) -> Result<(), CraftError> {
        if v.is_finite() {
            Ok(())
        } else {
            Err(self.fail(key, v, "must be a finite number"))
        }
    }

    fn inside(&self, key: &str, x: f64, half: f64) -> Result<(), CraftError> {
        if x.is_finite() && x.abs() <= half * (1.0 + 1e-9) {
            Ok(())
        } else {
            Err(self.fail(
                key,
                x,
                &format!("must lie inside the cushion, |x| ≤ L/2 = {half}"),
            ))
        }
    }

    fn at(&self, key: &str, x: f64, want: f64) -> Result<(), CraftError> {
        if (x - want).abs() <= 1e-9 * want.abs().max(1.0) {
            Ok(())
        } else {
            Err(self.fail(
                key,
                x,
                &format!(
                    "must equal {want} (the modal solution assumes the seals at the cushion ends)"
                ),
            ))
        }
    }
}

pub(super) fn check(c: &Craft, path: &Path) -> Result<(), CraftError> {
    let k = Checker { path };
    if c.schema != SCHEMA {
        return Err(k.fail("schema", &c.schema, &format!("expected \"{SCHEMA}\"")));
    }
    match c.seal_type.as_str() {
        "panel" if c.bag.is_some() => {
            return Err(k.fail(
                "seal_type",
                "panel",
                "a panel craft must not have a [bag] table",
            ))
        }
        "bag" if c.bag.is_none() => {
            return Err(k.fail("seal_type", "bag", "a bag craft needs a [bag] table"))
        }
        "panel" | "bag" => {}
        other => return Err(k.fail("seal_type", other, "expected \"panel\" or \"bag\"")),
    }
    let e = &c.environment;
    k.positive("environment.g", e.g)?;
    k.positive("environment.rho_water", e.rho_water)?;
    k.positive("environment.rho_air_atm", e.rho_air_atm)?;
    k.positive("environment.p_atm", e.p_atm)?;
    if !(e.gamma_air > 1.0 && e.gamma_air.is_finite()) {
        return Err(k.fail("environment.gamma_air", e.gamma_air, "must exceed 1"));
    }
    if let Some(ca) = e.c_air {
        k.positive("environment.c_air", ca)?;
    }
    let cu = &c.cushion;
    k.positive("cushion.length", cu.length)?;
    k.positive("cushion.beam", cu.beam)?;
    k.positive("cushion.height", cu.height)?;
    k.finite("cushion.x_centre_from_cg", cu.x_centre_from_cg)?;
    k.positive("cushion.p0", cu.p0)?;
    if !(1..=MAX_N_MODES).contains(&cu.n_modes) {
        return Err(k.fail(
            "cushion.n_modes",
            cu.n_modes,
            &format!(
                "must be 1 to {MAX_N_MODES} (mode {MAX_N_MODES} of a 35 m cushion is near 1 kHz)"
            ),
        ));
    }
    k.non_negative("cushion.extra_modal_damping", cu.extra_modal_damping)?;
    k.positive("mass.mass", c.mass.mass)?;
    k.positive("mass.pitch_inertia", c.mass.pitch_inertia)?;
    let sh = &c.sidehulls;
    if sh.count == 0 {
        return Err(k.fail("sidehulls.count", 0, "must be at least 1"));
    }
    k.positive("sidehulls.beam", sh.beam)?;
    k.positive("sidehulls.draft", sh.draft)?;
    k.finite("sidehulls.x_aft", sh.x_aft)?;
    if sh.x_fwd.partial_cmp(&sh.x_aft) != Some(std::cmp::Ordering::Greater) {
        return Err(k.fail(
            "sidehulls.x_fwd",
            sh.x_fwd,
            "must be forward of sidehulls.x_aft",
        ));
    }
    k.non_negative(
        "sidehulls.added_mass_coefficient",
        sh.added_mass_coefficient,
    )?;
    k.finite("sidehulls.c55_extra", sh.c55_extra)?;
    let half = cu.length / 2.0;
    if c.fans.is_empty() {
        return Err(k.fail(
            "fans",
            "[]",
            "at least one fan is needed to carry the mean flow",
        ));
    }
    for (i, f) in c.fans.iter().enumerate() {
        k.inside(&format!("fans.{i}.x"), f.x, half)?;
        k.positive(&format!("fans.{i}.q0"), f.q0)?;
        k.finite(&format!("fans.{i}.dq_dp"), f.dq_dp)?;
        if let Some(fb) = f.bandwidth_hz {
            k.positive(&format!("fans.{i}.bandwidth_hz"), fb)?;
        }
        if let Some(points) = &f.curve {
            check_fan_curve(&k, i, f, points, cu.p0)?;
        }
    }
    k.at("seals.bow.x", c.seals.bow.x, half)?;
    k.at("seals.stern.x", c.seals.stern.x, -half)?;
    for (name, s) in [("bow", &c.seals.bow), ("stern", &c.seals.stern)] {
        k.positive(
            &format!("seals.{name}.discharge_coefficient"),
            s.discharge_coefficient,
        )?;
        k.non_negative(&format!("seals.{name}.constant_area"), s.constant_area)?;
    }
    if let MeanGap::Keyword(s) = &c.seals.stern.mean_gap {
        return Err(k.fail(
            "seals.stern.mean_gap",
            s,
            "must be a number [m]; only the bow gap is solved",
        ));
    }
    match (&c.seals.bow.mean_gap, c.mean_flow.closure) {
        (MeanGap::Keyword(s), _) if s != "balance" => {
            return Err(k.fail(
                "seals.bow.mean_gap",
                s,
                "expected a number [m] or \"balance\"",
            ))
        }
        (MeanGap::Keyword(_), Closure::BowGap) => {}
        (MeanGap::Keyword(s), closure) => {
            return Err(k.fail(
                "seals.bow.mean_gap",
                s,
                &format!(
                "\"balance\" needs mean_flow.closure = \"bow_gap\", not {closure:?}; give a number"
            ),
            ))
        }
        (MeanGap::Value(v), _) => k.finite("seals.bow.mean_gap", *v)?,
    }
    if c.mean_flow.closure == Closure::SteenMean {
        return Err(k.fail(
            "mean_flow.closure",
            "steen_mean",
            "not implemented (MODEL.md §9.1 leaves it unspecified); use bow_gap, bow_constant_area or none",
        ));
    }
    if let Some(b) = &c.bag {
        k.at("bag.x", b.x, -half)?;
        k.positive("bag.face_area", b.face_area)?;
        k.positive("bag.volume", b.volume)?;
        k.positive("bag.mean_pressure", b.mean_pressure)?;
        for (key, v) in [
            ("bag.dvb_dpb", b.dvb_dpb),
            ("bag.dvb_dpc", b.dvb_dpc),
            ("bag.dvc_dpc", b.dvc_dpc),
            ("bag.dvc_dpb", b.dvc_dpb),
            ("bag.dh_dpc", b.dh_dpc),
            ("bag.dh_dpb", b.dh_dpb),
        ] {
            k.finite(key, v)?;
        }
        k.non_negative("bag.dvc_dpc", b.dvc_dpc)?;
        k.non_negative("bag.g_bag_fan", b.g_bag_fan)?;
        k.non_negative("bag.g_bag_leak", b.g_bag_leak)?;
        k.non_negative("bag.g_cushion_bag", b.g_cushion_bag)?;
        k.non_negative("bag.deck_area", b.deck_area)?;
    }
    let r = &c.rcs;
    k.inside("rcs.x", r.x, half)?;
    k.non_negative("rcs.bias_area", r.bias_area)?;
    k.positive("rcs.discharge_coefficient", r.discharge_coefficient)?;
    k.finite("rcs.gain", r.gain)?;
    if let Some(t) = r.tap_x {
        if r.signal == super::RcsSignal::Pressure {
            k.inside("rcs.tap_x", t, half)?;
        } else {
            k.finite("rcs.tap_x", t)?;
        }
    }
    if let Some(f) = r.bandwidth_hz {
        k.positive("rcs.bandwidth_hz", f)?;
    }
    if let Some(a) = r.max_area {
        k.positive("rcs.max_area", a)?;
        if r.bias_area > a {
            return Err(k.fail(
                "rcs.bias_area",
                r.bias_area,
                &format!("must not exceed rcs.max_area = {a} m²"),
            ));
        }
    }
    if r.location == super::VentLocation::Bag && c.bag.is_none() {
        return Err(k.fail(
            "rcs.location",
            "bag",
            "a bag vent needs a bag craft (a [bag] table)",
        ));
    }
    let (op, sea) = (&c.operation, &c.sea);
    k.ensure(
        op.speed_kn.is_finite() && op.speed_kn >= 0.0,
        "operation.speed_kn",
        op.speed_kn,
        "must be zero or positive",
    )?;
    k.ensure(
        op.heading_deg == 0.0,
        "operation.heading_deg",
        op.heading_deg,
        "only head seas (0) are modelled",
    )?;
    k.non_negative("sea.hs", sea.hs)?;
    k.ensure(
        sea.hs <= 30.0,
        "sea.hs",
        sea.hs,
        "must be at most 30 m (no sea is higher)",
    )?;
    k.positive("sea.tp", sea.tp)?;
    k.ensure(
        sea.jonswap_gamma >= 1.0 && sea.jonswap_gamma.is_finite(),
        "sea.jonswap_gamma",
        sea.jonswap_gamma,
        "must be at least 1",
    )?;
    k.ensure(
        (0.0..=100.0).contains(&sea.spreading_s),
        "sea.spreading_s",
        sea.spreading_s,
        "must be 0 (long-crested) … 100 (cos^200, nearly long-crested)",
    )?;
    for (name, pos) in &c.sensors {
        match pos {
            SensorPos::At(x) if name.starts_with("p_") => {
                k.inside(&format!("sensors.{name}"), *x, half)?
            }
            SensorPos::At(x) => k.finite(&format!("sensors.{name}"), *x)?,
            SensorPos::Keyword(s) if s == "bag" && c.bag.is_some() => {}
            SensorPos::Keyword(s) => {
                return Err(k.fail(
                    &format!("sensors.{name}"),
                    s,
                    "expected a position [m] (or \"bag\" on a bag craft)",
                ))
            }
        }
    }
    if c.prefilter.order == 0 {
        return Err(k.fail("prefilter.order", 0, "must be at least 1"));
    }
    k.positive("prefilter.cutoff_hz", c.prefilter.cutoff_hz)?;
    k.positive("prefilter.sample_rate_hz", c.prefilter.sample_rate_hz)?;
    let y = &c.synth;
    k.non_negative("synth.flutter_area_rms.0", y.flutter_area_rms[0])?;
    k.non_negative("synth.flutter_area_rms.1", y.flutter_area_rms[1])?;
    k.positive("synth.flutter_band_hz", y.flutter_band_hz)?;
    k.non_negative("synth.noise_pressure_pa", y.noise_pressure_pa)?;
    k.non_negative("synth.noise_acceleration", y.noise_acceleration)?;
    if !(4..=32).contains(&y.adc_bits) {
        return Err(k.fail("synth.adc_bits", y.adc_bits, "must be 4 to 32"));
    }
    k.positive("synth.range_pressure_mmwc", y.range_pressure_mmwc)?;
    k.positive("synth.range_acceleration", y.range_acceleration)?;
    let ratio = y.internal_rate_hz / c.prefilter.sample_rate_hz;
    if !(y.internal_rate_hz >= 1000.0 && (ratio - ratio.round()).abs() < 1e-9) {
        return Err(k.fail(
            "synth.internal_rate_hz",
            y.internal_rate_hz,
            "must be at least 1000 Hz and a whole multiple of prefilter.sample_rate_hz",
        ));
    }
    let s = &c.solver;
    k.positive("solver.f_min_hz", s.f_min_hz)?;
    if s.f_max_hz.partial_cmp(&s.f_min_hz) != Some(std::cmp::Ordering::Greater) {
        return Err(k.fail("solver.f_max_hz", s.f_max_hz, "must exceed solver.f_min_hz"));
    }
    k.positive("solver.df_hz", s.df_hz)?;
    let points = (s.f_max_hz - s.f_min_hz) / s.df_hz;
    if points > MAX_SOLVER_POINTS as f64 {
        return Err(k.fail(
            "solver.df_hz",
            s.df_hz,
            &format!(
                "gives {points:.0} frequencies between f_min_hz and f_max_hz; at most {MAX_SOLVER_POINTS} (raise df_hz)"
            ),
        ));
    }
    k.positive("solver.df_tolerance", s.df_tolerance)?;
    if !(s.relaxation > 0.0 && s.relaxation <= 1.0) {
        return Err(k.fail("solver.relaxation", s.relaxation, "must be in (0, 1]"));
    }
    if !(1..=MAX_ITERATIONS).contains(&s.max_iterations) {
        return Err(k.fail(
            "solver.max_iterations",
            s.max_iterations,
            &format!("must be 1 to {MAX_ITERATIONS}"),
        ));
    }
    Ok(())
}

/// A fan curve must be a curve (see [`super::fan_curve::FanCurve::from_points`]), cover p0, and
/// agree there with `q0` (0.5 %) and `dq_dp` (2 % of the largest secant slope of the table), so
/// that the frequency-domain model's line is the curve's tangent.
fn check_fan_curve(
    k: &Checker,
    i: usize,
    f: &super::Fan,
    points: &[[f64; 2]],
    p0: f64,
) -> Result<(), CraftError> {
    let key = format!("fans.{i}.curve");
    let curve = super::fan_curve::FanCurve::from_points(points)
        .map_err(|e| k.fail(&key, format!("{} points", points.len()), &e))?;
    let (lo, hi) = curve.range();
    k.ensure(
        lo <= p0 && p0 <= hi,
        &key,
        format!("{lo}…{hi} Pa"),
        &format!("the curve must cover the mean cushion pressure p0 = {p0} Pa"),
    )?;
    let (q, dq) = curve.eval(p0);
    k.ensure(
        (q - f.q0).abs() <= 5e-3 * f.q0,
        &format!("fans.{i}.q0"),
        f.q0,
        &format!("the fan curve gives {q:.6} m³/s at p0 = {p0} Pa; set q0 to that value"),
    )?;
    let scale = points
        .windows(2)
        .map(|w| ((w[1][1] - w[0][1]) / (w[1][0] - w[0][0])).abs())
        .fold(0.0, f64::max);
    k.ensure(
        (dq - f.dq_dp).abs() <= 0.02 * scale.max(1e-12),
        &format!("fans.{i}.dq_dp"),
        f.dq_dp,
        &format!(
            "the fan curve's slope at p0 = {p0} Pa is {dq:.6e} m³/(s Pa); set dq_dp to that value"
        ),
    )
}
