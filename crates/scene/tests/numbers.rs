//! Every number of every scene in the repository, replaced in turn by NaN, is refused at parse
//! time at its own line: the class of "a non-finite number accepted and run" closed field by
//! field over the whole schema as the scenes use it (demos, verification and hard cases).

use std::path::{Path, PathBuf};

fn repo() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

/// The `.ron` files under `cases/`.
fn scene_files() -> Vec<PathBuf> {
    let mut out = Vec::new();
    for dir in ["demos", "verification", "hard"] {
        let d = repo().join("cases").join(dir);
        for e in std::fs::read_dir(&d).unwrap().flatten() {
            if e.path().extension().is_some_and(|x| x == "ron") {
                out.push(e.path());
            }
        }
    }
    out.sort();
    out
}

/// Byte ranges of the text that are code: strings and comments blanked out.
fn code_mask(text: &str) -> Vec<bool> {
    let b = text.as_bytes();
    let mut code = vec![true; b.len()];
    let mut i = 0;
    while i < b.len() {
        if b[i] == b'"' {
            let start = i;
            i += 1;
            while i < b.len() && b[i] != b'"' {
                i += if b[i] == b'\\' { 2 } else { 1 };
            }
            code[start..(i + 1).min(b.len())].fill(false);
        } else if b[i..].starts_with(b"//") {
            let start = i;
            while i < b.len() && b[i] != b'\n' {
                i += 1;
            }
            code[start..i].fill(false);
        } else if b[i..].starts_with(b"/*") {
            let start = i;
            while i + 1 < b.len() && !b[i..].starts_with(b"*/") {
                i += 1;
            }
            code[start..(i + 2).min(b.len())].fill(false);
        }
        i += 1;
    }
    code
}

/// The scene of a file as the parser sees it: a scene file whole, a case's `scene: Scene(…)`
/// with blank lines before it so that lines keep their numbers.
fn scene_part(text: &str) -> Option<String> {
    if text.trim_start().starts_with("Scene(") || !text.contains("scene: Scene(") {
        return text.contains("Scene(").then(|| text.to_string());
    }
    let code = code_mask(text);
    let start = text.find("scene: Scene(")? + "scene: ".len();
    let (mut depth, mut end) = (0i32, None);
    for (i, c) in text.char_indices().skip_while(|(i, _)| *i < start) {
        if !code[i] {
            continue;
        }
        match c {
            '(' | '[' | '{' => depth += 1,
            ')' | ']' | '}' => {
                depth -= 1;
                if depth == 0 {
                    end = Some(i + 1);
                    break;
                }
            }
            _ => {}
        }
    }
    let lines = text[..start].matches('\n').count();
    Some(format!("{}{}", "\n".repeat(lines), &text[start..end?]))
}

/// (byte start, byte end, line) of every numeric literal in the code of `text`.
fn numbers(text: &str) -> Vec<(usize, usize, usize)> {
    let code = code_mask(text);
    let b = text.as_bytes();
    let mut out = Vec::new();
    let mut i = 0;
    while i < b.len() {
        let starts = code[i]
            && (b[i].is_ascii_digit()
                || (b[i] == b'-' && i + 1 < b.len() && b[i + 1].is_ascii_digit()))
            && (i == 0
                || !(b[i - 1].is_ascii_alphanumeric() || b[i - 1] == b'_' || b[i - 1] == b'.'));
        if !starts {
            i += 1;
            continue;
        }
        let s = i;
        i += 1;
        while i < b.len()
            && (b[i].is_ascii_alphanumeric()
                || b[i] == b'.'
                || b[i] == b'_'
                || ((b[i] == b'-' || b[i] == b'+') && matches!(b[i - 1], b'e' | b'E')))
        {
            i += 1;
        }
        let line = text[..s].matches('\n').count() + 1;
        out.push((s, i, line));
    }
    out
}

#[test]
fn every_number_of_every_scene_replaced_by_nan_is_refused_at_its_line() {
    let (mut tried, mut files) = (0, 0);
    for file in scene_files() {
        let text = std::fs::read_to_string(&file).unwrap();
        let Some(scene) = scene_part(&text) else {
            continue;
        };
        // (a hard case refused as written, for its own reason, has nothing to test here)
        if hfdem_scene::parse(&scene, &file).is_err() {
            continue;
        }
        files += 1;
        for (s, e, line) in numbers(&scene) {
            let bad = format!("{}NaN{}", &scene[..s], &scene[e..]);
            match hfdem_scene::parse(&bad, &file) {
                Ok(_) => panic!(
                    "{}:{line}: `{}` replaced by NaN was accepted",
                    file.display(),
                    &scene[s..e]
                ),
                Err(err) => {
                    let msg = err.to_string();
                    let at = format!("{}:{line}:", file.display());
                    assert!(
                        msg.contains(&at),
                        "{}:{line}: `{}` replaced by NaN is refused, but not at its line: {msg}",
                        file.display(),
                        &scene[s..e]
                    );
                }
            }
            tried += 1;
        }
    }
    assert!(
        files >= 40 && tried >= 1000,
        "{files} files, {tried} numbers"
    );
}
