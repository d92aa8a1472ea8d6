//! Damping and the central-difference integrator (seed eq. 1: M ẍ + C ẋ = F).

use rayon::prelude::*;

use crate::{Constraint, ElasticTets, FaceLoad, Mirror, NodalState, Platen};

/// Nodes per block of the integrator's parallel loop. Fixed, not derived from the threads: each
/// block sums its own damping and external power, and the blocks' sums are added in block order,
/// so the energy account does not depend on the number of threads.
const NODE_BLOCK: usize = 4_096;
/// Below this many nodes the loop runs serially (the same blocks and sums).
const NODE_PAR_MIN: usize = 32_768;

type V3 = [f64; 3];

/// The damping rates α_i of the nodes (1/s): one shared by all, the common case (read once, not
/// once a node), or one a node.
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub enum NodalRates {
    Uniform(f64),
    PerNode(Vec<f64>),
}

impl NodalRates {
    /// The rates `rates`, kept as one when they are all the same bits.
    pub fn of(rates: Vec<f64>) -> NodalRates {
        match rates.first() {
            Some(&a) if rates.iter().all(|r| r.to_bits() == a.to_bits()) => NodalRates::Uniform(a),
            _ => NodalRates::PerNode(rates),
        }
    }

    /// The rate of node `i`.
    #[inline]
    pub fn at(&self, i: usize) -> f64 {
        match self {
            NodalRates::Uniform(a) => *a,
            NodalRates::PerNode(r) => r[i],
        }
    }

    /// Whether it holds rates for `nodes` nodes.
    fn fits(&self, nodes: usize) -> bool {
        match self {
            NodalRates::Uniform(_) => true,
            NodalRates::PerNode(r) => r.len() == nodes,
        }
    }
}

/// Damping C = diag(c_i) with c_i = α_i m_i (mass proportional; seed eq. 2, C = μI per node).
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub enum Damping {
    /// No damping: dynamic problems (waves, impact).
    #[default]
    None,
    /// The seed's critical damping μ = 2h√(ρE) (eq. 3), read as the critical damping of the
    /// one-degree-of-freedom element of mass ρh³ and stiffness Eh, i.e. c = 2h²√(ρE), and spread to
    /// the nodes by mass: α_e = 2√(E/ρ)/h_e with h_e the edge of the regular tetrahedron of the same
    /// volume. It damps the element-scale modes critically and strongly overdamps the slow ones.
    Seed,
    /// A fraction ξ of critical damping of the body's fundamental mode ω₁: α = 2ξω₁. The caller
    /// supplies ω₁ (see `hfdem-coupling`, which estimates it from the body size and wave speed).
    /// ξ ≈ 1 is the fastest dynamic relaxation.
    Critical { fraction: f64 },
    /// A given rate α (1/s): c_i = α m_i.
    Rate(f64),
}

impl Damping {
    /// Nodal damping rates α_i = c_i/m_i (1/s) for the tetrahedra `tets` with lumped masses
    /// `mass`; `omega_fundamental` is used by [`Damping::Critical`].
    pub fn nodal_rates(
        &self,
        tets: &ElasticTets,
        mass: &[f64],
        omega_fundamental: f64,
    ) -> Vec<f64> {
        let n = mass.len();
        match *self {
            Damping::None => vec![0.0; n],
            Damping::Rate(a) => vec![a; n],
            Damping::Critical { fraction } => vec![2.0 * fraction * omega_fundamental; n],
            Damping::Seed => {
                let mut c = vec![0.0; n];
                for e in 0..tets.len() {
                    let [lam, g] = tets.lame[e];
                    let young = g * (3.0 * lam + 2.0 * g) / (lam + g);
                    let rho = tets.density[e];
                    let v = tets.volume[e];
                    let h = (6.0 * std::f64::consts::SQRT_2 * v).cbrt();
                    let share = 0.25 * rho * v * 2.0 * (young / rho).sqrt() / h;
                    for &i in &tets.nodes[e] {
                        c[i as usize] += share;
                    }
                }
                c.iter()
                    .zip(mass)
                    .map(|(c, m)| if *m > 0.0 { c / m } else { 0.0 })
                    .collect()
            }
        }
    }
}

/// Running energy totals (J), for the time series and the energy-balance check
/// W_ext = K + U + D (+ joint dissipation in later modules).
#[derive(Clone, Copy, Debug, Default, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct EnergyLedger {
    /// Work of face loads, gravity and reactions at prescribed nodes.
    pub external_work: f64,
    /// Energy taken out by damping.
    pub damping_dissipation: f64,
}

/// The explicit central-difference integrator with its boundary conditions.
///
/// v^{n+½} = [(1 − αΔt/2) v^{n−½} + Δt F/m] / (1 + αΔt/2),  x^{n+1} = x^n + Δt v^{n+½}
/// (damping force evaluated at the mid-point average, which keeps the scheme second order;
/// Belytschko, Liu & Moran, §6.2.)
#[derive(Clone, Debug, serde::Serialize, serde::Deserialize)]
pub struct Integrator {
    /// Time step (s).
    pub dt: f64,
    /// Time of the current positions (s).
    pub time: f64,
    /// Number of steps taken.
    pub steps: u64,
    /// Nodal damping rates α_i (1/s).
    pub damping: NodalRates,
    pub constraints: Vec<Constraint>,
    pub face_loads: Vec<FaceLoad>,
    /// Gravity acceleration (m/s²), applied as m_i g.
    pub gravity: Option<[f64; 3]>,
    pub energy: EnergyLedger,
    /// Reaction force of each constraint in the last step (N), summed over its nodes.
    pub reactions: Vec<[f64; 3]>,
    external: Vec<[f64; 3]>,
    /// The nodes with a prescribed axis, in ascending order, and per axis the index of the
    /// condition that prescribes it (constraints first, then platens, then mirrors; [`FREE`] for a
    /// free axis).
    /// Sparse: the loop over all nodes reads no per-node table, only this list.
    held: Vec<(u32, [u32; 3])>,
    /// Per block of [`NODE_BLOCK`] nodes: the damping and external power of its free nodes
    /// (reused every step).
    #[serde(skip)]
    block_power: Vec<[f64; 2]>,
    /// Per constraint, this step's velocity when it has no gradient (the same at all its nodes,
    /// so evaluated once a step, not once a node; reused every step).
    #[serde(skip)]
    uniform_velocity: Vec<Option<[f64; 3]>>,
    /// Force-controlled rigid platens and their velocity along their axis (m/s).
    pub platens: Vec<Platen>,
    platen_velocity: Vec<f64>,
    /// Position of each platen along its axis relative to the start (m).
    pub platen_displacement: Vec<f64>,
    /// Planes of symmetry: their ghost nodes follow their nodes' images.
    #[serde(default)]
    pub mirrors: Vec<Mirror>,
    /// One mass per group of four nodes, when every group 4t..4t+3 weighs the same to the bit
    /// (the nodes a tetrahedron owns in a fully split mesh): the free nodes' loop reads it
    /// instead of `state.mass`, a quarter of the bytes. Empty otherwise
    /// ([`Self::with_group_masses`]).
    #[serde(default)]
    group_mass: Vec<f64>,
}

const FREE: u32 = u32::MAX;

impl Integrator {
    /// The bytes one [`Self::advance`] must move for `nodes` nodes (reads plus writes): mass (one
    /// per group of four when they share it) and force read (and the damping rate, unless all
    /// nodes share one), velocity and position read and written, and the external forces read
    /// when there are face loads or gravity; the list of held nodes read.
    pub fn step_bytes(&self, nodes: usize) -> usize {
        use std::mem::size_of;
        let v3 = size_of::<[f64; 3]>();
        let loaded = !(self.face_loads.is_empty() && self.gravity.is_none());
        let rate = match self.damping {
            NodalRates::Uniform(_) => 0,
            NodalRates::PerNode(_) => size_of::<f64>(),
        };
        let mass = if self.group_mass.is_empty() {
            nodes * size_of::<f64>()
        } else {
            self.group_mass.len() * size_of::<f64>()
        };
        mass + nodes * (rate + v3 + 4 * v3 + if loaded { v3 } else { 0 })
            + self.held.len() * size_of::<(u32, [u32; 3])>()
    }

    /// Whether the integrator's arrays fit `nodes` nodes and its conditions name only those:
    /// what a state read back (a checkpoint) must satisfy before a step. The reason otherwise.
    pub fn check_sizes(&self, nodes: usize) -> Result<(), String> {
        if !(self.dt > 0.0 && self.dt.is_finite()) {
            return Err(format!("the time step is {}", self.dt));
        }
        let (nc, np) = (self.constraints.len(), self.platens.len());
        if !self.damping.fits(nodes) {
            return Err(format!("the damping rates do not fit {nodes} nodes"));
        }
        if self.held.windows(2).any(|w| w[0].0 >= w[1].0)
            || self.held.last().is_some_and(|h| h.0 as usize >= nodes)
        {
            return Err(format!(
                "the held nodes are not ascending node numbers below {nodes}"
            ));
        }
        let lens = [
            ("external", self.external.len(), nodes),
            ("reactions", self.reactions.len(), nc),
            ("platen_velocity", self.platen_velocity.len(), np),
            ("platen_displacement", self.platen_displacement.len(), np),
        ];
        if !self.group_mass.is_empty() && 4 * self.group_mass.len() != nodes {
            return Err(format!(
                "{} group masses for {nodes} nodes (one a group of four)",
                self.group_mass.len()
            ));
        }
        if let Some((name, n, want)) = lens.iter().find(|(_, n, want)| n != want) {
            return Err(format!("{name} has {n} entries, not {want}"));
        }
        let held = (nc + np + self.mirrors.len()) as u32;
        if self
            .held
            .iter()
            .flat_map(|h| h.1)
            .any(|c| c != FREE && c >= held)
        {
            return Err("a node is prescribed by a condition that does not exist".into());
        }
        let beyond = |v: &[u32]| v.iter().any(|&i| i as usize >= nodes);
        if let Some(c) = self.constraints.iter().find(|c| beyond(&c.nodes)) {
            return Err(format!(
                "constraint {:?} names a node beyond the {nodes}",
                c.name
            ));
        }
        if let Some(p) = self.platens.iter().find(|p| beyond(&p.nodes) || p.axis > 2) {
            return Err(format!(
                "platen {:?} names a node or an axis that does not exist",
                p.name
            ));
        }
        if let Some(m) = self.mirrors.iter().find(|m| {
            m.axis > 2
                || m.pairs.iter().any(|&[g, r]| {
                    g as usize >= nodes
                        || r >= g
                        || self.held.binary_search_by_key(&g, |h| h.0).is_err()
                })
        }) {
            return Err(format!(
                "mirror {:?} names an axis or a ghost that does not exist, or a ghost not above its node",
                m.name
            ));
        }
        if let Some(f) = self
            .face_loads
            .iter()
            .find(|f| f.faces.iter().any(|t| beyond(t)) || !f.sizes_agree())
        {
            return Err(format!("face load {:?} does not fit the mesh", f.name));
        }
        Ok(())
    }

    /// An integrator for `nodes` nodes with step `dt`.
    pub fn new(
        nodes: usize,
        dt: f64,
        damping: Vec<f64>,
        constraints: Vec<Constraint>,
        face_loads: Vec<FaceLoad>,
        gravity: Option<[f64; 3]>,
    ) -> Integrator {
        let mut prescribed = vec![[FREE; 3]; nodes];
        for (c, con) in constraints.iter().enumerate() {
            for &i in &con.nodes {
                for k in 0..3 {
                    if con.axes[k] {
                        prescribed[i as usize][k] = c as u32;
                    }
                }
            }
        }
        Integrator {
            dt,
            time: 0.0,
            steps: 0,
            damping: NodalRates::of(damping),
            reactions: vec![[0.0; 3]; constraints.len()],
            constraints,
            face_loads,
            gravity,
            energy: EnergyLedger::default(),
            external: vec![[0.0; 3]; nodes],
            held: held_list(&prescribed),
            block_power: Vec::new(),
            uniform_velocity: Vec::new(),
            platens: Vec::new(),
            platen_velocity: Vec::new(),
            platen_displacement: Vec::new(),
            mirrors: Vec::new(),
            group_mass: Vec::new(),
        }
    }

    /// Adds force-controlled rigid platens (after the constraints; a node held by both follows the
    /// platen on its axis).
    pub fn with_platens(mut self, platens: Vec<Platen>) -> Integrator {
        let base = self.constraints.len() as u32;
        let mut prescribed = vec![[FREE; 3]; self.external.len()];
        for &(i, c) in &self.held {
            prescribed[i as usize] = c;
        }
        for (p, pl) in platens.iter().enumerate() {
            for &i in &pl.nodes {
                prescribed[i as usize][pl.axis] = base + p as u32;
            }
        }
        self.held = held_list(&prescribed);
        self.platen_velocity = vec![0.0; platens.len()];
        self.platen_displacement = vec![0.0; platens.len()];
        self.platens = platens;
        self
    }

    /// Adds planes of symmetry (after the constraints and platens; a ghost is held by its mirror
    /// alone on all three axes). Each ghost must be numbered above its node: the held nodes are
    /// advanced in node order, so the node's new velocity is known when its ghost takes its image.
    pub fn with_mirrors(mut self, mirrors: Vec<Mirror>) -> Integrator {
        let base = (self.constraints.len() + self.platens.len()) as u32;
        let mut prescribed = vec![[FREE; 3]; self.external.len()];
        for &(i, c) in &self.held {
            prescribed[i as usize] = c;
        }
        for (m, mr) in mirrors.iter().enumerate() {
            for &[g, _] in &mr.pairs {
                prescribed[g as usize] = [base + m as u32; 3];
            }
        }
        self.held = held_list(&prescribed);
        self.mirrors = mirrors;
        self
    }

    /// Reads the masses of the free nodes by groups of four when every group 4t..4t+3 of `mass`
    /// holds one value to the bit (a fully split mesh, whose tetrahedron t owns those nodes): the
    /// same arithmetic on a quarter of the bytes. Otherwise, or when the count is not a multiple
    /// of four, it keeps reading `state.mass`. `mass` must be the state's masses, unchanged for
    /// the rest of the run ([`Self::check_masses`] says whether they still agree).
    pub fn with_group_masses(mut self, mass: &[f64]) -> Integrator {
        let grouped = mass.len().is_multiple_of(4)
            && mass
                .chunks_exact(4)
                .all(|g| g.iter().all(|m| m.to_bits() == g[0].to_bits()));
        self.group_mass = if grouped && !mass.is_empty() {
            mass.chunks_exact(4).map(|g| g[0]).collect()
        } else {
            Vec::new()
        };
        self
    }

    /// Whether the group masses, if any, are those of `mass` (a state read back must agree
    /// with the integrator's copy); the first node that differs otherwise.
    pub fn check_masses(&self, mass: &[f64]) -> Result<(), String> {
        if self.group_mass.is_empty() {
            return Ok(());
        }
        if 4 * self.group_mass.len() != mass.len() {
            return Err(format!(
                "{} group masses for {} nodes",
                self.group_mass.len(),
                mass.len()
            ));
        }
        match mass
            .iter()
            .enumerate()
            .find(|(i, m)| m.to_bits() != self.group_mass[i >> 2].to_bits())
        {
            Some((i, m)) => Err(format!(
                "node {i} has mass {m:e} kg, its group {:e} kg",
                self.group_mass[i >> 2]
            )),
            None => Ok(()),
        }
    }

    /// Adds face loads and gravity at the current time into `state.force` (and keeps them for the
    /// external-work account).
    pub fn add_external_forces(&mut self, state: &mut NodalState) {
        if self.face_loads.is_empty() && self.gravity.is_none() {
            return; // `external` stays zero: nothing to add or account for
        }
        self.external.iter_mut().for_each(|f| *f = [0.0; 3]);
        for load in &self.face_loads {
            load.add_forces(&state.position, self.time, &mut self.external);
        }
        if let Some(g) = self.gravity {
            for (f, m) in self.external.iter_mut().zip(&state.mass) {
                for k in 0..3 {
                    f[k] += m * g[k];
                }
            }
        }
        for (f, e) in state.force.iter_mut().zip(&self.external) {
            for k in 0..3 {
                f[k] += e[k];
            }
        }
    }

    /// Advances velocities and positions by one step with the forces in `state.force`
    /// (internal + external + whatever other modules added), enforcing the constraints and
    /// recording reactions and energy.
    pub fn advance(&mut self, state: &mut NodalState) {
        let dt = self.dt;
        let t_mid = self.time + 0.5 * dt;
        // Rigid platens: M_p v̇ + α M_p v = Σ f + F(t), one velocity along the axis for all nodes.
        let mut platen_power = 0.0;
        for (p, pl) in self.platens.iter().enumerate() {
            let (mut mass, mut force, mut damp) = (0.0, 0.0, 0.0);
            for &i in &pl.nodes {
                let i = i as usize;
                mass += state.mass[i];
                force += state.force[i][pl.axis];
                damp += self.damping.at(i) * state.mass[i];
            }
            let applied = pl.force * pl.amplitude.at(self.time);
            let alpha = if mass > 0.0 { damp / mass } else { 0.0 };
            let v_old = self.platen_velocity[p];
            let v_new = ((1.0 - 0.5 * alpha * dt) * v_old + dt * (force + applied) / mass)
                / (1.0 + 0.5 * alpha * dt);
            platen_power += applied * 0.5 * (v_old + v_new);
            self.platen_velocity[p] = v_new;
            self.platen_displacement[p] += dt * v_new;
        }
        let n_constraints = self.constraints.len() as u32;
        self.reactions.iter_mut().for_each(|r| *r = [0.0; 3]);
        // without face loads and gravity `external` is zero: not read (24 bytes a node a step)
        let loaded = !(self.face_loads.is_empty() && self.gravity.is_none());
        // the free nodes, in blocks (in parallel on large models); the held ones after, in node
        // order, so that the reactions sum in node order
        let n = state.len();
        let (damping, external, held) = (&self.damping, &self.external, &self.held);
        let group_mass = &self.group_mass;
        let NodalState {
            position,
            velocity,
            force,
            mass,
            reference,
        } = state;
        let free_block = |(b, (x, v)): (usize, (&mut [V3], &mut [V3]))| {
            let first = b * NODE_BLOCK;
            let end = first + x.len();
            // the held nodes of this block, skipped here
            let mut next = held.partition_point(|h| (h.0 as usize) < first);
            let (mut ext_power, mut damp_power) = (0.0, 0.0);
            for i in first..end {
                if next < held.len() && held[next].0 as usize == i {
                    next += 1;
                    continue;
                }
                let m = if group_mass.is_empty() {
                    mass[i]
                } else {
                    group_mass[i >> 2]
                };
                let alpha = damping.at(i);
                let f = force[i];
                let v_old = v[i - first];
                let mut v_new = [0.0; 3];
                for k in 0..3 {
                    v_new[k] = ((1.0 - 0.5 * alpha * dt) * v_old[k] + dt * f[k] / m)
                        / (1.0 + 0.5 * alpha * dt);
                    if loaded {
                        ext_power += external[i][k] * 0.5 * (v_old[k] + v_new[k]);
                    }
                    let vm = 0.5 * (v_old[k] + v_new[k]);
                    damp_power += alpha * m * vm * vm;
                }
                v[i - first] = v_new;
                let x = &mut x[i - first];
                for k in 0..3 {
                    x[k] += dt * v_new[k];
                }
            }
            [ext_power, damp_power]
        };
        if n >= NODE_PAR_MIN {
            position
                .par_chunks_mut(NODE_BLOCK)
                .zip(velocity.par_chunks_mut(NODE_BLOCK))
                .enumerate()
                .map(free_block)
                .collect_into_vec(&mut self.block_power);
        } else {
            self.block_power.clear();
            self.block_power.extend(
                position
                    .chunks_mut(NODE_BLOCK)
                    .zip(velocity.chunks_mut(NODE_BLOCK))
                    .enumerate()
                    .map(free_block),
            );
        }
        let (mut ext_power, mut damp_power) = (0.0, 0.0);
        for p in &self.block_power {
            ext_power += p[0];
            damp_power += p[1];
        }
        let first_mirror = n_constraints + self.platens.len() as u32;
        self.uniform_velocity.clear();
        self.uniform_velocity.extend(
            self.constraints
                .iter()
                .map(|c| c.gradient.is_none().then(|| c.velocity_at([0.0; 3], t_mid))),
        );
        let (uniform, constraints) = (&self.uniform_velocity, &self.constraints);
        let (platen_velocity, reactions) = (&self.platen_velocity, &mut self.reactions);
        for &(i, prescribed) in held {
            let i = i as usize;
            if prescribed[0] != FREE && prescribed[0] >= first_mirror {
                // a ghost: its node's image (the node, numbered below, is advanced already)
                let mr = &self.mirrors[(prescribed[0] - first_mirror) as usize];
                let Ok(p) = mr.pairs.binary_search_by_key(&(i as u32), |g| g[0]) else {
                    continue;
                };
                let r = mr.pairs[p][1] as usize;
                let (m, alpha, f, v_old) = (mass[i], self.damping.at(i), force[i], velocity[i]);
                let v_new = mr.image(velocity[r], false);
                for k in 0..3 {
                    // the force that holds it there, from m a + α m v = F + R, does the work
                    let vm = 0.5 * (v_old[k] + v_new[k]);
                    let held = m * (v_new[k] - v_old[k]) / dt + alpha * m * vm - f[k];
                    ext_power += held * vm;
                    damp_power += alpha * m * vm * vm;
                }
                velocity[i] = v_new;
                position[i] = mr.image(position[r], true);
                continue;
            }
            let (m, alpha, f, v_old) = (mass[i], damping.at(i), force[i], velocity[i]);
            // a constraint with a gradient: its velocity at this node, evaluated once per node
            let mut at_node: Option<(u32, [f64; 3])> = None;
            // each axis written as it is found (not gathered into a vector read back whole)
            for k in 0..3 {
                let c = prescribed[k];
                let vk = if c == FREE {
                    let vk = ((1.0 - 0.5 * alpha * dt) * v_old[k] + dt * f[k] / m)
                        / (1.0 + 0.5 * alpha * dt);
                    if loaded {
                        ext_power += external[i][k] * 0.5 * (v_old[k] + vk);
                    }
                    vk
                } else if c >= n_constraints {
                    // on a platen: its velocity along the axis (the platen does the work)
                    platen_velocity[(c - n_constraints) as usize]
                } else {
                    let vk = match uniform[c as usize] {
                        Some(v) => v[k],
                        None => match at_node {
                            Some((gc, v)) if gc == c => v[k],
                            _ => {
                                let v = constraints[c as usize].velocity_at(reference[i], t_mid);
                                at_node = Some((c, v));
                                v[k]
                            }
                        },
                    };
                    // reaction R from m a + α m v = F + R
                    let r = m * (vk - v_old[k]) / dt + alpha * m * 0.5 * (vk + v_old[k]) - f[k];
                    reactions[c as usize][k] += r;
                    let applied = if loaded { external[i][k] } else { 0.0 };
                    ext_power += (applied + r) * 0.5 * (v_old[k] + vk);
                    vk
                };
                let vm = 0.5 * (v_old[k] + vk);
                damp_power += alpha * m * vm * vm;
                velocity[i][k] = vk;
                position[i][k] += dt * vk;
            }
        }
        self.energy.external_work += dt * (ext_power + platen_power);
        self.energy.damping_dissipation += dt * damp_power;
        self.time += dt;
        self.steps += 1;
    }
}

/// The held nodes of a per-node table of prescribed axes, in ascending order.
fn held_list(prescribed: &[[u32; 3]]) -> Vec<(u32, [u32; 3])> {
    prescribed
        .iter()
        .enumerate()
        .filter(|(_, p)| p.iter().any(|&c| c != FREE))
        .map(|(i, &p)| (i as u32, p))
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn state(mass: Vec<f64>) -> NodalState {
        let n = mass.len();
        let reference: Vec<[f64; 3]> = (0..n).map(|i| [i as f64, 0.5 * i as f64, 0.0]).collect();
        NodalState {
            position: reference.clone(),
            reference,
            velocity: vec![[0.0; 3]; n],
            force: vec![[0.0; 3]; n],
            mass,
        }
    }

    /// Steps `s` three times under forces that differ from node to node.
    fn run(integrator: &mut Integrator, s: &mut NodalState) {
        for step in 0..3 {
            for (i, f) in s.force.iter_mut().enumerate() {
                *f = [0.3 * i as f64 - step as f64, 1.0 / (1.0 + i as f64), -0.7];
            }
            integrator.advance(s);
        }
    }

    #[test]
    fn group_masses_give_the_per_node_bits_on_a_quarter_of_the_bytes() {
        let mass = vec![2.0, 2.0, 2.0, 2.0, 0.3, 0.3, 0.3, 0.3];
        let plain = Integrator::new(8, 1e-3, vec![5.0; 8], Vec::new(), Vec::new(), None);
        let grouped = plain.clone().with_group_masses(&mass);
        assert_eq!(
            plain.step_bytes(8) - grouped.step_bytes(8),
            6 * std::mem::size_of::<f64>()
        );
        let (mut a, mut b) = (state(mass.clone()), state(mass.clone()));
        let (mut pa, mut pb) = (plain, grouped);
        run(&mut pa, &mut a);
        run(&mut pb, &mut b);
        let bits = |s: &NodalState| -> Vec<u64> {
            s.position
                .iter()
                .chain(&s.velocity)
                .flatten()
                .map(|v| v.to_bits())
                .collect()
        };
        assert_eq!(bits(&a), bits(&b));
        assert_eq!(
            pa.energy.damping_dissipation.to_bits(),
            pb.energy.damping_dissipation.to_bits()
        );
        // a state whose masses changed no longer agrees with the copy
        let mut changed = mass.clone();
        changed[5] = 0.4;
        let e = pb.check_masses(&changed).unwrap_err();
        assert!(e.contains("node 5"), "{e}");
        assert!(pb.check_masses(&mass).is_ok());
        assert!(pb.check_sizes(8).is_ok() && pb.check_sizes(12).is_err());
    }

    #[test]
    fn masses_that_differ_within_a_group_or_do_not_fill_groups_are_read_per_node() {
        let plain = Integrator::new(8, 1e-3, vec![5.0; 8], Vec::new(), Vec::new(), None);
        let uneven = [2.0, 2.0, 2.0, 2.0 + 1e-15, 1.0, 1.0, 1.0, 1.0];
        let bytes = plain.step_bytes(8);
        assert_eq!(
            plain.clone().with_group_masses(&uneven).step_bytes(8),
            bytes
        );
        let plain6 = Integrator::new(6, 1e-3, vec![5.0; 6], Vec::new(), Vec::new(), None);
        let six = plain6.clone().with_group_masses(&[1.0; 6]);
        assert_eq!(six.step_bytes(6), plain6.step_bytes(6));
        assert!(six.check_masses(&[2.0; 6]).is_ok());
    }
}
