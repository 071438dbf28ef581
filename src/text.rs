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

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn controls_become_visible() {
        assert_eq!(escape_controls("plain ä"), "plain ä");
        assert_eq!(
            escape_controls("a\u{1b}[31mred\nb\u{9b}"),
            "a\\u{1b}[31mred\\nb\\u{9b}"
        );
    }
}
