//! Every field of the golden data's loaders (`tests/common/mod.rs`) is read by some test file or by
//! a helper of `tests/common/`, and every function of `tests/common/` is called by a test file.
//! The loaders deny unknown fields, so with this every key that `scripts/mujoco_reference.py` records is compared by a test. rustc's
//! dead-code lint cannot tell: it judges one test binary at a time, and each reads its own share of
//! the shared module (which the test files therefore declare with `#[allow(dead_code)]`).
//!
//! A textual check: a field counts as read where a test file has `.field` not followed by an
//! identifier character or `(` (a method call of the same name does not count); fields of the
//! same name in two loaders count together.

use std::fs;
use std::path::Path;

fn read(path: &Path) -> String {
    fs::read_to_string(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()))
}

/// Whether one of `texts` reads `.field` (not a method of the same name, nor a longer name).
fn reads(texts: &[String], field: &str) -> bool {
    let pattern = format!(".{field}");
    texts.iter().any(|text| {
        text.match_indices(&pattern)
            .any(|(i, _)| !text[i + pattern.len()..].starts_with(|c: char| c.is_alphanumeric() || c == '_' || c == '('))
    })
}

#[test]
fn every_loaded_field_is_read_by_a_test() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests");
    let tests: Vec<String> = fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|x| x == "rs") && !p.ends_with("golden_fields.rs"))
        .map(|p| read(&p))
        .collect();
    let (mut fields, mut functions) = (Vec::new(), Vec::new());
    for file in ["common/mod.rs", "common/envs.rs"] {
        let mut within: Option<String> = None;
        for line in read(&dir.join(file)).lines().map(str::trim) {
            if let Some(rest) = line.strip_prefix("pub struct ") {
                within = rest.ends_with('{').then(|| rest.split([' ', '{']).next().unwrap().to_string());
            } else if line == "}" {
                within = None;
            } else if let Some(rest) = line.strip_prefix("pub fn ") {
                functions.push(rest.split(['(', '<']).next().unwrap().to_string());
            } else if let (Some(name), Some((field, _))) = (&within, line.strip_prefix("pub ").and_then(|l| l.split_once(':'))) {
                fields.push(format!("{name}.{field}"));
            }
        }
    }
    assert!(fields.len() > 50 && functions.len() > 5, "the loaders were not parsed: {fields:?} {functions:?}");
    // A field read by a shared helper counts too: every helper is called by a test (checked below).
    let helpers: Vec<String> = ["common/mod.rs", "common/envs.rs"].iter().map(|f| read(&dir.join(f))).collect();
    let unread: Vec<&String> = fields
        .iter()
        .filter(|f| {
            let field = f.split_once('.').unwrap().1;
            !reads(&tests, field) && !reads(&helpers, field)
        })
        .collect();
    let uncalled: Vec<&String> = functions.iter().filter(|f| !tests.iter().any(|text| text.contains(&format!("{f}(")))).collect();
    println!("{} loaded fields and {} functions of tests/common/, each used by a test file", fields.len(), functions.len());
    assert!(unread.is_empty(), "loaded but read by no test: {unread:?} (compare them in a test, or drop them from the loader)");
    assert!(uncalled.is_empty(), "called by no test file: {uncalled:?}");
}
