//! The matrix-seepage module of a model (`hfdem-porous` on the mesh vertices) and its Biot
//! coupling to the solid: the pore pressure's forces on the tetrahedra (and, with
//! `pore_pressure_on_joints`, on the joints' faces), and the solid's volumetric strain rate as a
//! source of the flow.

use hfdem_joint::JointSet;
use hfdem_mech::{ElasticTets, NodalState};
use hfdem_mesh::TetMesh;
use hfdem_mesh::fdem::FdemMesh;

use crate::fracture::NetworkRule;
use crate::{CouplingError, SeepageConfig, fracture};

/// The matrix-seepage module of a model.
#[derive(Debug, serde::Serialize, serde::Deserialize)]
pub struct SeepageModule {
    pub solver: hfdem_porous::Seepage,
    pub config: SeepageConfig,
    /// The explicit stable step (s).
    pub stable_dt: f64,
    /// Substeps taken by the explicit solver so far.
    pub substeps: u64,
    /// The first failure of the implicit solve, if any (reported by `Model::check`).
    pub failure: Option<String>,
    /// The sources of the boundary fluxes (m³/s); the Biot source is added to them each step.
    base_source: Vec<f64>,
    /// Leak-off from the fracture into each vertex for the coming step (m³/s), cleared by it.
    pub(crate) leak_source: Vec<f64>,
    /// Vertices the scene holds at a pressure (the fracture does not take them over).
    user_held: Vec<bool>,
    /// The sources while a step runs with the leak-off added.
    stash: Vec<f64>,
    /// Volumetric strain of each tetrahedron at the last step.
    strain_v: Vec<f64>,
    /// The solid's source of this step, Σ −α ∂ε_v/∂t V (m³/s; 0 with a rigid solid).
    solid_rate: f64,
    /// α p̄ of each tetrahedron this step (Pa), p̄ the mean of its four vertices' pressures.
    #[serde(skip)]
    tet_pressure: Vec<f64>,
    /// The pore fluid's work on the solid so far (J): its Biot forces on the tetrahedra and its
    /// pressure on the joints, booked as the integrator books its loads (dt times the power at
    /// the mean of the velocities before and after the step).
    pub pore_work: f64,
    /// The power of this step's Biot forces on the tetrahedra at the velocities before it (W).
    #[serde(skip)]
    power_before: f64,
    /// This step's pore pressure forces on the joints.
    #[serde(skip)]
    ledger: crate::ledger::Ledger,
}

impl SeepageModule {
    /// Advances the matrix by `dt` (implicit, or explicit substeps) with the leak-off of the
    /// fracture added to the sources for this step.
    pub(crate) fn advance(&mut self, dt: f64) {
        let leak = self.leak_source.iter().any(|&q| q != 0.0);
        if leak {
            self.stash.clone_from(&self.solver.source);
            for (s, q) in self.solver.source.iter_mut().zip(&self.leak_source) {
                *s += q;
            }
        }
        if self.config.implicit {
            // factorised in `Model::new` for this step (again when the held vertices change): a
            // failure here is kept for `check`
            if let Err(e) = self.solver.step_implicit(dt) {
                self.failure.get_or_insert_with(|| e.to_string());
            }
        } else {
            self.substeps += self.solver.advance_explicit(dt, 1.0) as u64;
        }
        self.solver.book_from_solid(dt * self.solid_rate);
        if leak {
            std::mem::swap(&mut self.solver.source, &mut self.stash);
            self.leak_source.iter_mut().for_each(|q| *q = 0.0);
        }
    }

    /// Whether the scene holds vertex `v` at a pressure.
    pub(crate) fn user_held(&self, v: u32) -> bool {
        self.user_held[v as usize]
    }
}

impl SeepageModule {
    /// The module of `sc` on `mesh`'s vertices: initial and held pressures, boundary fluxes and
    /// sources (not yet factorised: [`SeepageModule::prefactor`]).
    pub(crate) fn new(mesh: &TetMesh, sc: SeepageConfig) -> Result<SeepageModule, CouplingError> {
        let mut solver =
            hfdem_porous::Seepage::new(&mesh.vertices, &mesh.tets, &sc.media, sc.gravity)?;
        solver
            .pressure
            .iter_mut()
            .for_each(|p| *p = sc.initial_pressure);
        for (_, vertices, value, amp) in &sc.pressure {
            solver.set_pressure_boundary(vertices, value * amp.at(0.0));
        }
        for (faces, flux) in &sc.flux {
            solver.add_flux_boundary(&mesh.vertices, faces, *flux);
        }
        for &(v, rate) in &sc.sources {
            solver.source[v as usize] += rate;
        }
        let stable = solver.stable_step();
        if sc.rigid && sc.implicit && sc.dt.is_none() {
            return Err(CouplingError::MissingStep {
                module: "seepage",
                field: "seepage.dt",
            });
        }
        let base_source = solver.source.clone();
        let mut user_held = vec![false; mesh.vertices.len()];
        for (_, vertices, _, _) in &sc.pressure {
            for &v in vertices {
                user_held[v as usize] = true;
            }
        }
        Ok(SeepageModule {
            solver,
            config: sc,
            stable_dt: stable,
            substeps: 0,
            failure: None,
            base_source,
            leak_source: vec![0.0; mesh.vertices.len()],
            tet_pressure: Vec::new(),
            pore_work: 0.0,
            power_before: 0.0,
            ledger: Default::default(),
            user_held,
            stash: Vec::new(),
            strain_v: vec![0.0; mesh.tets.len()],
            solid_rate: 0.0,
        })
    }

    /// Factorises the implicit operator for steps of `dt` (implicit solver only).
    pub(crate) fn prefactor(&mut self, dt: f64) -> Result<(), CouplingError> {
        if self.config.implicit {
            self.solver.prefactor(dt)?;
        }
        Ok(())
    }

    /// The pore fluid's undrained stiffening of the solid, α²M = α²/S per tetrahedron, which the
    /// explicit step must resolve; `None` for a rigid solid. Refuses a zero storage (an
    /// incompressible fluid has no explicit stable step).
    pub(crate) fn undrained_moduli(sc: &SeepageConfig) -> Result<Option<Vec<f64>>, CouplingError> {
        if sc.rigid {
            return Ok(None);
        }
        let mut extra = Vec::with_capacity(sc.media.len());
        for (e, (md, a)) in sc.media.iter().zip(&sc.biot).enumerate() {
            if md.storage.is_nan() || md.storage <= 0.0 {
                return Err(CouplingError::Storage { tet: e });
            }
            extra.push(a * a / md.storage);
        }
        Ok(Some(extra))
    }

    /// The held pressures at time `t`, and (coupled solid) the Biot source of the step: −α ∂ε_v/∂t
    /// over each tetrahedron, a quarter to each vertex.
    pub(crate) fn take_solid_rate(
        &mut self,
        tets: &ElasticTets,
        mesh: &TetMesh,
        x: &[[f64; 3]],
        t: f64,
        dt: f64,
        coupled: bool,
    ) {
        for (_, vertices, value, amp) in &self.config.pressure {
            self.solver
                .set_pressure_boundary(vertices, value * amp.at(t));
        }
        if !coupled {
            return;
        }
        self.solver.source.copy_from_slice(&self.base_source);
        self.solid_rate = 0.0;
        // the Biot forces' power after the step: Σ_a α p̄ V ∇N_a·v_a is α p̄ V times the rate
        // of tr F, which is linear in the positions (the same rate the source takes)
        let mut power_after = 0.0;
        let pressure = &self.tet_pressure;
        for e in 0..tets.len() {
            let f = tets.deformation_gradient(x, e);
            let ev = f[0][0] + f[1][1] + f[2][2] - 3.0;
            let rate = (ev - self.strain_v[e]) / dt;
            self.strain_v[e] = ev;
            if let Some(p) = pressure.get(e) {
                power_after += p * tets.volume[e] * rate;
            }
            let q = -self.config.biot[e] * rate * tets.volume[e] / 4.0;
            self.solid_rate += 4.0 * q;
            for &v in &mesh.tets[e] {
                self.solver.source[v as usize] += q;
            }
        }
        self.pore_work += 0.5 * dt * (self.power_before + power_after);
        self.power_before = 0.0;
    }

    /// Books the work of this step's pore pressure on the joints once the solid has stepped to
    /// the velocities `v` (the tetrahedra's Biot forces are booked with the step's source, by
    /// [`Self::take_solid_rate`]).
    pub(crate) fn book_joint_work(&mut self, v: &[[f64; 3]], dt: f64) {
        self.pore_work += self.ledger.book(v, dt);
    }

    /// Biot's forces of the pore pressure on the solid: on the tetrahedra, and with
    /// `pore_pressure_on_joints` on the faces of the joints outside the fracture network
    /// (`network`: per joint whether in it, and the points its fluid reaches).
    pub(crate) fn add_forces(
        &mut self,
        tets: &ElasticTets,
        mesh: &TetMesh,
        joints: Option<(&JointSet, &FdemMesh)>,
        network: Option<(&[bool], NetworkRule)>,
        state: &mut NodalState,
    ) {
        let NodalState {
            position: x,
            velocity: v,
            force,
            ..
        } = state;
        tet_biot_pressure(
            &mesh.tets,
            &self.config.biot,
            &self.solver.pressure,
            &mut self.tet_pressure,
        );
        self.power_before = add_biot_forces(tets, &self.tet_pressure, v, force);
        self.ledger.clear();
        if let (true, Some((js, fdem))) = (self.config.pore_pressure_on_joints, joints) {
            let mut add = |n: u32, f: [f64; 3]| self.ledger.add(force, v, n, f);
            add_joint_pore_pressure(js, fdem, &self.tet_pressure, network, x, &mut add);
        }
    }
}

/// α p̄ of each tetrahedron into `out`, p̄ the mean pore pressure of its four vertices (P1
/// pressure, constant-strain element): the value its Biot forces and its joints' pore pressure use.
fn tet_biot_pressure(vertices_of: &[[u32; 4]], biot: &[f64], pressure: &[f64], out: &mut Vec<f64>) {
    out.clear();
    out.extend(
        vertices_of
            .iter()
            .zip(biot)
            .map(|(vs, a)| a * 0.25 * vs.iter().map(|&v| pressure[v as usize]).sum::<f64>()),
    );
}

/// Biot's total stress σ = σ' − αpI: each tetrahedron adds α p̄ V ∇N_a to its nodes (`tet_pressure`
/// from [`tet_biot_pressure`]) — as if α p̄ pushed every face out, A/3 at each corner. Returns
/// their power at the velocities `v` (W).
fn add_biot_forces(
    tets: &ElasticTets,
    tet_pressure: &[f64],
    v: &[[f64; 3]],
    force: &mut [[f64; 3]],
) -> f64 {
    let mut power = 0.0;
    for e in 0..tets.len() {
        let w = tets.volume[e] * tet_pressure[e];
        if w == 0.0 {
            continue;
        }
        let d = &tets.dm_inv[e];
        let n = tets.nodes[e];
        for k in 0..3 {
            // ∇N_1..3 are the rows of D_m⁻¹; ∇N_0 = −Σ
            let g = [d[0][k], d[1][k], d[2][k]];
            let f0 = -(g[0] + g[1] + g[2]);
            force[n[0] as usize][k] += w * f0;
            force[n[1] as usize][k] += w * g[0];
            force[n[2] as usize][k] += w * g[1];
            force[n[3] as usize][k] += w * g[2];
            power += w
                * (f0 * v[n[0] as usize][k]
                    + g[0] * v[n[1] as usize][k]
                    + g[1] * v[n[2] as usize][k]
                    + g[2] * v[n[3] as usize][k]);
        }
    }
    power
}

/// The pore pressure on the joints (effective stress). Biot's −αpI in the tetrahedra presses on
/// the joints between them by αp, so that without this a joint carries the total traction σ·n and
/// a rise of the pore pressure closes it. Here each joint outside the fracture network
/// (`network`) gets the pore pressure back on its two faces, pushing them apart, and then carries
/// the effective traction σ'·n = σ·n + αp n: it softens and breaks by the effective stress, as
/// the Haimson–Fairhurst breakdown of a permeable wall assumes; so do the points of a network
/// joint that the fracture's fluid has not reached ([`fracture::wet_points`]). The pressure is
/// uniform over the joint, (α_a p̄_a + α_b p̄_b)/2 from its two tetrahedra, p̄ the mean of a
/// tetrahedron's four vertices — the same P0 value the tetrahedra's Biot forces use
/// (`add_biot_forces`: α p̄ A/3 out through each face corner), so that a pressure uniform over
/// the two cancels exactly and a gradient leaves the seepage force α∇p. A consistent P1 face
/// pressure would not match the tetrahedra's P0 forces vertex by vertex: a pressure raised at
/// one vertex would squeeze the tetrahedra around it, whose volumetric strain raises it further
/// through the Biot source (`docs/notes/biot-joint-pressure.md`). Network joints carry the
/// fracture fluid's pressure instead (`FractureModule`).
fn add_joint_pore_pressure(
    joints: &JointSet,
    fdem: &FdemMesh,
    tet_pressure: &[f64],
    network: Option<(&[bool], NetworkRule)>,
    x: &[[f64; 3]],
    add: &mut impl FnMut(u32, [f64; 3]),
) {
    for (j, (jt, face)) in joints.joints().iter().zip(&fdem.joints).enumerate() {
        // a network joint's points the fracture fluid has not reached keep the pore pressure
        let points = if let Some((in_network, rule)) = network
            && in_network[j]
        {
            fracture::wet_points(joints, j, rule).map(|w| !w)
        } else {
            [true; 3]
        };
        if points == [false; 3] {
            continue;
        }
        let p = 0.5 * (tet_pressure[face.tet_a as usize] + tet_pressure[face.tet_b as usize]);
        fracture::push_faces_apart(jt, x, [p; 3], points, add);
    }
}
