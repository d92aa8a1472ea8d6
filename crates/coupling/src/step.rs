//! The explicit step of a model as named stages, in the order they act ([`Model::step`]), each
//! timed into the [`StepProfile`].

use crate::Model;
use crate::boundary::contact_surface;
use hfdem_joint::OwnedTets;
use hfdem_mech::NodalState;

use crate::contribution::ForceContribution;

/// Wall time (s) of the steps so far, by module, as `Model::step` spends it: where a run's time
/// goes (printed in the run summary). Reading the clock costs ≈ 20 ns, a few times a step.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct StepProfile {
    /// Tetrahedron forces, external loads and the integrator.
    pub mechanics: f64,
    /// The joint force pass, break detection and the crack-face pressure forces (with the
    /// tetrahedra's forces when the mesh is fully split: the two are one pass).
    pub joints: f64,
    /// Broad and narrow phase.
    pub contact: f64,
    /// Biot forces and sources, and the matrix flow.
    pub matrix_flow: f64,
    /// Growth of the network, its geometry, the fracture flow and the leak-off.
    pub fracture_flow: f64,
}

impl StepProfile {
    /// The total and each module's share of it, in step order, for modules that took time.
    pub fn shares(&self) -> (f64, Vec<(&'static str, f64)>) {
        let parts = [
            ("mechanics", self.mechanics),
            ("joints", self.joints),
            ("contact", self.contact),
            ("matrix flow", self.matrix_flow),
            ("fracture flow", self.fracture_flow),
        ];
        let total: f64 = parts.iter().map(|p| p.1).sum();
        let shares = parts
            .iter()
            .filter(|p| p.1 > 0.0)
            .map(|&(n, t)| (n, if total > 0.0 { t / total } else { 0.0 }))
            .collect();
        (total, shares)
    }

    /// The shares as one line, e.g. "mechanics 25 %, joints 57 %" (`decimals` after the point).
    pub fn shares_line(&self, decimals: usize) -> String {
        self.shares()
            .1
            .iter()
            .map(|(n, s)| format!("{n} {:.*} %", decimals, 100.0 * s))
            .collect::<Vec<_>>()
            .join(", ")
    }
}

/// Adds the time since `*t` to `slot` and restarts `*t`.
fn lap(slot: &mut f64, t: &mut std::time::Instant) {
    let now = std::time::Instant::now();
    *slot += (now - *t).as_secs_f64();
    *t = now;
}

impl Model {
    /// One explicit step: solid forces, joint forces (with the fracture fluid's pressure on the
    /// crack faces), contact, Biot coupling, integration, then the fluids. See ARCHITECTURE.md,
    /// "What flows in one step".
    pub fn step(&mut self) {
        let rigid = self.rigid();
        let mut clock = std::time::Instant::now();
        let mut prof = self.profile;
        if rigid {
            // the solid is held still: the model's step is the fluids' step
            self.integrator.time += self.integrator.dt;
            self.integrator.steps += 1;
        } else {
            if self.joints.is_some() && self.tets.owns_nodes() {
                // a fully split mesh: the tetrahedra's forces in the joints' pass
                self.solid_and_joint_forces();
                lap(&mut prof.joints, &mut clock);
            } else {
                self.solid_forces();
                lap(&mut prof.mechanics, &mut clock);
                if self.joints.is_some() {
                    self.joint_forces();
                    lap(&mut prof.joints, &mut clock);
                }
            }
            if self.contact.is_some() {
                self.contact_forces();
                lap(&mut prof.contact, &mut clock);
            }
            if self.seepage.is_some() {
                self.biot_forces();
                lap(&mut prof.matrix_flow, &mut clock);
            }
            self.integrate();
            lap(&mut prof.mechanics, &mut clock);
        }
        if self.seepage.is_some() {
            self.biot_source(rigid);
            lap(&mut prof.matrix_flow, &mut clock);
        }
        if self.fracture.is_some() {
            // the matrix flow runs inside, with the leak-off: counted here
            self.fluid_advance();
            lap(&mut prof.fracture_flow, &mut clock);
        } else if self.seepage.is_some() {
            self.matrix_advance();
            lap(&mut prof.matrix_flow, &mut clock);
        }
        self.profile = prof;
    }

    /// The tetrahedra's forces; the first contribution overwrites the forces of the last step
    /// (no separate clearing).
    fn solid_forces(&mut self) {
        apply(
            &mut self.tets,
            &mut self.state,
            self.integrator.time,
            self.integrator.dt,
        );
    }

    /// The joints' forces (damage, breaks, events), and the fracture fluid's pressure on the faces
    /// of the network's joints.
    fn joint_forces(&mut self) {
        let Some(j) = &mut self.joints else { return };
        apply(j, &mut self.state, self.integrator.time, self.integrator.dt);
        if let Some(f) = &mut self.fracture {
            let s = &mut self.state;
            f.add_pressure_forces(j, &s.position, &s.velocity, &mut s.force);
        }
    }

    /// The tetrahedra's and the joints' forces in one pass over blocks of the mesh (tetrahedra
    /// that own their nodes: the same bits as [`Self::solid_forces`] then the joints' pass), and
    /// the fracture fluid's pressure on the network's faces.
    fn solid_and_joint_forces(&mut self) {
        let Some(j) = &mut self.joints else { return };
        self.tets.prepare();
        let (tets, s) = (&self.tets, &mut self.state);
        let x = &s.position;
        let forces = |range, out: &mut [[f64; 3]]| tets.set_own_forces(x, range, out);
        let owned = OwnedTets {
            count: tets.len(),
            forces: &forces,
        };
        j.set_forces_with_tets(x, &mut s.force, self.integrator.time, owned);
        if let Some(f) = &mut self.fracture {
            f.add_pressure_forces(j, &s.position, &s.velocity, &mut s.force);
        }
    }

    /// Contact: the broad phase when a node has used up the buffer, then the narrow phase.
    fn contact_forces(&mut self) {
        let Some(c) = &mut self.contact else { return };
        if c.needs_rebuild(&self.state.position) {
            let surface = contact_surface(
                &self.boundary_faces,
                self.joints.as_ref(),
                self.fdem.as_ref(),
            );
            c.rebuild(&self.state.position, &surface);
        }
        apply(c, &mut self.state, self.integrator.time, self.integrator.dt);
    }

    /// The pore pressure's forces on the solid (Biot).
    fn biot_forces(&mut self) {
        let Some(s) = &mut self.seepage else { return };
        let joints = self.joints.as_ref().zip(self.fdem.as_ref());
        let network = self.fracture.as_ref().map(|f| f.network());
        s.add_forces(&self.tets, &self.mesh, joints, network, &mut self.state);
    }

    /// Face loads and gravity, then the damped central-difference update.
    fn integrate(&mut self) {
        self.integrator.add_external_forces(&mut self.state);
        self.integrator.advance(&mut self.state);
        let (v, dt) = (&self.state.velocity, self.integrator.dt);
        if let Some(f) = &mut self.fracture {
            f.book_fluid_work(v, dt);
        }
        if let Some(s) = &mut self.seepage {
            s.book_joint_work(v, dt);
        }
        if let Some(c) = &mut self.contact {
            c.book_work(v, dt);
        }
    }

    /// The held pore pressures at the new time and, with a stepped solid, the volumetric strain
    /// rate as the seepage's source.
    fn biot_source(&mut self, rigid: bool) {
        let Some(s) = &mut self.seepage else { return };
        s.take_solid_rate(
            &self.tets,
            &self.mesh,
            &self.state.position,
            self.integrator.time,
            self.integrator.dt,
            !rigid,
        );
    }

    /// New fracture faces join, then the fracture flow and the matrix flow with the leak-off.
    fn fluid_advance(&mut self) {
        let (Some(f), Some(j), Some(fd)) = (&mut self.fracture, &self.joints, &self.fdem) else {
            return;
        };
        f.grow(fd, j, &self.state.position);
        f.step(
            j,
            &self.state.position,
            &self.state.mass,
            self.integrator.time,
            self.integrator.dt,
            self.seepage.as_mut(),
        );
    }

    /// The matrix flow alone (no fracture flow).
    fn matrix_advance(&mut self) {
        if let Some(s) = &mut self.seepage {
            s.advance(self.integrator.dt);
        }
    }
}

/// One force contribution's forces at the state's positions and velocities, into its forces.
fn apply(part: &mut dyn ForceContribution, s: &mut NodalState, time: f64, dt: f64) {
    part.add_forces(&s.position, &s.velocity, &s.mass, time, dt, &mut s.force);
}
