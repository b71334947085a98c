//! Architecture rules of issue 12, checked on the real `src/` tree.
//!
//! The tree is read with `syn` from `src/lib.rs` and `src/main.rs`, following
//! `mod` declarations (`#[path]` honoured; `#[cfg(test)]` items, test modules
//! included, are skipped entirely: tests may import freely and may be long).
//!
//! 1. **No module dependency cycle.** A module is a file module or a
//!    non-test inline `mod x { … }`. An edge A → B exists where A's code
//!    names a path into B:
//!    - each leaf of a `use` (or `pub use`) tree rooted at `crate`, `self`,
//!      `super`, a child module, or a name bound to a module by another `use`
//!      of A: `use crate::{a::X, b::{Y, Z}}` gives edges to `crate::a` and
//!      `crate::b`, each resolved to the longest prefix that is a module;
//!    - each inline path of two or more segments rooted the same way, in code,
//!      types, patterns, and in the tokens of macro calls and attributes
//!      (`crate::api::dynamic::spawn(…)`, `super::foo()`, `status::Status`
//!      for a child `status`, `sibling::f()` after `use super::*`); a path
//!      rooted at a `use`-bound module name counts only when it goes deeper
//!      than that module (the `use` is already the edge to the module);
//!    - edges to ancestors and descendants count like any other; the
//!      `mod child;` declaration, visibility restrictions (`pub(in …)`), doc
//!      comments and string literals are not edges.
//!
//!    Every strongly connected component of more than one module is reported
//!    with all its internal edges (file:line and what the source says), so
//!    that one can choose which to cut.
//! 2. **No function longer than [`MAX_FN_LINES`] lines**, counted from the
//!    line of the `fn` keyword to the line of the closing brace, inclusive
//!    (doc comments and attributes above it do not count). Free functions,
//!    methods in impls, trait default methods and nested fns all count.
//! 3. **No file longer than [`MAX_FILE_LINES`] lines.** The *whole* file is
//!    counted, its `#[cfg(test)] mod tests` included: the rule is about what
//!    a newcomer opens and must scroll through, and a long test module is a
//!    sign that it belongs in its own file. Files listed in
//!    [`GENERATED_FILES`] are exempt; each must exist and say `@generated` in
//!    its first lines.
//!
//! The checker itself lives in `tests/architecture/checker.rs`; the
//! `self_tests` module below runs it on small synthetic trees so that it
//! cannot pass by reading nothing.

#[path = "architecture/checker.rs"]
mod checker;

use std::collections::BTreeMap;
use std::fmt::Write as _;
use std::path::Path;
use std::sync::OnceLock;

use checker::{Analysis, analyze, component_edges, cycles};

/// Rule 2.
const MAX_FN_LINES: usize = 100;
/// Rule 3.
const MAX_FILE_LINES: usize = 700;
/// Package-relative paths of generated files, exempt from rule 3. Empty: no
/// generated code exists today.
const GENERATED_FILES: &[&str] = &[];
/// The crate roots. The library's modules are named `crate::…`, the
/// binary's `main::…`.
const ROOTS: &[&str] = &["src/lib.rs", "src/main.rs"];

/// The real tree, read once for all tests.
fn real_tree() -> &'static Analysis {
    static TREE: OnceLock<Analysis> = OnceLock::new();
    TREE.get_or_init(|| {
        let package = Path::new(env!("CARGO_MANIFEST_DIR"));
        let read = |path: &str| std::fs::read_to_string(package.join(path)).ok();
        analyze(ROOTS, &read).unwrap_or_else(|e| panic!("cannot read the source tree: {e}"))
    })
}

/// The module cycles as an actionable list, `None` when there is none.
fn cycle_report(tree: &Analysis) -> Option<String> {
    let components = cycles(tree.modules.len(), &tree.edges);
    if components.is_empty() {
        return None;
    }
    let name = |i: usize| tree.modules[i].name.as_str();
    let mut out = format!(
        "rule 1 (issue 12): the module graph of src/ has {} cycle(s) \
         (strongly connected components). Cut edges until no module can reach \
         itself; each edge is listed with every place that makes it:\n",
        components.len()
    );
    for (n, component) in components.iter().enumerate() {
        let names: Vec<&str> = component.iter().map(|&i| name(i)).collect();
        let edges = component_edges(component, &tree.edges);
        let mut by_pair: BTreeMap<(usize, usize), Vec<_>> = BTreeMap::new();
        for edge in &edges {
            by_pair.entry((edge.from, edge.to)).or_default().push(*edge);
        }
        let _ = writeln!(
            out,
            "\ncycle {} ({} modules, {} edges): {}",
            n + 1,
            component.len(),
            by_pair.len(),
            names.join(", ")
        );
        for ((from, to), sites) in &by_pair {
            let _ = writeln!(out, "  {} -> {}", name(*from), name(*to));
            let mut by_line: BTreeMap<(&str, usize), Vec<&str>> = BTreeMap::new();
            for site in sites {
                by_line
                    .entry((site.file.as_str(), site.line))
                    .or_default()
                    .push(site.what.as_str());
            }
            for ((file, line), whats) in by_line {
                let _ = writeln!(out, "      {file}:{line}  {}", merge_names(&whats));
            }
        }
    }
    Some(out)
}

/// The leaves of one source line, as written: `use a::{X, Y}` for
/// `use a::X` and `use a::Y`; different paths are joined with `; `.
fn merge_names(whats: &[&str]) -> String {
    let split: Vec<_> = whats.iter().map(|w| w.rsplit_once("::")).collect();
    match split.first() {
        Some(Some((prefix, _)))
            if whats.len() > 1 && split.iter().all(|s| s.is_some_and(|(p, _)| p == *prefix)) =>
        {
            let names: Vec<&str> = split.iter().flatten().map(|(_, name)| *name).collect();
            format!("{prefix}::{{{}}}", names.join(", "))
        }
        _ => whats.join("; "),
    }
}

/// The functions longer than `max` lines, `None` when there is none.
fn long_function_report(tree: &Analysis, max: usize) -> Option<String> {
    let mut long: Vec<_> = tree.functions.iter().filter(|f| f.lines > max).collect();
    if long.is_empty() {
        return None;
    }
    long.sort_by(|a, b| (&a.file, a.line).cmp(&(&b.file, b.line)));
    let mut out = format!(
        "rule 2 (issue 12): {} function(s) longer than {max} lines (fn line to \
         closing brace); split them:\n",
        long.len()
    );
    for f in long {
        let _ = writeln!(
            out,
            "  {}:{}  {}  ({} lines)",
            f.file, f.line, f.name, f.lines
        );
    }
    Some(out)
}

/// The files longer than `max` lines, except `generated`; `None` when none.
fn long_file_report(tree: &Analysis, max: usize, generated: &[&str]) -> Option<String> {
    let long: Vec<_> = tree
        .files
        .iter()
        .filter(|f| f.lines > max && !generated.contains(&f.path.as_str()))
        .collect();
    if long.is_empty() {
        return None;
    }
    let mut out = format!(
        "rule 3 (issue 12): {} file(s) longer than {max} lines (whole file, \
         test modules included); split them:\n",
        long.len()
    );
    for f in long {
        let _ = writeln!(out, "  {}  ({} lines)", f.path, f.lines);
    }
    Some(out)
}

#[test]
fn module_graph_has_no_cycle() {
    if let Some(report) = cycle_report(real_tree()) {
        panic!("{report}");
    }
}

#[test]
fn no_function_is_longer_than_100_lines() {
    if let Some(report) = long_function_report(real_tree(), MAX_FN_LINES) {
        panic!("{report}");
    }
}

#[test]
fn no_file_is_longer_than_700_lines() {
    if let Some(report) = long_file_report(real_tree(), MAX_FILE_LINES, GENERATED_FILES) {
        panic!("{report}");
    }
}

/// The checks above would pass on an empty read: make sure they read the tree.
#[test]
fn the_real_tree_is_read() {
    let tree = real_tree();
    let library = tree
        .modules
        .iter()
        .filter(|m| m.name == "crate" || m.name.starts_with("crate::"))
        .count();
    eprintln!(
        "read {} modules ({library} in the library), {} files, {} edges, {} functions",
        tree.modules.len(),
        tree.files.len(),
        tree.edges.len(),
        tree.functions.len()
    );
    assert!(library > 50, "only {library} library modules read");
    assert!(
        tree.modules.iter().any(|m| m.name == "main"),
        "src/main.rs not read"
    );
    assert!(
        tree.files.len() > 50,
        "only {} files read",
        tree.files.len()
    );
    assert!(
        tree.edges.len() > 100,
        "only {} edges found",
        tree.edges.len()
    );
    assert!(
        tree.functions.len() > 500,
        "only {} functions found",
        tree.functions.len()
    );
    // Every file under src/ is some module's file: none escaped the walk.
    let read: Vec<&str> = tree.files.iter().map(|f| f.path.as_str()).collect();
    let mut missing = Vec::new();
    let mut pending = vec![Path::new(env!("CARGO_MANIFEST_DIR")).join("src")];
    while let Some(dir) = pending.pop() {
        for entry in std::fs::read_dir(&dir).expect("src/ readable") {
            let path = entry.expect("src/ entry").path();
            if path.is_dir() {
                pending.push(path);
            } else if path.extension().is_some_and(|e| e == "rs") {
                let relative = path
                    .strip_prefix(env!("CARGO_MANIFEST_DIR"))
                    .expect("under the package")
                    .to_string_lossy()
                    .replace('\\', "/");
                if !read.contains(&relative.as_str()) {
                    missing.push(relative);
                }
            }
        }
    }
    // A file only a `#[cfg(test)] mod x;` declares is legitimately skipped.
    missing.retain(|path| !tree.test_files.contains(path));
    assert!(
        missing.is_empty(),
        "files under src/ that no `mod` declaration reaches: {missing:?}"
    );
}

#[test]
fn generated_files_are_marked() {
    let package = Path::new(env!("CARGO_MANIFEST_DIR"));
    for path in GENERATED_FILES {
        let text = std::fs::read_to_string(package.join(path))
            .unwrap_or_else(|e| panic!("GENERATED_FILES lists {path}, unreadable: {e}"));
        assert!(
            text.lines().take(5).any(|l| l.contains("@generated")),
            "GENERATED_FILES lists {path}, but its first lines do not say @generated"
        );
    }
}

/// The checker on small synthetic trees.
mod self_tests {
    use super::*;

    /// Analyses the in-memory tree `files` (path, text) rooted at `src/lib.rs`.
    fn tree(files: &[(&str, &str)]) -> Analysis {
        let files: BTreeMap<String, String> = files
            .iter()
            .map(|(p, t)| (p.to_string(), t.to_string()))
            .collect();
        let read = |path: &str| files.get(path).cloned();
        analyze(&["src/lib.rs"], &read).expect("synthetic tree reads")
    }

    /// The edges as `from -> to @ line`.
    fn edges(tree: &Analysis) -> Vec<String> {
        tree.edges
            .iter()
            .map(|e| {
                let (from, to) = (&tree.modules[e.from].name, &tree.modules[e.to].name);
                format!("{from} -> {to} @ {}:{}", e.file, e.line)
            })
            .collect()
    }

    fn cycle_names(tree: &Analysis) -> Vec<Vec<String>> {
        cycles(tree.modules.len(), &tree.edges)
            .into_iter()
            .map(|c| {
                c.into_iter()
                    .map(|i| tree.modules[i].name.clone())
                    .collect()
            })
            .collect()
    }

    /// A function of exactly `lines` lines (fn line to closing brace).
    fn function_of(lines: usize) -> String {
        let mut text = String::from("/// Doc lines do not count.\n#[inline]\nfn f() {\n");
        for _ in 0..lines - 2 {
            text.push_str("    let _ = 0;\n");
        }
        text.push_str("}\n");
        text
    }

    #[test]
    fn two_module_cycle_is_found_with_its_edges() {
        let t = tree(&[
            ("src/lib.rs", "mod a;\nmod b;\nmod c;\n"),
            ("src/a.rs", "use crate::b::B;\npub struct A;\n"),
            (
                "src/b.rs",
                "pub struct B;\n\npub fn f() -> crate::a::A {\n    crate::c::g();\n    crate::a::A\n}\n",
            ),
            ("src/c.rs", "pub fn g() {}\n"),
        ]);
        assert_eq!(cycle_names(&t), [["crate::a", "crate::b"]]);
        assert_eq!(
            edges(&t),
            [
                "crate::a -> crate::b @ src/a.rs:1",
                "crate::b -> crate::a @ src/b.rs:3",
                "crate::b -> crate::a @ src/b.rs:5",
                "crate::b -> crate::c @ src/b.rs:4",
            ]
        );
        let report = cycle_report(&t).expect("a cycle is reported");
        assert!(report.contains("src/a.rs:1  use crate::b::B"), "{report}");
        assert!(report.contains("src/b.rs:5  path crate::a::A"), "{report}");
        assert!(report.contains("crate::b -> crate::a\n"), "{report}");
        assert!(!report.contains("crate::c"), "{report}");
    }

    #[test]
    fn grouped_use_tree_resolves_to_the_longest_module_prefix() {
        let t = tree(&[
            ("src/lib.rs", "mod a;\nmod b;\nmod c;\n"),
            (
                "src/a.rs",
                "use crate::{\n    b::{inner::X, Y},\n    c::*,\n};\nuse std::fmt;\n",
            ),
            (
                "src/b.rs",
                "pub mod inner {\n    pub struct X;\n}\npub struct Y;\n",
            ),
            ("src/c.rs", "pub struct Z;\n"),
        ]);
        assert_eq!(
            edges(&t),
            [
                "crate::a -> crate::b @ src/a.rs:2",
                "crate::a -> crate::b::inner @ src/a.rs:2",
                "crate::a -> crate::c @ src/a.rs:3",
            ]
        );
        assert!(cycle_names(&t).is_empty());
    }

    #[test]
    fn cfg_test_modules_and_their_imports_are_ignored() {
        let long_test = function_of(150).replace("fn f", "fn long_test");
        let b = format!(
            "pub struct B;\n#[cfg(test)]\nmod tests {{\n    use crate::a::*;\n{long_test}}}\n\
             #[cfg(test)]\nuse crate::a::A;\n#[cfg(all(test, unix))]\nmod more;\n"
        );
        let t = tree(&[
            ("src/lib.rs", "mod a;\nmod b;\n"),
            ("src/a.rs", "use crate::b::B;\npub struct A;\n"),
            ("src/b.rs", &b),
        ]);
        assert_eq!(edges(&t), ["crate::a -> crate::b @ src/a.rs:1"]);
        assert!(cycle_names(&t).is_empty());
        assert!(t.modules.iter().all(|m| !m.name.contains("tests")));
        assert!(t.functions.is_empty(), "{:?}", t.functions);
    }

    #[test]
    fn function_of_101_lines_is_caught_and_100_is_not() {
        let t = tree(&[("src/lib.rs", &function_of(100))]);
        assert_eq!(t.functions.len(), 1);
        assert_eq!((t.functions[0].line, t.functions[0].lines), (3, 100));
        assert!(long_function_report(&t, MAX_FN_LINES).is_none());

        let method = format!(
            "struct S;\nimpl S {{\n{}}}\n",
            function_of(101).replace("fn f", "fn m")
        );
        let t = tree(&[("src/lib.rs", &method)]);
        let report = long_function_report(&t, MAX_FN_LINES).expect("101 lines is too long");
        assert!(
            report.contains("src/lib.rs:5  S::m  (101 lines)"),
            "{report}"
        );
    }

    #[test]
    fn nested_and_trait_functions_are_measured() {
        let source = "trait T {\n    fn d(&self) {\n        fn inner() {\n        }\n    }\n    fn decl(&self);\n}\n";
        let t = tree(&[("src/lib.rs", source)]);
        let found: Vec<_> = t
            .functions
            .iter()
            .map(|f| (f.name.as_str(), f.line, f.lines))
            .collect();
        assert_eq!(found, [("T::d", 2, 4), ("inner", 3, 2)]);
    }

    #[test]
    fn parent_and_child_using_each_other_is_a_cycle() {
        let t = tree(&[
            ("src/lib.rs", "pub mod api;\n"),
            (
                "src/api/mod.rs",
                "mod status;\nmod tokens;\npub use status::Status;\npub struct Problem;\npub struct Other;\n",
            ),
            (
                "src/api/status.rs",
                "use super::{Other, Problem};\npub struct Status;\n",
            ),
            // Declared but unused by its parent: no cycle.
            ("src/api/tokens.rs", "use super::Problem;\n"),
        ]);
        assert_eq!(cycle_names(&t), [["crate::api", "crate::api::status"]]);
        let report = cycle_report(&t).expect("cycle");
        assert!(
            report.contains("src/api/mod.rs:3  pub use status::Status"),
            "{report}"
        );
        assert!(
            report.contains("src/api/status.rs:1  use super::{Other, Problem}"),
            "{report}"
        );
    }

    #[test]
    fn paths_in_macros_aliases_and_globs_are_edges() {
        let t = tree(&[
            ("src/lib.rs", "mod a;\nmod b;\nmod c;\n"),
            (
                "src/a.rs",
                "use crate::b;\nuse super::*;\nfn f() {\n    println!(\"{}\", crate::c::g());\n    b::inner::h();\n    b::k();\n    c::g();\n}\n",
            ),
            (
                "src/b.rs",
                "pub mod inner {\n    pub fn h() {}\n}\npub fn k() {}\n",
            ),
            ("src/c.rs", "pub fn g() -> u8 {\n    0\n}\n"),
        ]);
        assert_eq!(
            edges(&t),
            [
                "crate::a -> crate @ src/a.rs:2",
                "crate::a -> crate::b @ src/a.rs:1",
                "crate::a -> crate::b::inner @ src/a.rs:5",
                "crate::a -> crate::c @ src/a.rs:4",
                "crate::a -> crate::c @ src/a.rs:7",
            ]
        );
    }

    #[test]
    fn path_attribute_and_nested_files_are_followed() {
        let t = tree(&[
            (
                "src/lib.rs",
                "mod x;\n#[path = \"other/y_impl.rs\"]\nmod y;\n",
            ),
            ("src/x.rs", "mod deep {\n    mod z;\n}\n"),
            ("src/x/deep/z.rs", "use crate::y::Y;\n"),
            ("src/other/y_impl.rs", "pub struct Y;\n"),
        ]);
        let names: Vec<_> = t.modules.iter().map(|m| m.name.as_str()).collect();
        assert_eq!(
            names,
            [
                "crate",
                "crate::x",
                "crate::x::deep",
                "crate::x::deep::z",
                "crate::y"
            ]
        );
        assert_eq!(
            edges(&t),
            ["crate::x::deep::z -> crate::y @ src/x/deep/z.rs:1"]
        );
    }

    #[test]
    fn long_files_are_reported_unless_generated() {
        let long = "// line\n".repeat(701);
        let t = tree(&[
            ("src/lib.rs", "mod big;\nmod ok;\n"),
            ("src/big.rs", &long),
            ("src/ok.rs", &"// line\n".repeat(700)),
        ]);
        let report = long_file_report(&t, MAX_FILE_LINES, &[]).expect("701 lines is too long");
        assert!(report.contains("src/big.rs  (701 lines)"), "{report}");
        assert!(!report.contains("src/ok.rs"), "{report}");
        assert!(long_file_report(&t, MAX_FILE_LINES, &["src/big.rs"]).is_none());
    }
}
