//! The fracture-flow module of a model: the network over the joints, injection, leak-off to the
//! matrix and the fluid pressure on the crack faces.

use hfdem_fracflow::{FaceGeometry, FlowParams, FractureFlow};
use hfdem_joint::{Joint, JointSet, kinematics};
use hfdem_mech::Amplitude;
use hfdem_mesh::fdem::FdemMesh;

use crate::{CouplingError, Note, SeepageModule};

mod leakoff;
mod solid;
mod wall;
pub(crate) use solid::push_faces_apart;
pub(crate) use wall::{WallLayers, WallRock, wall_rock};

/// How fluid leaves the fracture into the matrix.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub enum LeakOff {
    /// No exchange (an impermeable matrix, or no matrix flow in the model).
    None,
    /// Pressure continuity: where the fracture is full, the matrix vertex is held at the fracture
    /// pressure and what enters it leaves the fracture (needs matrix seepage).
    Continuity,
    /// Continuity through a resolved wall: a vertex whose fracture fills leaks first through its
    /// wall layer (`wall.rs`), and is held at the fracture pressure once the matrix has caught
    /// up (needs matrix seepage).
    WallLayer,
    /// A finite exchange q = λ (p_f − p_m) per unit area of each face (λ in m/(Pa·s), both faces).
    Exchange(f64),
}

/// When a joint joins the fracture network (its faces take fluid and carry its pressure).
#[derive(Clone, Copy, Debug, Default, PartialEq, serde::Serialize, serde::Deserialize)]
pub enum NetworkRule {
    /// Once it begins to soften (a point past its peak): the fluid reaches into the process
    /// zone ahead of the broken crack and loads it, as in the toughness-regime solutions the
    /// verification compares with. A dry process zone shields the tip: on the plane-strain
    /// K-vertex case (`kgd-k`) the crack grew 10–20 % short with fluid in broken joints only.
    #[default]
    Damaged,
    /// Once it is broken (all three points at D = 1): the crack tip and its process zone stay dry.
    Broken,
    /// As `Damaged`, but the fluid reaches only the points that have begun to soften: a face's
    /// intact points neither store fluid nor carry its pressure. Under `Damaged` the whole face
    /// takes the crack's pressure at its first point's onset, so the pressure leads the softening
    /// by up to a cell; at a borehole's wall that pressure on intact rock beside the fracture's
    /// mouth breaks the wall into fragments (93 tetrahedra detached on `breakdown`'s plate), where
    /// this rule cuts out one cell where the crack forks. The K- and M-vertex cases rely on that
    /// lead on their meshes (`docs/notes/network-points.md`).
    SoftenedPoints,
}

impl NetworkRule {
    /// Whether a joint joins at its first point's onset (else once broken).
    pub fn joins_softened(self) -> bool {
        matches!(self, NetworkRule::Damaged | NetworkRule::SoftenedPoints)
    }
}

/// What drives an injection.
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub enum Control {
    /// Injection rate value·a(t) (m³/s).
    Rate { value: f64, amplitude: Amplitude },
    /// Pressure value·a(t) (Pa) held at the injection point.
    Pressure { value: f64, amplitude: Amplitude },
}

/// Where fluid is injected.
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub enum Site {
    /// The network vertex nearest this point (m).
    Point([f64; 3]),
    /// These mesh vertices, lumped into one pressure (a borehole section or a set of faces).
    Vertices(Vec<u32>),
}

/// One injection.
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Injection {
    pub name: String,
    pub site: Site,
    /// Extra volume of the injection point (m³; a cavity or the wellbore), 0 for none.
    pub cavity: f64,
    pub control: Control,
    /// Boundary faces (mesh vertices, oriented out of the rock) that the injection's pressure
    /// loads: the wall of a borehole or cavity. Empty for none.
    #[serde(default)]
    pub wall: Vec<[u32; 3]>,
}

/// What the fracture-flow module needs.
#[derive(Clone, Debug, serde::Serialize, serde::Deserialize)]
pub struct FractureFlowConfig {
    pub params: FlowParams,
    /// The pre-existing fractures start full at this pressure (Pa); `None`: they start dry.
    pub initial_pressure: Option<f64>,
    pub injections: Vec<Injection>,
    /// Held fracture pressures: (name, mesh vertices, value in Pa, amplitude). Vertices not in the
    /// network are ignored.
    pub pressure: Vec<(String, Vec<u32>, f64, Amplitude)>,
    pub leak_off: LeakOff,
    /// When joints join the network.
    #[serde(default)]
    pub network: NetworkRule,
    pub implicit: bool,
    /// The solid is not stepped: apertures stay at a₀ and the model advances by the fluid step.
    pub rigid: bool,
    /// The fluid step for a rigid solid (s).
    pub dt: Option<f64>,
    /// Most active-set iterations of an implicit step.
    #[serde(default = "active_set_limit")]
    pub active_set_iterations: usize,
}

fn active_set_limit() -> usize {
    hfdem_fracflow::ACTIVE_SET_LIMIT
}

/// The fracture-flow module of a model.
#[derive(Debug, serde::Serialize, serde::Deserialize)]
pub struct FractureModule {
    pub flow: FractureFlow,
    pub config: FractureFlowConfig,
    /// The degree of freedom of each injection.
    pub injection_dof: Vec<u32>,
    /// Explicit substeps taken so far.
    pub substeps: u64,
    /// The first failure of the implicit solve, if any.
    pub failure: Option<String>,
    /// Per joint: whether it is in the network.
    in_network: Vec<bool>,
    /// Mesh vertices of each cavity degree of freedom (plain vertices are `flow.dof_vertex`).
    cavity_vertices: Vec<(u32, Vec<u32>)>,
    /// Per injection with a wall: its degree of freedom and the wall's faces on split nodes
    /// (oriented out of the rock), loaded by its pressure.
    #[serde(default)]
    walls: Vec<(u32, Vec<[u32; 3]>)>,
    /// Matrix vertices this module holds at the fracture pressure (continuity leak-off).
    held_matrix: Vec<u32>,
    /// The wall layers of continuity leak-off (`wall.rs`).
    wall: WallLayers,
    /// Buffer of the continuity settlement: (degree of freedom, matrix vertex) pairs.
    #[serde(skip)]
    settle_scratch: Vec<(u32, u32)>,
    /// Leak-off rate of the last step (m³/s); the volume so far is `flow.balance.leaked`.
    pub leak_rate: f64,
    /// ∫ p dt of the first injection's pressure since the start (Pa·s), each step's pressure
    /// after its solve times the step; two readings give the mean pressure between them.
    #[serde(default)]
    pressure_time: f64,
    /// Faces added by joints that joined the network during the run.
    pub grown: u64,
    /// Break events already looked at.
    events_seen: usize,
    /// Softening onsets already looked at.
    #[serde(default)]
    onsets_seen: usize,
    /// Sealed pre-existing joints not yet in the network: each joins once a point of it
    /// separates by more than `aperture_min`.
    #[serde(default)]
    sealed: Vec<u32>,
    /// The room the mechanical step leaves for the fluid's stiffness: ω²_allowed − ω²_solid
    /// (rad²/s²); infinite for a rigid solid.
    spare_omega2: f64,
    /// Degrees of freedom whose fluid bulk modulus is scaled down now, the most at any step so
    /// far, and the smallest ratio K_eff/K_f applied.
    pub capped: usize,
    pub capped_max: usize,
    pub min_bulk_ratio: f64,
    /// Per node: the Gershgorin row of the stiffness bound (kept zero between steps).
    node_area: Vec<f64>,
    bound_scratch: BoundScratch,
    /// Buffers of the leak-off: the area per degree of freedom, the matrix vertices to hold.
    area_scratch: Vec<f64>,
    want_scratch: Vec<(u32, f64)>,
    /// The fluid's work on the solid so far (J): its pressure forces on the crack faces and the
    /// injection walls, each step's force times the node's mean velocity over the step, as the
    /// integrator books its external loads.
    #[serde(default)]
    pub fluid_work: f64,
    /// This step's pressure forces (booked by [`FractureModule::book_fluid_work`] once the solid
    /// has stepped).
    #[serde(skip)]
    ledger: crate::ledger::Ledger,
}

/// Buffers of the fluid-stiffness bound, reused every step.
#[derive(Debug, Default, serde::Serialize, serde::Deserialize)]
struct BoundScratch {
    /// Per network face: area, corner dofs, the two nodes of each corner.
    faces: Vec<(f64, [u32; 3], [[usize; 2]; 3])>,
    s: Vec<f64>,
    worst: Vec<f64>,
    touched: Vec<usize>,
}

/// The geometry of joint `j`'s face at positions `x`: mid-surface corners, and per corner a₀ plus
/// the faces' opening past contact, and how far pressed faces have closed it (the signed
/// [`JointSet::separation`]'s two parts: see [`FaceGeometry`]); at a point the fluid does not
/// reach by `rule` ([`wet_points`]) the storage's aperture stays a₀.
pub(crate) fn face_geometry(
    joints: &JointSet,
    j: usize,
    x: &[[f64; 3]],
    rule: NetworkRule,
) -> FaceGeometry {
    let jt = &joints.joints()[j];
    let a0 = joints.aperture0(j);
    let s = joints.separation(j, x);
    let wet = wet_points(joints, j, rule);
    FaceGeometry {
        corners: std::array::from_fn(|i| {
            let (a, b) = (x[jt.a[i] as usize], x[jt.b[i] as usize]);
            std::array::from_fn(|k| 0.5 * (a[k] + b[k]))
        }),
        aperture: s.map(|s| a0 + s.max(0.0)),
        // a point still intact stores its initial aperture whatever its faces do (the fluid does
        // not part rock that has not begun to fail); the conductance takes its opening as before
        pressed: std::array::from_fn(|i| {
            if wet[i] {
                s[i].min(0.0)
            } else {
                -s[i].max(0.0)
            }
        }),
    }
}

/// Which of joint `j`'s three points the fluid of its network face reaches: all of them, or
/// under [`NetworkRule::SoftenedPoints`] those that have begun to soften (D > 0; every point of
/// a broken or pre-existing joint). The storage ([`face_geometry`]) and the pressure's nodal
/// forces ([`solid::push_faces_apart`]) take the same points, so that F = Σ p ∂V/∂x still holds.
pub(crate) fn wet_points(joints: &JointSet, j: usize, rule: NetworkRule) -> [bool; 3] {
    if rule == NetworkRule::SoftenedPoints {
        joints.states()[j].map(|p| p.damage > 0.0)
    } else {
        [true; 3]
    }
}

fn vertices_of(fdem: &FdemMesh, joints: &JointSet, j: usize) -> [u32; 3] {
    joints.joints()[j].a.map(|n| fdem.node_vertex[n as usize])
}

/// The mesh vertices of each injection: its own (a borehole or surface), or for a point the
/// network vertex nearest it (any vertex, for a cavity before the network exists). An injection
/// that touches no network vertex needs a cavity.
fn injection_vertices(
    config: &FractureFlowConfig,
    vertices: &[[f64; 3]],
    net_vertices: &[u32],
    sealed_hint: &'static str,
) -> Result<Vec<Vec<u32>>, CouplingError> {
    let mut pending = Vec::new();
    for inj in &config.injections {
        let verts = match &inj.site {
            Site::Vertices(v) => v.clone(),
            Site::Point(at) => {
                let nearest = |set: &mut dyn Iterator<Item = u32>| {
                    set.min_by(|&a, &b| {
                        let d = |v: u32| {
                            let q = vertices[v as usize];
                            (0..3).map(|k| (q[k] - at[k]).powi(2)).sum::<f64>()
                        };
                        d(a).total_cmp(&d(b))
                    })
                };
                let v = if net_vertices.is_empty() {
                    if inj.cavity <= 0.0 {
                        return Err(CouplingError::NoFractureToInject {
                            name: inj.name.clone(),
                            at: *at,
                            hint: sealed_hint,
                        });
                    }
                    nearest(&mut (0..vertices.len() as u32))
                } else {
                    nearest(&mut net_vertices.iter().copied())
                };
                vec![v.unwrap_or(0)]
            }
        };
        if verts.is_empty() {
            return Err(CouplingError::InjectionWithoutVertex {
                name: inj.name.clone(),
            });
        }
        let touches = verts.iter().any(|v| net_vertices.binary_search(v).is_ok());
        if !touches && inj.cavity <= 0.0 {
            return Err(CouplingError::InjectionOffNetwork {
                name: inj.name.clone(),
                vertex: verts[0],
                hint: sealed_hint,
            });
        }
        pending.push(verts);
    }
    Ok(pending)
}

impl FractureModule {
    /// Builds the network of the joints broken now (the pre-existing fractures), the injection
    /// points and the initial fill.
    pub(crate) fn new(
        config: FractureFlowConfig,
        fdem: &FdemMesh,
        joints: &JointSet,
        x: &[[f64; 3]],
        vertices: &[[f64; 3]],
        matrix_rock: Option<Vec<(u32, WallRock)>>,
        wall_nodes: Vec<Vec<[u32; 3]>>,
    ) -> Result<FractureModule, CouplingError> {
        let has_matrix = matrix_rock.is_some();
        let mut flow = FractureFlow::new(config.params)?;
        flow.set_active_set_limit(config.active_set_iterations);
        if matches!(config.leak_off, LeakOff::Continuity | LeakOff::WallLayer) && !has_matrix {
            return Err(CouplingError::ContinuityWithoutMatrix);
        }
        let damaged = config.network.joins_softened();
        let network: Vec<usize> = (0..joints.len())
            .filter(|&j| {
                (joints.is_broken(j) || (damaged && joints.is_softened(j))) && !joints.is_sealed(j)
            })
            .collect();
        // sealed joints wait until their faces part
        let sealed: Vec<u32> = (0..joints.len() as u32)
            .filter(|&j| joints.is_sealed(j as usize))
            .collect();
        let sealed_hint = if sealed.is_empty() {
            ""
        } else {
            " (a sealed pre-existing fracture is not in the network until its faces part)"
        };
        // network vertices, for point injections
        let mut net_vertices: Vec<u32> = network
            .iter()
            .flat_map(|&j| vertices_of(fdem, joints, j))
            .collect();
        net_vertices.sort_unstable();
        net_vertices.dedup();
        let mut cavity_vertices = Vec::new();
        let pending = injection_vertices(&config, vertices, &net_vertices, sealed_hint)?;
        // cavities first (their vertices map to them before any face joins); a single network
        // vertex is its own degree of freedom, known once the faces are in
        let sites: Vec<Result<u32, u32>> = config
            .injections
            .iter()
            .zip(pending)
            .map(|(inj, verts)| {
                if verts.len() > 1 || inj.cavity > 0.0 {
                    let d = flow.add_cavity(&verts, inj.cavity);
                    cavity_vertices.push((d, verts));
                    Ok(d)
                } else {
                    Err(verts[0])
                }
            })
            .collect();
        let mut in_network = vec![false; joints.len()];
        for &j in &network {
            flow.add_face(
                j as u32,
                vertices_of(fdem, joints, j),
                face_geometry(joints, j, x, config.network),
            );
            in_network[j] = true;
        }
        let injection_dof = sites
            .into_iter()
            .map(|site| match site {
                Ok(d) => Ok(d),
                Err(v) => flow
                    .dof(v)
                    .ok_or(CouplingError::InjectionVertexNotInNetwork(v)),
            })
            .collect::<Result<Vec<u32>, CouplingError>>()?;
        if let Some(p) = config.initial_pressure {
            flow.fill(p);
        }
        let walls = injection_dof
            .iter()
            .zip(wall_nodes)
            .filter(|(_, w)| !w.is_empty())
            .map(|(&d, w)| (d, w))
            .collect();
        let mut m = FractureModule {
            flow,
            config,
            injection_dof,
            substeps: 0,
            failure: None,
            in_network,
            cavity_vertices,
            walls,
            held_matrix: Vec::new(),
            wall: WallLayers::new(matrix_rock.unwrap_or_default()),
            settle_scratch: Vec::new(),
            leak_rate: 0.0,
            pressure_time: 0.0,
            grown: 0,
            events_seen: joints.events().len(),
            onsets_seen: joints.onsets().len(),
            sealed,
            spare_omega2: f64::INFINITY,
            capped: 0,
            capped_max: 0,
            min_bulk_ratio: 1.0,
            node_area: Vec::new(),
            bound_scratch: BoundScratch::default(),
            area_scratch: Vec::new(),
            want_scratch: Vec::new(),
            fluid_work: 0.0,
            ledger: Default::default(),
        };
        m.apply_controls(0.0, 0.0);
        m.flow.restart_balance();
        Ok(m)
    }

    /// The mesh vertices of degree of freedom `d`.
    fn dof_vertices(&self, d: u32) -> &[u32] {
        match self.cavity_vertices.iter().find(|(c, _)| *c == d) {
            Some((_, v)) => v,
            None => std::slice::from_ref(&self.flow.dof_vertex[d as usize]),
        }
    }

    /// Injection rates and held pressures at time `t` for a step `dt` (the rate at mid-step).
    fn apply_controls(&mut self, t: f64, dt: f64) {
        self.flow.release_all();
        self.flow.clear_sources();
        for (_, verts, value, amp) in &self.config.pressure {
            self.flow.hold(verts, value * amp.at(t));
        }
        for (inj, &d) in self.config.injections.iter().zip(&self.injection_dof) {
            match &inj.control {
                Control::Rate { value, amplitude } => {
                    self.flow.add_source(d, value * amplitude.at(t - 0.5 * dt));
                }
                Control::Pressure { value, amplitude } => {
                    self.flow.hold_dof(d, value * amplitude.at(t));
                }
            }
        }
    }

    /// Joints broken (or, by the network rule, begun to soften) since the last call, and sealed
    /// ones whose faces have parted, join the network (dry; their volume is added now).
    pub(crate) fn grow(&mut self, fdem: &FdemMesh, joints: &JointSet, x: &[[f64; 3]]) {
        // the break events and the onsets are in time order: only those since the last call are new
        let events = joints.events();
        let broken = events[self.events_seen.min(events.len())..]
            .iter()
            .map(|ev| ev.joint);
        let onsets = if self.config.network.joins_softened() {
            let onsets = joints.onsets();
            &onsets[self.onsets_seen.min(onsets.len())..]
        } else {
            &[]
        };
        // sealed joints whose faces have parted, taken out of the waiting list
        let a_min = self.config.params.aperture_min;
        let mut opened = Vec::new();
        self.sealed.retain(|&j| {
            let open = joints.separation(j as usize, x).iter().any(|&s| s > a_min);
            if open {
                opened.push(j);
            }
            !open
        });
        for j in onsets.iter().copied().chain(broken).chain(opened) {
            let j = j as usize;
            if !self.in_network[j] {
                self.flow.add_face(
                    j as u32,
                    vertices_of(fdem, joints, j),
                    face_geometry(joints, j, x, self.config.network),
                );
                self.in_network[j] = true;
                self.grown += 1;
            }
        }
        self.events_seen = joints.events().len();
        self.onsets_seen = joints.onsets().len();
    }

    /// One fluid step over `dt` ending at time `t`: geometry from `x` (unless rigid), controls,
    /// fracture flow, then the matrix with the leak-off between them.
    pub(crate) fn step(
        &mut self,
        joints: &JointSet,
        x: &[[f64; 3]],
        mass: &[f64],
        t: f64,
        dt: f64,
        matrix: Option<&mut SeepageModule>,
    ) {
        // a rigid solid keeps the geometry the faces joined with (apertures a₀): nothing to update
        if !self.config.rigid {
            let rule = self.config.network;
            self.flow
                .update_geometry(|j| face_geometry(joints, j as usize, x, rule));
            self.bound_stiffness(joints, x, mass);
        }
        self.apply_controls(t, dt);
        self.leak_off_before_flow(matrix.as_deref(), dt);
        if self.config.implicit {
            if let Err(e) = self.flow.step_implicit(dt) {
                self.failure.get_or_insert_with(|| e.to_string());
            }
        } else {
            self.substeps += self.flow.advance_explicit(dt, 1.0) as u64;
        }
        if !self.injection_dof.is_empty() {
            self.pressure_time += dt * self.injection_pressure();
        }
        let Some(m) = matrix else {
            self.leak_rate = 0.0;
            return;
        };
        self.leak_off_after_flow(m, dt);
    }

    /// Per joint, whether it is in the network, and the rule by which its points take fluid.
    pub(crate) fn network(&self) -> (&[bool], NetworkRule) {
        (&self.in_network, self.config.network)
    }

    /// Whether the module's own arrays fit the network, the joints and the mesh (a module read
    /// back from a checkpoint must).
    pub(crate) fn check_sizes(&self, joints: usize, vertices: usize) -> Result<(), String> {
        self.flow.check_sizes()?;
        self.wall.check_sizes(self.flow.len(), vertices)?;
        let dofs = self.flow.len() as u32;
        if self.in_network.len() != joints {
            return Err("the network's joint flags do not fit the joints".into());
        }
        if self.flow.dof_vertex.iter().any(|&v| v as usize >= vertices)
            || self
                .cavity_vertices
                .iter()
                .any(|(d, vs)| *d >= dofs || vs.iter().any(|&v| v as usize >= vertices))
            || self.injection_dof.iter().any(|&d| d >= dofs)
            || self.walls.iter().any(|(d, _)| *d >= dofs)
        {
            return Err(
                "the network names a vertex or a degree of freedom that does not exist".into(),
            );
        }
        Ok(())
    }

    /// What the run should be told about the fracture flow.
    pub fn notes(&self) -> Vec<Note> {
        let mut notes: Vec<Note> = self.never_filled().into_iter().collect();
        let steps = self.flow.unsettled_steps();
        if steps > 0 {
            notes.push(Note::ActiveSetUnsettled {
                steps,
                limit: self.config.active_set_iterations,
            });
        }
        notes
    }

    /// A note on the run so far when something a user would not expect happened: a
    /// rate-controlled injection into a fracture that stays mostly dry (its fluid fills less than
    /// half its volume) while most of the injected fluid has left into the matrix — the leak-off
    /// outpaces the injection, so the fracture carries almost no pressure and cannot grow. (Only
    /// full vertices leak here, so such a fracture fills at the well and nowhere else.)
    fn never_filled(&self) -> Option<Note> {
        let rate = self
            .config
            .injections
            .iter()
            .any(|i| matches!(i.control, Control::Rate { .. }));
        let b = self.flow.balance();
        let volume = self.flow.fracture_volume();
        let filled = if volume > 0.0 { b.stored / volume } else { 0.0 };
        (rate && b.injected > 0.0 && b.leaked > 0.5 * b.injected && filled < 0.5).then_some(
            Note::FractureNeverFilled {
                filled,
                leaked: b.leaked,
                injected: b.injected,
            },
        )
    }

    /// The geometry joint `j`'s network face has at positions `x`, the points its fluid reaches
    /// by this module's rule ([`NetworkRule`]).
    pub fn face_geometry(&self, joints: &JointSet, j: usize, x: &[[f64; 3]]) -> FaceGeometry {
        face_geometry(joints, j, x, self.config.network)
    }

    /// Whether each joint is in the fracture network.
    pub fn in_network(&self) -> &[bool] {
        &self.in_network
    }

    /// The pressure at the first injection (Pa), or NaN without one.
    pub fn injection_pressure(&self) -> f64 {
        self.injection_dof
            .first()
            .map_or(f64::NAN, |&d| self.flow.pressure[d as usize])
    }

    /// The time integral of the first injection's pressure since the start (Pa·s; 0 without an
    /// injection). Its difference between two times over their distance is the mean pressure
    /// between them: what a quasi-static closed form describes when the density-scaled solid
    /// rings about it (`series.csv`'s `injection_pressure_mean`).
    pub fn injection_pressure_integral(&self) -> f64 {
        self.pressure_time
    }

    /// Volume injected so far, by rate and through held pressures (m³).
    pub fn injected_volume(&self) -> f64 {
        let b = self.flow.balance();
        b.injected + b.held
    }
}
