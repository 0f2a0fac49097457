//! House rules, checked on the sources themselves (parsed with `syn`, not grepped):
//! * no two Rust files import each other (a `use` or an inline `crate::`/`super::`/child-module path
//!   from A into B and from B into A), in any crate of the workspace. A module's `pub use` of its own
//!   descendants is its table of contents and not counted: a parent that only declares and
//!   re-exports its children may be used by them; a parent whose code calls a child may not;
//! * no function in the survey crate or the bench is longer than [`MAX_FN_LINES`] lines, except one
//!   marked as a data table by a `// house: data table` line right above it.
//!
//! Python's import cycles are checked in `tests/test_house.py`.

use std::collections::{BTreeMap, BTreeSet};
use std::path::{Path, PathBuf};

use syn::spanned::Spanned;
use syn::visit::Visit;

/// "About 80 lines": a function longer than this is doing more than one thing.
const MAX_FN_LINES: usize = 80;

/// Directories (from the repository root) whose functions must stay short.
const SHORT_FN_ROOTS: &[&str] = &["orchestrator/survey", "orchestrator/benches"];

const DATA_TABLE_MARK: &str = "// house: data table";

fn repo_root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .parent()
        .expect("xtask sits in the repository root")
        .to_path_buf()
}

/// Every directory under `dir` (itself included) that can hold sources: build output, hidden
/// directories and fuzz corpora are skipped.
fn source_dirs(dir: &Path, out: &mut Vec<PathBuf>) {
    out.push(dir.to_path_buf());
    let Ok(entries) = std::fs::read_dir(dir) else {
        return;
    };
    for e in entries.flatten() {
        let name = e.file_name();
        let name = name.to_string_lossy();
        if e.path().is_dir() && name != "target" && !name.starts_with('.') && name != "corpus" {
            source_dirs(&e.path(), out);
        }
    }
}

fn rust_files(dir: &Path, out: &mut Vec<PathBuf>) {
    let mut dirs = Vec::new();
    source_dirs(dir, &mut dirs);
    for d in dirs {
        let Ok(entries) = std::fs::read_dir(&d) else {
            continue;
        };
        out.extend(
            entries
                .flatten()
                .map(|e| e.path())
                .filter(|p| p.is_file() && p.extension().is_some_and(|x| x == "rs")),
        );
    }
}

fn parse(path: &Path) -> syn::File {
    let text = std::fs::read_to_string(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    syn::parse_file(&text).unwrap_or_else(|e| panic!("{}: {e}", path.display()))
}

// ---- import cycles ----

/// One crate: module path (e.g. ["survey", "report"]) -> the file that holds it.
struct Crate {
    modules: BTreeMap<Vec<String>, PathBuf>,
}

/// The crates of the workspace: every directory with a Cargo.toml and a src/ (plus bench/test/example
/// roots, each its own crate root), roots lib.rs, main.rs and the files directly in tests/, benches/,
/// examples/ (and their `name/main.rs`).
fn crate_roots(root: &Path) -> Vec<PathBuf> {
    let mut dirs = Vec::new();
    source_dirs(root, &mut dirs);
    let mut roots = Vec::new();
    for dir in dirs.into_iter().filter(|d| d.join("Cargo.toml").is_file()) {
        for f in ["src/lib.rs", "src/main.rs"] {
            if dir.join(f).is_file() {
                roots.push(dir.join(f));
            }
        }
        if let Ok(bins) = std::fs::read_dir(dir.join("src/bin")) {
            for b in bins.flatten() {
                if b.path().extension().is_some_and(|e| e == "rs") {
                    roots.push(b.path());
                }
            }
        }
        for sub in ["tests", "benches", "examples", "fuzz_targets"] {
            let Ok(entries) = std::fs::read_dir(dir.join(sub)) else {
                continue;
            };
            for e in entries.flatten() {
                let p = e.path();
                if p.extension().is_some_and(|x| x == "rs") {
                    roots.push(p);
                } else if p.join("main.rs").is_file() {
                    roots.push(p.join("main.rs"));
                }
            }
        }
    }
    roots
}

/// Walks `mod x;` declarations from a crate root, mapping each module path to its file.
fn load_crate(root_file: &Path) -> Crate {
    let mut modules = BTreeMap::new();
    let dir = root_file
        .parent()
        .expect("a root file has a directory")
        .to_path_buf();
    load_module(root_file, &dir, Vec::new(), &mut modules);
    Crate { modules }
}

/// `dir` is where this module's children live (for `foo.rs` that is `foo/`, for `mod.rs`/root the same dir).
fn load_module(
    file: &Path,
    dir: &Path,
    path: Vec<String>,
    modules: &mut BTreeMap<Vec<String>, PathBuf>,
) {
    modules.insert(path.clone(), file.to_path_buf());
    let ast = parse(file);
    load_items(&ast.items, file, dir, &path, modules);
}

fn load_items(
    items: &[syn::Item],
    file: &Path,
    dir: &Path,
    path: &[String],
    modules: &mut BTreeMap<Vec<String>, PathBuf>,
) {
    for item in items {
        let syn::Item::Mod(m) = item else { continue };
        let mut child = path.to_vec();
        child.push(m.ident.to_string());
        if let Some((_, inner)) = &m.content {
            // An inline module lives in this file; its own `mod x;` children sit in dir/name/.
            modules.insert(child.clone(), file.to_path_buf());
            load_items(inner, file, &dir.join(m.ident.to_string()), &child, modules);
            continue;
        }
        let explicit = m.attrs.iter().find_map(|a| {
            let syn::Meta::NameValue(nv) = &a.meta else {
                return None;
            };
            if !nv.path.is_ident("path") {
                return None;
            }
            let syn::Expr::Lit(syn::ExprLit {
                lit: syn::Lit::Str(s),
                ..
            }) = &nv.value
            else {
                return None;
            };
            Some(file.parent().unwrap_or(dir).join(s.value()))
        });
        let name = m.ident.to_string();
        let candidates = match explicit {
            Some(p) => vec![p],
            None => vec![
                dir.join(format!("{name}.rs")),
                dir.join(&name).join("mod.rs"),
            ],
        };
        let Some(found) = candidates.into_iter().find(|p| p.is_file()) else {
            continue;
        };
        let child_dir = if found.file_name().is_some_and(|n| n == "mod.rs") {
            found.parent().unwrap_or(dir).to_path_buf()
        } else {
            found.with_extension("")
        };
        load_module(&found, &child_dir, child, modules);
    }
}

/// Collects every module-relative path a file mentions, resolved to absolute module paths.
struct Refs<'a> {
    krate: &'a Crate,
    /// The module the visitor is in (inline modules push onto it).
    scope: Vec<String>,
    found: BTreeSet<Vec<String>>,
}

impl Refs<'_> {
    fn resolve(&mut self, segs: &[String]) {
        let Some(first) = segs.first() else { return };
        let abs: Vec<String> = match first.as_str() {
            "crate" => segs[1..].to_vec(),
            "self" => self.scope.iter().chain(&segs[1..]).cloned().collect(),
            "super" => {
                let mut base = self.scope.clone();
                let mut rest = segs;
                while rest.first().is_some_and(|s| s == "super") {
                    base.pop();
                    rest = &rest[1..];
                }
                base.into_iter().chain(rest.iter().cloned()).collect()
            }
            child => {
                let mut p = self.scope.clone();
                p.push(child.to_string());
                if !self.krate.modules.contains_key(&p) {
                    return; // an external crate, a local item or a type
                }
                p.into_iter().chain(segs[1..].iter().cloned()).collect()
            }
        };
        self.found.insert(abs);
    }

    fn use_tree(&mut self, prefix: &mut Vec<String>, tree: &syn::UseTree) {
        match tree {
            syn::UseTree::Path(p) => {
                prefix.push(p.ident.to_string());
                self.use_tree(prefix, &p.tree);
                prefix.pop();
            }
            syn::UseTree::Name(n) => {
                prefix.push(n.ident.to_string());
                self.resolve(&prefix.clone());
                prefix.pop();
            }
            syn::UseTree::Rename(r) => {
                prefix.push(r.ident.to_string());
                self.resolve(&prefix.clone());
                prefix.pop();
            }
            syn::UseTree::Glob(_) => self.resolve(&prefix.clone()),
            syn::UseTree::Group(g) => {
                for t in &g.items {
                    self.use_tree(prefix, t);
                }
            }
        }
    }
}

impl<'ast> Visit<'ast> for Refs<'_> {
    fn visit_item_use(&mut self, u: &'ast syn::ItemUse) {
        let before = self.found.clone();
        self.use_tree(&mut Vec::new(), &u.tree);
        if !matches!(u.vis, syn::Visibility::Inherited) {
            // A module re-exporting its own children's items is their table of contents, not a
            // dependence of its code on them.
            let scope = self.scope.clone();
            self.found.retain(|p| {
                before.contains(p) || !(p.len() > scope.len() && p.starts_with(&scope))
            });
        }
    }
    fn visit_path(&mut self, p: &'ast syn::Path) {
        let segs: Vec<String> = p.segments.iter().map(|s| s.ident.to_string()).collect();
        if segs.len() > 1 {
            self.resolve(&segs);
        }
        syn::visit::visit_path(self, p);
    }
    fn visit_item_mod(&mut self, m: &'ast syn::ItemMod) {
        if m.content.is_some() {
            self.scope.push(m.ident.to_string());
            syn::visit::visit_item_mod(self, m);
            self.scope.pop();
        }
    }
}

/// The file a module path lives in: its longest prefix that is a module.
fn file_of<'a>(krate: &'a Crate, path: &[String]) -> Option<&'a PathBuf> {
    (0..=path.len())
        .rev()
        .find_map(|n| krate.modules.get(&path[..n]))
}

/// file -> files it imports from, within one crate.
fn import_graph(krate: &Crate) -> BTreeMap<PathBuf, BTreeSet<PathBuf>> {
    let mut graph: BTreeMap<PathBuf, BTreeSet<PathBuf>> = BTreeMap::new();
    let mut files: BTreeMap<&PathBuf, Vec<&Vec<String>>> = BTreeMap::new();
    for (path, file) in &krate.modules {
        files.entry(file).or_default().push(path);
    }
    for (file, paths) in files {
        // The shortest module path of the file is the file's own scope (inline modules are visited within).
        let Some(scope) = paths.iter().min_by_key(|p| p.len()) else {
            continue;
        };
        let mut refs = Refs {
            krate,
            scope: (*scope).clone(),
            found: BTreeSet::new(),
        };
        refs.visit_file(&parse(file));
        let targets = graph.entry(file.clone()).or_default();
        for r in &refs.found {
            if let Some(target) = file_of(krate, r) {
                if target != file {
                    targets.insert(target.clone());
                }
            }
        }
    }
    graph
}

fn mutual_pairs(graph: &BTreeMap<PathBuf, BTreeSet<PathBuf>>) -> Vec<(PathBuf, PathBuf)> {
    let mut pairs = Vec::new();
    for (a, targets) in graph {
        for b in targets {
            if a < b && graph.get(b).is_some_and(|t| t.contains(a)) {
                pairs.push((a.clone(), b.clone()));
            }
        }
    }
    pairs
}

#[test]
fn no_two_rust_files_import_each_other() {
    let root = repo_root();
    let mut problems = Vec::new();
    let mut crates = 0;
    for krate_root in crate_roots(&root) {
        let krate = load_crate(&krate_root);
        crates += 1;
        for (a, b) in mutual_pairs(&import_graph(&krate)) {
            let rel = |p: &Path| p.strip_prefix(&root).unwrap_or(p).display().to_string();
            problems.push(format!("{} <-> {}", rel(&a), rel(&b)));
        }
    }
    assert!(
        crates > 20,
        "found only {crates} crate roots under {}",
        root.display()
    );
    assert!(
        problems.is_empty(),
        "files that import each other:\n  {}",
        problems.join("\n  ")
    );
}

/// The checker finds a cycle it is shown (so the test above can fail).
#[test]
fn a_cycle_between_two_files_is_found() {
    let dir = std::env::temp_dir().join(format!("drape-house-{}", std::process::id()));
    std::fs::create_dir_all(dir.join("a")).unwrap();
    std::fs::write(dir.join("lib.rs"), "mod a;\nmod b;\npub use a::X;\n").unwrap();
    std::fs::write(
        dir.join("a.rs"),
        "mod inner;\npub struct X;\nfn f() -> crate::b::Y { super::b::Y }\n",
    )
    .unwrap();
    std::fs::write(dir.join("a/inner.rs"), "pub struct Z;\n").unwrap();
    std::fs::write(
        dir.join("b.rs"),
        "use crate::a::{inner::Z, X};\npub struct Y;\n",
    )
    .unwrap();
    let krate = load_crate(&dir.join("lib.rs"));
    assert_eq!(krate.modules.len(), 4);
    let graph = import_graph(&krate);
    let pairs = mutual_pairs(&graph);
    // lib -> a (pub use), a <-> b; b -> a/inner.
    assert_eq!(pairs, vec![(dir.join("a.rs"), dir.join("b.rs"))]);
    assert!(graph[&dir.join("b.rs")].contains(&dir.join("a/inner.rs")));
    std::fs::remove_dir_all(&dir).ok();
}

// ---- function lengths ----

struct Lengths<'a> {
    lines: &'a [&'a str],
    long: Vec<(usize, usize, String)>,
}

impl Lengths<'_> {
    /// From the signature to the closing brace: doc comments and attributes do not count.
    fn check(&mut self, sig: &syn::Signature, body: &syn::Block) {
        let name = &sig.ident;
        let (start, end) = (sig.span().start().line, body.span().end().line);
        let n = end + 1 - start;
        // The mark sits on the line above the function (or above its attributes).
        let marked = self.lines[..start.saturating_sub(1)]
            .iter()
            .rev()
            .take_while(|l| {
                let t = l.trim_start();
                t.starts_with("//") || t.starts_with("#[")
            })
            .any(|l| l.trim() == DATA_TABLE_MARK);
        if n > MAX_FN_LINES && !marked {
            self.long.push((n, start, name.to_string()));
        }
    }
}

impl<'ast> Visit<'ast> for Lengths<'_> {
    fn visit_item_fn(&mut self, f: &'ast syn::ItemFn) {
        self.check(&f.sig, &f.block);
        syn::visit::visit_item_fn(self, f);
    }
    fn visit_impl_item_fn(&mut self, f: &'ast syn::ImplItemFn) {
        self.check(&f.sig, &f.block);
        syn::visit::visit_impl_item_fn(self, f);
    }
    fn visit_trait_item_fn(&mut self, f: &'ast syn::TraitItemFn) {
        if let Some(body) = &f.default {
            self.check(&f.sig, body);
        }
        syn::visit::visit_trait_item_fn(self, f);
    }
}

fn long_functions(path: &Path) -> Vec<(usize, usize, String)> {
    let text = std::fs::read_to_string(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    let lines: Vec<&str> = text.lines().collect();
    let mut v = Lengths {
        lines: &lines,
        long: Vec::new(),
    };
    v.visit_file(&parse(path));
    v.long
}

#[test]
fn survey_and_bench_functions_are_short() {
    let root = repo_root();
    let mut files = Vec::new();
    for dir in SHORT_FN_ROOTS {
        rust_files(&root.join(dir), &mut files);
    }
    assert!(
        files.len() > 10,
        "found only {} files under {SHORT_FN_ROOTS:?}",
        files.len()
    );
    let mut problems = Vec::new();
    for f in &files {
        for (n, line, name) in long_functions(f) {
            let rel = f.strip_prefix(&root).unwrap_or(f).display().to_string();
            problems.push(format!("{rel}:{line} fn {name}: {n} lines"));
        }
    }
    assert!(
        problems.is_empty(),
        "functions over {MAX_FN_LINES} lines (split them, or mark a pure data table with `{DATA_TABLE_MARK}`):\n  {}",
        problems.join("\n  ")
    );
}

/// The length check counts a long function and honours the data-table mark.
#[test]
fn a_long_function_is_found_and_a_marked_table_is_not() {
    let body = "    let _ = 1;\n".repeat(MAX_FN_LINES);
    let text = format!("fn long() {{\n{body}}}\n\n{DATA_TABLE_MARK}\n#[allow(dead_code)]\nfn table() {{\n{body}}}\n\nfn short() {{}}\n");
    let path = std::env::temp_dir().join(format!("drape-house-len-{}.rs", std::process::id()));
    std::fs::write(&path, text).unwrap();
    let long = long_functions(&path);
    std::fs::remove_file(&path).ok();
    assert_eq!(long, vec![(MAX_FN_LINES + 2, 1, "long".to_string())]);
}
