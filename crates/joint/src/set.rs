//! All the joints of a model: their laws and point states, the force pass, the work account and
//! the break events.

use rayon::prelude::*;

#[cfg(test)]
use crate::JointLawSpec;
use crate::{Joint, JointError, JointLaw, PointState, RELEASE_SLIP, RELEASE_TURN_COS, Traction};

/// Failure mode of a break, from the share of the damage that came from opening: above ⅔ mode I,
/// below ⅓ mode II, mixed between.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub enum Mode {
    I,
    II,
    Mixed,
}

impl Mode {
    fn of_share(share: f64) -> Mode {
        if share > 2.0 / 3.0 {
            Mode::I
        } else if share < 1.0 / 3.0 {
            Mode::II
        } else {
            Mode::Mixed
        }
    }

    /// 1, 2 or 3 (mixed), for output arrays.
    pub fn code(self) -> i32 {
        match self {
            Mode::I => 1,
            Mode::II => 2,
            Mode::Mixed => 3,
        }
    }

    pub fn name(self) -> &'static str {
        match self {
            Mode::I => "I",
            Mode::II => "II",
            Mode::Mixed => "mixed",
        }
    }
}

/// One joint break: a synthetic acoustic-emission record.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct BreakEvent {
    /// Time of the break (s).
    pub time: f64,
    pub joint: u32,
    /// Centroid of the joint's mid-surface (m).
    pub centroid: [f64; 3],
    /// Area of the joint (m²).
    pub area: f64,
    pub mode: Mode,
    /// Work done on the joint from the start until it broke (J): the energy it took out of the
    /// solid (pre-peak work included; it is not recovered once the joint is broken).
    pub energy: f64,
}

/// Kinematics of one point of a joint.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PointKinematics {
    /// Normal opening (m), positive apart.
    pub opening: f64,
    /// Slip vector in the joint plane (m).
    pub slip: [f64; 3],
}

use hfdem_geom::area_vector;

/// Whether the two faces of `joint` have turned against each other by more than 10° (the cosine
/// of their normals below [`RELEASE_TURN_COS`]; a degenerate face counts as turned).
fn faces_turned(joint: &Joint, x: &[[f64; 3]]) -> bool {
    let normal = |f: [u32; 3]| area_vector(x[f[0] as usize], x[f[1] as usize], x[f[2] as usize]);
    let (a, b) = (normal(joint.a), normal(joint.b));
    let dot = a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
    let norms = ((a[0] * a[0] + a[1] * a[1] + a[2] * a[2])
        * (b[0] * b[0] + b[1] * b[1] + b[2] * b[2]))
        .sqrt();
    // a NaN (a degenerate face) counts as turned
    dot.partial_cmp(&(RELEASE_TURN_COS * norms)) != Some(std::cmp::Ordering::Greater)
}

/// The frame of a joint at given positions: the mid-surface of its three node pairs and each
/// pair's relative displacement split into opening and slip.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct JointFrame {
    /// Unit normal of the mid-surface, from face A into face B (zero for a degenerate one).
    pub normal: [f64; 3],
    /// Area of the mid-surface (m²).
    pub area: f64,
    /// Centroid of the mid-surface (m).
    pub centroid: [f64; 3],
    /// Opening and slip of the three node pairs.
    pub points: [PointKinematics; 3],
}

/// The frame of `joint` at positions `x` ([`JointFrame`]).
pub fn kinematics(joint: &Joint, x: &[[f64; 3]]) -> JointFrame {
    let p = |i: u32| x[i as usize];
    let mid: [[f64; 3]; 3] = std::array::from_fn(|i| {
        let (a, b) = (p(joint.a[i]), p(joint.b[i]));
        [
            0.5 * (a[0] + b[0]),
            0.5 * (a[1] + b[1]),
            0.5 * (a[2] + b[2]),
        ]
    });
    let c = area_vector(mid[0], mid[1], mid[2]);
    let twice = (c[0] * c[0] + c[1] * c[1] + c[2] * c[2]).sqrt();
    let n = if twice > 0.0 {
        [c[0] / twice, c[1] / twice, c[2] / twice]
    } else {
        [0.0; 3]
    };
    let centroid = std::array::from_fn(|k| (mid[0][k] + mid[1][k] + mid[2][k]) / 3.0);
    let points = std::array::from_fn(|i| {
        let (a, b) = (p(joint.a[i]), p(joint.b[i]));
        let d = [b[0] - a[0], b[1] - a[1], b[2] - a[2]];
        let o = d[0] * n[0] + d[1] * n[1] + d[2] * n[2];
        PointKinematics {
            opening: o,
            slip: [d[0] - o * n[0], d[1] - o * n[1], d[2] - o * n[2]],
        }
    });
    JointFrame {
        normal: n,
        area: 0.5 * twice,
        centroid,
        points,
    }
}

/// The joints of a model with their laws, states and history.
#[derive(Clone, Debug, serde::Serialize, serde::Deserialize)]
pub struct JointSet {
    joints: Vec<Joint>,
    laws: Vec<JointLaw>,
    /// Index into `laws` of each joint.
    law_of: Vec<u16>,
    states: Vec<[PointState; 3]>,
    /// Whether each joint is broken (all three points at D = 1).
    broken: Vec<bool>,
    /// Joints born broken (pre-existing fractures).
    pre_existing: Vec<bool>,
    /// Initial hydraulic aperture of pre-existing joints (m), 0 for the others.
    aperture0: Vec<f64>,
    /// Pre-existing joints kept out of the fracture flow until their faces part (empty: none;
    /// read it through [`JointSet::is_sealed`]).
    sealed: Vec<bool>,
    /// Time each joint broke (s); NaN while intact, 0 for pre-existing ones.
    break_time: Vec<f64>,
    /// Every break so far, in time order.
    events: Vec<BreakEvent>,
    /// Whether each joint has begun to soften (a point past its peak, D > 0; broken and
    /// pre-existing joints included).
    softened: Vec<bool>,
    /// The joints in the order they began to soften during the run (pre-existing ones are not
    /// listed): the process zone ahead of each crack tip, for a fracture network that takes the
    /// fluid up to the tip.
    onsets: Vec<u32>,
    /// Per joint: the force buffer of the parallel pass and the work account of its points.
    history: Vec<JointHistory>,
    /// Per joint: the relative displacement at which it carries its initial (in-situ) traction.
    offset: Vec<Offset>,
}

/// What the force pass keeps per joint between steps.
#[derive(Clone, Copy, Debug, Default, serde::Serialize, serde::Deserialize)]
struct JointHistory {
    /// A-side force of each point in the last pass (B gets the opposite), N.
    force: [[f64; 3]; 3],
    /// All three points broken after the last pass (read by the scatter with the force, on the
    /// same cache line, so the scatter need not read the states again).
    all_broken: bool,
    /// A point has begun to soften (D > 0), likewise.
    any_softened: bool,
    /// Cumulative work on each point (J): each increment per unit area times the point's share
    /// of the area at that step. (Not per unit area times the area at the end: the mid-surface
    /// of a fragment's node pairs, and so its area, grows as it flies off its partner.)
    work: [f64; 3],
    /// Relative displacement b − a and traction vector of each point at the last pass, for the
    /// trapezoidal work increment ½(tⁿ + tⁿ⁻¹)·(δⁿ − δⁿ⁻¹). The traction is kept in single
    /// precision: it only weighs an increment, so its rounding (6e-8 relative) stays that small in
    /// the work, and it saves 72 bytes of memory traffic per joint and step. (The displacement
    /// stays double: its rounding would add up over the steps.)
    delta: [[f64; 3]; 3],
    traction: [[f32; 3]; 3],
    /// Bit i: point i is broken and was released after its faces slid too far or turned against
    /// each other ([`RELEASE_SLIP`]); it carries no force again. (One byte beside the
    /// two flags in the struct's padding: the history stays 208 bytes.)
    released: u8,
}

/// The shift of a joint's reference for an initial traction: an opening along the current normal
/// and a slip vector (set in the reference frame, projected on the current plane).
#[derive(Clone, Copy, Debug, Default, PartialEq, serde::Serialize, serde::Deserialize)]
struct Offset {
    opening: f64,
    slip: [f64; 3],
}

/// Below this many joints the force pass runs sequentially.
const PAR_MIN: usize = 4096;

impl JointSet {
    /// The bytes one force pass must move between memory and the cores (reads plus writes, as a
    /// STREAM triad counts them): per joint its nodes, law index, offset and point states (read;
    /// written only when damage grows), its history (read and written), and the scatter's read of
    /// the forces and the broken flags; per node of the joints, the position read again and the
    /// force read and written (each node is shared by about three joints, which find it in cache).
    pub fn step_bytes(&self, nodes: usize) -> usize {
        use std::mem::size_of;
        let per_joint = size_of::<Joint>()
            + size_of::<u16>()
            + size_of::<Offset>()
            + size_of::<[PointState; 3]>()
            + 2 * size_of::<JointHistory>()
            + size_of::<[[f64; 3]; 3]>()
            + 3 * size_of::<bool>();
        self.joints.len() * per_joint + nodes * 3 * size_of::<[f64; 3]>()
    }

    /// Joints with one law each (`law_of` indexes `laws`).
    pub fn new(
        joints: Vec<Joint>,
        laws: Vec<JointLaw>,
        law_of: Vec<u16>,
    ) -> Result<JointSet, JointError> {
        if law_of.len() != joints.len() {
            return Err(JointError::Law(format!(
                "{} law indices for {} joints",
                law_of.len(),
                joints.len()
            )));
        }
        if let Some(bad) = law_of.iter().find(|&&l| l as usize >= laws.len()) {
            return Err(JointError::Law(format!(
                "law index {bad} but only {} laws",
                laws.len()
            )));
        }
        let n = joints.len();
        Ok(JointSet {
            joints,
            laws,
            law_of,
            states: vec![[PointState::default(); 3]; n],
            broken: vec![false; n],
            pre_existing: vec![false; n],
            aperture0: vec![0.0; n],
            sealed: Vec::new(),
            break_time: vec![f64::NAN; n],
            events: Vec::new(),
            softened: vec![false; n],
            onsets: Vec::new(),
            history: vec![JointHistory::default(); n],
            offset: vec![Offset::default(); n],
        })
    }

    pub fn len(&self) -> usize {
        self.joints.len()
    }

    pub fn is_empty(&self) -> bool {
        self.joints.is_empty()
    }

    /// The joints (node pairs and sizes), in joint order.
    pub fn joints(&self) -> &[Joint] {
        &self.joints
    }

    /// The laws; [`JointSet::law_of`] indexes them.
    pub fn laws(&self) -> &[JointLaw] {
        &self.laws
    }

    /// The index into [`JointSet::laws`] of each joint's law.
    pub fn law_of(&self) -> &[u16] {
        &self.law_of
    }

    /// The state of each joint's three points (damage, friction anchor, mode share).
    pub fn states(&self) -> &[[PointState; 3]] {
        &self.states
    }

    /// Whether each joint is broken (all three points at D = 1; pre-existing ones included).
    pub fn broken(&self) -> &[bool] {
        &self.broken
    }

    /// Whether joint `j` is broken.
    pub fn is_broken(&self, j: usize) -> bool {
        self.broken[j]
    }

    /// Whether joint `j` was born broken (a pre-existing fracture).
    pub fn is_pre_existing(&self, j: usize) -> bool {
        self.pre_existing[j]
    }

    /// The initial hydraulic aperture of joint `j` (m; 0 unless pre-existing).
    pub fn aperture0(&self, j: usize) -> f64 {
        self.aperture0[j]
    }

    /// The time joint `j` broke (s): NaN while intact, 0 for a pre-existing one.
    pub fn break_time(&self, j: usize) -> f64 {
        self.break_time[j]
    }

    /// Every break so far, in time order.
    pub fn events(&self) -> &[BreakEvent] {
        &self.events
    }

    /// Whether joint `j` has begun to soften (a point past its peak; broken and pre-existing
    /// joints included).
    pub fn is_softened(&self, j: usize) -> bool {
        self.softened[j]
    }

    /// The joints in the order they began to soften during the run (pre-existing ones are not
    /// listed): the process zone ahead of each crack tip.
    pub fn onsets(&self) -> &[u32] {
        &self.onsets
    }

    /// Makes joint `j` a pre-existing fracture: born broken, with initial aperture `aperture` (m).
    pub fn set_pre_existing(&mut self, j: usize, aperture: f64) {
        self.pre_existing[j] = true;
        self.broken[j] = true;
        self.break_time[j] = 0.0;
        self.softened[j] = true;
        self.aperture0[j] = aperture;
        for s in &mut self.states[j] {
            s.damage = 1.0;
        }
    }

    /// Marks joint `j` sealed: a pre-existing joint that the fracture flow leaves out until its
    /// faces part (the flow decides by how much).
    pub fn seal(&mut self, j: usize) {
        if self.sealed.len() != self.joints.len() {
            self.sealed.resize(self.joints.len(), false);
        }
        self.sealed[j] = true;
    }

    /// Whether joint `j` is sealed ([`JointSet::seal`]).
    pub fn is_sealed(&self, j: usize) -> bool {
        self.sealed.get(j).copied().unwrap_or(false)
    }

    /// Gives joint `j` the traction `traction` (Pa, the in-situ stress times the normal from A into
    /// B) at zero relative displacement, so that a body under in-situ stress starts in equilibrium.
    ///
    /// The joint's reference is shifted by the relative displacement at which its law carries that
    /// traction: o₀ = σ h/p in compression, the pre-peak branch inverted in tension
    /// (x = 1 − √(1 − σ/f_t)), and likewise s₀ for the shear part with f_s(σ); a broken joint gets
    /// the friction anchor that holds the shear. Returns false when the traction is at or beyond the
    /// joint's strength (the offset is then held at the peak).
    pub fn set_initial_traction(&mut self, j: usize, normal: [f64; 3], traction: [f64; 3]) -> bool {
        let law = self.laws[self.law_of[j] as usize];
        let h = self.joints[j].h;
        let sn = traction[0] * normal[0] + traction[1] * normal[1] + traction[2] * normal[2];
        let tau: [f64; 3] = std::array::from_fn(|k| traction[k] - sn * normal[k]);
        let tmag = (tau[0] * tau[0] + tau[1] * tau[1] + tau[2] * tau[2]).sqrt();
        let k = law.penalty() / h;
        let mut within = true;
        let o0 = if sn <= 0.0 {
            sn / k
        } else {
            let r = sn / law.tensile_strength();
            within &= r < 1.0;
            (1.0 - (1.0 - r.min(1.0)).sqrt()) * law.peak_opening(h)
        };
        let mut s0 = [0.0; 3];
        if self.broken[j] {
            within &= tmag <= -sn.min(0.0) * law.residual_friction().tan();
            for i in 0..3 {
                self.states[j][i].anchor = std::array::from_fn(|c| -tau[c] / k);
            }
        } else if tmag > 0.0 {
            let fs = law.shear_strength(sn);
            let r = tmag / fs;
            within &= r < 1.0;
            let sp = 2.0 * h * fs / law.penalty();
            let y = (1.0 - (1.0 - r.min(1.0)).sqrt()) * sp;
            s0 = std::array::from_fn(|c| y * tau[c] / tmag);
        }
        self.offset[j] = Offset {
            opening: o0,
            slip: s0,
        };
        within
    }

    /// The faces' separation (m) at each of joint `j`'s three points: the opening beyond the
    /// contact the in-situ compression holds, never negative. A joint given an in-situ
    /// compression starts with its faces pressed together by o₀ = σ h/p (the penalty's overlap,
    /// [`JointSet::set_initial_traction`]); while its compression eases the faces stay in contact,
    /// and only the opening past o₀ separates them. This is what a hydraulic aperture may add to
    /// its initial value: the penalty's overlap is a numerical compliance, not a gap.
    pub fn separation(&self, j: usize, x: &[[f64; 3]]) -> [f64; 3] {
        let pts = kinematics(&self.joints[j], x).points;
        let pressed = self.offset[j].opening.min(0.0);
        pts.map(|p| (p.opening + pressed).max(0.0))
    }

    /// Number of broken joints (pre-existing ones included).
    pub fn broken_count(&self) -> usize {
        self.broken.iter().filter(|&&b| b).count()
    }

    /// Points of broken joints released after their faces slid or turned too far for their
    /// pairing ([`crate::RELEASE_SLIP`]).
    pub fn released_count(&self) -> usize {
        self.history
            .iter()
            .map(|h| h.released.count_ones() as usize)
            .sum()
    }

    /// Total work done on all joints so far (J): stored in intact joints plus taken by breaking and
    /// friction. Used in the energy balance.
    pub fn work(&self) -> f64 {
        self.history
            .iter()
            .map(|h| h.work[0] + h.work[1] + h.work[2])
            .sum()
    }

    /// A rigorous bound on the largest eigenvalue of M⁻¹K_joints (rad²/s²): each point is an
    /// isotropic spring k = p A/(3h) (the initial slope of the law in opening, slip and contact)
    /// between its two nodes; Gershgorin's theorem on M^{-½} K M^{-½} gives
    /// λ ≤ max_i Σ_springs k (1/m_i + 1/√(m_i m_j)). Add it to the tetrahedra's bound.
    pub fn max_frequency_squared(&self, reference: &[[f64; 3]], mass: &[f64]) -> f64 {
        let mut row = vec![0.0; mass.len()];
        for (j, law) in self.joints.iter().zip(&self.law_of) {
            let area = kinematics(j, reference).area;
            let k = self.laws[*law as usize].penalty() * area / (3.0 * j.h);
            for i in 0..3 {
                let (a, b) = (j.a[i] as usize, j.b[i] as usize);
                let cross = k / (mass[a] * mass[b]).sqrt();
                row[a] += k / mass[a] + cross;
                row[b] += k / mass[b] + cross;
            }
        }
        row.into_iter().fold(0.0, f64::max)
    }

    /// Adds the joint forces at positions `x` into `force`, updates damage, the work account and the
    /// broken flags, and records a [`BreakEvent`] for each joint that breaks at time `time`.
    /// Returns the number of joints that broke in this pass.
    pub fn add_forces(&mut self, x: &[[f64; 3]], force: &mut [[f64; 3]], time: f64) -> usize {
        let laws = &self.laws;
        let law_of = &self.law_of;
        let joints = &self.joints;
        let offsets = &self.offset;
        let pass = |(j, (st, h)): (usize, (&mut [PointState; 3], &mut JointHistory))| {
            let joint = &joints[j];
            let law = &laws[law_of[j] as usize];
            let JointFrame {
                normal: n,
                area,
                points: mut pts,
                ..
            } = kinematics(joint, x);
            let off = offsets[j];
            if off != Offset::default() {
                let along = off.slip[0] * n[0] + off.slip[1] * n[1] + off.slip[2] * n[2];
                for p in &mut pts {
                    p.opening += off.opening;
                    for k in 0..3 {
                        p.slip[k] += off.slip[k] - along * n[k];
                    }
                }
            }
            let wgt = area / 3.0;
            // broken points still paired: released where their faces have turned or slid too far
            // for the pairing to describe their contact (RELEASE_SLIP)
            let mut paired = 0u8;
            for (i, s) in st.iter().enumerate() {
                if s.is_broken() && h.released & (1 << i) == 0 {
                    paired |= 1 << i;
                }
            }
            if paired != 0 && faces_turned(joint, x) {
                h.released |= paired;
            }
            for i in 0..3 {
                let bit = 1u8 << i;
                if paired & bit != 0 && h.released & bit == 0 {
                    let s = pts[i].slip;
                    if (s[0] * s[0] + s[1] * s[1] + s[2] * s[2]).sqrt() > RELEASE_SLIP * joint.h {
                        h.released |= bit;
                    }
                }
                let t = if h.released & bit != 0 {
                    Traction::default()
                } else {
                    law.traction(pts[i].opening, pts[i].slip, joint.h, &mut st[i])
                };
                let tv = [
                    t.normal * n[0] + t.shear[0],
                    t.normal * n[1] + t.shear[1],
                    t.normal * n[2] + t.shear[2],
                ];
                let d = [
                    pts[i].opening * n[0] + pts[i].slip[0],
                    pts[i].opening * n[1] + pts[i].slip[1],
                    pts[i].opening * n[2] + pts[i].slip[2],
                ];
                let mut dw = 0.0;
                for k in 0..3 {
                    dw += 0.5 * (tv[k] + f64::from(h.traction[i][k])) * (d[k] - h.delta[i][k]);
                    h.force[i][k] = wgt * tv[k];
                }
                h.work[i] += wgt * dw;
                h.delta[i] = d;
                h.traction[i] = tv.map(|t| t as f32);
            }
            h.all_broken = st.iter().all(|s| s.is_broken());
            h.any_softened = st.iter().any(|s| s.damage > 0.0);
        };
        if joints.len() >= PAR_MIN {
            self.states
                .par_iter_mut()
                .zip(self.history.par_iter_mut())
                .enumerate()
                .for_each(pass);
        } else {
            self.states
                .iter_mut()
                .zip(self.history.iter_mut())
                .enumerate()
                .for_each(pass);
        }
        self.scatter(x, force, time)
    }

    /// Whether the per-joint arrays agree and the joints name only `nodes` nodes and existing
    /// laws: what a state read back (a checkpoint) must satisfy before a pass.
    pub fn check_sizes(&self, nodes: usize) -> Result<(), String> {
        let n = self.joints.len();
        let lens = [
            self.law_of.len(),
            self.states.len(),
            self.broken.len(),
            self.pre_existing.len(),
            self.break_time.len(),
            self.softened.len(),
            self.history.len(),
            self.offset.len(),
        ];
        // (`sealed` stays empty until a joint is sealed)
        if lens.iter().any(|&l| l != n) || !(self.sealed.is_empty() || self.sealed.len() == n) {
            return Err(format!(
                "the per-joint arrays have {lens:?} and {} entries for {n} joints",
                self.sealed.len()
            ));
        }
        if let Some(j) = self
            .joints
            .iter()
            .position(|j| j.a.iter().chain(&j.b).any(|&i| i as usize >= nodes))
        {
            return Err(format!("joint {j} names a node beyond the {nodes}"));
        }
        if self.law_of.iter().any(|&l| l as usize >= self.laws.len()) {
            return Err("a joint names a law that does not exist".into());
        }
        if self.events.iter().any(|e| e.joint as usize >= n)
            || self.onsets.iter().any(|&j| j as usize >= n)
        {
            return Err("a break or onset names a joint that does not exist".into());
        }
        Ok(())
    }

    /// Adds the joints' forces (computed by the pass) to the nodes, then records new onsets and
    /// breaks (at `time`); returns the joints broken now.
    fn scatter(&mut self, x: &[[f64; 3]], force: &mut [[f64; 3]], time: f64) -> usize {
        // Scatter in joint order (deterministic), then look for new onsets and breaks. (A parallel gather per
        // node in joint order gives the same bits but was 29 % slower on the fully jointed box:
        // its reads of the joint buffers in node order miss the cache.)
        let mut new = 0;
        for (j, joint) in self.joints.iter().enumerate() {
            let h = &self.history[j];
            for i in 0..3 {
                for k in 0..3 {
                    force[joint.a[i] as usize][k] += h.force[i][k];
                    force[joint.b[i] as usize][k] -= h.force[i][k];
                }
            }
            if h.any_softened && !self.softened[j] {
                self.softened[j] = true;
                self.onsets.push(j as u32);
            }
            if h.all_broken && !self.broken[j] {
                self.broken[j] = true;
                self.break_time[j] = time;
                let JointFrame { area, centroid, .. } = kinematics(joint, x);
                let share = self.states[j].iter().map(|s| s.mode_i_share).sum::<f64>() / 3.0;
                let w = self.history[j].work;
                self.events.push(BreakEvent {
                    time,
                    joint: j as u32,
                    centroid,
                    area,
                    mode: Mode::of_share(share),
                    energy: w[0] + w[1] + w[2],
                });
                new += 1;
            }
        }
        new
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A law and a joint of size 1 between the triangle (0,0,0), (1,0,0), (0,1,0) of nodes 0–2 and
    /// its copy on nodes 3–5.
    fn unit_joint() -> (JointLaw, Joint) {
        let law = JointLawSpec {
            penalty: 1e12,
            tensile_strength: 5e6,
            cohesion: 8e6,
            friction: 0.5,
            g_i: 60.0,
            g_ii: 300.0,
            residual_friction: 0.3,
        }
        .build()
        .unwrap();
        let joint = Joint {
            a: [0, 1, 2],
            b: [3, 4, 5],
            h: 1.0,
        };
        (law, joint)
    }

    #[test]
    fn a_joint_pulled_apart_breaks_once_in_mode_i_with_its_work() {
        let (law, joint) = unit_joint();
        let mut set = JointSet::new(vec![joint], vec![law], vec![0]).unwrap();
        let base = [[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]];
        let end = law.peak_opening(1.0) + 1.01 * law.softening_opening();
        let n = 20000;
        for s in 0..=n {
            let o = end * s as f64 / n as f64;
            let mut x: Vec<[f64; 3]> = base.to_vec();
            x.extend(base.iter().map(|p| [p[0], p[1], o]));
            let mut f = vec![[0.0; 3]; 6];
            set.add_forces(&x, &mut f, s as f64);
        }
        assert_eq!(set.events.len(), 1);
        let e = set.events[0];
        assert_eq!(e.mode, Mode::I);
        assert!((e.area - 0.5).abs() < 1e-12);
        // work to break = area (G_I + ⅔ f_t o_p)
        let expect = 0.5 * (law.g_i() + law.peak_energy(1.0));
        assert!(
            (e.energy - expect).abs() < 1e-3 * expect,
            "{} vs {expect}",
            e.energy
        );
        assert_eq!(set.broken_count(), 1);
        // the work is kept in joules: face B flown off and turned half round (the mid-surface of
        // the node pairs shrinks to a point) leaves the account as it was
        let before = set.work();
        assert!((before - e.energy).abs() < 1e-9 * e.energy);
        let mut x: Vec<[f64; 3]> = base.to_vec();
        x.extend(base.iter().map(|p| {
            [
                1.0 / 3.0 - (p[0] - 1.0 / 3.0),
                1.0 / 3.0 - (p[1] - 1.0 / 3.0),
                5.0,
            ]
        }));
        let mut f = vec![[0.0; 3]; 6];
        set.add_forces(&x, &mut f, 1.0);
        assert!(f.iter().all(|v| *v == [0.0; 3]), "{f:?}");
        assert_eq!(set.work(), before);
    }

    #[test]
    fn a_broken_joint_slid_or_turned_too_far_is_released_for_good() {
        let (law, joint) = unit_joint();
        let broken = || {
            let mut set = JointSet::new(vec![joint], vec![law], vec![0]).unwrap();
            set.set_pre_existing(0, 1e-4);
            set
        };
        let base = [[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]];
        // face B at `o` from A along the normal (negative: pressed in) and slid along x by `s`;
        // returns the normal force on face A
        let pass = |set: &mut JointSet, o: f64, s: f64| {
            let mut x: Vec<[f64; 3]> = base.to_vec();
            x.extend(base.iter().map(|p| [p[0] + s, p[1], o]));
            let mut f = vec![[0.0; 3]; 6];
            set.add_forces(&x, &mut f, 0.0);
            f[..3].iter().map(|v| v[2]).sum::<f64>()
        };
        let s_max = RELEASE_SLIP * joint.h;
        // in contact and sliding: the penalty pushes A away from B (−z), up to the slip bound
        let mut set = broken();
        for s in [0.0, 0.5 * s_max, 0.99 * s_max] {
            assert!(pass(&mut set, -1e-6, s) < 0.0, "slip {s}");
        }
        assert_eq!(set.released_count(), 0);
        // past it every point is released and carries nothing
        assert_eq!(pass(&mut set, -1e-6, 1.01 * s_max), 0.0);
        assert_eq!(set.released_count(), 3);
        // for good: back at zero slip, a deep overlap (what a turned mid-surface reads) meets no
        // penalty
        assert_eq!(pass(&mut set, -1e-2, 0.0), 0.0);
        // an opening without turning keeps the pairing however wide: the crack closes onto its
        // own faces
        let mut set = broken();
        assert_eq!(pass(&mut set, 5.0 * joint.h, 0.0), 0.0);
        assert!(pass(&mut set, -1e-6, 0.0) < 0.0);
        assert_eq!(set.released_count(), 0);
        // faces turned against each other by more than 10° (B tilted about the x axis, in
        // contact at its first node): released, while 9° keeps the pairing
        let tilted = |set: &mut JointSet, deg: f64| {
            let (c, s) = (deg.to_radians().cos(), deg.to_radians().sin());
            let mut x: Vec<[f64; 3]> = base.to_vec();
            x.extend(base.iter().map(|p| [p[0], c * p[1], s * p[1] - 1e-6]));
            let mut f = vec![[0.0; 3]; 6];
            set.add_forces(&x, &mut f, 0.0);
        };
        let mut set = broken();
        tilted(&mut set, 9.0);
        assert_eq!(set.released_count(), 0);
        tilted(&mut set, 11.0);
        assert_eq!(set.released_count(), 3);
        // the rule is a broken point's: an intact joint sheared as far is not released
        let mut intact = JointSet::new(vec![joint], vec![law], vec![0]).unwrap();
        pass(&mut intact, -1e-6, 2.0 * s_max);
        assert_eq!(intact.released_count(), 0);
    }

    #[test]
    fn the_release_flag_fits_in_the_history_padding() {
        // the force pass reads and writes the history every step: its size is memory traffic
        assert_eq!(std::mem::size_of::<JointHistory>(), 208);
    }

    #[test]
    fn initial_traction_is_carried_at_zero_displacement() {
        let (law, joint) = unit_joint();
        let x = [
            [0.0, 0.0, 0.0],
            [1.0, 0.0, 0.0],
            [0.0, 1.0, 0.0],
            [0.0, 0.0, 0.0],
            [1.0, 0.0, 0.0],
            [0.0, 1.0, 0.0],
        ];
        for t0 in [[1e6, -2e6, -10e6], [0.5e6, 0.0, 3e6]] {
            let mut set = JointSet::new(vec![joint], vec![law], vec![0]).unwrap();
            assert!(set.set_initial_traction(0, [0.0, 0.0, 1.0], t0));
            let mut f = vec![[0.0; 3]; 6];
            set.add_forces(&x, &mut f, 0.0);
            // the force on face A is the traction times A/3 per node
            for k in 0..3 {
                let got: f64 = f[..3].iter().map(|v| v[k]).sum::<f64>() / 0.5;
                assert!((got - t0[k]).abs() < 1e-6 * 1e7, "{k}: {got} vs {}", t0[k]);
            }
            assert!(set.states[0].iter().all(|s| s.damage == 0.0));
        }
    }

    #[test]
    fn separation_counts_from_the_in_situ_contact() {
        let (law, joint) = unit_joint();
        let mut set = JointSet::new(vec![joint], vec![law], vec![0]).unwrap();
        // 10 MPa of in-situ compression: the faces start pressed together by o₀ = σ h/p = 1e-5 m
        assert!(set.set_initial_traction(0, [0.0, 0.0, 1.0], [0.0, 0.0, -10e6]));
        let o0 = 10e6 * 1.0 / 1e12;
        let base = [[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]];
        let at = |o: f64| {
            let mut x: Vec<[f64; 3]> = base.to_vec();
            x.extend(base.iter().map(|p| [p[0], p[1], o]));
            set.separation(0, &x)
        };
        assert_eq!(at(0.0), [0.0; 3]);
        // the compression eased to 4 MPa: still in contact, no separation
        assert_eq!(at(0.6 * o0), [0.0; 3]);
        // opened 2e-6 m past the contact
        for s in at(o0 + 2e-6) {
            assert!((s - 2e-6).abs() < 1e-15, "{s}");
        }
        // no in-situ stress: the opening itself
        let free = JointSet::new(vec![joint], vec![law], vec![0]).unwrap();
        let mut x: Vec<[f64; 3]> = base.to_vec();
        x.extend(base.iter().map(|p| [p[0], p[1], 3e-6]));
        for s in free.separation(0, &x) {
            assert!((s - 3e-6).abs() < 1e-15, "{s}");
        }
    }

    #[test]
    fn gershgorin_bound_is_exact_for_one_spring_pair() {
        // one joint between two unit masses per node: each point is a spring k between masses m,
        // whose frequency is ω² = 2k/m; the bound gives k/m + k/m = 2k/m.
        let law = JointLawSpec {
            penalty: 3e9,
            tensile_strength: 1e6,
            cohesion: 1e6,
            friction: 0.5,
            g_i: 1.0,
            g_ii: 1.0,
            residual_friction: 0.3,
        }
        .build()
        .unwrap();
        let joint = Joint {
            a: [0, 1, 2],
            b: [3, 4, 5],
            h: 1.0,
        };
        let set = JointSet::new(vec![joint], vec![law], vec![0]).unwrap();
        let x = [
            [0.0, 0.0, 0.0],
            [1.0, 0.0, 0.0],
            [0.0, 1.0, 0.0],
            [0.0, 0.0, 0.0],
            [1.0, 0.0, 0.0],
            [0.0, 1.0, 0.0],
        ];
        let k = 3e9 * 0.5 / 3.0;
        let w2 = set.max_frequency_squared(&x, &[2.0; 6]);
        assert!((w2 - 2.0 * k / 2.0).abs() < 1e-6 * w2);
    }
}
