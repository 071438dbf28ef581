//! Numeric craft parameters written in place, for the fit's inner loop. [`super::set_number`]
//! reaches any key through a TOML round trip of the whole craft (about 20 µs on the reference
//! crafts); a fit sets its free parameters at every residual evaluation, so the keys a craft
//! holds as plain numbers are written here through the typed field instead (well under 1 µs,
//! the craft checks included), and only the rest (optional keys, counts) take the round trip.
//! Either way the craft is checked after the change and a refusal names the key and why.

use super::{set_number, Craft, MeanGap};

/// The typed field of `path`, when the craft holds it as a plain number.
fn slot<'a>(c: &'a mut Craft, path: &str) -> Option<&'a mut f64> {
    let (head, rest) = path.split_once('.')?;
    Some(match (head, rest) {
        ("environment", "g") => &mut c.environment.g,
        ("environment", "rho_water") => &mut c.environment.rho_water,
        ("environment", "rho_air_atm") => &mut c.environment.rho_air_atm,
        ("environment", "p_atm") => &mut c.environment.p_atm,
        ("environment", "gamma_air") => &mut c.environment.gamma_air,
        ("cushion", "length") => &mut c.cushion.length,
        ("cushion", "beam") => &mut c.cushion.beam,
        ("cushion", "height") => &mut c.cushion.height,
        ("cushion", "x_centre_from_cg") => &mut c.cushion.x_centre_from_cg,
        ("cushion", "p0") => &mut c.cushion.p0,
        ("cushion", "extra_modal_damping") => &mut c.cushion.extra_modal_damping,
        ("mass", "mass") => &mut c.mass.mass,
        ("mass", "pitch_inertia") => &mut c.mass.pitch_inertia,
        ("sidehulls", "beam") => &mut c.sidehulls.beam,
        ("sidehulls", "draft") => &mut c.sidehulls.draft,
        ("sidehulls", "x_aft") => &mut c.sidehulls.x_aft,
        ("sidehulls", "x_fwd") => &mut c.sidehulls.x_fwd,
        ("sidehulls", "added_mass_coefficient") => &mut c.sidehulls.added_mass_coefficient,
        ("sidehulls", "c55_extra") => &mut c.sidehulls.c55_extra,
        ("seals", rest) => {
            let (end, key) = rest.split_once('.')?;
            let seal = match end {
                "bow" => &mut c.seals.bow,
                "stern" => &mut c.seals.stern,
                _ => return None,
            };
            match key {
                "x" => &mut seal.x,
                "discharge_coefficient" => &mut seal.discharge_coefficient,
                "constant_area" => &mut seal.constant_area,
                _ => return None,
            }
        }
        ("fans", rest) => {
            let (i, key) = rest.split_once('.')?;
            let fan = c.fans.get_mut(i.parse::<usize>().ok()?)?;
            match key {
                "x" => &mut fan.x,
                "q0" => &mut fan.q0,
                "dq_dp" => &mut fan.dq_dp,
                _ => return None,
            }
        }
        ("bag", key) => {
            let b = c.bag.as_mut()?;
            match key {
                "x" => &mut b.x,
                "face_area" => &mut b.face_area,
                "volume" => &mut b.volume,
                "mean_pressure" => &mut b.mean_pressure,
                "dvb_dpb" => &mut b.dvb_dpb,
                "dvb_dpc" => &mut b.dvb_dpc,
                "dvc_dpc" => &mut b.dvc_dpc,
                "dvc_dpb" => &mut b.dvc_dpb,
                "dh_dpc" => &mut b.dh_dpc,
                "dh_dpb" => &mut b.dh_dpb,
                "g_bag_fan" => &mut b.g_bag_fan,
                "g_bag_leak" => &mut b.g_bag_leak,
                "g_cushion_bag" => &mut b.g_cushion_bag,
                "deck_area" => &mut b.deck_area,
                _ => return None,
            }
        }
        ("rcs", "x") => &mut c.rcs.x,
        ("rcs", "bias_area") => &mut c.rcs.bias_area,
        ("rcs", "discharge_coefficient") => &mut c.rcs.discharge_coefficient,
        ("rcs", "gain") => &mut c.rcs.gain,
        ("operation", "speed_kn") => &mut c.operation.speed_kn,
        ("operation", "heading_deg") => &mut c.operation.heading_deg,
        ("sea", "hs") => &mut c.sea.hs,
        ("sea", "tp") => &mut c.sea.tp,
        ("sea", "jonswap_gamma") => &mut c.sea.jonswap_gamma,
        ("sea", "spreading_s") => &mut c.sea.spreading_s,
        _ => return None,
    })
}

/// A seal's mean gap (`seals.bow.mean_gap`): a number, or the keyword `balance` a number
/// replaces.
fn mean_gap<'a>(c: &'a mut Craft, path: &str) -> Option<&'a mut MeanGap> {
    match path {
        "seals.bow.mean_gap" => Some(&mut c.seals.bow.mean_gap),
        "seals.stern.mean_gap" => Some(&mut c.seals.stern.mean_gap),
        _ => None,
    }
}

/// Sets the number at `path` of `craft` to `value` in place, then checks the craft: the same
/// craft, or the same refusal, as [`set_number`] gives.
pub fn set_in_place(craft: &mut Craft, path: &str, value: f64) -> Result<(), String> {
    if let Some(x) = slot(craft, path) {
        *x = value;
    } else if let Some(g) = mean_gap(craft, path) {
        *g = MeanGap::Value(value);
    } else {
        *craft = set_number(craft, path, value)?;
        return Ok(());
    }
    craft
        .check(std::path::Path::new("<craft>"))
        .map_err(|e| e.to_string())
}

/// Whether `path` is written through its typed field (no TOML round trip).
#[cfg(test)]
pub(crate) fn is_typed(craft: &mut Craft, path: &str) -> bool {
    slot(craft, path).is_some() || mean_gap(craft, path).is_some()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::craft::numeric_leaves;

    fn reference(name: &str) -> Craft {
        let p = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("trials/crafts")
            .join(name);
        Craft::load(&p).unwrap()
    }

    /// Every numeric key of both reference crafts, set both ways to a few values: the same
    /// craft, or a refusal both ways with the same message.
    #[test]
    fn in_place_equals_the_round_trip_for_every_key() {
        for name in ["ses35_bag.toml", "ses35_panel.toml"] {
            let craft = reference(name);
            let leaves = numeric_leaves(&toml::Value::try_from(&craft).unwrap());
            let mut typed = 0;
            for (path, v) in &leaves {
                for value in [v * 1.1 + 1e-3, -v - 1.0, 0.0] {
                    let mut a = craft.clone();
                    let got = set_in_place(&mut a, path, value);
                    let want = set_number(&craft, path, value);
                    match (&got, want) {
                        (Ok(()), Ok(b)) => assert_eq!(a, b, "{name} {path} = {value}"),
                        (Err(e), Err(f)) => assert_eq!(e, &f, "{name} {path} = {value}"),
                        (g, w) => panic!("{name} {path} = {value}: {g:?} vs {w:?}"),
                    }
                }
                typed += usize::from(is_typed(&mut craft.clone(), path));
            }
            let untyped: Vec<&str> = leaves
                .iter()
                .map(|(p, _)| p.as_str())
                .filter(|p| !is_typed(&mut craft.clone(), p))
                .collect();
            // what takes the round trip: counts, and the recording chain, solver and synth
            // settings, which no fit frees
            for p in &untyped {
                let settings = ["prefilter.", "sensors.", "solver.", "synth."]
                    .iter()
                    .any(|s| p.starts_with(s));
                assert!(
                    settings || crate::craft::is_integer(&craft, p),
                    "{name}: {p} is a model parameter without a typed field"
                );
            }
            assert!(typed > 35, "{name}: {typed} typed");
        }
    }

    #[test]
    fn unknown_keys_are_refused_as_the_round_trip_refuses_them() {
        let mut c = reference("ses35_bag.toml");
        let e = set_in_place(&mut c, "bag.no_such_key", 1.0).unwrap_err();
        assert!(e.contains("no craft parameter 'bag.no_such_key'"), "{e}");
        let e = set_in_place(&mut c, "fans.7.q0", 1.0).unwrap_err();
        assert!(e.contains("fans.7.q0"), "{e}");
    }
}
