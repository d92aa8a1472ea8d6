//! What every force term of the explicit step shares: its forces, a bound on the stiffness it
//! adds (for the stable step) and the bytes it moves per step. The tetrahedra, the joints and
//! contact each implement [`ForceContribution`]; the model's stable step is the sum of their
//! bounds ([`stable_omega_squared`]), so a new force term is stable the moment it reports its own
//! bound.

use hfdem_contact::ContactSet;
use hfdem_joint::JointSet;
use hfdem_mech::ElasticTets;

/// What a contribution's stiffness bound may look at.
pub struct BoundInput<'a> {
    /// Reference positions of the nodes (m).
    pub reference: &'a [[f64; 3]],
    /// Lumped nodal masses (kg), density scaling included.
    pub mass: &'a [f64],
    /// The pore fluid's undrained stiffening α²M of each tetrahedron (Pa), when the solid is
    /// coupled to a pore fluid.
    pub undrained: Option<&'a [f64]>,
}

/// One force term of the explicit step.
pub trait ForceContribution {
    /// Its name in the model's module list and in messages.
    fn name(&self) -> &'static str;

    /// Its nodal forces at positions `x` and velocities `v` (masses `mass`, time `time`, step
    /// `dt`) into `force`. The solid's term, first in the step, overwrites `force`; every later
    /// term adds to it.
    fn add_forces(
        &mut self,
        x: &[[f64; 3]],
        v: &[[f64; 3]],
        mass: &[f64],
        time: f64,
        dt: f64,
        force: &mut [[f64; 3]],
    );

    /// A rigorous upper bound on the largest eigenvalue of M⁻¹K of its stiffness (rad²/s²).
    fn omega_squared_bound(&self, input: &BoundInput) -> f64;

    /// The bytes one force pass moves between memory and the cores (reads plus writes) on a
    /// model of `nodes` nodes; 0 where it is not counted.
    fn step_bytes(&self, nodes: usize) -> usize;
}

impl ForceContribution for ElasticTets {
    fn name(&self) -> &'static str {
        "mechanics"
    }

    fn add_forces(
        &mut self,
        x: &[[f64; 3]],
        _v: &[[f64; 3]],
        _mass: &[f64],
        _time: f64,
        _dt: f64,
        force: &mut [[f64; 3]],
    ) {
        self.set_forces(x, force);
    }

    /// The largest element eigenfrequency squared (with the undrained stiffening of a coupled
    /// pore fluid): rigorous for lumped masses.
    fn omega_squared_bound(&self, input: &BoundInput) -> f64 {
        let w = self
            .element_max_frequency_with_bulk(input.undrained)
            .into_iter()
            .fold(0.0, f64::max);
        w * w
    }

    fn step_bytes(&self, _nodes: usize) -> usize {
        ElasticTets::step_bytes(self)
    }
}

impl ForceContribution for JointSet {
    fn name(&self) -> &'static str {
        "joints"
    }

    fn add_forces(
        &mut self,
        x: &[[f64; 3]],
        _v: &[[f64; 3]],
        _mass: &[f64],
        time: f64,
        _dt: f64,
        force: &mut [[f64; 3]],
    ) {
        JointSet::add_forces(self, x, force, time);
    }

    /// Gershgorin's bound on the joints' springs ([`JointSet::max_frequency_squared`]).
    fn omega_squared_bound(&self, input: &BoundInput) -> f64 {
        self.max_frequency_squared(input.reference, input.mass)
    }

    fn step_bytes(&self, nodes: usize) -> usize {
        JointSet::step_bytes(self, nodes)
    }
}

impl ForceContribution for ContactSet {
    fn name(&self) -> &'static str {
        "contact"
    }

    fn add_forces(
        &mut self,
        x: &[[f64; 3]],
        v: &[[f64; 3]],
        mass: &[f64],
        _time: f64,
        dt: f64,
        force: &mut [[f64; 3]],
    ) {
        ContactSet::add_forces(self, x, v, mass, dt, force);
    }

    /// The penalty springs of the candidates found by the last search: the set must have been
    /// rebuilt on the current surface first.
    fn omega_squared_bound(&self, input: &BoundInput) -> f64 {
        self.max_frequency_squared(input.mass)
    }

    /// Not counted: its traffic follows the pairs in contact, not the model's size.
    fn step_bytes(&self, _nodes: usize) -> usize {
        0
    }
}

/// The stable step's ω²: the sum of the contributions' bounds (λ_max of a sum of symmetric
/// stiffnesses is at most the sum of their λ_max). Summed from the last contribution to the
/// first, so that the solid's bound, much the largest, is added last.
pub fn stable_omega_squared(parts: &[&dyn ForceContribution], input: &BoundInput) -> f64 {
    parts
        .iter()
        .rev()
        .fold(0.0, |sum, p| sum + p.omega_squared_bound(input))
}
