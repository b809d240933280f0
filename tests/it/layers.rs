//! The layers of docs/architecture.md, held by reading `src/`: a module may
//! name (`crate::…`) only the modules its rule allows. Each rule is written
//! here once; the architecture page lists the same.

use std::collections::BTreeSet;
use std::path::{Path, PathBuf};

/// `(module, what it must not name, why)`.
const RULES: &[(&str, &[&str], &str)] = &[
    (
        "fit",
        &[
            "prep", "eval", "study", "session", "truth", "robot", "sim", "io", "task", "teleop",
            "live", "viz", "gui", "web", "cli", "demo", "progress",
        ],
        "the fitting core imports nothing of the crate but itself",
    ),
    (
        "prep",
        &[
            "eval", "study", "robot", "sim", "io", "task", "teleop", "live", "viz", "gui", "web",
            "cli", "demo",
        ],
        "pre-processing sits on the fitting core and the session type",
    ),
    (
        "study",
        &[
            "eval", "robot", "sim", "io", "task", "teleop", "live", "viz", "gui", "web", "cli",
            "demo",
        ],
        "the data model sits on pre-processing",
    ),
    (
        "eval",
        &[
            "robot", "sim", "io", "task", "teleop", "live", "viz", "gui", "web", "cli", "demo",
        ],
        "the evaluation is pure: a study in, numbers out",
    ),
    (
        "robot",
        &[
            "prep", "eval", "study", "session", "truth", "sim", "io", "task", "teleop", "live",
            "viz", "gui", "web", "cli", "demo",
        ],
        "the robot uses only the fitting core's geometry",
    ),
    (
        "reach",
        &[
            "sim", "io", "task", "teleop", "live", "viz", "gui", "web", "cli", "demo",
        ],
        "reach is pure: a study, its mappings and a robot in, shares out",
    ),
    (
        "report",
        &[
            "sim", "io", "task", "teleop", "live", "viz", "gui", "web", "cli", "demo",
        ],
        "the report serialises what the evaluation computed",
    ),
    (
        "io",
        &[
            "sim", "eval", "teleop", "live", "viz", "gui", "web", "cli", "demo",
        ],
        "files in and out: no simulator, no evaluation, nothing above",
    ),
    (
        "teleop",
        &["sim", "io", "live", "viz", "gui", "web", "cli", "demo"],
        "the teleoperation loop takes the arm from robot",
    ),
    (
        "viz",
        &["live", "gui", "web", "cli", "demo"],
        "drawing never reaches the live refit or a face",
    ),
    (
        "web",
        &["gui", "cli"],
        "the served page never uses the window",
    ),
    (
        "live",
        &["gui", "web", "cli"],
        "the refit both faces share knows neither",
    ),
];

/// Every `.rs` file under `dir`.
fn sources(dir: &Path, out: &mut Vec<PathBuf>) {
    for entry in std::fs::read_dir(dir).unwrap() {
        let path = entry.unwrap().path();
        if path.is_dir() {
            sources(&path, out);
        } else if path.extension().is_some_and(|e| e == "rs") {
            out.push(path);
        }
    }
}

/// The crate's modules `text` names as `crate::<module>` outside comments.
fn named_modules(text: &str) -> BTreeSet<String> {
    let mut named = BTreeSet::new();
    for line in text.lines() {
        let code = line.split("//").next().unwrap_or("");
        let mut rest = code;
        while let Some(at) = rest.find("crate::") {
            rest = &rest[at + "crate::".len()..];
            let name: String = rest
                .chars()
                .take_while(|c| c.is_ascii_lowercase() || c.is_ascii_digit() || *c == '_')
                .collect();
            if !name.is_empty() {
                named.insert(name);
            }
        }
    }
    named
}

/// `(file, module it names)` pairs of `src/` that break a rule.
fn violations(src: &Path) -> Vec<String> {
    let mut files = Vec::new();
    sources(src, &mut files);
    let mut found = Vec::new();
    for file in files {
        let relative = file.strip_prefix(src).unwrap();
        let first = relative.components().next().unwrap().as_os_str();
        let module = first.to_string_lossy().trim_end_matches(".rs").to_owned();
        let Some((_, forbidden, why)) = RULES.iter().find(|(m, _, _)| *m == module) else {
            continue;
        };
        let text = std::fs::read_to_string(&file).unwrap();
        for named in named_modules(&text) {
            if forbidden.contains(&named.as_str()) {
                found.push(format!(
                    "src/{} names crate::{named} ({why})",
                    relative.display()
                ));
            }
        }
    }
    found.sort();
    found
}

#[test]
fn every_module_names_only_the_layers_below_it() {
    let src = Path::new(env!("CARGO_MANIFEST_DIR")).join("src");
    let found = violations(&src);
    assert!(
        found.is_empty(),
        "layer rules broken:\n{}",
        found.join("\n")
    );
}

/// The check itself: a forbidden import added to a copy of `src/` is found,
/// with its file and rule; one in a comment is not.
#[test]
fn a_forbidden_import_is_caught() {
    let src = Path::new(env!("CARGO_MANIFEST_DIR")).join("src");
    let copy = tempfile::tempdir().unwrap();
    let mut files = Vec::new();
    sources(&src, &mut files);
    for file in &files {
        let to = copy.path().join(file.strip_prefix(&src).unwrap());
        std::fs::create_dir_all(to.parent().unwrap()).unwrap();
        std::fs::copy(file, &to).unwrap();
    }
    let moments = copy.path().join("fit/moments.rs");
    let mut text = std::fs::read_to_string(&moments).unwrap();
    text.push_str("\n// use crate::eval::metric; (a comment names nothing)\n");
    std::fs::write(&moments, &text).unwrap();
    assert!(violations(copy.path()).is_empty());
    text.push_str("\n#[allow(unused_imports)]\nuse crate::eval::metric;\n");
    std::fs::write(&moments, &text).unwrap();
    let io = copy.path().join("io/atomic.rs");
    let mut io_text = std::fs::read_to_string(&io).unwrap();
    io_text.push_str("\nfn _demo() { let _ = crate::sim::SimOptions::default(); }\n");
    std::fs::write(&io, io_text).unwrap();
    assert_eq!(
        violations(copy.path()),
        [
            "src/fit/moments.rs names crate::eval (the fitting core imports nothing of the crate but itself)",
            "src/io/atomic.rs names crate::sim (files in and out: no simulator, no evaluation, nothing above)",
        ]
    );
}
