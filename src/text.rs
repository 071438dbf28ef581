//! Text that reaches a terminal: what a log or a manifest holds is data, never terminal control.

/// `s` with every control character (terminal escape sequences, line breaks, tabs, DEL, C1)
/// written as a visible escape (`\u{1b}`, `\n`, `\t`), so that an error message stays one line
/// and a hostile cell cannot drive the terminal.
pub fn escape_controls(s: &str) -> String {
    if !s.chars().any(char::is_control) {
        return s.to_string();
    }
    let mut out = String::with_capacity(s.len() + 8);
    for c in s.chars() {
        match c {
            '\n' => out.push_str("\\n"),
            '\r' => out.push_str("\\r"),
            '\t' => out.push_str("\\t"),
            c if c.is_control() => out.push_str(&format!("\\u{{{:x}}}", c as u32)),
            c => out.push(c),
        }
    }
    out
}

/// A TOML parse error of `text` as one readable line: `line N: what` (the message of the
/// parser without its quoted snippet; a list of expected keys stays on the line).
pub fn toml_error(text: &str, e: &toml::de::Error) -> String {
    let msg: Vec<&str> = e
        .message()
        .lines()
        .map(str::trim)
        .filter(|l| !l.is_empty())
        .collect();
    let msg = msg.join(" ");
    match e.span() {
        Some(span) => {
            let line = text[..span.start.min(text.len())].matches('\n').count() + 1;
            format!("line {line}: {msg}")
        }
        None => msg,
    }
}

/// A piece of input quoted in a message: control characters escaped, and cut to 60 characters
/// (with "…") so that one bad cell cannot fill the terminal.
pub fn quote_input(s: &str) -> String {
    const MAX: usize = 60;
    let e = escape_controls(s);
    if e.chars().count() <= MAX {
        e
    } else {
        let cut: String = e.chars().take(MAX).collect();
        format!("{cut}…")
    }
}

/// "a, b, c, d, e and 3 more": at most five names of a list, for a message.
pub fn first_five(names: &[&str]) -> String {
    let mut s = names.iter().take(5).copied().collect::<Vec<_>>().join(", ");
    if names.len() > 5 {
        s.push_str(&format!(" and {} more", names.len() - 5));
    }
    s
}

/// "a, b or c": a list of choices for a message.
pub fn or_list(choices: &[&str]) -> String {
    match choices {
        [] => String::new(),
        [one] => (*one).to_string(),
        [init @ .., last] => format!("{} or {last}", init.join(", ")),
    }
}

/// Parses `text` (trimmed, any case) as one of `names`, (name, value) pairs whose first entry
/// for a value is its canonical name; `Err` lists the canonical names.
pub fn parse_choice<T: Copy + PartialEq>(
    text: &str,
    names: &[(&'static str, T)],
) -> Result<T, String> {
    let t = text.trim().to_ascii_lowercase();
    names
        .iter()
        .find(|(n, _)| *n == t)
        .map(|(_, v)| *v)
        .ok_or_else(|| format!("expected {}, found '{text}'", or_list(&canonical(names))))
}

/// The canonical name of each value of `names` (its first entry), in order.
pub fn canonical<T: PartialEq>(names: &[(&'static str, T)]) -> Vec<&'static str> {
    let mut out: Vec<&'static str> = Vec::new();
    for (i, (n, v)) in names.iter().enumerate() {
        if names[..i].iter().all(|(_, w)| w != v) {
            out.push(n);
        }
    }
    out
}

/// The canonical name of `value` in `names`.
pub fn name_of<T: PartialEq>(value: &T, names: &[(&'static str, T)]) -> &'static str {
    names
        .iter()
        .find(|(_, v)| v == value)
        .map_or("?", |(n, _)| n)
}

/// `FromStr` and `Display` for a choice enum over its name table (`(name, value)` pairs, the
/// first name of each value the one written): parsing is [`parse_choice`], display
/// [`name_of`] (padded like a `str`).
#[macro_export]
macro_rules! choice_names {
    ($ty:ty, $names:expr) => {
        impl std::str::FromStr for $ty {
            type Err = String;
            fn from_str(text: &str) -> Result<$ty, String> {
                $crate::text::parse_choice(text, $names)
            }
        }

        impl std::fmt::Display for $ty {
            fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
                f.pad($crate::text::name_of(self, $names))
            }
        }
    };
}

/// `x` with at most `decimals` decimals, trailing zeros dropped: 0.35, 45, 2.7.
pub fn decimal(x: f64, decimals: usize) -> String {
    let s = format!("{x:.decimals$}");
    if s.contains('.') {
        s.trim_end_matches('0').trim_end_matches('.').to_string()
    } else {
        s
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn toml_errors_are_one_line() {
        #[derive(Debug, serde::Deserialize)]
        #[serde(deny_unknown_fields)]
        #[allow(dead_code)]
        struct T {
            name: String,
            path: String,
        }
        let text = "name = 'a'\npath = 'b'\nx_m = 3\n";
        let e = toml::from_str::<T>(text).unwrap_err();
        let m = toml_error(text, &e);
        assert!(
            m.starts_with("line 3: unknown field `x_m`, expected"),
            "{m}"
        );
        assert!(!m.contains('\n') && !m.contains("x_m = 3"), "{m}");
    }

    #[test]
    fn controls_become_visible() {
        assert_eq!(escape_controls("plain ä"), "plain ä");
        assert_eq!(
            escape_controls("a\u{1b}[31mred\nb\u{9b}"),
            "a\\u{1b}[31mred\\nb\\u{9b}"
        );
    }
}
