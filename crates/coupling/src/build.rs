//! Building a model ([`Model::new`]): the modules a configuration asks for, over one mesh, in the
//! order they depend on each other — the solid's nodes (split where there are joints), the
//! joints with their pre-existing fractures and in-situ tractions, the boundaries carried to the
//! nodes, contact, the stable step over every force contribution, the fluids, and the model's
//! step and warnings.

use hfdem_contact::ContactSet;
use hfdem_joint::{Joint, JointSet, kinematics};
use hfdem_mech::{
    Constraint, ElasticTets, FaceLoad, Integrator, Material, Mirror, NodalState, Platen,
};
use hfdem_mesh::fdem::{FdemMesh, MirrorPlane, split};
use hfdem_mesh::{TetMesh, Topology};

use crate::boundary::{
    SurfaceFace, add_region_constraints, carry_boundaries, carry_platens, contact_surface,
    free_surface, injection_walls, set_initial_velocity,
};
use crate::contribution::{BoundInput, ForceContribution, stable_omega_squared};
use crate::diagnostics::snap_back_warnings;
use crate::{
    ContactMode, CouplingError, FractureFlowConfig, FractureModule, JointsConfig, MechanicsConfig,
    Model, ModelConfig, PreExisting, SeepageConfig, SeepageModule, StepProfile, Warning,
};

/// The solid's nodes and what acts on them, on mesh vertices or, with joints, on split nodes.
struct Solid {
    nodes: Vec<[f64; 3]>,
    tet_nodes: Vec<[u32; 4]>,
    fdem: Option<FdemMesh>,
    joints: Option<JointSet>,
    constraints: Vec<Constraint>,
    face_loads: Vec<FaceLoad>,
    platens: Vec<Platen>,
    /// Per injection: the wall faces its pressure loads.
    wall_nodes: Vec<Vec<[u32; 3]>>,
    /// Joints whose in-situ traction is at or beyond their strength.
    overstressed: usize,
    /// Planes of symmetry and their ghost nodes.
    mirrors: Vec<Mirror>,
}

impl Model {
    /// Builds the modules the configuration needs and computes the stable step.
    ///
    /// With joints, the mesh is split (own nodes per tetrahedron in fracturable regions) and
    /// boundary conditions given on mesh vertices and boundary faces are carried over to the split
    /// nodes.
    pub fn new(mesh: TetMesh, cfg: ModelConfig) -> Result<Model, CouplingError> {
        let mut m = cfg.mechanics;
        check_controls(&m, &mesh)?;
        let scaled = scaled_materials(&m);
        let mut modules = vec!["mechanics"];
        // the mesh's faces, for the split and for contact's free surface: built once, when needed
        let mut topo: Option<Topology> = None;
        let solid = match &cfg.joints {
            None => Solid::continuum(&mesh, &mut m),
            Some(jc) => {
                modules.push("joints");
                let topo = topo.get_or_insert_with(|| Topology::build(&mesh));
                jointed_solid(
                    &mesh,
                    topo,
                    jc,
                    &mut m,
                    (cfg.fracture.as_ref(), cfg.seepage.is_some()),
                )?
            }
        };
        let Solid {
            tet_nodes,
            fdem,
            joints,
            mut constraints,
            ..
        } = solid;
        add_region_constraints(&mesh, &tet_nodes, m.region_constraints, &mut constraints);
        let tets = ElasticTets::new(&solid.nodes, &tet_nodes, &scaled, m.strain, m.prestress)?;
        let mut state = NodalState::new(solid.nodes, &tets);
        // a ghost weighs what its node does: the joint between them then vibrates as the joint
        // of the whole symmetric body (the stable step's bound, the fluid's stiffness)
        for &[g, r] in solid.mirrors.iter().flat_map(|m| &m.pairs) {
            state.mass[g as usize] = state.mass[r as usize];
        }
        set_initial_velocity(&mesh, &tet_nodes, &m.initial_velocity, &mut state);
        let (contact, boundary_faces) = match cfg.contact {
            ContactMode::Full(params) => {
                modules.push("contact");
                let topo = topo.get_or_insert_with(|| Topology::build(&mesh));
                contact_set(
                    params,
                    topo,
                    &tet_nodes,
                    &state,
                    (fdem.as_ref(), joints.as_ref()),
                )?
            }
            _ => (None, Vec::new()),
        };
        let mirror_axes: Vec<usize> = solid.mirrors.iter().map(|m| m.axis).collect();
        let omega_fundamental = fundamental_frequency(&mesh, &scaled, &mirror_axes);
        let mut damping = m.damping.nodal_rates(&tets, &state.mass, omega_fundamental);
        for &[g, r] in solid.mirrors.iter().flat_map(|m| &m.pairs) {
            damping[g as usize] = damping[r as usize];
        }
        let alpha_max = damping.iter().cloned().fold(0.0, f64::max);
        let undrained = match &cfg.seepage {
            Some(sc) => SeepageModule::undrained_moduli(sc)?,
            None => None,
        };
        let w2_solid = solid_bound(
            &tets,
            joints.as_ref(),
            contact.as_ref(),
            &state,
            undrained.as_deref(),
        );
        let stable_dt = hfdem_mech::stable_time_step(w2_solid.sqrt(), alpha_max);
        let mut integrator = Integrator::new(
            state.len(),
            m.dt_factor * stable_dt,
            damping,
            constraints,
            solid.face_loads,
            // weight is the true mass's: m_scaled · g/s
            m.gravity.map(|g| g.map(|c| c / m.mass_scaling)),
        )
        .with_platens(solid.platens)
        .with_mirrors(solid.mirrors);
        let mut warnings = solid_warnings(joints.as_ref(), solid.overstressed);
        let (mut seepage, mut fracture) = fluids(
            cfg.seepage,
            cfg.fracture,
            &mesh,
            (fdem.as_ref(), joints.as_ref()),
            &state,
            solid.wall_nodes,
            &mut modules,
        )?;
        let room = FluidRoom {
            alpha_max,
            w2_solid,
        };
        model_step(
            &mut integrator,
            (fracture.as_mut(), seepage.as_ref()),
            (joints.as_ref(), &state),
            (m.dt_factor, room),
            (&mut warnings, &mut modules),
        )?;
        if let Some(s) = seepage.as_mut() {
            s.prefactor(integrator.dt)?;
        }
        Ok(Model {
            mesh,
            fdem,
            joints,
            seepage,
            fracture,
            contact,
            boundary_faces,
            tets,
            state,
            integrator,
            stable_dt,
            omega_fundamental,
            modules: modules.into_iter().map(String::from).collect(),
            profile: StepProfile::default(),
            mass_scaling: m.mass_scaling,
            warnings,
        })
    }
}

impl Solid {
    /// A solid without joints: the mesh's own vertices, the conditions as given.
    fn continuum(mesh: &TetMesh, m: &mut MechanicsConfig) -> Solid {
        Solid {
            nodes: mesh.vertices.clone(),
            tet_nodes: mesh.tets.clone(),
            fdem: None,
            joints: None,
            constraints: std::mem::take(&mut m.constraints),
            face_loads: std::mem::take(&mut m.face_loads),
            platens: std::mem::take(&mut m.platens),
            wall_nodes: Vec::new(),
            overstressed: 0,
            mirrors: Vec::new(),
        }
    }
}

/// The fluid modules the configuration asks for: the matrix seepage, then the fracture flow on
/// the split solid's joints.
fn fluids(
    seepage: Option<SeepageConfig>,
    fracture: Option<FractureFlowConfig>,
    mesh: &TetMesh,
    (fdem, joints): (Option<&FdemMesh>, Option<&JointSet>),
    state: &NodalState,
    wall_nodes: Vec<Vec<[u32; 3]>>,
    modules: &mut Vec<&'static str>,
) -> Result<(Option<SeepageModule>, Option<FractureModule>), CouplingError> {
    let seepage = match seepage {
        None => None,
        Some(sc) => {
            let s = SeepageModule::new(mesh, sc)?;
            modules.push("seepage");
            Some(s)
        }
    };
    let fracture = match fracture {
        None => None,
        Some(fc) => {
            let module =
                fracture_module(fc, fdem, joints, seepage.as_ref(), state, mesh, wall_nodes)?;
            modules.push("fracture-flow");
            Some(module)
        }
    };
    Ok((seepage, fracture))
}

/// The model's step once the fluids are in: the fluid step where the solid is rigid (it is then
/// not stepped), the subcycling warnings, and the fluid's stiffness fitted into the room the
/// solid's step leaves.
fn model_step(
    integrator: &mut Integrator,
    (fracture, seepage): (Option<&mut FractureModule>, Option<&SeepageModule>),
    (joints, state): (Option<&JointSet>, &NodalState),
    (dt_factor, room): (f64, FluidRoom),
    (warnings, modules): (&mut Vec<Warning>, &mut Vec<&'static str>),
) -> Result<(), CouplingError> {
    if rigid_model_step(
        integrator,
        fracture.as_deref(),
        seepage,
        dt_factor,
        warnings,
    )? {
        modules.retain(|m| *m != "mechanics");
    }
    if !(integrator.dt > 0.0 && integrator.dt.is_finite()) {
        return Err(CouplingError::TimeStep {
            dt: integrator.dt,
            stable: hfdem_mech::stable_time_step(room.w2_solid.sqrt(), room.alpha_max),
        });
    }
    subcycling_warnings(integrator, fracture.as_deref(), seepage, warnings);
    if let (Some(f), Some(js)) = (fracture, joints)
        && !f.config.rigid
        && let Some(w) = room.scale_fluid(integrator.dt, f, js, state)
    {
        warnings.push(w);
    }
    Ok(())
}

/// Contact over the free surface of the solid as built (the boundary faces, the broken joints'
/// faces); the first search is done, so the stable step's bound counts its candidates.
fn contact_set(
    params: hfdem_contact::ContactParams,
    topo: &Topology,
    tet_nodes: &[[u32; 4]],
    state: &NodalState,
    (fdem, joints): (Option<&FdemMesh>, Option<&JointSet>),
) -> Result<(Option<ContactSet>, Vec<SurfaceFace>), CouplingError> {
    let faces = free_surface(topo, tet_nodes);
    let node_vertex = fdem.map_or_else(
        || (0..state.len() as u32).collect(),
        |f| f.node_vertex.clone(),
    );
    let mut set = ContactSet::new(params, tet_nodes.to_vec(), node_vertex)?;
    let surface = contact_surface(&faces, joints, fdem);
    set.rebuild(&state.position, &surface);
    Ok((Some(set), faces))
}

/// The warnings of the solid as built: joints whose law snaps back at their size, joints
/// overstressed by the in-situ stress.
fn solid_warnings(joints: Option<&JointSet>, overstressed: usize) -> Vec<Warning> {
    let mut warnings: Vec<Warning> = joints.map_or_else(Vec::new, snap_back_warnings);
    if overstressed > 0 {
        warnings.push(Warning::Overstressed {
            joints: overstressed,
        });
    }
    warnings
}

/// The solid's ω² bound: the sum of the bounds of the tetrahedra, the joints and contact.
fn solid_bound(
    tets: &ElasticTets,
    joints: Option<&JointSet>,
    contact: Option<&ContactSet>,
    state: &NodalState,
    undrained: Option<&[f64]>,
) -> f64 {
    let mut parts: Vec<&dyn ForceContribution> = vec![tets];
    parts.extend(joints.map(|j| j as &dyn ForceContribution));
    parts.extend(contact.map(|c| c as &dyn ForceContribution));
    let input = BoundInput {
        reference: &state.reference,
        mass: &state.mass,
        undrained,
    };
    stable_omega_squared(&parts, &input)
}

/// The fracture-flow module, once the solid modes agree and a rigid implicit flow has its step.
fn fracture_module(
    fc: FractureFlowConfig,
    fdem: Option<&FdemMesh>,
    joints: Option<&JointSet>,
    seepage: Option<&SeepageModule>,
    state: &NodalState,
    mesh: &TetMesh,
    wall_nodes: Vec<Vec<[u32; 3]>>,
) -> Result<FractureModule, CouplingError> {
    let (Some(fd), Some(js)) = (fdem, joints) else {
        return Err(CouplingError::FractureFlowWithoutJoints);
    };
    if let Some(s) = seepage
        && s.config.rigid != fc.rigid
    {
        return Err(CouplingError::SolidModesDisagree {
            seepage_rigid: s.config.rigid,
        });
    }
    if fc.rigid && fc.implicit && fc.dt.is_none() {
        return Err(CouplingError::MissingStep {
            module: "fracture flow",
            field: "fracture_flow.dt",
        });
    }
    FractureModule::new(
        fc,
        fd,
        js,
        &state.position,
        &mesh.vertices,
        seepage.is_some(),
        wall_nodes,
    )
}

/// The room the step leaves for the fluid's stiffness in the joints: the central-difference
/// limit ω² = (4 − 2α Δt)/Δt² at the step taken, less the solid's bound.
struct FluidRoom {
    alpha_max: f64,
    w2_solid: f64,
}

impl FluidRoom {
    /// Scales the fluid's stiffness where it would not fit; the warning, if any vertex was.
    fn scale_fluid(
        &self,
        dt: f64,
        f: &mut FractureModule,
        js: &JointSet,
        state: &NodalState,
    ) -> Option<Warning> {
        let allowed = (4.0 - 2.0 * self.alpha_max * dt) / (dt * dt);
        let n = f.set_spare(
            (allowed - self.w2_solid).max(0.0),
            js,
            &state.position,
            &state.mass,
        );
        (n > 0).then_some(Warning::FluidStiffnessScaled {
            vertices: n,
            min_ratio: f.min_bulk_ratio,
        })
    }
}

/// A mesh with tetrahedra, the step factor in (0, 1] and the density scaling a finite factor ≥ 1.
fn check_controls(m: &MechanicsConfig, mesh: &TetMesh) -> Result<(), CouplingError> {
    if mesh.tets.is_empty() {
        return Err(CouplingError::EmptyMesh);
    }
    if !(m.dt_factor > 0.0 && m.dt_factor <= 1.0) {
        return Err(CouplingError::StepFactor(m.dt_factor));
    }
    if !(m.mass_scaling >= 1.0 && m.mass_scaling.is_finite()) {
        return Err(CouplingError::MassScaling(m.mass_scaling));
    }
    Ok(())
}

/// The materials with the density scaling applied.
fn scaled_materials(m: &MechanicsConfig) -> Vec<Material> {
    m.materials
        .iter()
        .map(|mt| Material {
            density: mt.density * m.mass_scaling,
            ..*mt
        })
        .collect()
}

/// Fundamental-mode estimate for fraction-of-critical damping: ω₁ ≈ π c_s / L with L the largest
/// extent of the body (a half wavelength of the slowest shear wave across it). Across a mirror
/// plane (`mirror_axes`) the body is the mesh and its image: twice the mesh's extent, so that a
/// body modelled on one side is damped as the whole one.
fn fundamental_frequency(mesh: &TetMesh, materials: &[Material], mirror_axes: &[usize]) -> f64 {
    let (lo, hi) = mesh.bounding_box();
    let extent = (0..3)
        .map(|k| {
            let e = hi[k] - lo[k];
            if mirror_axes.contains(&k) { 2.0 * e } else { e }
        })
        .fold(0.0, f64::max);
    let cs = materials
        .iter()
        .map(|x| x.s_wave_speed())
        .fold(f64::INFINITY, f64::min);
    std::f64::consts::PI * cs / extent
}

/// The solid of a model with joints: the FDEM split, the joint set with its laws, pre-existing
/// fractures and in-situ tractions, the mirror planes, and every boundary carried to the split
/// nodes (taken out of `m`); `matrix`: the model has seepage.
fn jointed_solid(
    mesh: &TetMesh,
    topo: &Topology,
    jc: &JointsConfig,
    m: &mut MechanicsConfig,
    (fracture, matrix): (Option<&crate::FractureFlowConfig>, bool),
) -> Result<Solid, CouplingError> {
    let planes = mirror_planes(mesh, topo, jc, m, (fracture, matrix))?;
    let fdem = split(mesh, topo, &jc.fracturable, jc.interfaces, &planes);
    let mut set = joint_set(mesh, &fdem, jc)?;
    mark_pre_existing(mesh, &fdem, jc, &mut set)?;
    let overstressed = match &m.prestress {
        Some(pre) => apply_in_situ(&fdem, pre, &mut set, &jc.mirrors)?,
        None => 0,
    };
    let mirrors = planes
        .iter()
        .zip(&jc.mirrors)
        .enumerate()
        .map(|(p, (plane, (name, _)))| Mirror {
            name: name.clone(),
            axis: plane.axis,
            at: plane.at,
            pairs: fdem
                .ghosts
                .iter()
                .filter(|g| g.plane as usize == p)
                .map(|g| [g.node, g.real])
                .collect(),
        })
        .collect();
    let (constraints, face_loads) = carry_boundaries(
        mesh,
        topo,
        &fdem,
        std::mem::take(&mut m.constraints),
        std::mem::take(&mut m.face_loads),
    )?;
    let mut platens = std::mem::take(&mut m.platens);
    carry_platens(mesh, topo, &fdem, &mut platens)?;
    let wall_nodes = match fracture {
        Some(fc) => injection_walls(mesh, topo, &fdem, fc)?,
        None => Vec::new(),
    };
    Ok(Solid {
        nodes: fdem.nodes.clone(),
        tet_nodes: fdem.tets.clone(),
        fdem: Some(fdem),
        joints: Some(set),
        constraints,
        face_loads,
        platens,
        wall_nodes,
        overstressed,
        mirrors,
    })
}

/// The mirror planes of the joints' configuration, once the scene is symmetric about each: no
/// gravity across a plane, and no leak-off into a matrix (`matrix`: the model has seepage), whose
/// share in the mirrored rock is not modelled.
fn mirror_planes(
    mesh: &TetMesh,
    topo: &Topology,
    jc: &JointsConfig,
    m: &MechanicsConfig,
    (fracture, matrix): (Option<&crate::FractureFlowConfig>, bool),
) -> Result<Vec<MirrorPlane>, CouplingError> {
    let mut planes = Vec::with_capacity(jc.mirrors.len());
    for (name, faces) in &jc.mirrors {
        let bad = |reason: String| CouplingError::Mirror {
            name: name.clone(),
            reason,
        };
        let plane = MirrorPlane::of_faces(mesh, topo, faces).map_err(bad)?;
        if m.gravity.is_some_and(|g| g[plane.axis] != 0.0) {
            return Err(bad(
                "gravity has a component across it, so the rock beyond is not this one's mirror image".into(),
            ));
        }
        if matrix && fracture.is_some_and(|f| f.leak_off != crate::LeakOff::None) {
            return Err(bad(
                "the fracture leaks off into the matrix, and the leak-off into the mirrored rock is not modelled: mesh the whole body".into(),
            ));
        }
        planes.push(plane);
    }
    Ok(planes)
}

/// The joints of the split (size h = the shortest edge of each face) with their laws: each
/// joint's law is the first `region_laws` entry covering both of its tetrahedra's regions, else
/// the scene's `law`.
fn joint_set(
    mesh: &TetMesh,
    fdem: &FdemMesh,
    jc: &JointsConfig,
) -> Result<JointSet, CouplingError> {
    let list: Vec<Joint> = fdem
        .joints
        .iter()
        .map(|j| {
            let p = j.a.map(|i| fdem.nodes[i as usize]);
            let e = |u: usize, v: usize| {
                ((0..3).map(|k| (p[u][k] - p[v][k]).powi(2)).sum::<f64>()).sqrt()
            };
            Joint {
                a: j.a,
                b: j.b,
                h: e(0, 1).min(e(1, 2)).min(e(2, 0)),
            }
        })
        .collect();
    let region = |t: u32| mesh.tet_region[t as usize] as usize;
    let law_of: Vec<u16> = fdem
        .joints
        .iter()
        .map(|jf| {
            let (ra, rb) = (region(jf.tet_a), region(jf.tet_b));
            jc.region_laws
                .iter()
                .position(|(covers, _)| covers[ra] && covers[rb])
                .map_or(0, |k| k as u16 + 1)
        })
        .collect();
    let laws = std::iter::once(jc.law)
        .chain(jc.region_laws.iter().map(|(_, l)| *l))
        .collect();
    Ok(JointSet::new(list, laws, law_of)?)
}

/// Marks the joints of each pre-existing fracture broken (and sealed ones sealed); refuses one
/// that lies on no joint.
fn mark_pre_existing(
    mesh: &TetMesh,
    fdem: &FdemMesh,
    jc: &JointsConfig,
    set: &mut JointSet,
) -> Result<(), CouplingError> {
    for (k, pre) in jc.pre_existing.iter().enumerate() {
        let (ids, aperture, sealed) = match pre {
            PreExisting::Disc {
                center,
                normal,
                radius,
                tolerance,
                aperture,
                sealed,
            } => (
                fdem.joints_on_disc(*center, *normal, *radius, *tolerance),
                *aperture,
                *sealed,
            ),
            PreExisting::Polygon {
                corners,
                tolerance,
                aperture,
                sealed,
            } => (
                fdem.joints_on_polygon(corners, *tolerance),
                *aperture,
                *sealed,
            ),
            PreExisting::Surface {
                surface,
                aperture,
                sealed,
            } => (fdem.joints_on_surface(mesh, *surface), *aperture, *sealed),
        };
        if ids.is_empty() {
            // asked for and silently absent would be worse than refused
            // a surface by its name, and where its joints must be
            let what = match pre {
                PreExisting::Surface { surface, .. } => format!(
                    "mesh surface {:?}: a fracture surface carries joints only where it lies inside a fracturable region or, with `interfaces`, between two regions",
                    mesh.surfaces
                        .get(*surface as usize)
                        .map_or("?", String::as_str)
                ),
                _ => pre.describe(),
            };
            return Err(CouplingError::PreExistingOnNoJoint { index: k + 1, what });
        }
        for j in ids {
            set.set_pre_existing(j, aperture);
            if sealed {
                set.seal(j);
            }
        }
    }
    Ok(())
}

/// In-situ stress: every joint starts carrying σ₀·n, so the body starts in equilibrium. Returns
/// the number of joints whose traction is at or beyond their strength.
/// A mirror joint's stress must have no shear on its plane (the body would not be symmetric).
fn apply_in_situ(
    fdem: &FdemMesh,
    prestress: &[[f64; 6]],
    set: &mut JointSet,
    mirrors: &[(String, Vec<[u32; 3]>)],
) -> Result<usize, CouplingError> {
    let mut overstressed = 0;
    for (j, jf) in fdem.joints.iter().enumerate() {
        let s = prestress[jf.tet_a as usize];
        let n = kinematics(&set.joints()[j], &fdem.nodes).normal;
        let t = [
            s[0] * n[0] + s[5] * n[1] + s[4] * n[2],
            s[5] * n[0] + s[1] * n[1] + s[3] * n[2],
            s[4] * n[0] + s[3] * n[1] + s[2] * n[2],
        ];
        if fdem.is_ghost(jf.a[0]) {
            let normal = t[0] * n[0] + t[1] * n[1] + t[2] * n[2];
            let shear = (0..3)
                .map(|k| (t[k] - normal * n[k]).powi(2))
                .sum::<f64>()
                .sqrt();
            if shear > 1e-9 * (normal.abs() + shear) {
                let plane = fdem
                    .ghosts
                    .iter()
                    .find(|g| g.node == jf.a[0])
                    .map_or(0, |g| g.plane);
                return Err(CouplingError::Mirror {
                    name: mirrors
                        .get(plane as usize)
                        .map_or_else(String::new, |m| m.0.clone()),
                    reason: format!(
                        "the in-situ stress of tetrahedron {} has a shear traction of {shear:.3e} Pa on it, so the rock beyond is not this one's mirror image",
                        jf.tet_a
                    ),
                });
            }
        }
        if !set.set_initial_traction(j, n, t) {
            overstressed += 1;
        }
    }
    Ok(overstressed)
}

/// For a rigid solid, the model's step is the fluid's: the fracture flow's (its `dt`, or its
/// explicit stable step times the factor), else the seepage's. Returns whether the solid is
/// rigid.
fn rigid_model_step(
    integrator: &mut Integrator,
    fracture: Option<&FractureModule>,
    seepage: Option<&SeepageModule>,
    dt_factor: f64,
    warnings: &mut Vec<Warning>,
) -> Result<bool, CouplingError> {
    if let Some(f) = fracture.filter(|f| f.config.rigid) {
        let stable = f.flow.stable_step();
        integrator.dt = match (f.config.implicit, f.config.dt) {
            (true, dt) => dt.unwrap_or(stable),
            (false, Some(dt)) => dt,
            (false, None) => dt_factor * stable,
        };
        if !integrator.dt.is_finite() {
            return Err(CouplingError::NoFlowStep);
        }
        return Ok(true);
    }
    let Some(s) = seepage.filter(|s| s.config.rigid) else {
        return Ok(false);
    };
    integrator.dt = match (s.config.implicit, s.config.dt) {
        (true, dt) => dt.unwrap_or(s.stable_dt),
        (false, Some(dt)) => {
            if dt > s.stable_dt {
                warnings.push(Warning::SeepageStepSubcycled {
                    dt,
                    stable: s.stable_dt,
                    substeps: (dt / s.stable_dt).ceil(),
                });
            }
            dt
        }
        (false, None) => dt_factor * s.stable_dt,
    };
    Ok(true)
}

/// Warnings for explicit fluid steps below the model's step (subcycled).
fn subcycling_warnings(
    integrator: &Integrator,
    fracture: Option<&FractureModule>,
    seepage: Option<&SeepageModule>,
    warnings: &mut Vec<Warning>,
) {
    if let Some(f) = fracture.filter(|f| !f.config.implicit) {
        let limit = f.flow.stable_step();
        if limit < integrator.dt {
            warnings.push(Warning::FractureFlowSubcycled {
                limit,
                dt: integrator.dt,
                substeps: (integrator.dt / limit).ceil(),
            });
        }
    }
    if let Some(s) =
        seepage.filter(|s| !s.config.rigid && !s.config.implicit && s.stable_dt < integrator.dt)
    {
        warnings.push(Warning::SeepageSubcycled {
            stable: s.stable_dt,
        });
    }
}
