//! Where a part of a scene is written: the line and column of a field or a list entry named by
//! its path in the scene (`boundary[3].on`, `joints.pre_existing[1]`), found by walking the RON
//! text's structure — brackets, field names and entries, skipping strings and comments — the way
//! the parser read it. Checks made after parsing (a region the mesh lacks, a boundary on no face)
//! point at the entry they are about this way, never at the first place a name appears in the
//! text.
//!
//! A path segment is a field name or `[i]`, an entry of a list or of a tuple. A path that goes
//! through an enum variant or a struct goes through its parentheses (`mesh: Box(cells: …)` is
//! `mesh.cells`); a newtype (`Some(…)`, `Boxes([…])`) is seen through (`mesh[1]` is the second
//! box of `mesh: Boxes([…])`). A scene inside a case file (`scene: Scene(…)`) is
//! found under the root's `scene` field. A path not written in full (a field left at its default)
//! locates its longest written prefix.

/// A scene path's segments: a field name or an entry index.
#[derive(Debug, PartialEq)]
enum Segment<'p> {
    Field(&'p str),
    Index(usize),
}

fn segments(path: &str) -> Vec<Segment<'_>> {
    let mut out = Vec::new();
    for part in path.split('.').filter(|p| !p.is_empty()) {
        let (name, mut rest) = match part.find('[') {
            Some(i) => (&part[..i], &part[i..]),
            None => (part, ""),
        };
        if !name.is_empty() {
            out.push(Segment::Field(name));
        }
        while let Some(close) = rest.find(']') {
            if let Ok(i) = rest[1..close].parse() {
                out.push(Segment::Index(i));
            }
            rest = &rest[close + 1..];
        }
    }
    out
}

/// The byte after the whitespace and comments (`//…`, nested `/* … */`) at `i`.
fn skip_blank(b: &[u8], mut i: usize) -> usize {
    loop {
        while i < b.len() && b[i].is_ascii_whitespace() {
            i += 1;
        }
        if b[i..].starts_with(b"//") {
            while i < b.len() && b[i] != b'\n' {
                i += 1;
            }
        } else if b[i..].starts_with(b"/*") {
            let mut depth = 0usize;
            while i < b.len() {
                if b[i..].starts_with(b"/*") {
                    depth += 1;
                    i += 2;
                } else if b[i..].starts_with(b"*/") {
                    depth -= 1;
                    i += 2;
                    if depth == 0 {
                        break;
                    }
                } else {
                    i += 1;
                }
            }
        } else {
            return i;
        }
    }
}

fn is_ident(c: u8) -> bool {
    c.is_ascii_alphanumeric() || c == b'_'
}

/// The byte after the string, raw string (`r#"…"#`) or character literal at `i`.
fn skip_quoted(b: &[u8], mut i: usize) -> usize {
    if b[i] == b'r' || b[i] == b'b' && b.get(i + 1) == Some(&b'r') {
        while i < b.len() && b[i] != b'#' && b[i] != b'"' {
            i += 1;
        }
        let hashes = b[i..].iter().take_while(|&&c| c == b'#').count();
        i += hashes + 1;
        while i < b.len() {
            if b[i] == b'"'
                && b[i + 1..]
                    .iter()
                    .take(hashes)
                    .filter(|&&c| c == b'#')
                    .count()
                    == hashes
            {
                return (i + 1 + hashes).min(b.len());
            }
            i += 1;
        }
        return b.len();
    }
    if b[i] == b'b' {
        i += 1;
    }
    let quote = b[i];
    i += 1;
    while i < b.len() && b[i] != quote {
        i += if b[i] == b'\\' { 2 } else { 1 };
    }
    (i + 1).min(b.len())
}

/// Whether a quoted literal starts at `i` (`"`, `'`, `r"`, `r#"`, `b"`, `br"`).
fn quoted_at(b: &[u8], i: usize) -> bool {
    match b[i] {
        b'"' | b'\'' => true,
        b'r' => matches!(b.get(i + 1), Some(b'"' | b'#')) && (i == 0 || !is_ident(b[i - 1])),
        b'b' => {
            (i == 0 || !is_ident(b[i - 1]))
                && (matches!(b.get(i + 1), Some(b'"' | b'\''))
                    || b.get(i + 1) == Some(&b'r') && matches!(b.get(i + 2), Some(b'"' | b'#')))
        }
        _ => false,
    }
}

/// The byte after the value at `i` (which starts a value: no blank before it).
fn skip_value(b: &[u8], mut i: usize) -> usize {
    let mut depth = 0usize;
    while i < b.len() {
        if quoted_at(b, i) {
            i = skip_quoted(b, i);
            if depth == 0 {
                return i;
            }
            continue;
        }
        if b[i..].starts_with(b"//") || b[i..].starts_with(b"/*") {
            i = skip_blank(b, i);
            continue;
        }
        match b[i] {
            b'(' | b'[' | b'{' => depth += 1,
            b')' | b']' | b'}' => {
                if depth == 0 {
                    return i;
                }
                depth -= 1;
                if depth == 0 {
                    return i + 1;
                }
            }
            b',' | b':' if depth == 0 => return i,
            c if depth == 0 && c.is_ascii_whitespace() => {
                // an identifier followed by its parentheses is one value (`Box (…)`)
                let next = skip_blank(b, i);
                if next < b.len() && matches!(b[next], b'(' | b'[' | b'{') && is_ident(b[i - 1]) {
                    i = next;
                    continue;
                }
                return i;
            }
            _ => {}
        }
        i += 1;
    }
    b.len()
}

/// An entry of a compound value: where it starts, its field name (for `name: value`) and where
/// its value starts.
struct Entry<'t> {
    start: usize,
    field: Option<&'t str>,
    value: usize,
}

/// The entries of the compound value at `i` (`Name(…)`, `(…)`, `[…]`, `{…}`); none if it is not
/// one. Map entries (`key: value`) come with their key as the field when it is a string.
fn entries<'t>(text: &'t str, i: usize) -> Vec<Entry<'t>> {
    let b = text.as_bytes();
    let mut open = i;
    while open < b.len() && is_ident(b[open]) {
        open += 1;
    }
    open = skip_blank(b, open);
    if open >= b.len() || !matches!(b[open], b'(' | b'[' | b'{') {
        return Vec::new();
    }
    let mut out = Vec::new();
    let mut at = skip_blank(b, open + 1);
    while at < b.len() && !matches!(b[at], b')' | b']' | b'}') {
        let start = at;
        let end = skip_value(b, at);
        let after = skip_blank(b, end);
        let (field, value_start) = if after < b.len() && b[after] == b':' {
            let key = text[start..end].trim_matches('"');
            (Some(key), skip_blank(b, after + 1))
        } else {
            (None, start)
        };
        let value_end = if field.is_some() {
            skip_value(b, value_start)
        } else {
            end
        };
        out.push(Entry {
            start,
            field,
            value: value_start,
        });
        at = skip_blank(b, value_end);
        if at < b.len() && b[at] == b',' {
            at = skip_blank(b, at + 1);
        } else if value_end == at && at < b.len() && !matches!(b[at], b')' | b']' | b'}') {
            break; // not RON the parser accepted: stop rather than loop
        }
    }
    out
}

/// The offset of what `path` names under the value at `root`, or of its longest found prefix,
/// and how many segments were found.
fn walk(text: &str, root: usize, path: &[Segment]) -> (usize, usize) {
    let b = text.as_bytes();
    let (mut at, mut found) = (root, 0);
    let mut value = root;
    for seg in path {
        // a newtype (`Some(x)`, `Boxes([…])`, `Critical(0.5)`) is seen through
        while b.get(value).is_some_and(|&c| is_ident(c)) {
            match &entries(text, value)[..] {
                [only] if only.field.is_none() && only.value != value => value = only.value,
                _ => break,
            }
        }
        let es = entries(text, value);
        let hit = match seg {
            Segment::Field(name) => es.into_iter().find(|e| e.field == Some(name)),
            Segment::Index(k) => es.into_iter().nth(*k),
        };
        match hit {
            Some(e) => {
                at = e.start;
                value = e.value;
                found += 1;
            }
            None => break,
        }
    }
    (at, found)
}

/// Line and column (1-based) of byte `at` of `text`.
fn line_col(text: &str, at: usize) -> (usize, usize) {
    let before = &text[..at.min(text.len())];
    let line = before.matches('\n').count() + 1;
    let col = before.len() - before.rfind('\n').map_or(0, |i| i + 1) + 1;
    (line, col)
}

/// Line and column (1-based) of the part of the scene `path` names (see the module's
/// description); the scene's own start for an empty path, (1, 1) for a text with no value.
pub(crate) fn locate_path(text: &str, path: &str) -> (usize, usize) {
    let b = text.as_bytes();
    let mut root = skip_blank(b, 0);
    // `#![enable(…)]` extension lines before the value
    while text[root..].starts_with("#!") {
        root = skip_blank(b, skip_value(b, root + 2));
    }
    if root >= b.len() {
        return (1, 1);
    }
    let segs = segments(path);
    let (at, found) = walk(text, root, &segs);
    if found == 0
        && let (scene, 1) = walk(text, root, &[Segment::Field("scene")])
    {
        let value = entries(text, root)
            .into_iter()
            .find(|e| e.field == Some("scene"))
            .map_or(scene, |e| e.value);
        let (inner, _) = walk(text, value, &segs);
        return line_col(text, inner);
    }
    line_col(text, at)
}

#[cfg(test)]
mod tests {
    use super::*;

    const SCENE: &str = r##"// a comment with "quotes" and a ( bracket
Scene(
    title: "a (tricky) title, with: colons",
    mesh: Box(min: (-1, -1, -1), max: (1, 1, 1), cells: (2, 2, 2)),
    materials: [
        Material(region: "*", density: 2500, young: 20e9, poisson: 0.25),
        /* the soft one */ Material(region: "soft", density: 2000, young: 1e9, poisson: 0.3),
    ],
    boundary: [Fixed(on: "zmin", axes: "z"), Pressure(on: "zmax", value: r#"1e6"#)],
    seepage: Some(Seepage(media: {"soft": Medium(porosity: 0.2)})),
)"##;

    fn at(path: &str) -> (usize, usize) {
        locate_path(SCENE, path)
    }

    #[test]
    fn fields_and_entries_are_found_where_they_are_written() {
        assert_eq!(at(""), (2, 1));
        assert_eq!(at("title"), (3, 5));
        assert_eq!(at("mesh.cells"), (4, 50));
        assert_eq!(at("mesh.cells[2]"), (4, 64));
        assert_eq!(at("materials[0]"), (6, 9));
        assert_eq!(at("materials[1]"), (7, 28));
        assert_eq!(at("materials[1].young"), (7, 68));
        assert_eq!(at("boundary[1].on"), (9, 55));
        assert_eq!(at("seepage.media.soft.porosity"), (10, 50));
        let boxes =
            "Scene(mesh: Boxes([Box(name: \"a\"), Box(name: \"b\")]), damping: Critical(0.5))";
        assert_eq!(locate_path(boxes, "mesh[1].name"), (1, 40));
        assert_eq!(locate_path(boxes, "damping"), (1, 54));
    }

    #[test]
    fn a_path_not_written_in_full_locates_its_longest_written_prefix() {
        assert_eq!(at("materials[1].friction"), at("materials[1]"));
        assert_eq!(at("materials[7]"), at("materials"));
        assert_eq!(at("joints"), at(""));
    }

    #[test]
    fn a_scene_inside_a_case_file_is_found_under_its_scene_field() {
        let case = format!("Case(\n  description: \"x\",\n  scene: {SCENE},\n)");
        assert_eq!(locate_path(&case, "materials[1]").0, 3 + 6);
        assert_eq!(locate_path(&case, "boundary[1].on").0, 3 + 8);
    }

    #[test]
    fn every_scene_in_cases_and_every_cut_of_them_is_walked_without_a_panic() {
        let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../cases");
        let paths = [
            "",
            "mesh",
            "mesh[1].name",
            "materials[0].young",
            "boundary[2].on",
            "joints.pre_existing[0].normal",
            "fracture_flow.injection[0].at",
            "seepage.media[0]",
            "time.end",
        ];
        let mut files = 0;
        for dir in ["demos", "verification", "hard"] {
            for e in std::fs::read_dir(root.join(dir)).unwrap() {
                let path = e.unwrap().path();
                if path.extension().is_none_or(|x| x != "ron") {
                    continue;
                }
                let text = std::fs::read_to_string(path).unwrap();
                files += 1;
                for cut in (0..text.len())
                    .step_by(97)
                    .filter(|&c| text.is_char_boundary(c))
                {
                    for p in paths {
                        let (line, col) = locate_path(&text[..cut], p);
                        assert!(line >= 1 && col >= 1);
                    }
                }
            }
        }
        assert!(files > 30, "{files}");
    }

    #[test]
    fn paths_are_read_as_fields_and_indices() {
        use Segment::*;
        assert_eq!(
            segments("a.b[2][0].c"),
            vec![Field("a"), Field("b"), Index(2), Index(0), Field("c")]
        );
        assert_eq!(segments(""), vec![]);
    }

    #[test]
    fn no_text_makes_the_walk_fail() {
        for text in [
            "",
            "(",
            "Scene(",
            "Scene(a:",
            "Scene(a: ",
            "Scene(a: S",
            "Scene(a: [",
            "\"open",
            "/* open",
            "r#\"x",
            "Scene(a: b c d)",
        ] {
            let _ = locate_path(text, "a[0].b");
        }
    }
}
