//! The checker behind `tests/architecture.rs`: reads a crate's module tree
//! with `syn`, and computes the module dependency graph, the function lengths
//! and the file lengths as plain data.
//!
//! Everything that needs a span (a line number) is computed inside
//! [`analyze`]: `proc-macro2`'s spans outside a procedural macro refer to a
//! thread-local source map, so the syntax trees never leave that function and
//! the returned [`Analysis`] can be shared between test threads.

use std::collections::{BTreeMap, BTreeSet};

use proc_macro2::{Delimiter, Spacing, TokenStream, TokenTree};
use syn::visit::{self, Visit};
use syn::{Attribute, Item, Meta, Token, UseTree, punctuated::Punctuated};

/// One module: a file module or a non-test inline `mod x { … }`.
#[derive(Debug, Clone)]
pub struct Module {
    /// `crate::api::status` (library) or `main::…` (binary crate root).
    pub name: String,
    /// The file that holds the module's code, relative to the package root.
    pub file: String,
    /// The module that declares it (`None` for a crate root).
    pub parent: Option<usize>,
    /// Child modules by name.
    pub children: BTreeMap<String, usize>,
}

/// A dependency of one module on another, at one place in the source.
#[derive(Debug, Clone, PartialEq, Eq, PartialOrd, Ord)]
pub struct Edge {
    pub from: usize,
    pub to: usize,
    pub file: String,
    pub line: usize,
    /// What the source says there, e.g. `pub use status::Status` or
    /// `path crate::api::dynamic::spawn`.
    pub what: String,
}

/// A function with a body: free function, method, trait default, nested fn.
#[derive(Debug, Clone)]
pub struct Function {
    /// `name`, `Type::name` or `Trait::name`.
    pub name: String,
    pub file: String,
    /// Line of the `fn` keyword.
    pub line: usize,
    /// From the `fn` keyword line to the closing brace line, inclusive.
    pub lines: usize,
}

/// A source file reached from a crate root.
#[derive(Debug, Clone)]
pub struct SourceFile {
    pub path: String,
    /// Number of lines of the whole file (its test modules included).
    pub lines: usize,
}

/// What [`analyze`] read.
#[derive(Debug, Clone, Default)]
pub struct Analysis {
    pub modules: Vec<Module>,
    /// Deduplicated, sorted, no self-edges.
    pub edges: Vec<Edge>,
    pub functions: Vec<Function>,
    pub files: Vec<SourceFile>,
    /// Files of `#[cfg(test)] mod x;` declarations: not read.
    pub test_files: Vec<String>,
}

/// Reads a file by its package-relative path (`src/api/mod.rs`).
pub type Reader<'a> = &'a dyn Fn(&str) -> Option<String>;

/// Reads the crates whose root files are `roots` (`src/lib.rs`, `src/main.rs`),
/// following `mod` declarations (and `#[path]`), skipping `#[cfg(test)]` items.
///
/// The first root's modules are named `crate::…`; any other root's modules
/// are named after the root file's stem (`main::…`). `crate::` paths resolve
/// within their own crate; paths into other crates are not edges.
pub fn analyze(roots: &[&str], read: Reader<'_>) -> Result<Analysis, String> {
    let mut loader = Loader {
        read,
        roots: roots.iter().map(|r| r.to_string()).collect(),
        modules: Vec::new(),
        items: Vec::new(),
        files: Vec::new(),
        functions: Vec::new(),
        test_files: Vec::new(),
    };
    for (i, root) in roots.iter().enumerate() {
        let name = if i == 0 {
            "crate".to_string()
        } else {
            file_stem(root).to_string()
        };
        let ast = loader.parse(root)?;
        loader.load_module(root, name, None, &[], ast.items)?;
    }
    let mut edges = BTreeSet::new();
    for (index, items) in loader.items.iter().enumerate() {
        module_edges(&loader.modules, index, items, &mut edges);
    }
    Ok(Analysis {
        modules: loader.modules,
        edges: edges.into_iter().collect(),
        functions: loader.functions,
        files: loader.files,
        test_files: loader.test_files,
    })
}

struct Loader<'a> {
    read: Reader<'a>,
    roots: Vec<String>,
    modules: Vec<Module>,
    /// Each module's own items: its child modules removed (they are modules
    /// of their own), and its `#[cfg(test)]` items.
    items: Vec<Vec<Item>>,
    files: Vec<SourceFile>,
    functions: Vec<Function>,
    test_files: Vec<String>,
}

impl Loader<'_> {
    /// Parses `path`, measuring its functions and its length on the way.
    fn parse(&mut self, path: &str) -> Result<syn::File, String> {
        let text = (self.read)(path).ok_or_else(|| format!("cannot read {path}"))?;
        let ast = syn::parse_file(&text).map_err(|e| {
            let at = e.span().start();
            format!("{path}:{}:{}: cannot parse: {e}", at.line, at.column + 1)
        })?;
        // A file shared by two crates is measured once.
        if self.files.iter().all(|f| f.path != path) {
            self.functions.extend(file_functions(path, &ast));
            self.files.push(SourceFile {
                path: path.to_string(),
                lines: text.lines().count(),
            });
        }
        Ok(ast)
    }

    /// Registers module `name` whose code is `items` in `file` (nested
    /// `inline` modules deep inside that file), and loads its children.
    fn load_module(
        &mut self,
        file: &str,
        name: String,
        parent: Option<usize>,
        inline: &[String],
        items: Vec<Item>,
    ) -> Result<usize, String> {
        let index = self.modules.len();
        self.modules.push(Module {
            name: name.clone(),
            file: file.to_string(),
            parent,
            children: BTreeMap::new(),
        });
        self.items.push(Vec::new());
        let mut own = Vec::new();
        for item in items {
            if is_test_only(item_attrs(&item)) {
                if let Item::Mod(m) = &item
                    && m.content.is_none()
                {
                    let line = m.ident.span().start().line;
                    let name = m.ident.to_string();
                    if let Ok(path) = self.module_file(file, inline, &name, &m.attrs, line) {
                        self.test_files.push(path);
                    }
                }
                continue;
            }
            let Item::Mod(module) = item else {
                own.push(item);
                continue;
            };
            let child_name = module.ident.to_string();
            let full = format!("{name}::{child_name}");
            let child = match module.content {
                Some((_, child_items)) => {
                    let mut nested = inline.to_vec();
                    nested.push(child_name.clone());
                    self.load_module(file, full, Some(index), &nested, child_items)?
                }
                None => {
                    let line = module.ident.span().start().line;
                    let path = self.module_file(file, inline, &child_name, &module.attrs, line)?;
                    let ast = self.parse(&path)?;
                    self.load_module(&path, full, Some(index), &[], ast.items)?
                }
            };
            self.modules[index].children.insert(child_name, child);
        }
        self.items[index] = own;
        Ok(index)
    }

    /// The file of `mod name;` declared in `file` inside the inline modules
    /// `inline`, by the rules of the Rust reference (including `#[path]`).
    fn module_file(
        &self,
        file: &str,
        inline: &[String],
        name: &str,
        attrs: &[Attribute],
        line: usize,
    ) -> Result<String, String> {
        let dir = parent_dir(file);
        // A "mod-rs" file (crate root or `mod.rs`) owns its directory; any
        // other module file `foo.rs` owns `foo/`.
        let mod_rs = file_stem(file) == "mod" || self.roots.iter().any(|r| r == file);
        let path_attr = attrs.iter().find_map(|attr| match &attr.meta {
            Meta::NameValue(nv) if nv.path.is_ident("path") => match &nv.value {
                syn::Expr::Lit(syn::ExprLit {
                    lit: syn::Lit::Str(s),
                    ..
                }) => Some(s.value()),
                _ => None,
            },
            _ => None,
        });
        let mut base = dir.to_string();
        if !(mod_rs || (path_attr.is_some() && inline.is_empty())) {
            base = join(&base, file_stem(file));
        }
        for segment in inline {
            base = join(&base, segment);
        }
        if let Some(path) = path_attr {
            let candidate = normalize(&join(&base, &path));
            return match (self.read)(&candidate) {
                Some(_) => Ok(candidate),
                None => Err(format!(
                    "{file}:{line}: #[path] file {candidate} of mod {name} not found"
                )),
            };
        }
        let flat = join(&base, &format!("{name}.rs"));
        let nested = join(&join(&base, name), "mod.rs");
        match ((self.read)(&flat).is_some(), (self.read)(&nested).is_some()) {
            (true, false) => Ok(flat),
            (false, true) => Ok(nested),
            (true, true) => Err(format!(
                "{file}:{line}: mod {name}: both {flat} and {nested} exist"
            )),
            (false, false) => Err(format!(
                "{file}:{line}: mod {name}: neither {flat} nor {nested} found"
            )),
        }
    }
}

fn parent_dir(path: &str) -> &str {
    path.rsplit_once('/').map_or("", |(dir, _)| dir)
}

fn file_stem(path: &str) -> &str {
    let name = path.rsplit_once('/').map_or(path, |(_, name)| name);
    name.strip_suffix(".rs").unwrap_or(name)
}

fn join(dir: &str, name: &str) -> String {
    if dir.is_empty() {
        name.to_string()
    } else {
        format!("{dir}/{name}")
    }
}

/// Removes `.` and `dir/..` components.
fn normalize(path: &str) -> String {
    let mut parts: Vec<&str> = Vec::new();
    for part in path.split('/') {
        match part {
            "." | "" => {}
            ".." if parts.last().is_some_and(|p| *p != "..") => {
                parts.pop();
            }
            _ => parts.push(part),
        }
    }
    parts.join("/")
}

fn item_attrs(item: &Item) -> &[Attribute] {
    match item {
        Item::Const(i) => &i.attrs,
        Item::Enum(i) => &i.attrs,
        Item::ExternCrate(i) => &i.attrs,
        Item::Fn(i) => &i.attrs,
        Item::ForeignMod(i) => &i.attrs,
        Item::Impl(i) => &i.attrs,
        Item::Macro(i) => &i.attrs,
        Item::Mod(i) => &i.attrs,
        Item::Static(i) => &i.attrs,
        Item::Struct(i) => &i.attrs,
        Item::Trait(i) => &i.attrs,
        Item::TraitAlias(i) => &i.attrs,
        Item::Type(i) => &i.attrs,
        Item::Union(i) => &i.attrs,
        Item::Use(i) => &i.attrs,
        _ => &[],
    }
}

/// True when an attribute `#[cfg(test)]` (or `#[cfg(all(test, …))]`) makes
/// the item exist only in test builds.
pub fn is_test_only(attrs: &[Attribute]) -> bool {
    attrs.iter().any(|attr| {
        attr.path().is_ident("cfg")
            && attr
                .parse_args::<Meta>()
                .is_ok_and(|meta| implies_test(&meta))
    })
}

fn implies_test(meta: &Meta) -> bool {
    match meta {
        Meta::Path(path) => path.is_ident("test"),
        Meta::List(list) if list.path.is_ident("all") => list
            .parse_args_with(Punctuated::<Meta, Token![,]>::parse_terminated)
            .is_ok_and(|all| all.iter().any(implies_test)),
        _ => false,
    }
}

// ---------------------------------------------------------------------------
// Dependency edges
// ---------------------------------------------------------------------------

/// A path as written: its segments (`crate`, `super`, `self` kept) and the
/// line of each segment.
#[derive(Debug, Clone)]
struct RawPath {
    segments: Vec<String>,
    line: usize,
    /// Leading `::`: an external crate, never an edge.
    global: bool,
}

/// One leaf of a `use` tree, flattened: `use crate::{a::X, b::*}` gives
/// `crate::a::X` and `crate::b::*`.
#[derive(Debug, Clone)]
struct UseLeaf {
    path: RawPath,
    /// The name it binds (`X`, or the rename), `None` for a glob or `_`.
    binds: Option<String>,
    glob: bool,
    public: bool,
}

/// How a path's first segment was resolved.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Root {
    /// `crate`, `self`, `super` or a child module's name.
    Module,
    /// A name bound by a `use` of a whole module.
    Binding,
    /// A child of a module imported with a glob.
    Glob,
}

/// The names a module's `use` items bind to whole modules, and the modules
/// it glob-imports.
#[derive(Default)]
struct Scope {
    bindings: BTreeMap<String, usize>,
    globs: BTreeSet<usize>,
}

/// Resolves `segments` as written in module `from`: the deepest module named
/// by a prefix of the path, how many segments name modules, and how the
/// first segment resolved. `None` when the path does not start in this crate.
fn resolve(
    modules: &[Module],
    from: usize,
    segments: &[String],
    scope: &Scope,
) -> Option<(usize, usize, Root)> {
    let first = segments.first()?;
    let (mut at, mut used, root) = match first.as_str() {
        "crate" => (crate_root(modules, from), 1, Root::Module),
        "self" => (from, 1, Root::Module),
        "super" => (from, 0, Root::Module),
        name => {
            if let Some(&child) = modules[from].children.get(name) {
                (child, 1, Root::Module)
            } else if let Some(&bound) = scope.bindings.get(name) {
                (bound, 1, Root::Binding)
            } else {
                let child = scope
                    .globs
                    .iter()
                    .find_map(|&g| modules[g].children.get(name).copied())?;
                (child, 1, Root::Glob)
            }
        }
    };
    while segments.get(used).is_some_and(|s| s == "super") {
        at = modules[at].parent?;
        used += 1;
    }
    while let Some(&child) = segments.get(used).and_then(|s| modules[at].children.get(s)) {
        at = child;
        used += 1;
    }
    Some((at, used, root))
}

fn crate_root(modules: &[Module], mut at: usize) -> usize {
    while let Some(parent) = modules[at].parent {
        at = parent;
    }
    at
}

/// Adds the edges of module `from` (its own `items`) to `edges`.
///
/// - every `use` leaf (at module level or in a block, `pub use` included)
///   that resolves into this crate gives an edge to the longest module prefix
///   of its path;
/// - every inline path of two or more segments (in code, types, patterns,
///   macro arguments and attribute arguments) rooted at `crate`, `self`,
///   `super`, a child module's name, or a child of a glob-imported module;
/// - an inline path rooted at a name that a `use` binds to a whole module
///   counts only when it goes deeper than that module (the `use` line is
///   already the edge to the module itself).
///
/// Not edges: `mod x;` declarations, visibility restrictions
/// (`pub(in crate::x)`), doc comments and string literals.
fn module_edges(modules: &[Module], from: usize, items: &[Item], edges: &mut BTreeSet<Edge>) {
    let mut collector = Collector::default();
    for item in items {
        collector.visit_item(item);
    }
    let file = &modules[from].file;
    // Bindings first: a `use` may start at a module bound by another `use`.
    let mut scope = Scope::default();
    for _ in 0..3 {
        for leaf in &collector.uses {
            if leaf.path.global {
                continue;
            }
            let Some((to, used, _)) = resolve(modules, from, &leaf.path.segments, &scope) else {
                continue;
            };
            let whole = if leaf.glob {
                used + 1 == leaf.path.segments.len()
            } else {
                used == leaf.path.segments.len()
            };
            if !whole {
                continue;
            }
            if leaf.glob {
                scope.globs.insert(to);
            } else if let Some(name) = &leaf.binds {
                scope.bindings.insert(name.clone(), to);
            }
        }
    }
    for leaf in &collector.uses {
        if leaf.path.global {
            continue;
        }
        if let Some((to, _, _)) = resolve(modules, from, &leaf.path.segments, &scope) {
            let keyword = if leaf.public { "pub use" } else { "use" };
            push_edge(edges, from, to, file, leaf.path.line, || {
                format!("{keyword} {}", leaf.path.segments.join("::"))
            });
        }
    }
    for (path, in_tokens) in &collector.paths {
        if path.global || path.segments.len() < 2 {
            continue;
        }
        let Some((to, used, root)) = resolve(modules, from, &path.segments, &scope) else {
            continue;
        };
        if root == Root::Binding && used < 2 {
            continue;
        }
        let kind = if *in_tokens {
            "path (macro/attribute)"
        } else {
            "path"
        };
        push_edge(edges, from, to, file, path.line, || {
            format!("{kind} {}", path.segments.join("::"))
        });
    }
}

fn push_edge(
    edges: &mut BTreeSet<Edge>,
    from: usize,
    to: usize,
    file: &str,
    line: usize,
    what: impl FnOnce() -> String,
) {
    if from != to {
        edges.insert(Edge {
            from,
            to,
            file: file.to_string(),
            line,
            what: what(),
        });
    }
}

/// Collects the `use` leaves and the paths of a module's items.
#[derive(Default)]
struct Collector {
    uses: Vec<UseLeaf>,
    /// Paths, and whether each was found in macro or attribute tokens.
    paths: Vec<(RawPath, bool)>,
}

impl<'ast> Visit<'ast> for Collector {
    fn visit_item(&mut self, item: &'ast Item) {
        if !is_test_only(item_attrs(item)) {
            visit::visit_item(self, item);
        }
    }

    fn visit_impl_item(&mut self, item: &'ast syn::ImplItem) {
        let attrs = match item {
            syn::ImplItem::Const(i) => &i.attrs,
            syn::ImplItem::Fn(i) => &i.attrs,
            syn::ImplItem::Type(i) => &i.attrs,
            syn::ImplItem::Macro(i) => &i.attrs,
            _ => return visit::visit_impl_item(self, item),
        };
        if !is_test_only(attrs) {
            visit::visit_impl_item(self, item);
        }
    }

    fn visit_item_use(&mut self, item: &'ast syn::ItemUse) {
        let public = !matches!(item.vis, syn::Visibility::Inherited);
        let global = item.leading_colon.is_some();
        flatten_use(&item.tree, &mut Vec::new(), global, public, &mut self.uses);
    }

    fn visit_path(&mut self, path: &'ast syn::Path) {
        if let Some(first) = path.segments.first() {
            self.paths.push((
                RawPath {
                    segments: path.segments.iter().map(|s| s.ident.to_string()).collect(),
                    line: first.ident.span().start().line,
                    global: path.leading_colon.is_some(),
                },
                false,
            ));
        }
        visit::visit_path(self, path);
    }

    fn visit_visibility(&mut self, _: &'ast syn::Visibility) {}

    fn visit_macro(&mut self, mac: &'ast syn::Macro) {
        self.visit_path(&mac.path);
        token_paths(mac.tokens.clone(), &mut self.paths);
    }

    fn visit_attribute(&mut self, attr: &'ast Attribute) {
        // `#[doc = "…"]` and `#[path = "…"]` hold strings: nothing to see.
        if let Meta::List(list) = &attr.meta {
            if !list.path.is_ident("cfg") {
                token_paths(list.tokens.clone(), &mut self.paths);
            }
        } else if let Meta::Path(path) = &attr.meta {
            self.visit_path(path);
        }
    }
}

/// Flattens a `use` tree into its leaves, `prefix` holding the segments
/// above `tree`.
fn flatten_use(
    tree: &UseTree,
    prefix: &mut Vec<String>,
    global: bool,
    public: bool,
    out: &mut Vec<UseLeaf>,
) {
    let leaf = |segments: Vec<String>, line: usize, binds: Option<String>, glob: bool| UseLeaf {
        path: RawPath {
            segments,
            line,
            global,
        },
        binds,
        glob,
        public,
    };
    match tree {
        UseTree::Path(p) => {
            prefix.push(p.ident.to_string());
            flatten_use(&p.tree, prefix, global, public, out);
            prefix.pop();
        }
        UseTree::Name(n) if n.ident == "self" => {
            let line = n.ident.span().start().line;
            out.push(leaf(prefix.clone(), line, prefix.last().cloned(), false));
        }
        UseTree::Name(n) => {
            let mut segments = prefix.clone();
            segments.push(n.ident.to_string());
            let line = n.ident.span().start().line;
            out.push(leaf(segments, line, Some(n.ident.to_string()), false));
        }
        UseTree::Rename(r) => {
            let mut segments = prefix.clone();
            if r.ident != "self" {
                segments.push(r.ident.to_string());
            }
            let line = r.ident.span().start().line;
            let binds = (r.rename != "_").then(|| r.rename.to_string());
            out.push(leaf(segments, line, binds, false));
        }
        UseTree::Glob(g) => {
            let mut segments = prefix.clone();
            segments.push("*".to_string());
            let line = g.star_token.span.start().line;
            out.push(leaf(segments, line, None, true));
        }
        UseTree::Group(g) => {
            for item in &g.items {
                flatten_use(item, prefix, global, public, out);
            }
        }
    }
}

/// Finds `a::b::c` sequences in macro or attribute tokens (which `syn` does
/// not parse), `$crate::…` included.
fn token_paths(tokens: TokenStream, out: &mut Vec<(RawPath, bool)>) {
    let tokens: Vec<TokenTree> = tokens.into_iter().collect();
    let mut i = 0;
    while i < tokens.len() {
        if let TokenTree::Group(group) = &tokens[i] {
            if group.delimiter() != Delimiter::None || !group.stream().is_empty() {
                token_paths(group.stream(), out);
            }
            i += 1;
            continue;
        }
        let TokenTree::Ident(first) = &tokens[i] else {
            i += 1;
            continue;
        };
        // After `::` (a leading `::`, or a path continued after `<…>`): not
        // a path that starts in this crate.
        let global = i >= 2 && is_colon(&tokens[i - 1]) && is_joint_colon(&tokens[i - 2]);
        let mut segments = vec![first.to_string()];
        let mut j = i + 1;
        while j + 2 < tokens.len()
            && is_joint_colon(&tokens[j])
            && is_colon(&tokens[j + 1])
            && matches!(tokens[j + 2], TokenTree::Ident(_))
        {
            segments.push(tokens[j + 2].to_string());
            j += 3;
        }
        if segments.len() > 1 {
            out.push((
                RawPath {
                    segments,
                    line: first.span().start().line,
                    global,
                },
                true,
            ));
        }
        i = j;
    }
}

fn is_colon(token: &TokenTree) -> bool {
    matches!(token, TokenTree::Punct(p) if p.as_char() == ':')
}

fn is_joint_colon(token: &TokenTree) -> bool {
    matches!(token, TokenTree::Punct(p) if p.as_char() == ':' && p.spacing() == Spacing::Joint)
}

// ---------------------------------------------------------------------------
// Function lengths
// ---------------------------------------------------------------------------

/// Every function with a body in `ast` outside `#[cfg(test)]` items.
fn file_functions(path: &str, ast: &syn::File) -> Vec<Function> {
    let mut finder = FnFinder {
        file: path,
        owner: None,
        found: Vec::new(),
    };
    for item in &ast.items {
        finder.visit_item(item);
    }
    finder.found
}

struct FnFinder<'a> {
    file: &'a str,
    /// The `impl` type or trait around the current item.
    owner: Option<String>,
    found: Vec<Function>,
}

impl FnFinder<'_> {
    fn record(&mut self, name: &syn::Ident, fn_token: &Token![fn], block: &syn::Block) {
        let line = fn_token.span.start().line;
        let end = block.brace_token.span.close().end().line;
        let name = match &self.owner {
            Some(owner) => format!("{owner}::{name}"),
            None => name.to_string(),
        };
        self.found.push(Function {
            name,
            file: self.file.to_string(),
            line,
            lines: end + 1 - line,
        });
    }

    fn with_owner(&mut self, owner: Option<String>, body: impl FnOnce(&mut Self)) {
        let outer = std::mem::replace(&mut self.owner, owner);
        body(self);
        self.owner = outer;
    }
}

impl<'ast> Visit<'ast> for FnFinder<'_> {
    fn visit_item(&mut self, item: &'ast Item) {
        if !is_test_only(item_attrs(item)) {
            visit::visit_item(self, item);
        }
    }

    fn visit_item_fn(&mut self, f: &'ast syn::ItemFn) {
        self.record(&f.sig.ident, &f.sig.fn_token, &f.block);
        // A nested fn is not a method of the surrounding impl.
        self.with_owner(None, |this| visit::visit_item_fn(this, f));
    }

    fn visit_item_impl(&mut self, i: &'ast syn::ItemImpl) {
        let owner = match &*i.self_ty {
            syn::Type::Path(p) => p.path.segments.last().map(|s| s.ident.to_string()),
            _ => None,
        };
        self.with_owner(owner, |this| visit::visit_item_impl(this, i));
    }

    fn visit_item_trait(&mut self, t: &'ast syn::ItemTrait) {
        self.with_owner(Some(t.ident.to_string()), |this| {
            visit::visit_item_trait(this, t)
        });
    }

    fn visit_impl_item_fn(&mut self, f: &'ast syn::ImplItemFn) {
        if is_test_only(&f.attrs) {
            return;
        }
        self.record(&f.sig.ident, &f.sig.fn_token, &f.block);
        self.with_owner(None, |this| visit::visit_impl_item_fn(this, f));
    }

    fn visit_trait_item_fn(&mut self, f: &'ast syn::TraitItemFn) {
        if is_test_only(&f.attrs) {
            return;
        }
        if let Some(block) = &f.default {
            self.record(&f.sig.ident, &f.sig.fn_token, block);
        }
        self.with_owner(None, |this| visit::visit_trait_item_fn(this, f));
    }
}

// ---------------------------------------------------------------------------
// Cycles
// ---------------------------------------------------------------------------

/// The strongly connected components of more than one module (Tarjan's
/// algorithm), each sorted by module index, in order of their first module.
pub fn cycles(module_count: usize, edges: &[Edge]) -> Vec<Vec<usize>> {
    let mut next: Vec<BTreeSet<usize>> = vec![BTreeSet::new(); module_count];
    for edge in edges {
        next[edge.from].insert(edge.to);
    }
    let mut tarjan = Tarjan {
        next: &next,
        index: vec![None; module_count],
        low: vec![0; module_count],
        on_stack: vec![false; module_count],
        stack: Vec::new(),
        counter: 0,
        components: Vec::new(),
    };
    for v in 0..module_count {
        if tarjan.index[v].is_none() {
            tarjan.connect(v);
        }
    }
    let mut components: Vec<Vec<usize>> = tarjan
        .components
        .into_iter()
        .filter(|c| c.len() > 1)
        .map(|mut c| {
            c.sort_unstable();
            c
        })
        .collect();
    components.sort();
    components
}

struct Tarjan<'a> {
    next: &'a [BTreeSet<usize>],
    index: Vec<Option<usize>>,
    low: Vec<usize>,
    on_stack: Vec<bool>,
    stack: Vec<usize>,
    counter: usize,
    components: Vec<Vec<usize>>,
}

impl Tarjan<'_> {
    fn connect(&mut self, v: usize) {
        self.index[v] = Some(self.counter);
        self.low[v] = self.counter;
        self.counter += 1;
        self.stack.push(v);
        self.on_stack[v] = true;
        for &w in self.next[v].iter() {
            match self.index[w] {
                None => {
                    self.connect(w);
                    self.low[v] = self.low[v].min(self.low[w]);
                }
                Some(index) if self.on_stack[w] => self.low[v] = self.low[v].min(index),
                Some(_) => {}
            }
        }
        if Some(self.low[v]) == self.index[v] {
            let mut component = Vec::new();
            while let Some(w) = self.stack.pop() {
                self.on_stack[w] = false;
                component.push(w);
                if w == v {
                    break;
                }
            }
            self.components.push(component);
        }
    }
}

/// The edges whose two ends are both in `component`.
pub fn component_edges<'a>(component: &[usize], edges: &'a [Edge]) -> Vec<&'a Edge> {
    edges
        .iter()
        .filter(|e| component.contains(&e.from) && component.contains(&e.to))
        .collect()
}
