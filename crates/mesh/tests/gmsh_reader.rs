//! The Gmsh reader on committed fixtures (made by `fixtures/make_fixtures.py`).

use hfdem_mesh::gmsh::{fixture_dir, parse_msh, read_msh};
use hfdem_mesh::{TetMesh, Topology};

fn check_two_boxes(m: &TetMesh) {
    // Two unit cubes: volume exactly 2 (the mesh conforms to the planar faces).
    assert!(
        (m.total_volume() - 2.0).abs() < 1e-12,
        "volume {}",
        m.total_volume()
    );
    let lower = m.region_index("lower").expect("region lower");
    let upper = m.region_index("upper").expect("region upper");
    for (t, &r) in m.tet_region.iter().enumerate() {
        let z: f64 = m.tet_vertices(t).iter().map(|v| v[2]).sum::<f64>() / 4.0;
        assert_eq!(r, if z < 1.0 { lower } else { upper }, "tet {t} at z {z}");
    }
    let top = m.surface_index("top").expect("surface top");
    let bottom = m.surface_index("bottom").expect("surface bottom");
    let area = |s: u32| -> f64 {
        m.faces
            .iter()
            .filter(|f| f.surface == s)
            .map(|f| {
                let [a, b, c] = f.vertices.map(|v| m.vertices[v as usize]);
                let u = [b[0] - a[0], b[1] - a[1], b[2] - a[2]];
                let w = [c[0] - a[0], c[1] - a[1], c[2] - a[2]];
                let n = [
                    u[1] * w[2] - u[2] * w[1],
                    u[2] * w[0] - u[0] * w[2],
                    u[0] * w[1] - u[1] * w[0],
                ];
                0.5 * (n[0] * n[0] + n[1] * n[1] + n[2] * n[2]).sqrt()
            })
            .sum()
    };
    assert!((area(top) - 1.0).abs() < 1e-12);
    assert!((area(bottom) - 1.0).abs() < 1e-12);
    for v in m.surface_vertices(top) {
        assert!((m.vertices[v as usize][2] - 2.0).abs() < 1e-12);
    }
    // every tetrahedron is positive and the topology is closed
    assert!((0..m.tets.len()).all(|t| m.volume(t) > 0.0));
    let topo = Topology::build(m);
    assert_eq!(
        4 * m.tets.len(),
        2 * topo.internal_faces().count() + topo.boundary_faces().count()
    );
}

#[test]
fn reads_msh41_ascii() {
    check_two_boxes(&read_msh(fixture_dir().join("two_boxes_v41.msh")).unwrap());
}

#[test]
fn reads_msh41_binary() {
    check_two_boxes(&read_msh(fixture_dir().join("two_boxes_v41_bin.msh")).unwrap());
}

#[test]
fn reads_msh22_ascii() {
    check_two_boxes(&read_msh(fixture_dir().join("two_boxes_v22.msh")).unwrap());
}

#[test]
fn all_formats_give_the_same_mesh() {
    let a = read_msh(fixture_dir().join("two_boxes_v41.msh")).unwrap();
    let b = read_msh(fixture_dir().join("two_boxes_v41_bin.msh")).unwrap();
    let c = read_msh(fixture_dir().join("two_boxes_v22.msh")).unwrap();
    assert_eq!(a.tets.len(), b.tets.len());
    assert_eq!(a.tets.len(), c.tets.len());
    assert_eq!(a.tets, b.tets);
    // ASCII prints 16 significant digits, binary is exact.
    for (x, y) in a.vertices.iter().zip(&b.vertices) {
        assert!(
            (0..3).all(|k| (x[k] - y[k]).abs() < 1e-14),
            "{x:?} vs {y:?}"
        );
    }
    assert_eq!(a.vertices.len(), c.vertices.len());
    // 2.2 may number elements differently: compare the sorted element volumes.
    let vols = |m: &TetMesh| {
        let mut v: Vec<f64> = (0..m.tets.len()).map(|t| m.volume(t)).collect();
        v.sort_by(f64::total_cmp);
        v
    };
    for (x, y) in vols(&a).iter().zip(vols(&c).iter()) {
        assert!((x - y).abs() < 1e-12 * x.abs().max(1e-300) + 1e-18);
    }
}

#[test]
fn files_saved_with_parametric_node_coordinates_give_the_same_mesh() {
    // Gmsh's Mesh.SaveParametric: u (curves), u v (surfaces) after each node's x y z
    for (plain, parametric) in [
        ("two_boxes_v41.msh", "two_boxes_v41_parametric.msh"),
        ("two_boxes_v41_bin.msh", "two_boxes_v41_parametric_bin.msh"),
    ] {
        let a = read_msh(fixture_dir().join(plain)).unwrap();
        let p = read_msh(fixture_dir().join(parametric)).unwrap_or_else(|e| panic!("{e}"));
        check_two_boxes(&p);
        assert_eq!(a.tets, p.tets, "{parametric}");
        assert_eq!(a.vertices, p.vertices, "{parametric}");
        assert_eq!(a.faces.len(), p.faces.len(), "{parametric}");
    }
}

#[test]
fn missing_file_names_the_path() {
    let e = read_msh("/nonexistent/dir/block.msh")
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("cannot read mesh file /nonexistent/dir/block.msh"),
        "{e}"
    );
}

#[test]
fn truncated_files_are_refused_with_a_line() {
    for name in [
        "two_boxes_v41.msh",
        "two_boxes_v41_bin.msh",
        "two_boxes_v22.msh",
    ] {
        let bytes = std::fs::read(fixture_dir().join(name)).unwrap();
        let cut = &bytes[..bytes.len() * 2 / 3];
        let e = parse_msh(cut, std::path::Path::new(name))
            .unwrap_err()
            .to_string();
        assert!(e.starts_with(&format!("{name}:")), "{name}: {e}");
    }
}

#[test]
fn malformed_node_line_is_reported_at_its_line() {
    let text = std::fs::read_to_string(fixture_dir().join("two_boxes_v22.msh")).unwrap();
    let bad = text.replacen("\n5 1 0 0\n", "\n5 1 zero 0\n", 1);
    let e = parse_msh(bad.as_bytes(), std::path::Path::new("bad.msh"))
        .unwrap_err()
        .to_string();
    // line 18 of the file: 12 header lines, $Nodes, count, nodes 1..4
    assert!(e.starts_with("bad.msh:18:"), "{e}");
    assert!(e.contains("expected `id x y z`"), "{e}");
}

#[test]
fn not_a_msh_file_is_refused() {
    let e = parse_msh(b"hello", std::path::Path::new("x.msh"))
        .unwrap_err()
        .to_string();
    assert!(e.contains("not a Gmsh .msh file"), "{e}");
    let e = parse_msh(
        b"$MeshFormat\n3.0 0 8\n$EndMeshFormat\n",
        std::path::Path::new("x.msh"),
    )
    .unwrap_err()
    .to_string();
    assert!(e.contains("unsupported Gmsh format version 3.0"), "{e}");
}

#[test]
fn section_headers_the_msh41_parser_would_overflow_on_are_refused() {
    // (found by the gmsh fuzz target: no entries, or a largest tag below the smallest)
    let good = std::fs::read_to_string(fixture_dir().join("two_boxes_v41.msh")).unwrap();
    let header = |section: &str| {
        let at = good.find(section).unwrap() + section.len() + 1;
        let end = at + good[at..].find('\n').unwrap();
        (at, end)
    };
    for (section, bad) in [
        ("$Nodes", "1 0 1 0"),
        ("$Nodes", "45 422 422 1"),
        ("$Elements", "1 0 1 0"),
    ] {
        let (at, end) = header(section);
        let text = format!("{}{bad}{}", &good[..at], &good[end..]);
        let e = hfdem_mesh::gmsh::parse_msh(text.as_bytes(), std::path::Path::new("bad.msh"))
            .unwrap_err()
            .to_string();
        assert!(
            e.contains(&format!("{section} announces")) && e.contains("at least one"),
            "{section} {bad}: {e}"
        );
    }
}
