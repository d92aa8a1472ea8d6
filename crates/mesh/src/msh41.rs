//! What the MSH 4.1 parser (`mshio`) cannot take as it is, dealt with before it reads a file.
//!
//! - Node blocks with parametric coordinates (Gmsh's `Mesh.SaveParametric`): it reads only plain
//!   blocks, so such a `$Nodes` section is rewritten as plain blocks — the same tags and
//!   positions, the parametric coordinates (u for a curve's nodes, u v for a surface's, u v w for
//!   a volume's) dropped, since a tetrahedral mesh needs only x y z.
//! - Section headers it would overflow on: a `$Nodes` or `$Elements` header announcing no entries
//!   or a largest tag below the smallest (it subtracts them unchecked).
//!
//! Reference: Gmsh reference manual, §10.1 (MSH 4.1, `$Nodes`, `$Elements`).

/// The file with its `$Nodes` section's parametric blocks made plain, or `None` when it has none
/// or when the section does not read as MSH 4.1 (the parser then says what is wrong).
/// `binary` and `size_t` (4 or 8 bytes) come from the `$MeshFormat` line.
pub(crate) fn plain_nodes(bytes: &[u8], binary: bool, size_t: usize) -> Option<Vec<u8>> {
    let body = section_body(bytes, b"$Nodes")?;
    let (section, end) = if binary {
        binary_blocks(&bytes[body..], size_t)?
    } else {
        ascii_blocks(&bytes[body..])?
    };
    let mut out = Vec::with_capacity(bytes.len());
    out.extend_from_slice(&bytes[..body]);
    out.extend_from_slice(&section);
    out.extend_from_slice(&bytes[body + end..]);
    Some(out)
}

/// The header of section `name` (`$Nodes` or `$Elements`): its block count, entry count and
/// smallest and largest tags; `None` when the file has no such section or its header does not
/// read (the parser then says what is wrong).
pub(crate) fn section_header(
    bytes: &[u8],
    name: &[u8],
    binary: bool,
    size_t: usize,
) -> Option<[u64; 4]> {
    let b = &bytes[section_body(bytes, name)?..];
    if binary {
        let mut out = [0u64; 4];
        for (k, o) in out.iter_mut().enumerate() {
            let s = b.get(k * size_t..(k + 1) * size_t)?;
            *o = if size_t == 4 {
                u64::from(u32::from_le_bytes(s.try_into().ok()?))
            } else {
                u64::from_le_bytes(s.try_into().ok()?)
            };
        }
        Some(out)
    } else {
        let mut at = 0;
        let mut out = [0u64; 4];
        for o in &mut out {
            *o = number(b, &mut at)?;
        }
        Some(out)
    }
}

/// Where the body of section `name` starts: the byte after its opening line.
fn section_body(bytes: &[u8], name: &[u8]) -> Option<usize> {
    let at = crate::gmsh::find(bytes, name)? + name.len();
    Some(at + bytes[at..].iter().position(|&b| b == b'\n')? + 1)
}

/// The whitespace-separated words of `b` from `*at`, one at a time.
fn word<'a>(b: &'a [u8], at: &mut usize) -> Option<&'a str> {
    while *at < b.len() && b[*at].is_ascii_whitespace() {
        *at += 1;
    }
    let start = *at;
    while *at < b.len() && !b[*at].is_ascii_whitespace() {
        *at += 1;
    }
    (start < *at).then(|| std::str::from_utf8(&b[start..*at]).ok())?
}

fn number<T: std::str::FromStr>(b: &[u8], at: &mut usize) -> Option<T> {
    word(b, at)?.parse().ok()
}

/// The plain section of an ASCII body, and where the body's blocks end; `None` if no block is
/// parametric.
fn ascii_blocks(b: &[u8]) -> Option<(Vec<u8>, usize)> {
    let mut at = 0;
    let head: Vec<u64> = (0..4).map(|_| number(b, &mut at)).collect::<Option<_>>()?;
    let mut out = format!("{} {} {} {}\n", head[0], head[1], head[2], head[3]);
    let mut any = false;
    for _ in 0..head[0] {
        let dim: usize = number(b, &mut at)?;
        let tag: i64 = number(b, &mut at)?;
        let parametric: u8 = number(b, &mut at)?;
        let n: usize = number(b, &mut at)?;
        if dim > 3 || parametric > 1 || n > b.len() {
            return None;
        }
        any |= parametric == 1;
        out.push_str(&format!("{dim} {tag} 0 {n}\n"));
        for _ in 0..n {
            out.push_str(word(b, &mut at)?);
            out.push('\n');
        }
        let extra = if parametric == 1 { dim } else { 0 };
        for _ in 0..n {
            let xyz: Vec<&str> = (0..3).map(|_| word(b, &mut at)).collect::<Option<_>>()?;
            out.push_str(&xyz.join(" "));
            out.push('\n');
            for _ in 0..extra {
                word(b, &mut at)?;
            }
        }
    }
    // up to the line end after the last coordinate
    while at < b.len() && b[at] != b'\n' {
        at += 1;
    }
    any.then_some((out.into_bytes(), (at + 1).min(b.len())))
}

/// The plain section of a binary body (little-endian, as Gmsh writes on the machines it runs on),
/// and where its blocks end; `None` if no block is parametric.
fn binary_blocks(b: &[u8], size_t: usize) -> Option<(Vec<u8>, usize)> {
    let take = |at: &mut usize, n: usize| -> Option<&[u8]> {
        let s = b.get(*at..at.checked_add(n)?)?;
        *at += n;
        Some(s)
    };
    let size = |s: &[u8]| -> u64 {
        if s.len() == 4 {
            u64::from(u32::from_le_bytes([s[0], s[1], s[2], s[3]]))
        } else {
            u64::from_le_bytes(s.try_into().unwrap_or([0; 8]))
        }
    };
    let int = |s: &[u8]| i32::from_le_bytes([s[0], s[1], s[2], s[3]]);
    let mut at = 0;
    let head = take(&mut at, 4 * size_t)?;
    let blocks = size(&head[..size_t]);
    let mut out = head.to_vec();
    let mut any = false;
    for _ in 0..blocks {
        let dim_tag = take(&mut at, 8)?.to_vec();
        let parametric = int(take(&mut at, 4)?);
        let n_bytes = take(&mut at, size_t)?.to_vec();
        let n = usize::try_from(size(&n_bytes)).ok()?;
        let dim = int(&dim_tag[..4]);
        if !(0..=3).contains(&dim) || !(0..=1).contains(&parametric) || n > b.len() {
            return None;
        }
        any |= parametric == 1;
        out.extend_from_slice(&dim_tag);
        out.extend_from_slice(&0i32.to_le_bytes());
        out.extend_from_slice(&n_bytes);
        out.extend_from_slice(take(&mut at, n.checked_mul(size_t)?)?);
        let extra = if parametric == 1 { dim as usize } else { 0 };
        for _ in 0..n {
            out.extend_from_slice(take(&mut at, 24)?);
            take(&mut at, 8 * extra)?;
        }
    }
    any.then_some((out, at))
}

#[cfg(test)]
mod tests {
    use super::*;

    const PARAMETRIC: &str = "$MeshFormat\n4.1 0 8\n$EndMeshFormat\n$Nodes\n2 3 1 3\n1 5 1 2\n1\n2\n0 0 0 0.25\n1 0 0 0.75\n0 1 0 1\n3\n0 1 0\n$EndNodes\n$Elements\n";

    #[test]
    fn ascii_parametric_blocks_become_plain_with_the_same_tags_and_positions() {
        let plain = plain_nodes(PARAMETRIC.as_bytes(), false, 8).expect("a parametric block");
        assert_eq!(
            String::from_utf8(plain).unwrap(),
            "$MeshFormat\n4.1 0 8\n$EndMeshFormat\n$Nodes\n2 3 1 3\n1 5 0 2\n1\n2\n0 0 0\n1 0 0\n0 1 0 1\n3\n0 1 0\n$EndNodes\n$Elements\n"
        );
    }

    #[test]
    fn a_file_without_parametric_blocks_is_left_alone() {
        let plain = PARAMETRIC
            .replace("1 5 1 2", "1 5 0 2")
            .replace(" 0.25", "")
            .replace(" 0.75", "");
        assert!(plain_nodes(plain.as_bytes(), false, 8).is_none());
        assert!(plain_nodes(b"$Nodes\n1 2", false, 8).is_none());
        assert!(plain_nodes(b"no nodes", true, 8).is_none());
    }

    #[test]
    fn binary_parametric_blocks_become_plain() {
        let mut body = Vec::new();
        for v in [1u64, 2, 1, 2] {
            body.extend_from_slice(&v.to_le_bytes());
        }
        for v in [2i32, 7, 1] {
            body.extend_from_slice(&v.to_le_bytes());
        }
        body.extend_from_slice(&2u64.to_le_bytes());
        body.extend_from_slice(&1u64.to_le_bytes());
        body.extend_from_slice(&2u64.to_le_bytes());
        for x in [0.0f64, 0.0, 0.0, 0.1, 0.2, 1.0, 0.0, 0.0, 0.3, 0.4] {
            body.extend_from_slice(&x.to_le_bytes());
        }
        let mut file = b"$MeshFormat\n4.1 1 8\n$EndMeshFormat\n$Nodes\n".to_vec();
        file.extend_from_slice(&body);
        file.extend_from_slice(b"\n$EndNodes\n");
        let plain = plain_nodes(&file, true, 8).expect("a parametric block");
        // 16 bytes of u v per node are gone, the flag is 0, the rest is as it was
        assert_eq!(plain.len(), file.len() - 32);
        let flag_at = file.len() - body.len() - 11 + 32 + 8;
        assert_eq!(&plain[flag_at..flag_at + 4], &0i32.to_le_bytes());
        let first_x = flag_at + 4 + 8 + 16;
        assert_eq!(&plain[first_x + 24..first_x + 32], &1.0f64.to_le_bytes());
    }
}
