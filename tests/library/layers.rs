//! The import graph of the library: layers that only point down.
//!
//! Reads every file under `src/` (comments stripped), resolves each `crate::…`, `super::…` and
//! `self::…` path (with `use` groups `{a, b::c}` expanded) to the module it names, and checks
//! - no domain module names `app` (the commands) or the binary's `cli`;
//! - the top-level modules form no cycle;
//! - inside each module directory, the sibling files and sub-directories form no cycle (a
//!   parent's `mod.rs` re-exporting its children is not an edge).

use std::collections::{BTreeMap, BTreeSet};
use std::path::{Path, PathBuf};

/// A source file's module path: `src/fit/sea.rs` → `["fit", "sea"]`, `src/fit/mod.rs` →
/// `["fit"]`.
fn module_path(src: &Path, file: &Path) -> Vec<String> {
    let rel = file.strip_prefix(src).unwrap();
    let mut parts: Vec<String> = rel
        .iter()
        .map(|c| c.to_string_lossy().into_owned())
        .collect();
    let last = parts.pop().unwrap();
    let stem = last.trim_end_matches(".rs");
    if stem != "mod" && stem != "lib" {
        parts.push(stem.to_string());
    }
    parts
}

fn rust_files(dir: &Path, out: &mut Vec<PathBuf>) {
    for e in std::fs::read_dir(dir).unwrap() {
        let p = e.unwrap().path();
        if p.is_dir() {
            rust_files(&p, out);
        } else if p.extension().is_some_and(|x| x == "rs") {
            out.push(p);
        }
    }
}

/// The text without `//` comments (line and doc comments), so that doc links are not edges.
fn code(text: &str) -> String {
    text.lines()
        .map(|l| l.split("//").next().unwrap_or(""))
        .collect::<Vec<_>>()
        .join("\n")
}

fn ident_len(s: &str) -> usize {
    s.find(|c: char| !(c.is_ascii_alphanumeric() || c == '_'))
        .unwrap_or(s.len())
}

/// The absolute module paths named from a file whose module path is `here`.
fn named_paths(text: &str, here: &[String]) -> Vec<Vec<String>> {
    let mut found = Vec::new();
    let bytes = text.as_bytes();
    let mut i = 0;
    while i < text.len() {
        let rest = &text[i..];
        let starts_word = i == 0 || {
            let c = bytes[i - 1] as char;
            !(c.is_ascii_alphanumeric() || c == '_' || c == ':')
        };
        let root = ["crate::", "super::", "self::"]
            .into_iter()
            .find(|r| starts_word && rest.starts_with(r));
        let Some(root) = root else {
            i += rest.chars().next().map_or(1, char::len_utf8);
            continue;
        };
        // the module the path starts from
        let mut base: Vec<String> = match root {
            "crate::" => Vec::new(),
            _ => {
                // `self` is the file's own module; `super` its parent
                let mut b = here.to_vec();
                if root == "super::" {
                    b.pop();
                }
                b
            }
        };
        let mut j = i + root.len();
        while text[j..].starts_with("super::") {
            base.pop();
            j += "super::".len();
        }
        found.extend(segments(&text[j..], &base));
        i = j;
    }
    found
}

/// The paths `base::…` spelled at the start of `s` (an identifier chain, or a `{…}` group).
fn segments(s: &str, base: &[String]) -> Vec<Vec<String>> {
    if let Some(inner) = s.strip_prefix('{') {
        // split the group at its top-level commas
        let mut depth = 0;
        let mut items = Vec::new();
        let mut start = 0;
        for (k, c) in inner.char_indices() {
            match c {
                '{' => depth += 1,
                '}' if depth == 0 => {
                    items.push(&inner[start..k]);
                    break;
                }
                '}' => depth -= 1,
                ',' if depth == 0 => {
                    items.push(&inner[start..k]);
                    start = k + 1;
                }
                _ => {}
            }
        }
        return items
            .into_iter()
            .flat_map(|it| segments(it.trim_start(), base))
            .collect();
    }
    let n = ident_len(s);
    if n == 0 {
        return Vec::new();
    }
    let mut p = base.to_vec();
    p.push(s[..n].to_string());
    match s[n..].strip_prefix("::") {
        Some(more) if more.starts_with('{') || ident_len(more) > 0 => {
            let deeper = segments(more, &p);
            if deeper.is_empty() {
                vec![p]
            } else {
                deeper
            }
        }
        _ => vec![p],
    }
}

/// Edges between units: the unit of a module path is its component at `depth`, among the
/// files whose path starts with `prefix`.
type Graph = BTreeMap<String, BTreeSet<String>>;

fn graph(
    files: &[(Vec<String>, bool, String)],
    prefix: &[String],
    units: &BTreeSet<String>,
) -> Graph {
    let depth = prefix.len();
    let mut g = Graph::new();
    for (here, _, text) in files {
        if here.len() <= depth || here[..depth] != *prefix {
            continue;
        }
        let from = &here[depth];
        for p in named_paths(text, here) {
            if p.len() > depth
                && p[..depth] == *prefix
                && units.contains(&p[depth])
                && p[depth] != *from
            {
                g.entry(from.clone()).or_default().insert(p[depth].clone());
            }
        }
    }
    g
}

/// A cycle of `g`, if it has one, as the list of its units.
fn cycle(g: &Graph) -> Option<Vec<String>> {
    fn visit(
        u: &str,
        g: &Graph,
        state: &mut BTreeMap<String, u8>,
        stack: &mut Vec<String>,
    ) -> Option<Vec<String>> {
        state.insert(u.to_string(), 1);
        stack.push(u.to_string());
        for v in g.get(u).into_iter().flatten() {
            match state.get(v.as_str()).copied().unwrap_or(0) {
                1 => {
                    let k = stack.iter().position(|s| s == v).unwrap();
                    let mut c = stack[k..].to_vec();
                    c.push(v.clone());
                    return Some(c);
                }
                0 => {
                    if let Some(c) = visit(v, g, state, stack) {
                        return Some(c);
                    }
                }
                _ => {}
            }
        }
        stack.pop();
        state.insert(u.to_string(), 2);
        None
    }
    let mut state = BTreeMap::new();
    for u in g.keys() {
        if state.get(u.as_str()).copied().unwrap_or(0) == 0 {
            if let Some(c) = visit(u, g, &mut state, &mut Vec::new()) {
                return Some(c);
            }
        }
    }
    None
}

fn library() -> Vec<(Vec<String>, bool, String)> {
    let src = Path::new(env!("CARGO_MANIFEST_DIR")).join("src");
    let mut files = Vec::new();
    rust_files(&src, &mut files);
    files
        .into_iter()
        // the binary's own files are not the library
        .filter(|f| {
            let r = f.strip_prefix(&src).unwrap();
            !(r.starts_with("cli") || r == Path::new("main.rs"))
        })
        .map(|f| {
            let stem = f.file_stem().unwrap().to_string_lossy().into_owned();
            let is_mod = stem == "mod" || stem == "lib";
            let here = module_path(&src, &f);
            (here, is_mod, code(&std::fs::read_to_string(&f).unwrap()))
        })
        .collect()
}

fn units(files: &[(Vec<String>, bool, String)], prefix: &[String]) -> BTreeSet<String> {
    files
        .iter()
        .filter(|(h, _, _)| h.len() > prefix.len() && h[..prefix.len()] == *prefix)
        .map(|(h, _, _)| h[prefix.len()].clone())
        .collect()
}

#[test]
fn the_resolver_reads_groups_and_super() {
    let here = vec!["fit".to_string(), "sea".to_string()];
    let got = named_paths(
        "use super::{problem::craft_of, data::{BinGrid, Measured}};\nlet x = crate::model::Frozen;",
        &here,
    );
    let s: Vec<String> = got.iter().map(|p| p.join("::")).collect();
    assert_eq!(
        s,
        [
            "fit::problem::craft_of",
            "fit::data::BinGrid",
            "fit::data::Measured",
            "model::Frozen"
        ]
    );
    // a cycle is found, a chain is not
    let mut g = Graph::new();
    g.entry("a".into()).or_default().insert("b".into());
    assert_eq!(cycle(&g), None);
    g.entry("b".into()).or_default().insert("a".into());
    assert_eq!(cycle(&g).unwrap().len(), 3);
}

#[test]
fn no_domain_module_names_the_commands() {
    let files = library();
    let top = units(&files, &[]);
    let g = graph(&files, &[], &top);
    let up: Vec<String> = g
        .iter()
        .filter(|(from, _)| from.as_str() != "app")
        .flat_map(|(from, to)| {
            to.iter()
                .filter(|t| *t == "app" || *t == "cli")
                .map(move |t| format!("{from} → {t}"))
        })
        .collect();
    assert!(up.is_empty(), "domain modules naming the commands: {up:?}");
    assert!(
        top.contains("app") && top.contains("model") && top.len() > 10,
        "{top:?}"
    );
}

#[test]
fn the_top_level_modules_form_no_cycle() {
    let files = library();
    let g = graph(&files, &[], &units(&files, &[]));
    // the graph is not empty: the resolver sees the real imports
    assert!(
        g["fit"].contains("model") && g["app"].contains("report"),
        "{g:?}"
    );
    assert_eq!(cycle(&g), None, "a cycle among the top-level modules");
}

#[test]
fn no_module_directory_has_a_cycle_among_its_files() {
    let files = library();
    let dirs: BTreeSet<Vec<String>> = files
        .iter()
        .filter(|(h, is_mod, _)| *is_mod && !h.is_empty())
        .map(|(h, _, _)| h.clone())
        .collect();
    assert!(dirs.len() > 8, "{dirs:?}");
    let mut cycles = Vec::new();
    for d in &dirs {
        let g = graph(&files, d, &units(&files, d));
        if let Some(c) = cycle(&g) {
            cycles.push(format!("{}: {}", d.join("::"), c.join(" → ")));
        }
    }
    assert!(cycles.is_empty(), "{cycles:#?}");
}
