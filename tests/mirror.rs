//! A plane of symmetry with joints on it (`Joints(mirror: …)`): the half body and its ghosts
//! against the whole body built from the half and its reflection.

use std::collections::HashMap;

use hfdem::coupling::{
    ContactMode, Control, FlowParams, FractureFlowConfig, Injection, JointsConfig, LeakOff,
    MechanicsConfig, Model, ModelConfig, NetworkRule, PreExisting, Site,
};
use hfdem::joint::JointLawSpec;
use hfdem::mech::{Amplitude, Constraint, Damping, Material};
use hfdem::mesh::TetMesh;
use hfdem::mesh::generate::{BoxSpec, box_mesh};

/// The half body: a jittered unit box above z = 0.
fn half() -> TetMesh {
    box_mesh(&BoxSpec {
        cells: [4, 4, 3],
        jitter: 0.2,
        seed: 7,
        ..BoxSpec::default()
    })
    .expect("box")
}

/// The half body and its reflection in z = 0, the vertices of the plane shared: region 0 below,
/// region 1 above.
fn whole(h: &TetMesh) -> TetMesh {
    let on_plane = |p: [f64; 3]| p[2] == 0.0;
    let mut vertices = h.vertices.clone();
    let mut image = vec![0u32; h.vertices.len()];
    for (i, p) in h.vertices.iter().enumerate() {
        image[i] = if on_plane(*p) {
            i as u32
        } else {
            vertices.push([p[0], p[1], -p[2]]);
            (vertices.len() - 1) as u32
        };
    }
    let mut tets = h.tets.clone();
    // the reflection turns a tetrahedron inside out: two vertices swap back
    tets.extend(h.tets.iter().map(|t| {
        [
            image[t[0] as usize],
            image[t[2] as usize],
            image[t[1] as usize],
            image[t[3] as usize],
        ]
    }));
    let n = h.tets.len();
    TetMesh {
        vertices,
        tets,
        tet_region: (0..2 * n).map(|t| u32::from(t < n)).collect(),
        regions: vec!["lower".into(), "upper".into()],
        faces: Vec::new(),
        surfaces: Vec::new(),
    }
}

fn law() -> hfdem::joint::JointLaw {
    JointLawSpec {
        penalty: 200e9,
        tensile_strength: 2e6,
        cohesion: 4e6,
        friction: 0.5,
        g_i: 20.0,
        g_ii: 100.0,
        residual_friction: 0.45,
    }
    .build()
    .expect("law")
}

/// The vertices of `mesh` where `on` holds, held on `axes` with velocity `v` (m/s).
fn held(mesh: &TetMesh, on: impl Fn([f64; 3]) -> bool, axes: [bool; 3], v: [f64; 3]) -> Constraint {
    Constraint {
        name: "held".into(),
        nodes: (0..mesh.vertices.len() as u32)
            .filter(|&i| on(mesh.vertices[i as usize]))
            .collect(),
        axes,
        velocity: v,
        gradient: None,
        amplitude: Amplitude::Constant,
    }
}

/// The fluid of the second test: water injected at the centre of a notch on the plane, under an
/// isotropic in-situ compression.
const SIGMA0: f64 = -5e6;

fn model(mesh: TetMesh, joints: JointsConfig, constraints: Vec<Constraint>, fluid: bool) -> Model {
    let rock = Material::new(2700.0, 20e9, 0.25).expect("material");
    let mut mech = MechanicsConfig::elastic(vec![rock; mesh.tets.len()]);
    mech.damping = Damping::Critical { fraction: 0.2 };
    mech.constraints = constraints;
    let fracture = fluid.then(|| {
        mech.prestress = Some(vec![
            [SIGMA0, SIGMA0, SIGMA0, 0.0, 0.0, 0.0];
            mesh.tets.len()
        ]);
        FractureFlowConfig {
            params: FlowParams::water(),
            initial_pressure: Some(-SIGMA0),
            injections: vec![Injection {
                name: "well".into(),
                site: Site::Point([0.5, 0.5, 0.0]),
                cavity: 0.0,
                control: Control::Rate {
                    value: 2e-3,
                    amplitude: Amplitude::Constant,
                },
                wall: Vec::new(),
            }],
            pressure: Vec::new(),
            leak_off: LeakOff::None,
            network: NetworkRule::Damaged,
            implicit: true,
            rigid: false,
            dt: None,
            active_set_iterations: hfdem::fracflow::ACTIVE_SET_LIMIT,
        }
    });
    Model::new(
        mesh,
        ModelConfig {
            mechanics: mech,
            joints: Some(joints),
            seepage: None,
            fracture,
            contact: ContactMode::None,
        },
    )
    .expect("model")
}

/// The whole body and the half with its mirror, pulled apart (`fluid` false: the top pulled up and
/// sideways, the whole body's bottom by the image of that) or opened by fluid injected into a
/// notch under in-situ stress (rollers on every face but the plane), stepped side by side: every
/// node of the half where its twin in the whole body is, every ghost where the whole body's node
/// below the plane is, the same joints broken, the same fracture pressures.
fn compare(fluid: bool) {
    let h = half();
    let bottom = h.surface_index("zmin").expect("zmin");
    let faces: Vec<[u32; 3]> = h
        .faces
        .iter()
        .filter(|f| f.surface == bottom)
        .map(|f| f.vertices)
        .collect();
    let w = whole(&h);
    let conditions = |m: &TetMesh, whole: bool| -> Vec<Constraint> {
        if fluid {
            let mut c = vec![
                held(
                    m,
                    |p| p[0] == 0.0 || p[0] == 1.0,
                    [true, false, false],
                    [0.0; 3],
                ),
                held(
                    m,
                    |p| p[1] == 0.0 || p[1] == 1.0,
                    [false, true, false],
                    [0.0; 3],
                ),
                held(m, |p| p[2] == 1.0, [false, false, true], [0.0; 3]),
            ];
            if whole {
                c.push(held(m, |p| p[2] == -1.0, [false, false, true], [0.0; 3]));
            }
            c
        } else {
            let v = [0.004, -0.002, 0.02];
            let mut c = vec![held(m, |p| p[2] == 1.0, [true; 3], v)];
            if whole {
                c.push(held(m, |p| p[2] == -1.0, [true; 3], [v[0], v[1], -v[2]]));
            }
            c
        }
    };
    let notch = || {
        if fluid {
            vec![PreExisting::Disc {
                center: [0.5, 0.5, 0.0],
                normal: [0.0, 0.0, 1.0],
                radius: 0.3,
                tolerance: 1e-9,
                aperture: 1e-5,
                sealed: false,
            }]
        } else {
            Vec::new()
        }
    };
    let mut full = model(
        w.clone(),
        JointsConfig {
            fracturable: vec![false, false],
            interfaces: true,
            law: law(),
            region_laws: Vec::new(),
            pre_existing: notch(),
            mirrors: Vec::new(),
        },
        conditions(&w, true),
        fluid,
    );
    let mut mirror = model(
        h.clone(),
        JointsConfig {
            fracturable: vec![false],
            interfaces: false,
            law: law(),
            region_laws: Vec::new(),
            pre_existing: notch(),
            mirrors: vec![("zmin".into(), faces)],
        },
        conditions(&h, false),
        fluid,
    );
    assert_eq!(
        full.joints.as_ref().unwrap().len(),
        mirror.joints.as_ref().unwrap().len()
    );
    // the same stable step: a ghost weighs what its node does
    assert!((full.dt() - mirror.dt()).abs() <= 1e-12 * full.dt());

    // the whole body's nodes of each region, by reference position
    let key = |p: [f64; 3]| p.map(f64::to_bits);
    let fd = full.fdem.as_ref().unwrap();
    let mut upper = HashMap::new();
    let mut lower = HashMap::new();
    for (t, nodes) in fd.tets.iter().enumerate() {
        let side = if w.tet_region[t] == 1 {
            &mut upper
        } else {
            &mut lower
        };
        for &n in nodes {
            side.insert(key(fd.nodes[n as usize]), n as usize);
        }
    }
    let ghost: Vec<bool> = {
        let md = mirror.fdem.as_ref().unwrap();
        (0..md.nodes.len() as u32).map(|n| md.is_ghost(n)).collect()
    };
    let pressures = |m: &Model| -> HashMap<u32, f64> {
        m.fracture.as_ref().map_or_else(HashMap::new, |f| {
            f.flow
                .dof_vertex
                .iter()
                .zip(&f.flow.pressure)
                .map(|(&v, &p)| (v, p))
                .collect()
        })
    };
    let mut broke = 0;
    for step in 1..=4000 {
        full.step();
        mirror.step();
        if step % 100 != 0 {
            continue;
        }
        let scale = full
            .state
            .position
            .iter()
            .zip(&full.state.reference)
            .map(|(x, r)| (0..3).map(|k| (x[k] - r[k]).abs()).fold(0.0, f64::max))
            .fold(0.0, f64::max);
        let mut worst = 0.0f64;
        for (i, r) in mirror.state.reference.iter().enumerate() {
            // a node matches its twin above the plane; a ghost, the whole body's node below it
            let twin = if ghost[i] {
                lower[&key(*r)]
            } else {
                upper[&key(*r)]
            };
            let (a, b) = (mirror.state.position[i], full.state.position[twin]);
            worst = worst.max((0..3).map(|k| (a[k] - b[k]).abs()).fold(0.0, f64::max));
        }
        // (pulled apart, the sums run in the same order in both models and the bits agree)
        assert!(
            worst <= 1e-9 * scale,
            "step {step}: the half body is {worst:e} m off the whole one (displacements {scale:e} m)"
        );
        broke = full.joints.as_ref().unwrap().broken_count();
        assert_eq!(
            broke,
            mirror.joints.as_ref().unwrap().broken_count(),
            "step {step}: broken joints"
        );
        // (the network's faces, and so its sums, come in another order: the last bits differ)
        let (pf, pm) = (pressures(&full), pressures(&mirror));
        assert_eq!(
            pf.keys().collect::<std::collections::BTreeSet<_>>(),
            pm.keys().collect::<std::collections::BTreeSet<_>>(),
            "step {step}: the network's vertices"
        );
        for (v, p) in &pf {
            assert!(
                (p - pm[v]).abs() <= 1e-9 * p.abs().max(-SIGMA0),
                "step {step}: pressure at vertex {v}: {p} Pa whole, {} Pa half",
                pm[v]
            );
        }
    }
    let notch = if fluid { notch_joints(&full) } else { 0 };
    assert!(broke > notch, "nothing broke: the test shows too little");
}

/// The joints a model starts with broken.
fn notch_joints(m: &Model) -> usize {
    let j = m.joints.as_ref().unwrap();
    (0..j.len()).filter(|&k| j.is_pre_existing(k)).count()
}

#[test]
fn the_half_body_with_its_mirror_moves_as_the_whole_body_when_pulled_apart() {
    compare(false);
}

#[test]
fn the_half_body_with_its_mirror_moves_as_the_whole_body_when_a_fluid_opens_the_plane() {
    compare(true);
}

/// A scene of the half box with a mirror plane below, with `extra` in its joints and `rest`
/// after them.
fn scene(extra: &str, rest: &str) -> String {
    format!(
        "Scene(
        mesh: Box(cells: (2, 2, 2)),
        materials: [Material(region: \"*\", density: 2700, young: 20e9, poisson: 0.25)],
        joints: Joints(mirror: [\"zmin\"], {extra} law: JointLaw(penalty: 200e9, tensile_strength: 2e6, cohesion: 4e6, friction: 30, g_i: 20, g_ii: 100, residual_friction: 25)),
        {rest}
        time: Time(steps: 10),
    )"
    )
}

fn refusal(text: &str) -> String {
    match hfdem::run::prepare(text, std::path::Path::new("mirror.ron")) {
        Ok(_) => panic!("accepted:\n{text}"),
        Err(e) => format!("{e:#}"),
    }
}

#[test]
fn a_mirror_plane_builds_alone_and_a_scene_not_symmetric_about_it_is_refused() {
    // joints on the mirror alone: no fracturable region is needed
    let (_, m) = hfdem::run::prepare(&scene("", ""), std::path::Path::new("mirror.ron"))
        .expect("a mirror plane alone");
    assert_eq!(m.joints.as_ref().unwrap().len(), 8);
    // a condition on the mirror's own surface: named by its line (the fifth)
    let e = refusal(&scene("", "boundary: [Fixed(on: \"zmin\", axes: \"z\")],"));
    assert!(
        e.starts_with("mirror.ron:5:") && e.contains("mirror plane"),
        "{e}"
    );
    // a surface that does not exist
    let e = refusal(&scene("", "").replace("[\"zmin\"]", "[\"bottom\"]"));
    assert!(
        e.starts_with("mirror.ron:4:") && e.contains("\"bottom\""),
        "{e}"
    );
    // shear on the plane from the in-situ stress
    let e = refusal(&scene(
        "",
        "in_situ: [InSitu(region: \"*\", stress: (-10e6, -10e6, -10e6, 0, 1e6, 0))],",
    ));
    assert!(e.contains("shear traction"), "{e}");
    // gravity across it
    let e = refusal(&scene("", "gravity: (0, 0, -9.81),"));
    assert!(e.contains("gravity"), "{e}");
}
