//! NI scaling of TDMS channels: the `NI_Scale[i]_…` properties LabVIEW and DAQmx write when a
//! channel's raw values are stored unscaled.
//!
//! A channel (or its group, or the file) lists scales `0..NI_Number_Of_Scales`; each has a type
//! and an input source, the index of the scale whose output it takes, or raw data when there is
//! none. The channel's values are the last scale's output. cobble applies Linear
//! (`y = slope·x + intercept`) and Polynomial (`y = Σ cⱼ xʲ`) scales and refuses the others.
//!
//! Every index, count and source is a claim of the file: the chain is followed over the scales
//! the properties hold, each at most once, so a count of 10¹⁸ or a scale that is its own input
//! is an error at once, not a loop.

use std::collections::{BTreeMap, HashMap};
use std::path::Path;

use super::segments::Object;
use super::types::Prop;
use crate::ingest::error::IngestError;

/// NI's "raw data" input source.
const RAW_SOURCE: f64 = 4_294_967_295.0;

/// A scale applied to raw values.
#[derive(Debug, Clone)]
pub(super) enum Scale {
    Linear { slope: f64, intercept: f64 },
    Polynomial(Vec<f64>),
}

impl Scale {
    /// The scale's output for input `x`.
    pub(super) fn apply(&self, x: f64) -> f64 {
        match self {
            Scale::Linear { slope, intercept } => slope * x + intercept,
            Scale::Polynomial(c) => c.iter().rev().fold(0.0, |acc, &a| acc * x + a),
        }
    }
}

/// A property value as a whole number in `0..=max`, if it is one.
fn index_of(p: &Prop, max: u64) -> Option<u64> {
    let x = p.num()?;
    (x.is_finite() && x >= 0.0 && x.fract() == 0.0 && x <= max as f64).then_some(x as u64)
}

/// The NI scaling of a channel from the first of `levels` (the channel, its group, the file)
/// that has scale properties: the scales from the raw value to the last one, in the order to
/// apply them; empty when there are none or `NI_Scaling_Status` says the values are scaled.
pub(super) fn scaling(
    path: &Path,
    channel: &str,
    levels: &[&Object],
) -> Result<Vec<Scale>, IngestError> {
    let Some(obj) = levels.iter().find(|o| {
        o.props
            .iter()
            .any(|(k, _)| k.starts_with("NI_Scale[") || k == "NI_Number_Of_Scales")
    }) else {
        return Ok(Vec::new());
    };
    let bad = |detail: String| IngestError::BadMetadata {
        path: path.to_path_buf(),
        key: format!("{channel}: NI scaling"),
        value: String::new(),
        expected: detail,
    };
    if obj
        .prop("NI_Scaling_Status")
        .is_some_and(|s| s.text().eq_ignore_ascii_case("scaled"))
    {
        return Ok(Vec::new());
    }
    // the scale properties by index, each index parsed once
    let mut scales: BTreeMap<u64, HashMap<&str, &Prop>> = BTreeMap::new();
    for (k, v) in &obj.props {
        let Some(rest) = k.strip_prefix("NI_Scale[") else {
            continue;
        };
        let (i, key) = rest
            .split_once("]_")
            .and_then(|(i, key)| Some((i.parse::<u64>().ok()?, key)))
            .ok_or_else(|| {
                bad(format!(
                    "a property NI_Scale[index]_name, found '{}'",
                    crate::text::quote_input(k)
                ))
            })?;
        scales.entry(i).or_default().insert(key, v);
    }
    let present = scales.len() as u64;
    let count = match obj.prop("NI_Number_Of_Scales") {
        Some(p) => index_of(p, present).ok_or_else(|| {
            bad(format!(
                "NI_Number_Of_Scales a whole number of scales, at most the {present} the properties describe; found {}",
                crate::text::quote_input(&p.text())
            ))
        })?,
        None => match scales.keys().next_back() {
            // the highest index + 1, when the indices are 0..n
            Some(&last) if last < present => last + 1,
            Some(&last) => {
                return Err(bad(format!(
                    "scales numbered 0 to {}, found NI_Scale[{last}] among {present} without NI_Number_Of_Scales",
                    present.saturating_sub(1)
                )))
            }
            None => 0,
        },
    };
    if count == 0 {
        return Ok(Vec::new());
    }
    if let Some(&i) = scales.keys().find(|&&i| i >= count) {
        return Err(bad(format!(
            "scale indices below NI_Number_Of_Scales = {count}, found NI_Scale[{i}]"
        )));
    }
    let mut chain = Vec::new();
    let mut visited = vec![false; count as usize];
    let mut i = count - 1;
    loop {
        if std::mem::replace(&mut visited[i as usize], true) {
            return Err(bad(format!(
                "NI scales whose input sources end in raw data; NI_Scale[{i}] is reached twice (a loop)"
            )));
        }
        let props = scales.get(&i);
        let get = |key: &str| props.and_then(|p| p.get(key).copied());
        let kind = get("Scale_Type").map(Prop::text).ok_or_else(|| {
            bad(format!(
                "NI_Scale[{i}]_Scale_Type (a DAQmx scaler without its properties is unsupported)"
            ))
        })?;
        let num = |key: &str| {
            get(key)
                .and_then(Prop::num)
                .filter(|x| x.is_finite())
                .ok_or_else(|| {
                    bad(format!(
                        "a finite number in NI_Scale[{i}]_{key} for the {} scale",
                        crate::text::quote_input(&kind)
                    ))
                })
        };
        let (scale, source_key) = match kind.as_str() {
            "Linear" => (
                Scale::Linear {
                    slope: num("Linear_Slope")?,
                    intercept: num("Linear_Y_Intercept")?,
                },
                "Linear_Input_Source",
            ),
            "Polynomial" => {
                let size_key = "Polynomial_Coefficients_Size";
                let held = props.map_or(0, |p| p.len()) as u64;
                let n = get(size_key)
                    .and_then(|p| index_of(p, held))
                    .filter(|&n| n >= 1)
                    .ok_or_else(|| {
                        bad(format!(
                            "NI_Scale[{i}]_{size_key} a whole number from 1 to the coefficients given"
                        ))
                    })?;
                let c = (0..n)
                    .map(|j| num(&format!("Polynomial_Coefficients[{j}]")))
                    .collect::<Result<Vec<_>, _>>()?;
                (Scale::Polynomial(c), "Polynomial_Input_Source")
            }
            other => {
                return Err(bad(format!(
                    "scale type Linear or Polynomial, found '{}' in NI_Scale[{i}]; export the channel scaled",
                    crate::text::quote_input(other)
                )))
            }
        };
        chain.push(scale);
        match get(source_key) {
            Some(p) if p.num() == Some(RAW_SOURCE) => break,
            Some(p) => {
                i = index_of(p, count - 1).ok_or_else(|| {
                    bad(format!(
                        "NI_Scale[{i}]_{source_key} a scale index below {count} or {RAW_SOURCE} (raw data), found {}",
                        crate::text::quote_input(&p.text())
                    ))
                })?
            }
            None => break,
        }
    }
    chain.reverse();
    Ok(chain)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn object(props: &[(&str, Prop)]) -> Object {
        let mut o = Object::default();
        for (k, v) in props {
            o.set(k.to_string(), v.clone());
        }
        o
    }

    fn linear(i: u32, source: f64) -> Vec<(String, Prop)> {
        vec![
            (
                format!("NI_Scale[{i}]_Scale_Type"),
                Prop::Text("Linear".into()),
            ),
            (format!("NI_Scale[{i}]_Linear_Slope"), Prop::Num(2.0)),
            (format!("NI_Scale[{i}]_Linear_Y_Intercept"), Prop::Num(1.0)),
            (
                format!("NI_Scale[{i}]_Linear_Input_Source"),
                Prop::Num(source),
            ),
        ]
    }

    #[test]
    fn scales_chain_in_order() {
        let mut o = object(&[
            ("NI_Number_Of_Scales", Prop::Num(2.0)),
            ("NI_Scale[1]_Scale_Type", Prop::Text("Polynomial".into())),
            ("NI_Scale[1]_Polynomial_Coefficients_Size", Prop::Num(3.0)),
            ("NI_Scale[1]_Polynomial_Coefficients[0]", Prop::Num(0.5)),
            ("NI_Scale[1]_Polynomial_Coefficients[1]", Prop::Num(0.0)),
            ("NI_Scale[1]_Polynomial_Coefficients[2]", Prop::Num(1.0)),
            ("NI_Scale[1]_Polynomial_Input_Source", Prop::Num(0.0)),
        ]);
        for (k, v) in linear(0, RAW_SOURCE) {
            o.set(k, v);
        }
        let chain = scaling(Path::new("x.tdms"), "c", &[&o]).unwrap();
        // raw 3 -> linear 7 -> 0.5 + 49
        let y = chain.iter().fold(3.0, |x, s| s.apply(x));
        assert_eq!(y, 49.5);
        o.set("NI_Scaling_Status".into(), Prop::Text("scaled".into()));
        assert!(scaling(Path::new("x.tdms"), "c", &[&o]).unwrap().is_empty());
    }

    #[test]
    fn claimed_counts_loops_and_huge_indices_are_errors() {
        let fails = |o: &Object, needle: &str| {
            let e = scaling(Path::new("x.tdms"), "c", &[o])
                .unwrap_err()
                .to_string();
            assert!(e.contains(needle), "{e}");
        };
        let mut own_input = object(&[("NI_Number_Of_Scales", Prop::Num(1.0))]);
        for (k, v) in linear(0, 0.0) {
            own_input.set(k, v);
        }
        fails(&own_input, "a loop");
        let mut huge = own_input.clone();
        huge.set("NI_Number_Of_Scales".into(), Prop::Num(1e18));
        fails(&huge, "at most the 1 the properties describe");
        let lone = object(&[(
            "NI_Scale[18446744073709551615]_Scale_Type",
            Prop::Text("Linear".into()),
        )]);
        fails(&lone, "NI_Scale[18446744073709551615]");
        let mut beyond = object(&[("NI_Number_Of_Scales", Prop::Num(1.0))]);
        for (k, v) in linear(0, RAW_SOURCE).into_iter().chain(linear(3, 0.0)) {
            beyond.set(k, v);
        }
        fails(&beyond, "found NI_Scale[3]");
    }
}
