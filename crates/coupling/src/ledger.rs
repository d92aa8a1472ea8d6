//! The work of a force term that acts on the solid from outside the integrator's own loads (the
//! fracture fluid on the crack faces, the pore fluid on the joints): the energy account
//! (`Model::energy_account`) needs every force that moves the nodes, and a term the integrator
//! does not apply has to book its own.

/// One step's nodal forces of a term and their power before the step, booked as work once the
/// solid has stepped: dt times the power at the mean of the velocities before and after, as the
/// integrator books its external loads, so that every term of the account carries the same
/// time-discretisation error and the account closes to it.
#[derive(Debug, Default)]
pub(crate) struct Ledger {
    loads: Vec<(u32, [f64; 3])>,
    power_before: f64,
}

impl Ledger {
    /// Forgets the last step's forces (the start of a new force pass).
    pub(crate) fn clear(&mut self) {
        self.loads.clear();
        self.power_before = 0.0;
    }

    /// Adds `f` to node `n`'s entry of `force` and records it with its power at the velocities
    /// `v` before the step.
    pub(crate) fn add(&mut self, force: &mut [[f64; 3]], v: &[[f64; 3]], n: u32, f: [f64; 3]) {
        let (fi, vi) = (&mut force[n as usize], v[n as usize]);
        for k in 0..3 {
            fi[k] += f[k];
            self.power_before += f[k] * vi[k];
        }
        self.loads.push((n, f));
    }

    /// The work of the recorded forces over the step that took the nodes to velocities `v`
    /// (J), and a clean ledger for the next step.
    pub(crate) fn book(&mut self, v: &[[f64; 3]], dt: f64) -> f64 {
        let after: f64 = self
            .loads
            .iter()
            .map(|(n, f)| {
                let vi = v[*n as usize];
                f[0] * vi[0] + f[1] * vi[1] + f[2] * vi[2]
            })
            .sum();
        let w = 0.5 * dt * (self.power_before + after);
        self.clear();
        w
    }
}
