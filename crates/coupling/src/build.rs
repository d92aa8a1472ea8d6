//! Building a model ([`Model::new`]): the modules a configuration asks for, over one mesh, in the
//! order they depend on each other — the solid's nodes (split where there are joints), the
//! joints with their pre-existing fractures and in-situ tractions, the boundaries carried to the
//! nodes, contact, the stable step over every force contribution, the fluids, and the model's
//! step and warnings.

use hfdem_contact::ContactSet;
use hfdem_joint::{Joint, JointSet, kinematics};
use hfdem_mech::{Constraint, ElasticTets, FaceLoad, Integrator, Material, NodalState, Platen};
use hfdem_mesh::fdem::{FdemMesh, split};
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
                jointed_solid(&mesh, topo, jc, &mut m, cfg.fracture.as_ref())?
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
        let omega_fundamental = fundamental_frequency(&mesh, &scaled);
        let damping = m.damping.nodal_rates(&tets, &state.mass, omega_fundamental);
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
        .with_platens(solid.platens);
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
/// extent of the body (a half wavelength of the slowest shear wave across it).
fn fundamental_frequency(mesh: &TetMesh, materials: &[Material]) -> f64 {
    let (lo, hi) = mesh.bounding_box();
    let extent = (0..3).map(|k| hi[k] - lo[k]).fold(0.0, f64::max);
    let cs = materials
        .iter()
        .map(|x| x.s_wave_speed())
        .fold(f64::INFINITY, f64::min);
    std::f64::consts::PI * cs / extent
}

/// The solid of a model with joints: the FDEM split, the joint set with its laws, pre-existing
/// fractures and in-situ tractions, and every boundary carried to the split nodes (taken out of
/// `m`).
fn jointed_solid(
    mesh: &TetMesh,
    topo: &Topology,
    jc: &JointsConfig,
    m: &mut MechanicsConfig,
    fracture: Option<&crate::FractureFlowConfig>,
) -> Result<Solid, CouplingError> {
    let fdem = split(mesh, topo, &jc.fracturable, jc.interfaces);
    let mut set = joint_set(mesh, &fdem, jc)?;
    mark_pre_existing(mesh, &fdem, jc, &mut set)?;
    let overstressed = match &m.prestress {
        Some(pre) => apply_in_situ(&fdem, pre, &mut set),
        None => 0,
    };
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
    })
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
fn apply_in_situ(fdem: &FdemMesh, prestress: &[[f64; 6]], set: &mut JointSet) -> usize {
    let mut overstressed = 0;
    for (j, jf) in fdem.joints.iter().enumerate() {
        let s = prestress[jf.tet_a as usize];
        let n = kinematics(&set.joints()[j], &fdem.nodes).normal;
        let t = [
            s[0] * n[0] + s[5] * n[1] + s[4] * n[2],
            s[5] * n[0] + s[1] * n[1] + s[3] * n[2],
            s[4] * n[0] + s[3] * n[1] + s[2] * n[2],
        ];
        if !set.set_initial_traction(j, n, t) {
            overstressed += 1;
        }
    }
    overstressed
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
