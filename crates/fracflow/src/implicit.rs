//! The implicit step of the fracture flow: backward Euler over the network with an active set
//! for the filled vertices, each iteration one sparse Cholesky solve (faer).

use faer::linalg::solvers::Solve;
use faer::sparse::linalg::solvers::{Llt, SymbolicLlt};
use faer::sparse::{SparseColMat, Triplet};

use crate::{FlowError, FractureFlow, PAIRS};

impl FractureFlow {
    /// One backward-Euler step over `dt`: for the filled free degrees of freedom
    /// (V_i/K_f + dt G_i) p_i + dt Σ_j K_ij p_j = v_i − V_i + dt (Q_i + G_i p_m,i), partly filled ones
    /// at p_c, held ones at their pressure; the filled set is found by an active-set iteration
    /// (a filled vertex whose pressure falls below p_c empties, a partly filled one whose fluid
    /// exceeds its volume fills), at most the active-set limit of times — a step that reaches it
    /// with the set still changing is counted ([`FractureFlow::unsettled_steps`]) for the
    /// caller to report. The fluid is then updated from the fluxes at the new pressures, so mass
    /// is conserved to round-off whatever the solver's accuracy.
    pub fn step_implicit(&mut self, dt: f64) -> Result<(), FlowError> {
        let n = self.len();
        let pc = self.params.cavitation;
        let full = |i: usize, s: &FractureFlow| s.fluid_at(i, pc, s.volume[i]);
        let mut filled: Vec<bool> = (0..n).map(|i| self.fluid[i] >= full(i, self)).collect();
        let mut p = self.pressure.clone();
        let mut q = vec![0.0; n];
        let mut iterations = 0;
        loop {
            iterations += 1;
            for i in 0..n {
                if !self.held[i].is_nan() {
                    p[i] = self.held[i];
                } else if !filled[i] {
                    p[i] = pc;
                }
            }
            self.solve_filled(dt, &filled, &mut p)?;
            self.inflow(&p, &mut q);
            let mut changed = false;
            for i in 0..n {
                if !self.held[i].is_nan() {
                    continue;
                }
                if filled[i] && p[i] < pc {
                    filled[i] = false;
                    changed = true;
                } else if !filled[i] {
                    let ex = self.exchange[i] * (pc - self.matrix_pressure[i]);
                    let v = self.fluid[i] + dt * (q[i] + self.source[i] - ex);
                    if v > full(i, self) {
                        filled[i] = true;
                        changed = true;
                    }
                }
            }
            if !changed {
                break;
            }
            if iterations >= self.active_set_limit {
                self.unsettled_steps += 1;
                break;
            }
        }
        self.last_iterations = iterations;
        for i in 0..n {
            if !self.held[i].is_nan() {
                p[i] = self.held[i];
            } else if !filled[i] {
                p[i] = pc;
            }
        }
        self.inflow(&p, &mut q);
        for i in 0..n {
            let ex = self.exchange[i] * (p[i] - self.matrix_pressure[i]);
            self.exchanged[i] = dt * ex;
            self.balance.injected += dt * self.source[i];
            self.balance.leaked += dt * ex;
            self.fluid[i] += dt * (q[i] + self.source[i] - ex);
            let h = self.held[i];
            self.held_last[i] = 0.0;
            if !h.is_nan() {
                let t = self.fluid_at(i, h, self.volume[i]);
                self.balance.held += t - self.fluid[i];
                self.held_last[i] = t - self.fluid[i];
                self.fluid[i] = t;
            }
        }
        // the solved pressures (consistent with the fluid to the solver's round-off, which the
        // recomputation K_f (v/V − 1) would amplify by K_f/V)
        self.pressure.copy_from_slice(&p);
        self.balance.stored = self.fluid.iter().sum();
        self.last_dt = dt;
        Ok(())
    }

    /// Solves the filled free degrees of freedom for the pressure, the others fixed in `p`.
    fn solve_filled(&self, dt: f64, filled: &[bool], p: &mut [f64]) -> Result<(), FlowError> {
        let n = self.len();
        let mut map = vec![u32::MAX; n];
        let mut m = 0usize;
        for i in 0..n {
            if self.held[i].is_nan() && filled[i] {
                map[i] = m as u32;
                m += 1;
            }
        }
        if m == 0 {
            return Ok(());
        }
        let mut rhs = faer::Mat::<f64>::zeros(m, 1);
        let mut entries: Vec<(usize, usize, f64)> = Vec::with_capacity(m + 6 * self.faces.len());
        for i in 0..n {
            let r = map[i];
            if r == u32::MAX {
                continue;
            }
            let r = r as usize;
            let g = self.exchange[i];
            entries.push((r, r, self.volume[i] / self.bulk[i] + dt * g));
            rhs[(r, 0)] = self.fluid[i] - self.volume[i]
                + dt * (self.source[i] + g * self.matrix_pressure[i]);
        }
        for f in &self.faces {
            for (k, &(a, b)) in PAIRS.iter().enumerate() {
                let t = dt * f.trans[k];
                let (da, db) = (f.dof[a] as usize, f.dof[b] as usize);
                if da == db {
                    continue;
                }
                for (x, y) in [(da, db), (db, da)] {
                    let rx = map[x];
                    if rx == u32::MAX {
                        continue;
                    }
                    entries.push((rx as usize, rx as usize, t));
                    let ry = map[y];
                    if ry == u32::MAX {
                        rhs[(rx as usize, 0)] += t * p[y];
                    } else if ry < rx {
                        entries.push((rx as usize, ry as usize, -t));
                    }
                }
            }
        }
        entries.sort_unstable_by_key(|&(r, c, _)| (c, r));
        let mut trip: Vec<Triplet<usize, usize, f64>> = Vec::with_capacity(entries.len());
        for (r, c, v) in entries {
            match trip.last_mut() {
                Some(t) if t.row == r && t.col == c => t.val += v,
                _ => trip.push(Triplet::new(r, c, v)),
            }
        }
        let a = SparseColMat::<usize, f64>::try_new_from_triplets(m, m, &trip)
            .map_err(|e| FlowError::Factor(Box::new(e)))?;
        let symbolic = SymbolicLlt::try_new(a.symbolic(), faer::Side::Lower)
            .map_err(|e| FlowError::Factor(Box::new(e)))?;
        let llt = Llt::try_new_with_symbolic(symbolic, a.as_ref(), faer::Side::Lower)
            .map_err(|e| FlowError::Factor(Box::new(e)))?;
        llt.solve_in_place(rhs.as_mut());
        for i in 0..n {
            if map[i] != u32::MAX {
                p[i] = rhs[(map[i] as usize, 0)];
            }
        }
        Ok(())
    }
}
