//! The explicit step of the fracture flow: forward Euler subcycled to its stable step, the
//! volume change spread over the substeps, and the fluxes of a pressure field.

use crate::{FractureFlow, PAIRS};

impl FractureFlow {
    /// The explicit stable step: min over free, filled degrees of freedom of
    /// V_i / (K_f (Σ_j |t_ij| + G_i)) (s). Within it the update of a filled vertex is a convex
    /// combination (no overshoot). Infinite for a network with no flow.
    pub fn stable_step(&self) -> f64 {
        self.stable_step_with(&mut vec![0.0; self.len()])
    }

    /// [`FractureFlow::stable_step`] with `row` (one entry per degree of freedom) as scratch.
    pub(crate) fn stable_step_with(&self, row: &mut [f64]) -> f64 {
        row.iter_mut().for_each(|r| *r = 0.0);
        for f in &self.faces {
            for (k, &(a, b)) in PAIRS.iter().enumerate() {
                row[f.dof[a] as usize] += f.trans[k].abs();
                row[f.dof[b] as usize] += f.trans[k].abs();
            }
        }
        (0..self.len())
            .filter(|&i| self.held[i].is_nan())
            .map(|i| {
                let r = row[i] + self.exchange[i];
                if r > 0.0 {
                    self.volume[i].min(self.volume_old[i]) / (self.bulk[i] * r)
                } else {
                    f64::INFINITY
                }
            })
            .fold(f64::INFINITY, f64::min)
    }

    /// Net inflow into each degree of freedom from its neighbours at pressures `p` (m³/s).
    pub(crate) fn inflow(&self, p: &[f64], out: &mut [f64]) {
        out.iter_mut().for_each(|o| *o = 0.0);
        for f in &self.faces {
            for (k, &(a, b)) in PAIRS.iter().enumerate() {
                let (da, db) = (f.dof[a] as usize, f.dof[b] as usize);
                let q = f.trans[k] * (p[db] - p[da]);
                out[da] += q;
                out[db] -= q;
            }
        }
    }

    /// Advances by `dt` in explicit substeps of at most `factor` × the stable step, with the
    /// volume change of [`FractureFlow::update_geometry`] spread linearly over them. Returns the
    /// number of substeps.
    pub fn advance_explicit(&mut self, dt: f64, factor: f64) -> usize {
        let mut q = std::mem::take(&mut self.scratch);
        let h = factor.clamp(f64::MIN_POSITIVE, 1.0) * self.stable_step_with(&mut q);
        let n = if h.is_finite() {
            (dt / h).ceil().max(1.0) as usize
        } else {
            1
        };
        let n_dof = self.len();
        // the end-of-step volumes, kept while the current ones are interpolated (no allocation)
        let mut target = std::mem::take(&mut self.volume_end);
        target.clear();
        target.extend_from_slice(&self.volume);
        self.exchanged.iter_mut().for_each(|e| *e = 0.0);
        self.held_last.iter_mut().for_each(|e| *e = 0.0);
        let sub = dt / n as f64;
        self.volume.copy_from_slice(&self.volume_old);
        for s in 1..=n {
            // pressures at the start of the substep, volumes at its end
            self.refresh_pressure();
            let w = s as f64 / n as f64;
            for i in 0..n_dof {
                self.volume[i] = self.volume_old[i] + w * (target[i] - self.volume_old[i]);
            }
            self.inflow(&self.pressure, &mut q);
            for i in 0..n_dof {
                let ex = self.exchange[i] * (self.pressure[i] - self.matrix_pressure[i]);
                let dv = sub * (q[i] + self.source[i] - ex);
                self.balance.injected += sub * self.source[i];
                self.balance.leaked += sub * ex;
                self.exchanged[i] += sub * ex;
                self.fluid[i] += dv;
                let h = self.held[i];
                if !h.is_nan() {
                    let t = self.fluid_at(i, h, self.volume[i]);
                    self.balance.held += t - self.fluid[i];
                    self.held_last[i] += t - self.fluid[i];
                    self.fluid[i] = t;
                }
            }
        }
        self.volume.copy_from_slice(&target);
        self.volume_end = target;
        self.refresh_pressure();
        self.scratch = q;
        self.balance.stored = self.fluid.iter().sum();
        self.last_substeps = n;
        self.last_dt = dt;
        n
    }
}
