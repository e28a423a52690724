//! Every deviation pointer in the code's comments (`docs/method.md#anchor`, or `#anchor` after
//! a mention of docs/method.md) names an anchor that docs/method.md defines (`<a id="anchor">`).

use std::fs;
use std::path::Path;

/// Anchors named in the comments of one source text.
fn pointers(text: &str) -> Vec<String> {
    let mut out = Vec::new();
    for line in text.lines() {
        let Some(pos) = line.find("//") else {
            continue;
        };
        let comment = &line[pos..];
        let mut rest = comment;
        while let Some(i) = rest.find('#') {
            let name: String = rest[i + 1..]
                .chars()
                .take_while(|c| c.is_ascii_lowercase() || c.is_ascii_digit() || *c == '-')
                .collect();
            // `#[...]` attributes and `#1`-style numbers are not anchors.
            if name.len() >= 3 && name.starts_with(|c: char| c.is_ascii_lowercase()) {
                out.push(name);
            }
            rest = &rest[i + 1..];
        }
    }
    out
}

fn sources(dir: &Path, out: &mut Vec<(String, String)>) {
    for entry in fs::read_dir(dir).unwrap() {
        let path = entry.unwrap().path();
        if path.is_dir() {
            sources(&path, out);
        } else if path.extension().is_some_and(|e| e == "rs") {
            out.push((
                path.display().to_string(),
                fs::read_to_string(&path).unwrap(),
            ));
        }
    }
}

#[test]
fn every_method_pointer_names_an_existing_anchor() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let method = fs::read_to_string(root.join("docs/method.md")).unwrap();
    let mut files = Vec::new();
    sources(&root.join("src"), &mut files);
    let mut checked = 0;
    let mut missing = Vec::new();
    for (path, text) in &files {
        for anchor in pointers(text) {
            checked += 1;
            if !method.contains(&format!("<a id=\"{anchor}\"></a>")) {
                missing.push(format!("{path}: #{anchor}"));
            }
        }
    }
    assert!(
        missing.is_empty(),
        "pointers to missing anchors: {missing:?}"
    );
    // The code points at docs/method.md from every module with a deviation (about 40
    // pointers); far fewer means the scan no longer sees them.
    assert!(checked >= 25, "only {checked} pointers found");
}
