//! Nodal state as a structure of arrays.

use crate::ElasticTets;

/// Positions, velocities, forces and lumped masses of the nodes (one array per quantity).
#[derive(Clone, Debug, Default, serde::Serialize, serde::Deserialize)]
pub struct NodalState {
    /// Reference positions X (m).
    pub reference: Vec<[f64; 3]>,
    /// Current positions x (m).
    pub position: Vec<[f64; 3]>,
    /// Velocities at the last half step v^{n−½} (m/s).
    pub velocity: Vec<[f64; 3]>,
    /// Force accumulator F for the current step (N): every module adds into it.
    pub force: Vec<[f64; 3]>,
    /// Lumped masses (kg).
    pub mass: Vec<f64>,
}

impl NodalState {
    /// Whether every nodal array has one entry per node (a state read back must).
    pub fn check_sizes(&self) -> Result<(), String> {
        let n = self.reference.len();
        let lens = [
            self.position.len(),
            self.velocity.len(),
            self.force.len(),
            self.mass.len(),
        ];
        if lens.iter().any(|&l| l != n) {
            return Err(format!(
                "the nodal arrays have {lens:?} entries for {n} nodes"
            ));
        }
        Ok(())
    }

    /// A state at rest in the reference configuration with the lumped masses of `tets`.
    pub fn new(reference: Vec<[f64; 3]>, tets: &ElasticTets) -> NodalState {
        let n = reference.len();
        NodalState {
            position: reference.clone(),
            reference,
            velocity: vec![[0.0; 3]; n],
            force: vec![[0.0; 3]; n],
            mass: tets.lumped_mass(),
        }
    }

    /// Number of nodes.
    pub fn len(&self) -> usize {
        self.position.len()
    }

    /// Whether there are no nodes.
    pub fn is_empty(&self) -> bool {
        self.position.is_empty()
    }

    /// Displacement u = x − X of node `i` (m).
    #[inline]
    pub fn displacement(&self, i: usize) -> [f64; 3] {
        let (x, r) = (self.position[i], self.reference[i]);
        [x[0] - r[0], x[1] - r[1], x[2] - r[2]]
    }

    /// Sets the force accumulator to zero.
    pub fn clear_forces(&mut self) {
        self.force.iter_mut().for_each(|f| *f = [0.0; 3]);
    }

    /// Kinetic energy ½ Σ m v² (J) of the stored (half-step) velocities.
    pub fn kinetic_energy(&self) -> f64 {
        self.velocity
            .iter()
            .zip(&self.mass)
            .map(|(v, m)| 0.5 * m * (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]))
            .sum()
    }

    /// Total momentum Σ m v (kg·m/s).
    pub fn momentum(&self) -> [f64; 3] {
        let mut p = [0.0; 3];
        for (v, m) in self.velocity.iter().zip(&self.mass) {
            for k in 0..3 {
                p[k] += m * v[k];
            }
        }
        p
    }
}
