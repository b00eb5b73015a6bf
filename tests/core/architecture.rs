//! The layering of `src/` (docs/architecture.md), read from the source: no two modules import
//! each other, directly or around a loop, and the core imports no UI, GPU or Rerun crate. A
//! module is a file (`a/mod.rs` is `a`); a module may use its ancestors and descendants (a
//! parent re-exports its children), so those edges do not count.

use std::collections::{BTreeMap, BTreeSet};
use std::path::Path;

type Module = Vec<String>;

/// Every module of `src/` with its source, test modules left out.
fn modules() -> BTreeMap<Module, String> {
    fn walk(dir: &Path, root: &Path, out: &mut BTreeMap<Module, String>) {
        for entry in std::fs::read_dir(dir).expect("src") {
            let path = entry.expect("entry").path();
            if path.is_dir() {
                walk(&path, root, out);
            } else if path.extension().is_some_and(|e| e == "rs") {
                let rel = path
                    .strip_prefix(root)
                    .expect("under src")
                    .with_extension("");
                let mut m: Module = rel
                    .iter()
                    .map(|c| c.to_string_lossy().into_owned())
                    .collect();
                if m.last().is_some_and(|l| l == "mod") {
                    m.pop();
                }
                if m == ["lib"] || m == ["main"] {
                    m.clear();
                }
                let text = std::fs::read_to_string(&path).expect("source");
                out.insert(m, without_tests(&without_comments(&text)));
            }
        }
    }
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("src");
    let mut out = BTreeMap::new();
    walk(&root, &root, &mut out);
    out
}

/// The source without comments and string literals (a path in a doc comment is not a use).
fn without_comments(s: &str) -> String {
    let b = s.as_bytes();
    let mut out = String::with_capacity(s.len());
    let mut i = 0;
    while i < b.len() {
        if b[i..].starts_with(b"//") {
            while i < b.len() && b[i] != b'\n' {
                i += 1;
            }
        } else if b[i..].starts_with(b"/*") {
            i += 2;
            while i + 1 < b.len() && !b[i..].starts_with(b"*/") {
                i += 1;
            }
            i += 2;
        } else if b[i] == b'"' && (i == 0 || b[i - 1] != b'\'') {
            i += 1;
            while i < b.len() && b[i] != b'"' {
                i += if b[i] == b'\\' { 2 } else { 1 };
            }
            i += 1;
            out.push_str("\"\"");
        } else {
            let ch = s[i..].chars().next().expect("a char");
            out.push(ch);
            i += ch.len_utf8();
        }
    }
    out
}

/// The source without `#[cfg(test)] mod … { … }` blocks.
fn without_tests(s: &str) -> String {
    let mut out = s.to_string();
    while let Some(at) = out.find("#[cfg(test)]") {
        let rest = &out[at..];
        let Some(open) = rest.find('{') else { break };
        let is_mod = rest[..open].contains("mod ");
        if !is_mod {
            out.replace_range(at..at + "#[cfg(test)]".len(), "");
            continue;
        }
        let mut depth = 0;
        let mut end = out.len();
        for (k, c) in out[at + open..].char_indices() {
            match c {
                '{' => depth += 1,
                '}' => {
                    depth -= 1;
                    if depth == 0 {
                        end = at + open + k + 1;
                        break;
                    }
                }
                _ => {}
            }
        }
        out.replace_range(at..end, "");
    }
    out
}

/// The paths a `use` tree names: `a::{b, c::{d}}` gives `a::b`, `a::c::d`.
fn expand(prefix: &[String], tree: &str, out: &mut Vec<Vec<String>>) {
    let tree = tree.trim();
    if let Some(open) = tree.find('{') {
        let head: Vec<String> = tree[..open]
            .split("::")
            .map(str::trim)
            .filter(|s| !s.is_empty())
            .map(String::from)
            .collect();
        let inner = &tree[open + 1..tree.rfind('}').unwrap_or(tree.len())];
        let mut base = prefix.to_vec();
        base.extend(head);
        let (mut depth, mut start) = (0, 0);
        for (k, c) in inner.char_indices() {
            match c {
                '{' => depth += 1,
                '}' => depth -= 1,
                ',' if depth == 0 => {
                    expand(&base, &inner[start..k], out);
                    start = k + 1;
                }
                _ => {}
            }
        }
        expand(&base, &inner[start..], out);
    } else if !tree.is_empty() {
        let name = tree.split(" as ").next().unwrap_or(tree);
        let mut p = prefix.to_vec();
        p.extend(name.split("::").map(|s| s.trim().to_string()));
        out.push(p);
    }
}

/// The module a path from `from` lands in (the longest existing prefix), if it is in the crate.
fn resolve(from: &Module, path: &[String], known: &BTreeMap<Module, String>) -> Option<Module> {
    let (mut base, mut rest): (Module, &[String]) = match path.first()?.as_str() {
        "crate" => (Vec::new(), &path[1..]),
        "self" => (from.clone(), &path[1..]),
        "super" => (from.clone(), path),
        _ => return None,
    };
    while rest.first().is_some_and(|s| s == "super") {
        base.pop();
        rest = &rest[1..];
    }
    for seg in rest {
        base.push(seg.clone());
        if !known.contains_key(&base) {
            base.pop();
            break;
        }
    }
    Some(base)
}

/// Each module's imports of other modules of the crate.
fn imports(known: &BTreeMap<Module, String>) -> BTreeMap<Module, BTreeSet<Module>> {
    let mut out = BTreeMap::new();
    for (m, src) in known {
        let mut paths = Vec::new();
        let mut rest = src.as_str();
        while let Some(at) = rest.find("use ") {
            let before = rest[..at].chars().last();
            rest = &rest[at + 4..];
            if before.is_some_and(|c| c.is_alphanumeric() || c == '_') {
                continue;
            }
            let end = rest.find(';').unwrap_or(rest.len());
            let tree: String = rest[..end].split_whitespace().collect::<Vec<_>>().join(" ");
            expand(&[], &tree, &mut paths);
        }
        // Paths written in place: crate::a::b, super::c.
        for start in ["crate::", "super::"] {
            let mut rest = src.as_str();
            while let Some(at) = rest.find(start) {
                let before = rest[..at].chars().last();
                let tail = &rest[at..];
                let len = tail
                    .find(|c: char| !(c.is_alphanumeric() || c == '_' || c == ':'))
                    .unwrap_or(tail.len());
                if !before.is_some_and(|c| c.is_alphanumeric() || c == '_' || c == ':') {
                    paths.push(
                        tail[..len]
                            .split("::")
                            .filter(|s| !s.is_empty())
                            .map(String::from)
                            .collect(),
                    );
                }
                rest = &tail[len.max(1)..];
            }
        }
        let deps: BTreeSet<Module> = paths
            .iter()
            .filter_map(|p| resolve(m, p, known))
            .filter(|d| d != m)
            .collect();
        out.insert(m.clone(), deps);
    }
    out
}

fn related(a: &Module, b: &Module) -> bool {
    a.starts_with(b) || b.starts_with(a)
}

/// The loops of a graph (its strongly connected components of more than one node).
fn loops<N: Ord + Clone>(edges: &BTreeMap<N, BTreeSet<N>>) -> Vec<Vec<N>> {
    // Reachability by repeated search: the graphs here have about 200 nodes.
    let reach = |from: &N| -> BTreeSet<N> {
        let mut seen = BTreeSet::new();
        let mut todo = vec![from.clone()];
        while let Some(n) = todo.pop() {
            for m in edges.get(&n).into_iter().flatten() {
                if seen.insert(m.clone()) {
                    todo.push(m.clone());
                }
            }
        }
        seen
    };
    let reaches: BTreeMap<N, BTreeSet<N>> = edges.keys().map(|n| (n.clone(), reach(n))).collect();
    let mut done = BTreeSet::new();
    let mut out = Vec::new();
    for n in edges.keys() {
        if done.contains(n) || !reaches[n].contains(n) {
            continue;
        }
        let comp: Vec<N> = reaches[n]
            .iter()
            .filter(|m| reaches.get(*m).is_some_and(|r| r.contains(n)))
            .cloned()
            .collect();
        done.extend(comp.iter().cloned());
        out.push(comp);
    }
    out
}

fn name(m: &Module) -> String {
    if m.is_empty() {
        "crate".into()
    } else {
        m.join("::")
    }
}

#[test]
fn no_two_modules_import_each_other_directly_or_around_a_loop() {
    let known = modules();
    assert!(known.len() > 100, "{} modules read", known.len());
    let deps = imports(&known);
    // The reader finds imports: the session imports the events and the controller side.
    let session = vec!["session".to_string()];
    assert!(deps[&session].contains(&vec!["events".to_string()]));
    assert!(deps[&session].contains(&vec!["steering".to_string()]));
    let files: BTreeMap<Module, BTreeSet<Module>> = deps
        .iter()
        .map(|(m, d)| {
            (
                m.clone(),
                d.iter().filter(|x| !related(m, x)).cloned().collect(),
            )
        })
        .collect();
    let file_loops: Vec<Vec<String>> = loops(&files)
        .iter()
        .map(|c| c.iter().map(name).collect())
        .collect();
    assert!(
        file_loops.is_empty(),
        "modules importing each other: {file_loops:?}"
    );
    let mut top: BTreeMap<String, BTreeSet<String>> = BTreeMap::new();
    for (m, d) in &deps {
        let Some(a) = m.first() else { continue };
        for b in d.iter().filter_map(|x| x.first()).filter(|b| *b != a) {
            top.entry(a.clone()).or_default().insert(b.clone());
        }
    }
    let top_loops = loops(&top);
    assert!(
        top_loops.is_empty(),
        "top-level modules importing each other: {top_loops:?}"
    );
}

/// Whether `src` names `krate::…` (not as the tail of a longer name or path).
fn mentions_crate(src: &str, krate: &str) -> bool {
    let needle = format!("{krate}::");
    src.match_indices(&needle).any(|(at, _)| {
        !src[..at]
            .chars()
            .last()
            .is_some_and(|c| c.is_alphanumeric() || c == '_' || c == ':')
    })
}

#[test]
fn the_core_imports_no_ui_gpu_or_rerun_crate() {
    const CORE: &[&str] = &[
        "bench",
        "control",
        "design",
        "events",
        "gray_jpeg",
        "insertion",
        "kinematics",
        "link",
        "mechanics",
        "montecarlo",
        "palette",
        "planning",
        "plant",
        "process_memory",
        "scenario",
        "scene",
        "sensing",
        "session",
        "shutdown",
        "stats",
        "steering",
        "teaching",
        "tissue",
        "wall_clock",
    ];
    const FRONT_END_CRATES: [&str; 6] = ["eframe", "egui", "egui_plot", "wgpu", "rerun", "winit"];
    let known = modules();
    let mut found = Vec::new();
    for (m, src) in known
        .iter()
        .filter(|(m, _)| m.first().is_some_and(|t| CORE.contains(&t.as_str())))
    {
        for krate in FRONT_END_CRATES {
            if mentions_crate(src, krate) {
                found.push(format!("{} uses {krate}", name(m)));
            }
        }
    }
    found.dedup();
    assert!(found.is_empty(), "{found:?}");
    // Every core module the list names exists (a renamed one must be listed again).
    for c in CORE {
        assert!(known.contains_key(&vec![c.to_string()]), "no module {c}");
    }
}

/// The layers of `src/lib.rs`'s map, top first: a module may use its own layer and those above.
const LAYERS: &[&[&str]] = &[
    &[
        "scenario",
        "palette",
        "shutdown",
        "process_memory",
        "gray_jpeg",
        "wall_clock",
    ],
    &[
        "kinematics",
        "tissue",
        "mechanics",
        "sensing",
        "control",
        "design",
        "planning",
    ],
    &["events", "trial_metrics", "stats"],
    &["steering"],
    &["scene"],
    &["plant", "session", "link", "insertion"],
    &["montecarlo", "bench", "teaching"],
    &["render", "rerun_sink", "app", "cli"],
];

/// Each use of a module of a lower layer than the user's (after [`LAYERS`]), and each
/// top-level module on no layer.
fn layer_violations(known: &BTreeMap<Module, String>) -> Vec<String> {
    let layer_of = |m: &str| LAYERS.iter().position(|l| l.contains(&m));
    let mut wrong: Vec<String> = known
        .keys()
        .filter_map(|m| m.first())
        .collect::<BTreeSet<_>>()
        .into_iter()
        .filter(|t| layer_of(t).is_none())
        .map(|t| format!("{t} is on no layer of the map"))
        .collect();
    for (m, deps) in imports(known) {
        let Some(la) = m.first().and_then(|a| layer_of(a)) else {
            continue;
        };
        for d in deps.iter().filter_map(|d| d.first()) {
            if let Some(ld) = layer_of(d)
                && ld > la
            {
                wrong.push(format!(
                    "{} (layer {}) uses {d} (layer {})",
                    name(&m),
                    la + 1,
                    ld + 1
                ));
            }
        }
    }
    wrong
}

#[test]
fn each_layer_uses_only_its_own_and_the_layers_above_it() {
    let mut known = modules();
    let wrong = layer_violations(&known);
    assert!(wrong.is_empty(), "{}", wrong.join("\n"));
    // A planted use of the app from the scenario layer, and a module on no layer, are found.
    known.insert(
        vec!["scenario".into(), "planted".into()],
        "use crate::app::gui::run;".into(),
    );
    known.insert(vec!["unmapped".into()], String::new());
    let planted = layer_violations(&known);
    assert_eq!(
        planted,
        [
            "unmapped is on no layer of the map",
            "scenario::planted (layer 1) uses app (layer 8)"
        ],
        "{planted:?}"
    );
}

/// The layers of docs/architecture.md's table (`| N. … | `a`, `b` | … |`), top first.
fn documented_layers(doc: &str) -> Vec<Vec<String>> {
    let section = doc
        .split("## The modules in layers")
        .nth(1)
        .and_then(|s| s.split("\n## ").next())
        .unwrap_or("");
    section
        .lines()
        .filter_map(|l| {
            let cells: Vec<&str> = l.split('|').map(str::trim).collect();
            let first = cells.get(1)?;
            first
                .split('.')
                .next()?
                .parse::<usize>()
                .ok()
                .map(|_| cells.get(2).copied().unwrap_or(""))
        })
        .map(|modules| {
            modules
                .split(',')
                .map(|m| m.trim().trim_matches('`').to_string())
                .filter(|m| !m.is_empty())
                .collect()
        })
        .collect()
}

/// What is wrong between the maps: docs/architecture.md's layer table against [`LAYERS`], and
/// `src/lib.rs`'s modules against both and against its own doc comment's map.
fn map_mismatches(doc: &str, lib: &str) -> Vec<String> {
    let mut wrong = Vec::new();
    let documented = documented_layers(doc);
    let checked: Vec<Vec<String>> = LAYERS
        .iter()
        .map(|l| l.iter().map(|m| m.to_string()).collect())
        .collect();
    if documented != checked {
        wrong.push(format!(
            "docs/architecture.md's layers {documented:?} are not the test's {checked:?}"
        ));
    }
    let map: String = lib
        .lines()
        .filter(|l| l.starts_with("//!"))
        .collect::<Vec<_>>()
        .join("\n");
    for l in lib.lines() {
        let Some(m) = l
            .trim()
            .strip_prefix("pub mod ")
            .or_else(|| l.trim().strip_prefix("mod "))
            .and_then(|r| r.strip_suffix(';'))
        else {
            continue;
        };
        if !checked.iter().any(|layer| layer.iter().any(|x| x == m)) {
            wrong.push(format!("{m} is on no layer of docs/architecture.md"));
        }
        if !map.contains(&format!("`{m}`")) {
            wrong.push(format!("{m} is not in src/lib.rs's map"));
        }
    }
    wrong
}

#[test]
fn the_maps_name_every_module_on_its_layer() {
    let root = env!("CARGO_MANIFEST_DIR");
    let doc = std::fs::read_to_string(format!("{root}/docs/architecture.md")).unwrap();
    let lib = std::fs::read_to_string(format!("{root}/src/lib.rs")).unwrap();
    let wrong = map_mismatches(&doc, &lib);
    assert!(wrong.is_empty(), "{}", wrong.join("\n"));
    // A module added to lib.rs but to neither map, and a layer reordered in the doc, are found.
    let planted_lib = format!("{lib}\npub mod planted;\n");
    let planted_doc = doc.replacen("| 5. what is shown", "| 5. what is shown, moved", 1);
    let swapped = planted_doc.replacen("`scene` |", "`steering` |", 1);
    let found = map_mismatches(&swapped, &planted_lib);
    assert!(
        found.iter().any(|w| w.contains("planted is on no layer"))
            && found
                .iter()
                .any(|w| w.contains("planted is not in src/lib.rs's map"))
            && found.iter().any(|w| w.contains("are not the test's")),
        "{found:?}"
    );
}
