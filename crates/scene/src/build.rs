//! From a parsed [`Scene`] to a mesh and a [`ModelConfig`].

use std::path::Path;

use hfdem_coupling::{
    Control, FlowParams, FractureFlowConfig, Injection, JointsConfig, LeakOff, MechanicsConfig,
    ModelConfig, NetworkRule, PreExisting, SeepageConfig, Site,
};
use hfdem_joint::{JointLaw, JointLawSpec as LawParams};
use hfdem_mech::{
    Amplitude, Constraint, Damping, FaceLoad, FaceLoadKind, Material, Platen, StrainMeasure,
};
use hfdem_mesh::generate::{BoxSpec, Focus, Grading, Layer, box_mesh};
use hfdem_mesh::{TetMesh, Topology};

use crate::{
    AmplitudeSpec, Boundary, DampingSpec, FractureBoundary, FractureFlowSpec, GradingSpec,
    JointLawSpec, JointsSpec, LeakOffSpec, MeshOrder, MeshSource, NetworkSpec, OutputSpec,
    PreExistingSpec, Scene, SceneError, SeepageBoundary, SeepageSolver, SeepageSpec, SiteSpec,
    SolidMode, Strain, locate, locate_nth,
};

/// A scene made ready to run.
#[derive(Debug)]
pub struct Built {
    pub mesh: TetMesh,
    pub config: ModelConfig,
    /// End time (s), if given.
    pub end: Option<f64>,
    /// Step count, if given.
    pub steps: Option<u64>,
    pub output: OutputSpec,
    /// For each tetrahedron of `mesh`, its number in the mesh file or generator (a mesh file is
    /// renumbered for locality by default; see [`MeshOrder`]).
    pub source_tet: Vec<u32>,
}

/// The box faces a boundary condition may name on any mesh.
pub const BOX_FACES: [&str; 6] = ["xmin", "xmax", "ymin", "ymax", "zmin", "zmax"];

fn invalid(path: &Path, text: &str, needle: &str, message: String) -> SceneError {
    let (line, col) = locate(text, needle);
    SceneError::Invalid {
        path: path.to_path_buf(),
        line,
        col,
        message,
    }
}

/// The entry for `region`: the one naming it, else the one for `"*"`.
fn for_region<'a, T>(items: &'a [T], region: &str, name: impl Fn(&T) -> &str) -> Option<&'a T> {
    items
        .iter()
        .find(|m| name(m) == region)
        .or_else(|| items.iter().find(|m| name(m) == "*"))
}

/// Loads or generates the mesh of a scene; a mesh file is relative to the scene file's folder.
pub fn load_mesh(scene: &Scene, text: &str, path: &Path) -> Result<TetMesh, SceneError> {
    let mesh_err = |source| SceneError::Mesh {
        path: path.to_path_buf(),
        source,
    };
    match &scene.mesh {
        MeshSource::File { path: file } => {
            let base = path.parent().unwrap_or(Path::new("."));
            let full = base.join(file);
            if !full.exists() {
                return Err(invalid(
                    path,
                    text,
                    file,
                    format!("mesh file {} does not exist", full.display()),
                ));
            }
            hfdem_mesh::gmsh::read_msh(&full).map_err(mesh_err)
        }
        MeshSource::Boxes(list) => {
            let mut parts: Vec<(String, TetMesh)> = Vec::with_capacity(list.len());
            for (i, b) in list.iter().enumerate() {
                let name = b.name.clone().unwrap_or_else(|| format!("box{i}"));
                if parts.iter().any(|(n, _)| *n == name) {
                    return Err(invalid(
                        path,
                        text,
                        &format!("\"{name}\""),
                        format!(
                            "two boxes are named {name:?}: each box of `Boxes` needs its own name"
                        ),
                    ));
                }
                parts.push((name, generate_box(b).map_err(mesh_err)?));
            }
            Ok(hfdem_mesh::generate::merge(parts))
        }
        MeshSource::Box(b) => generate_box(b).map_err(mesh_err),
    }
}

/// The box generator's mesh of one `Box`.
fn generate_box(b: &crate::BoxMesh) -> Result<TetMesh, hfdem_mesh::MeshError> {
    {
        {
            let grading = b.grading.as_ref().map(|g| match g {
                GradingSpec::Plane { axis, at, ratio } => Grading {
                    focus: Focus::Plane {
                        axis: axis.index(),
                        at: *at,
                    },
                    ratio: ratio.0,
                },
                GradingSpec::Disc {
                    axis,
                    center,
                    radius,
                    ratio,
                } => Grading {
                    focus: Focus::Disc {
                        axis: axis.index(),
                        center: *center,
                        radius: radius.0,
                    },
                    ratio: ratio.0,
                },
            });
            let layer = b.layer.as_ref().map(|l| Layer {
                axis: l.axis.index(),
                at: l.at,
                names: [l.below.clone(), l.above.clone()],
            });
            box_mesh(&BoxSpec {
                min: b.min,
                max: b.max,
                cells: b.cells,
                jitter: b.jitter.0,
                seed: b.seed,
                grading,
                layer,
            })
        }
    }
}

/// Outward-oriented boundary triangles of the surface `name`: a named mesh surface, or else a face
/// of the bounding box.
fn surface_faces(mesh: &TetMesh, topo: &Topology, name: &str) -> Option<Vec<[u32; 3]>> {
    if let Some(s) = mesh.surface_index(name) {
        let faces = mesh
            .faces
            .iter()
            .filter(|f| f.surface == s)
            .filter_map(|f| {
                let mut key = f.vertices;
                key.sort_unstable();
                let i = topo.faces.binary_search_by(|g| g.vertices.cmp(&key)).ok()?;
                let g = &topo.faces[i];
                Some(Topology::oriented_face(mesh, g.tet.0, g.tet.1))
            })
            .collect();
        return Some(faces);
    }
    let k = BOX_FACES.iter().position(|f| *f == name)?;
    let (axis, max_side) = (k / 2, k % 2 == 1);
    let (lo, hi) = mesh.bounding_box();
    let extent = (0..3).map(|a| hi[a] - lo[a]).fold(0.0, f64::max);
    let plane = if max_side { hi[axis] } else { lo[axis] };
    let tol = 1e-9 * extent;
    Some(
        topo.boundary_faces()
            .filter(|f| {
                f.vertices
                    .iter()
                    .all(|&v| (mesh.vertices[v as usize][axis] - plane).abs() <= tol)
            })
            .map(|f| Topology::oriented_face(mesh, f.tet.0, f.tet.1))
            .collect(),
    )
}

fn parse_axes(axes: &str) -> Option<[bool; 3]> {
    let mut out = [false; 3];
    if axes.is_empty() {
        return None;
    }
    for c in axes.chars() {
        match c {
            'x' => out[0] = true,
            'y' => out[1] = true,
            'z' => out[2] = true,
            _ => return None,
        }
    }
    Some(out)
}

fn amplitude(a: &AmplitudeSpec) -> Amplitude {
    match a {
        AmplitudeSpec::Constant => Amplitude::Constant,
        AmplitudeSpec::Ramp { duration } => Amplitude::Ramp {
            duration: duration.0,
        },
        AmplitudeSpec::SmoothRamp { duration } => Amplitude::SmoothRamp {
            duration: duration.0,
        },
        AmplitudeSpec::Hann { duration } => Amplitude::Hann {
            duration: duration.0,
        },
        AmplitudeSpec::Table(t) => Amplitude::Table(t.clone()),
    }
}

/// The joint law of a scene's `JointLaw(…)` (angles in degrees there, radians here).
fn joint_law(l: &JointLawSpec) -> Result<JointLaw, hfdem_joint::JointError> {
    LawParams {
        penalty: l.penalty.0,
        tensile_strength: l.tensile_strength.0,
        cohesion: l.cohesion.0,
        friction: l.friction.0.to_radians(),
        g_i: l.g_i.0,
        g_ii: l.g_ii.0,
        residual_friction: l.residual_friction.0.to_radians(),
    }
    .build()
}

/// The joint module's configuration: region names resolved, angles in radians.
fn joints_config(
    js: &JointsSpec,
    mesh: &TetMesh,
    text: &str,
    path: &Path,
) -> Result<JointsConfig, SceneError> {
    let mut fracturable = vec![false; mesh.regions.len()];
    for name in &js.fracturable {
        if name == "*" {
            fracturable.iter_mut().for_each(|f| *f = true);
        } else if let Some(r) = mesh.region_index(name) {
            fracturable[r as usize] = true;
        } else {
            return Err(invalid(
                path,
                text,
                &format!("\"{name}\""),
                format!(
                    "fracturable region {name:?} is not in the mesh; regions: {}",
                    mesh.regions.join(", ")
                ),
            ));
        }
    }
    let law = joint_law(&js.law).map_err(|e| invalid(path, text, "JointLaw", e.to_string()))?;
    if js.region_laws.len() >= usize::from(u16::MAX) {
        return Err(invalid(
            path,
            text,
            "region_laws",
            format!(
                "{} region laws: at most {} are allowed",
                js.region_laws.len(),
                u16::MAX - 1
            ),
        ));
    }
    let mut region_laws = Vec::with_capacity(js.region_laws.len());
    for (k, rl) in js.region_laws.iter().enumerate() {
        // the errors of an entry point at its own `RegionLaw(`
        let at_entry = |message: String| {
            let (line, col) = locate_nth(text, "RegionLaw", k);
            SceneError::Invalid {
                path: path.to_path_buf(),
                line,
                col,
                message: format!("region law {}: {message}", k + 1),
            }
        };
        if rl.regions.is_empty() {
            return Err(at_entry("it needs at least one region".into()));
        }
        let mut covers = vec![false; mesh.regions.len()];
        for name in &rl.regions {
            let r = mesh.region_index(name).ok_or_else(|| {
                at_entry(format!(
                    "region {name:?} is not in the mesh; regions: {}",
                    mesh.regions.join(", ")
                ))
            })?;
            covers[r as usize] = true;
        }
        region_laws.push((
            covers,
            joint_law(&rl.law).map_err(|e| at_entry(e.to_string()))?,
        ));
    }
    let (lo, hi) = mesh.bounding_box();
    let extent = (0..3).map(|k| hi[k] - lo[k]).fold(0.0, f64::max);
    let mut pre_existing = Vec::new();
    for p in &js.pre_existing {
        pre_existing.push(match p {
            PreExistingSpec::Disc { center, normal, radius, tolerance, aperture, sealed } => {
                if normal.iter().all(|c| *c == 0.0) {
                    return Err(invalid(path, text, "Disc", "a pre-existing disc needs a non-zero normal".into()));
                }
                PreExisting::Disc { center: *center, normal: *normal, radius: radius.0, tolerance: tolerance.map_or(1e-6 * extent, |t| t.0), aperture: aperture.0, sealed: *sealed }
            }
            PreExistingSpec::Polygon { corners, tolerance, aperture, sealed } => {
                if corners.len() < 3 {
                    return Err(invalid(path, text, "Polygon", format!("a pre-existing polygon needs at least 3 corners, got {}", corners.len())));
                }
                PreExisting::Polygon { corners: corners.clone(), tolerance: tolerance.map_or(1e-6 * extent, |t| t.0), aperture: aperture.0, sealed: *sealed }
            }
            PreExistingSpec::Surface { name, aperture, sealed } => {
                let surface = mesh.surface_index(name).ok_or_else(|| {
                    invalid(path, text, &format!("\"{name}\""), format!("pre-existing fracture surface {name:?} is not in the mesh; surfaces: {}", mesh.surfaces.join(", ")))
                })?;
                // a fracture is a two-sided sheet: an edge of more than two of its triangles
                // (a T-junction or fin) has no consistent pair of faces
                let mut edges: std::collections::HashMap<(u32, u32), u32> = std::collections::HashMap::new();
                for f in mesh.faces.iter().filter(|f| f.surface == surface) {
                    let v = f.vertices;
                    for (a, b) in [(v[0], v[1]), (v[1], v[2]), (v[2], v[0])] {
                        *edges.entry((a.min(b), a.max(b))).or_default() += 1;
                    }
                }
                if let Some((&(a, b), &k)) = edges.iter().filter(|e| *e.1 > 2).min() {
                    let (xa, xb) = (mesh.vertices[a as usize], mesh.vertices[b as usize]);
                    return Err(invalid(path, text, &format!("\"{name}\""), format!(
                        "pre-existing fracture surface {name:?} is not manifold: {k} of its triangles share the edge from vertex {a} at {xa:?} to vertex {b} at {xb:?}; give each sheet its own physical surface (intersecting fractures are allowed as separate surfaces)"
                    )));
                }
                PreExisting::Surface { surface, aperture: aperture.0, sealed: *sealed }
            }
        });
    }
    if !js.interfaces && !fracturable.iter().any(|&f| f) {
        return Err(invalid(
            path,
            text,
            "Joints",
            "joints need a fracturable region or `interfaces: true`".into(),
        ));
    }
    Ok(JointsConfig {
        fracturable,
        interfaces: js.interfaces,
        law,
        region_laws,
        pre_existing,
    })
}

/// The seepage module's configuration: media per tetrahedron (storage S = φ/K_f + (α−φ)/K_s),
/// boundaries resolved to mesh vertices and faces.
fn seepage_config(
    sp: &SeepageSpec,
    scene: &Scene,
    mesh: &TetMesh,
    topo: &Topology,
    text: &str,
    path: &Path,
) -> Result<SeepageConfig, SceneError> {
    for m in &sp.media {
        if m.region != "*" && !mesh.regions.contains(&m.region) {
            return Err(invalid(
                path,
                text,
                &format!("\"{}\"", m.region),
                format!(
                    "seepage medium region {:?} is not in the mesh; regions: {}",
                    m.region,
                    mesh.regions.join(", ")
                ),
            ));
        }
    }
    let kf = sp.fluid.bulk_modulus.0;
    let mut region_medium = Vec::with_capacity(mesh.regions.len());
    for r in &mesh.regions {
        let Some(m) = for_region(&sp.media, r, |m| &m.region) else {
            return Err(invalid(
                path,
                text,
                "media",
                format!(
                    "region {r:?} has no seepage medium: add Medium(region: {r:?}, …) or one for \"*\""
                ),
            ));
        };
        let phi = m.porosity.0;
        if phi >= 1.0 {
            return Err(invalid(
                path,
                text,
                &format!("\"{}\"", m.region),
                format!("porosity {phi} of region {r:?} must be below 1"),
            ));
        }
        let alpha = m.biot.map_or(1.0, |a| a.0);
        if !(alpha > phi && alpha <= 1.0) {
            return Err(invalid(
                path,
                text,
                &format!("\"{}\"", m.region),
                format!("Biot coefficient {alpha} of region {r:?} must lie in (φ = {phi}, 1]"),
            ));
        }
        let ks_term = m.solid_bulk_modulus.map_or(0.0, |ks| (alpha - phi) / ks.0);
        let storage = phi / kf + ks_term;
        let axes = m
            .axes
            .unwrap_or([[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]]);
        let medium =
            hfdem_porous::Medium::anisotropic(m.permeability, axes, sp.fluid.viscosity.0, storage)
                .map_err(|e| {
                    invalid(
                        path,
                        text,
                        &format!("\"{}\"", m.region),
                        format!("seepage medium of region {r:?}: {e}"),
                    )
                })?;
        region_medium.push((medium, alpha));
    }
    let media = mesh
        .tet_region
        .iter()
        .map(|&r| region_medium[r as usize].0)
        .collect();
    let biot = mesh
        .tet_region
        .iter()
        .map(|&r| region_medium[r as usize].1)
        .collect();
    let (mut pressure, mut flux) = (Vec::new(), Vec::new());
    let mut sources = Vec::new();
    for b in &sp.boundary {
        let on = match b {
            SeepageBoundary::Pressure { on, .. } | SeepageBoundary::Flux { on, .. } => on,
            SeepageBoundary::Source { at, rate } => {
                let d = |v: &[f64; 3]| (0..3).map(|k| (v[k] - at[k]).powi(2)).sum::<f64>();
                let (lo, hi) = mesh.bounding_box();
                if (0..3).any(|k| at[k] < lo[k] || at[k] > hi[k]) {
                    return Err(invalid(
                        path,
                        text,
                        "Source",
                        format!(
                            "seepage source at {at:?} is outside the mesh (bounds {lo:?} .. {hi:?})"
                        ),
                    ));
                }
                let v = (0..mesh.vertices.len())
                    .min_by(|&i, &j| d(&mesh.vertices[i]).total_cmp(&d(&mesh.vertices[j])))
                    .unwrap_or(0);
                sources.push((v as u32, *rate));
                continue;
            }
        };
        let faces = surface_faces(mesh, topo, on)
            .filter(|f| !f.is_empty())
            .ok_or_else(|| {
                let mut names: Vec<String> = mesh.surfaces.clone();
                names.extend(BOX_FACES.iter().map(|s| s.to_string()));
                invalid(
                    path,
                    text,
                    &format!("\"{on}\""),
                    format!(
                        "seepage boundary surface {on:?} is not in the mesh; surfaces: {}",
                        names.join(", ")
                    ),
                )
            })?;
        match b {
            SeepageBoundary::Pressure {
                value,
                amplitude: a,
                ..
            } => {
                let mut v: Vec<u32> = faces.iter().flatten().copied().collect();
                v.sort_unstable();
                v.dedup();
                pressure.push((on.clone(), v, *value, amplitude(a)));
            }
            SeepageBoundary::Flux { value, .. } => flux.push((faces, *value)),
            SeepageBoundary::Source { .. } => {}
        }
    }
    let rho = sp.fluid.density.0;
    Ok(SeepageConfig {
        media,
        gravity: scene.gravity.map(|g| [rho * g[0], rho * g[1], rho * g[2]]),
        initial_pressure: sp.initial_pressure,
        pressure,
        flux,
        implicit: sp.solver == SeepageSolver::Implicit,
        rigid: sp.solid == SolidMode::Rigid,
        dt: sp.dt.map(|d| d.0),
        biot,
        sources,
        pore_pressure_on_joints: sp.pore_pressure_on_joints,
    })
}

/// The mesh vertices of a named surface (internal or boundary) or of a box face.
fn surface_vertices(mesh: &TetMesh, topo: &Topology, name: &str) -> Option<Vec<u32>> {
    let mut v: Vec<u32> = match mesh.surface_index(name) {
        Some(s) => mesh
            .faces
            .iter()
            .filter(|f| f.surface == s)
            .flat_map(|f| f.vertices)
            .collect(),
        None => surface_faces(mesh, topo, name)?
            .into_iter()
            .flatten()
            .collect(),
    };
    v.sort_unstable();
    v.dedup();
    Some(v)
}

/// The fracture-flow module's configuration: fluid, apertures, injections and held pressures on
/// mesh vertices.
fn fracture_config(
    fs: &FractureFlowSpec,
    scene: &Scene,
    mesh: &TetMesh,
    topo: &Topology,
    text: &str,
    path: &Path,
) -> Result<FractureFlowConfig, SceneError> {
    let fluid = fs
        .fluid
        .as_ref()
        .or(scene.seepage.as_ref().map(|s| &s.fluid))
        .ok_or_else(|| {
            invalid(
                path,
                text,
                "FractureFlow",
                "fracture_flow needs a `fluid` (or a `seepage` section whose fluid it shares)"
                    .into(),
            )
        })?;
    if scene.joints.is_none() {
        return Err(invalid(
            path,
            text,
            "FractureFlow",
            "fracture_flow needs a `joints` section: pre-existing fractures or fracturable regions make the network".into(),
        ));
    }
    let params = FlowParams {
        viscosity: fluid.viscosity.0,
        bulk_modulus: fluid.bulk_modulus.0,
        aperture_min: fs.aperture_min.0,
        aperture_max: fs.aperture_max.0,
        cavitation: fs.cavitation_pressure,
    };
    if params.aperture_max < params.aperture_min {
        return Err(invalid(
            path,
            text,
            "aperture_max",
            format!(
                "aperture_max {} m is below aperture_min {} m",
                params.aperture_max, params.aperture_min
            ),
        ));
    }
    let unknown = |on: &str, what: &str| {
        let mut names: Vec<String> = mesh.surfaces.clone();
        names.extend(BOX_FACES.iter().map(|s| s.to_string()));
        invalid(
            path,
            text,
            &format!("\"{on}\""),
            format!(
                "{what} surface {on:?} is not in the mesh; surfaces: {}",
                names.join(", ")
            ),
        )
    };
    let (lo, hi) = mesh.bounding_box();
    let outside = |p: &[f64; 3]| (0..3).any(|k| p[k] < lo[k] || p[k] > hi[k]);
    let mut injections = Vec::new();
    for inj in &fs.injection {
        let mut wall = Vec::new();
        let site = match &inj.at {
            SiteSpec::Point(at) => {
                if outside(at) {
                    return Err(invalid(
                        path,
                        text,
                        "Point",
                        format!(
                            "injection {:?} at {at:?} is outside the mesh (bounds {lo:?} .. {hi:?})",
                            inj.name
                        ),
                    ));
                }
                Site::Point(*at)
            }
            SiteSpec::Borehole { from, to, radius } => {
                if outside(from) || outside(to) {
                    return Err(invalid(
                        path,
                        text,
                        "Borehole",
                        format!(
                            "injection {:?}: the borehole {from:?} – {to:?} leaves the mesh (bounds {lo:?} .. {hi:?})",
                            inj.name
                        ),
                    ));
                }
                let d = [to[0] - from[0], to[1] - from[1], to[2] - from[2]];
                let dd = d[0] * d[0] + d[1] * d[1] + d[2] * d[2];
                let near: Vec<u32> = (0..mesh.vertices.len() as u32)
                    .filter(|&v| {
                        let x = mesh.vertices[v as usize];
                        let r = [x[0] - from[0], x[1] - from[1], x[2] - from[2]];
                        let s = if dd > 0.0 {
                            ((r[0] * d[0] + r[1] * d[1] + r[2] * d[2]) / dd).clamp(0.0, 1.0)
                        } else {
                            0.0
                        };
                        let q: [f64; 3] = std::array::from_fn(|k| r[k] - s * d[k]);
                        q[0] * q[0] + q[1] * q[1] + q[2] * q[2] <= radius.0 * radius.0
                    })
                    .collect();
                if near.is_empty() {
                    return Err(invalid(
                        path,
                        text,
                        "Borehole",
                        format!(
                            "injection {:?}: no mesh vertex lies within {} m of the borehole",
                            inj.name, radius.0
                        ),
                    ));
                }
                Site::Vertices(near)
            }
            SiteSpec::Surface(on) => {
                // the pressure of an injection through a surface loads the surface's boundary
                // faces: the wall of the borehole or cavity it stands for
                wall = surface_faces(mesh, topo, on)
                    .unwrap_or_default()
                    .into_iter()
                    .filter(|f| {
                        let mut key = *f;
                        key.sort_unstable();
                        topo.faces
                            .binary_search_by(|g| g.vertices.cmp(&key))
                            .is_ok_and(|i| topo.faces[i].is_boundary())
                    })
                    .collect();
                Site::Vertices(
                    surface_vertices(mesh, topo, on)
                        .filter(|v| !v.is_empty())
                        .ok_or_else(|| unknown(on, "injection"))?,
                )
            }
        };
        let amp = amplitude(&inj.amplitude);
        let control = match (inj.rate, inj.pressure) {
            (Some(q), None) => Control::Rate {
                value: q,
                amplitude: amp,
            },
            (None, Some(p)) => Control::Pressure {
                value: p,
                amplitude: amp,
            },
            _ => {
                return Err(invalid(
                    path,
                    text,
                    &format!("\"{}\"", inj.name),
                    format!(
                        "injection {:?} needs exactly one of `rate` (m³/s) or `pressure` (Pa)",
                        inj.name
                    ),
                ));
            }
        };
        injections.push(Injection {
            name: inj.name.clone(),
            site,
            cavity: inj.cavity.0,
            control,
            wall,
        });
    }
    let mut pressure = Vec::new();
    for b in &fs.boundary {
        let FractureBoundary::Pressure {
            on,
            value,
            amplitude: a,
        } = b;
        let vertices = if on == "fractures" {
            (0..mesh.vertices.len() as u32).collect()
        } else {
            surface_vertices(mesh, topo, on)
                .filter(|v| !v.is_empty())
                .ok_or_else(|| unknown(on, "fracture-flow boundary"))?
        };
        pressure.push((on.clone(), vertices, *value, amplitude(a)));
    }
    let leak_off = match fs.leak_off {
        LeakOffSpec::Auto if scene.seepage.is_some() => LeakOff::Continuity,
        LeakOffSpec::Auto | LeakOffSpec::None => LeakOff::None,
        LeakOffSpec::Continuity => {
            if scene.seepage.is_none() {
                return Err(invalid(
                    path,
                    text,
                    "Continuity",
                    "leak_off: Continuity needs a `seepage` section (the matrix the fluid leaks into)".into(),
                ));
            }
            LeakOff::Continuity
        }
        LeakOffSpec::Exchange(l) => LeakOff::Exchange(l.0),
    };
    Ok(FractureFlowConfig {
        params,
        initial_pressure: fs.initial_pressure,
        injections,
        pressure,
        leak_off,
        network: match fs.network {
            NetworkSpec::Damaged => NetworkRule::Damaged,
            NetworkSpec::Broken => NetworkRule::Broken,
        },
        implicit: fs.solver == SeepageSolver::Implicit,
        rigid: fs.solid == SolidMode::Rigid,
        dt: fs.dt.map(|d| d.0),
    })
}

/// Builds the mesh and the model configuration of `scene`. `text` is the scene's source (for the
/// line and column of errors) and `path` its file (for errors and relative mesh paths).
pub fn build(scene: &Scene, text: &str, path: &Path) -> Result<Built, SceneError> {
    if scene.time.end.is_none() && scene.time.steps.is_none() {
        return Err(invalid(
            path,
            text,
            "time",
            "time needs `end` (s) or `steps` (or both)".into(),
        ));
    }
    let mut mesh = load_mesh(scene, text, path)?;
    let renumber = match scene.mesh_order {
        MeshOrder::Auto => matches!(scene.mesh, MeshSource::File { .. }),
        MeshOrder::Hilbert => true,
        MeshOrder::AsGiven => false,
    };
    let source_tet = if renumber {
        mesh.renumber_along_hilbert()
    } else {
        (0..mesh.tets.len() as u32).collect()
    };
    let topo = Topology::build(&mesh);
    // Materials by region: a named region first, then "*".
    let regions = &mesh.regions;
    for m in &scene.materials {
        if m.region != "*" && !regions.contains(&m.region) {
            return Err(invalid(
                path,
                text,
                &format!("\"{}\"", m.region),
                format!(
                    "material region {:?} is not in the mesh; regions: {}",
                    m.region,
                    regions.join(", ")
                ),
            ));
        }
    }
    let mut region_material = Vec::with_capacity(regions.len());
    for r in regions {
        let Some(spec) = for_region(&scene.materials, r, |m| &m.region) else {
            return Err(invalid(
                path,
                text,
                "materials",
                format!(
                    "region {r:?} has no material: add Material(region: {r:?}, …) or one for \"*\""
                ),
            ));
        };
        let mat = Material::new(spec.density.0, spec.young.0, spec.poisson.0).map_err(|e| {
            invalid(
                path,
                text,
                &format!("\"{}\"", spec.region),
                format!("material for region {:?}: {e}", spec.region),
            )
        })?;
        region_material.push(mat);
    }
    let materials: Vec<Material> = mesh
        .tet_region
        .iter()
        .map(|&r| region_material[r as usize])
        .collect();
    // In-situ stress.
    let prestress = if scene.in_situ.is_empty() {
        None
    } else {
        let mut region_stress = vec![[0.0; 6]; regions.len()];
        for s in &scene.in_situ {
            let targets: Vec<usize> = if s.region == "*" {
                (0..regions.len()).collect()
            } else {
                match regions.iter().position(|r| r == &s.region) {
                    Some(i) => vec![i],
                    None => {
                        return Err(invalid(
                            path,
                            text,
                            &format!("\"{}\"", s.region),
                            format!(
                                "in-situ stress region {:?} is not in the mesh; regions: {}",
                                s.region,
                                regions.join(", ")
                            ),
                        ));
                    }
                }
            };
            for i in targets {
                region_stress[i] = s.stress;
            }
        }
        Some(
            mesh.tet_region
                .iter()
                .map(|&r| region_stress[r as usize])
                .collect(),
        )
    };
    // Boundary conditions.
    let mut constraints = Vec::new();
    let mut face_loads = Vec::new();
    let mut region_constraints = Vec::new();
    let mut platens = Vec::new();
    // (vertex, axis) → the surface that prescribes it, the velocity there and its amplitude
    let mut held_by: std::collections::HashMap<(u32, usize), (String, f64, Amplitude)> =
        std::collections::HashMap::new();
    for b in &scene.boundary {
        let on = b.on();
        let unknown = || {
            let mut names: Vec<String> = mesh.surfaces.clone();
            names.extend(BOX_FACES.iter().map(|s| s.to_string()));
            names.dedup();
            invalid(
                path,
                text,
                &format!("\"{on}\""),
                format!(
                    "surface {on:?} is not in the mesh; surfaces: {}; regions: {}",
                    names.join(", "),
                    mesh.regions.join(", ")
                ),
            )
        };
        // A surface (or box face) first; else a region, whose every node a constraint holds.
        let faces = surface_faces(&mesh, &topo, on);
        let region = if faces.is_none() {
            mesh.region_index(on)
        } else {
            None
        };
        if faces.is_none() && region.is_none() {
            return Err(unknown());
        }
        let faces = faces.unwrap_or_default();
        if region.is_none() && faces.is_empty() {
            return Err(invalid(
                path,
                text,
                &format!("\"{on}\""),
                format!("surface {on:?} has no boundary faces"),
            ));
        }
        let mut nodes: Vec<u32> = faces.iter().flatten().copied().collect();
        nodes.sort_unstable();
        nodes.dedup();
        let bad_axes = |axes: &str| {
            invalid(
                path,
                text,
                &format!("\"{axes}\""),
                format!(
                    "axes {axes:?} is not allowed: use a combination of x, y, z such as \"xyz\" or \"z\""
                ),
            )
        };
        let constraint = match b {
            Boundary::Fixed { axes, .. } => Some(Constraint {
                name: on.to_string(),
                nodes,
                axes: parse_axes(axes).ok_or_else(|| bad_axes(axes))?,
                velocity: [0.0; 3],
                gradient: None,
                amplitude: Amplitude::Constant,
            }),
            Boundary::Velocity {
                axes,
                value,
                gradient,
                amplitude: a,
                ..
            } => Some(Constraint {
                name: on.to_string(),
                nodes,
                axes: parse_axes(axes).ok_or_else(|| bad_axes(axes))?,
                velocity: *value,
                gradient: *gradient,
                amplitude: amplitude(a),
            }),
            Boundary::Platen {
                axis,
                force,
                amplitude: a,
                ..
            } => {
                if region.is_some() {
                    return Err(invalid(
                        path,
                        text,
                        &format!("\"{on}\""),
                        format!("{on:?} is a region: a platen acts on a surface"),
                    ));
                }
                platens.push(Platen {
                    name: on.to_string(),
                    nodes: nodes.clone(),
                    axis: axis.index(),
                    force: *force,
                    amplitude: amplitude(a),
                });
                None
            }
            Boundary::Traction { .. } | Boundary::Pressure { .. } if region.is_some() => {
                return Err(invalid(
                    path,
                    text,
                    &format!("\"{on}\""),
                    format!("{on:?} is a region: tractions and pressures act on surfaces"),
                ));
            }
            Boundary::Traction {
                value,
                amplitude: a,
                ..
            } => {
                face_loads.push(FaceLoad::new(
                    on,
                    faces,
                    FaceLoadKind::Traction(*value),
                    amplitude(a),
                    &mesh.vertices,
                ));
                None
            }
            Boundary::Pressure {
                value,
                amplitude: a,
                ..
            } => {
                face_loads.push(FaceLoad::new(
                    on,
                    faces,
                    FaceLoadKind::Pressure(*value),
                    amplitude(a),
                    &mesh.vertices,
                ));
                None
            }
        };
        // Two conditions on one node and axis must agree, or the later would silently win.
        let prescribed: Vec<(u32, usize, f64, Amplitude)> = match (&constraint, region) {
            (Some(c), None) => c
                .nodes
                .iter()
                .flat_map(|&n| {
                    let x = mesh.vertices[n as usize];
                    (0..3).filter(|&k| c.axes[k]).map(move |k| {
                        let g = c
                            .gradient
                            .map_or(0.0, |g| g[k][0] * x[0] + g[k][1] * x[1] + g[k][2] * x[2]);
                        (n, k, c.velocity[k] + g, c.amplitude.clone())
                    })
                })
                .collect(),
            (None, None) => match b {
                Boundary::Platen { axis, .. } => platens
                    .last()
                    .map(|p| {
                        p.nodes
                            .iter()
                            .map(|&n| (n, axis.index(), f64::NAN, Amplitude::Constant))
                            .collect()
                    })
                    .unwrap_or_default(),
                _ => Vec::new(),
            },
            _ => Vec::new(),
        };
        for (n, k, v, amp) in prescribed {
            match held_by.get(&(n, k)) {
                None => {
                    held_by.insert((n, k), (on.to_string(), v, amp));
                }
                Some((first, v0, amp0)) => {
                    // a platen (NaN) agrees with nothing; zero velocities agree whatever the amplitude
                    let same = v == *v0 && (v == 0.0 || amp == *amp0);
                    if !same {
                        let x = mesh.vertices[n as usize];
                        let show = |v: f64| {
                            if v.is_nan() {
                                "a platen's force".to_string()
                            } else {
                                format!("{v} m/s")
                            }
                        };
                        return Err(invalid(
                            path,
                            text,
                            &format!("\"{on}\""),
                            format!(
                                "boundary conditions on {first:?} and {on:?} conflict: both prescribe the {} motion of vertex {n} at ({}, {}, {}) m, as {} and as {}; give the shared nodes one condition (restrict the axes of one, or split the surface)",
                                ["x", "y", "z"][k],
                                x[0],
                                x[1],
                                x[2],
                                show(*v0),
                                show(v)
                            ),
                        ));
                    }
                }
            }
        }
        match (constraint, region) {
            (Some(c), Some(r)) => region_constraints.push((r, c)),
            (Some(c), None) => constraints.push(c),
            _ => {}
        }
    }
    let damping = match scene.damping {
        DampingSpec::None => Damping::None,
        DampingSpec::Seed => Damping::Seed,
        DampingSpec::Critical(f) => Damping::Critical { fraction: f.0 },
        DampingSpec::Rate(a) => Damping::Rate(a.0),
    };
    let mut initial_velocity = Vec::new();
    for iv in &scene.initial_velocity {
        let Some(r) = mesh.region_index(&iv.region) else {
            return Err(invalid(
                path,
                text,
                &format!("\"{}\"", iv.region),
                format!(
                    "initial velocity region {:?} is not in the mesh; regions: {}",
                    iv.region,
                    mesh.regions.join(", ")
                ),
            ));
        };
        initial_velocity.push((r, iv.value));
    }
    let contact = match &scene.contact {
        None => hfdem_coupling::ContactMode::None,
        Some(c) => match c.mode {
            crate::ContactModeSpec::None => hfdem_coupling::ContactMode::None,
            crate::ContactModeSpec::BrokenJoints => hfdem_coupling::ContactMode::BrokenJoints,
            crate::ContactModeSpec::Full => {
                let shortest = mesh
                    .tets
                    .iter()
                    .flat_map(|t| {
                        let p = t.map(|v| mesh.vertices[v as usize]);
                        [(0, 1), (0, 2), (0, 3), (1, 2), (1, 3), (2, 3)].map(|(a, b)| {
                            (0..3)
                                .map(|k| (p[a][k] - p[b][k]).powi(2))
                                .sum::<f64>()
                                .sqrt()
                        })
                    })
                    .fold(f64::INFINITY, f64::min);
                hfdem_coupling::ContactMode::Full(hfdem_contact::ContactParams {
                    penalty: c.penalty.0,
                    friction: c.friction.map_or(0.0, |d| d.0.to_radians().tan()),
                    buffer: c.buffer.map_or(0.25 * shortest, |b| b.0),
                    normal_damping: c.normal_damping.map_or(0.0, |x| x.0),
                })
            }
        },
    };
    let config = ModelConfig {
        mechanics: MechanicsConfig {
            materials,
            strain: match scene.strain {
                Strain::GreenLagrange => StrainMeasure::GreenLagrange,
                Strain::Small => StrainMeasure::Small,
            },
            prestress,
            damping,
            constraints,
            region_constraints,
            platens,
            face_loads,
            gravity: scene.gravity,
            dt_factor: scene.time.safety.0,
            mass_scaling: match scene.time.mass_scaling {
                None => 1.0,
                Some(s) if s.0 >= 1.0 => s.0,
                Some(s) => {
                    return Err(invalid(
                        path,
                        text,
                        "mass_scaling",
                        format!(
                            "mass_scaling {} must be ≥ 1: it multiplies the density (1 is none)",
                            s.0
                        ),
                    ));
                }
            },
            initial_velocity,
        },
        joints: match &scene.joints {
            None => None,
            Some(js) => Some(joints_config(js, &mesh, text, path)?),
        },
        seepage: match &scene.seepage {
            None => None,
            Some(sp) => Some(seepage_config(sp, scene, &mesh, &topo, text, path)?),
        },
        fracture: match &scene.fracture_flow {
            None => None,
            Some(fs) => Some(fracture_config(fs, scene, &mesh, &topo, text, path)?),
        },
        contact,
    };
    Ok(Built {
        mesh,
        config,
        end: scene.time.end.map(|e| e.0),
        steps: scene.time.steps,
        output: scene.output.clone(),
        source_tet,
    })
}
