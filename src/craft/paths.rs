//! Numeric craft parameters by key path (`bag.dvc_dpc`, `seals.bow.constant_area`,
//! `fans.0.dq_dp`), as the fit names its free parameters.

use super::Craft;

fn walk<'a>(v: &'a mut toml::Value, path: &str) -> Option<&'a mut toml::Value> {
    let mut cur = v;
    for part in path.split('.') {
        cur = match cur {
            toml::Value::Table(t) => t.get_mut(part)?,
            toml::Value::Array(a) => a.get_mut(part.parse::<usize>().ok()?)?,
            _ => return None,
        };
    }
    Some(cur)
}

/// The numeric value at `path`, or `None` if there is no number there.
pub fn get_number(craft: &Craft, path: &str) -> Option<f64> {
    let mut v = toml::Value::try_from(craft).ok()?;
    match walk(&mut v, path)? {
        toml::Value::Float(x) => Some(*x),
        toml::Value::Integer(i) => Some(*i as f64),
        _ => None,
    }
}

/// Whether the value at `path` is a whole-number key (a count such as `cushion.n_modes`), which
/// no fit can vary continuously.
pub fn is_integer(craft: &Craft, path: &str) -> bool {
    toml::Value::try_from(craft)
        .ok()
        .is_some_and(|mut v| matches!(walk(&mut v, path), Some(toml::Value::Integer(_))))
}

/// A copy of `craft` with the number at `path` set to `value`. `Err` names what is wrong: no
/// such key, not a number there, or a value the craft checks reject.
pub fn set_number(craft: &Craft, path: &str, value: f64) -> Result<Craft, String> {
    let mut v = toml::Value::try_from(craft).map_err(|e| e.to_string())?;
    let missing = || format!("no craft parameter '{path}'");
    if walk(&mut v, path).is_none() {
        // An optional key left out of the file (`rcs.tap_x`, `rcs.max_area`): add it to its
        // table; the craft's own schema (unknown keys are refused) decides whether it exists.
        let (parent, leaf) = path.rsplit_once('.').ok_or_else(missing)?;
        let Some(toml::Value::Table(t)) = walk(&mut v, parent) else {
            return Err(missing());
        };
        t.insert(leaf.to_string(), toml::Value::Float(value));
        let out: Craft = v.try_into().map_err(|_| missing())?;
        out.check(std::path::Path::new("<craft>"))
            .map_err(|e| e.to_string())?;
        return Ok(out);
    }
    let slot = walk(&mut v, path).ok_or_else(missing)?;
    match slot {
        toml::Value::Float(_) => *slot = toml::Value::Float(value),
        toml::Value::Integer(_) if value.fract() == 0.0 => {
            *slot = toml::Value::Integer(value as i64)
        }
        toml::Value::String(s) if s == "balance" => *slot = toml::Value::Float(value),
        _ => return Err(format!("craft parameter '{path}' is not a number")),
    }
    let out: Craft = v.try_into().map_err(|e: toml::de::Error| e.to_string())?;
    out.check(std::path::Path::new("<craft>"))
        .map_err(|e| e.to_string())?;
    Ok(out)
}

/// A copy of `craft` with each (key, value) of `changes` set in turn by [`set_number`]; `Err`
/// names the first change that fails and why.
pub fn with_values(craft: &Craft, changes: &[(String, f64)]) -> Result<Craft, String> {
    let mut c = craft.clone();
    for (k, v) in changes {
        c = set_number(&c, k, *v).map_err(|e| format!("{k}={v}: {e}"))?;
    }
    Ok(c)
}

/// Every numeric leaf of a TOML table as (dotted key, value), arrays indexed (`fans.0.q0`).
pub fn numeric_leaves(v: &toml::Value) -> Vec<(String, f64)> {
    fn walk(v: &toml::Value, prefix: &str, out: &mut Vec<(String, f64)>) {
        let key = |k: &str| {
            if prefix.is_empty() {
                k.to_string()
            } else {
                format!("{prefix}.{k}")
            }
        };
        match v {
            toml::Value::Table(t) => t.iter().for_each(|(k, v)| walk(v, &key(k), out)),
            toml::Value::Array(a) => a
                .iter()
                .enumerate()
                .for_each(|(i, v)| walk(v, &key(&i.to_string()), out)),
            toml::Value::Float(x) => out.push((prefix.to_string(), *x)),
            toml::Value::Integer(i) => out.push((prefix.to_string(), *i as f64)),
            _ => {}
        }
    }
    let mut out = Vec::new();
    walk(v, "", &mut out);
    out
}
