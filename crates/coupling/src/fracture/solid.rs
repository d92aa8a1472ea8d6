//! What the fracture network does to the solid: the fluid's pressure on the crack faces, and its
//! stiffness in the joints bounded by the room the mechanical step leaves (the per-vertex bulk
//! modulus scaled down where it would not fit).

use super::*;

impl FractureModule {
    /// Sets the room the mechanical step leaves for the fluid (rad²/s²) and applies the
    /// fluid-stiffness bound to the network as it is; returns the degrees of freedom scaled.
    pub(crate) fn set_spare(
        &mut self,
        spare_omega2: f64,
        joints: &JointSet,
        x: &[[f64; 3]],
        mass: &[f64],
    ) -> usize {
        self.spare_omega2 = spare_omega2;
        self.bound_stiffness(joints, x, mass);
        self.capped
    }

    /// The explicit coupling of fluid and solid is stable only if the stiffness of the fluid in
    /// a full, sealed crack fits in the mechanical step. Vertex d's fluid volume is
    /// V_d = Σ_faces ∫ N_d w dA, so moving a crack-face node n by δ along the normal changes it by
    /// g_d(n) δ with g_d(n) = Σ A(1 + δ)/12 over the faces at n (δ = 1 at d's own corner), and the
    /// pressure by K_d g_d(n) δ / V_d: the fluid adds the stiffness H = Σ_d (K_d/V_d) g_d g_dᵀ,
    /// whose largest eigenvalue with the nodal masses is bounded by the Gershgorin row sums
    /// ρ_n = Σ_d (K_d/V_d) g_d(n)/√m_n · s_d with s_d = Σ_n' g_d(n')/√m_n'. With the geometric row
    /// G_n = Σ_d g_d(n) s_d/√m_n, a ratio K_d/V_d ≤ c_d = room / max_{n at d} G_n keeps every row
    /// within the room the step leaves. So each vertex takes K_d = min(K_f, c_d V_d) (a
    /// fluid-compressibility scaling: the volume balance stays exact, the pressure
    /// responds more softly to the volume change where the crack is thin). The modulus is a
    /// function of the vertex's own volume (c_d changes only with the geometry and the network),
    /// so the pressure is a function of the state, p_d = K_d(V_d)(v_d/V_d − 1): a sealed crack
    /// stores and returns energy along any path, and a vertex that joined thin takes K_f back as it
    /// opens (a modulus kept at its thinnest value stored most of an injection by compression in a
    /// crack whose tip joins the network while barely open). Counted and reported.
    pub(super) fn bound_stiffness(&mut self, joints: &JointSet, x: &[[f64; 3]], mass: &[f64]) {
        let kf = self.config.params.bulk_modulus;
        let n_dof = self.flow.len();
        if !self.spare_omega2.is_finite()
            || self.config.rigid
            || (0..n_dof as u32).all(|d| self.flow.is_held(d))
        {
            return;
        }
        if self.node_area.len() != mass.len() {
            self.node_area = vec![0.0; mass.len()];
        }
        // per face: area, corner dofs and the nodes of each corner (both sides); the buffers are
        // kept between steps
        let mut sc = std::mem::take(&mut self.bound_scratch);
        sc.faces.clear();
        sc.faces
            .extend(self.flow.face_pressures().map(|(j, verts, _)| {
                let jt = &joints.joints()[j as usize];
                let area = kinematics(jt, x).area;
                let dof = verts.map(|v| self.flow.dof(v).unwrap_or(0));
                (
                    area,
                    dof,
                    std::array::from_fn(|i| [jt.a[i] as usize, jt.b[i] as usize]),
                )
            }));
        let w = |i: usize, j: usize| if i == j { 2.0 / 12.0 } else { 1.0 / 12.0 };
        // s_d = Σ_n g_d(n)/√m_n
        sc.s.clear();
        sc.s.resize(n_dof, 0.0);
        let s = &mut sc.s;
        for (area, dof, nodes) in &sc.faces {
            for i in 0..3 {
                for &n in &nodes[i] {
                    let im = 1.0 / mass[n].sqrt();
                    for j in 0..3 {
                        s[dof[j] as usize] += area * w(i, j) * im;
                    }
                }
            }
        }
        // G_n, accumulated in node_area
        sc.touched.clear();
        for (area, dof, nodes) in &sc.faces {
            for i in 0..3 {
                for &n in &nodes[i] {
                    if self.node_area[n] == 0.0 {
                        sc.touched.push(n);
                    }
                    let im = 1.0 / mass[n].sqrt();
                    for j in 0..3 {
                        let d = dof[j] as usize;
                        if !self.flow.is_held(d as u32) {
                            self.node_area[n] += area * w(i, j) * im * s[d];
                        }
                    }
                }
            }
        }
        // the largest row each dof takes part in
        sc.worst.clear();
        sc.worst.resize(n_dof, 0.0);
        let worst = &mut sc.worst;
        for (_, dof, nodes) in &sc.faces {
            for i in 0..3 {
                for &n in &nodes[i] {
                    for j in 0..3 {
                        let d = dof[j] as usize;
                        worst[d] = worst[d].max(self.node_area[n]);
                    }
                }
            }
        }
        for &n in &sc.touched {
            self.node_area[n] = 0.0;
        }
        for d in 0..n_dof {
            if self.flow.is_held(d as u32) {
                continue;
            }
            let k = if worst[d] > 0.0 {
                kf.min(self.spare_omega2 / worst[d] * self.flow.volumes()[d])
            } else {
                kf
            };
            if k < kf {
                self.min_bulk_ratio = self.min_bulk_ratio.min(k / kf);
            }
            self.flow.set_bulk(d as u32, k);
        }
        self.capped = self.flow.bulk().iter().filter(|&&b| b < kf).count();
        self.capped_max = self.capped_max.max(self.capped);
        self.bound_scratch = sc;
    }

    /// Adds the fluid pressure on both faces of every network joint to `force` (consistent nodal
    /// forces of the linear pressure over each face, along the face normal: F_a = A(2p_a + p_b +
    /// p_c)/12, pushing the faces apart), and the pressure of each injection with a wall on that
    /// wall (p A/3 per corner, into the rock, on the current geometry).
    /// Their power at the velocities `v` before the step is kept, with the forces, for
    /// [`Self::book_fluid_work`].
    pub(crate) fn add_pressure_forces(
        &mut self,
        joints: &JointSet,
        x: &[[f64; 3]],
        v: &[[f64; 3]],
        force: &mut [[f64; 3]],
    ) {
        let mut ledger = std::mem::take(&mut self.ledger);
        ledger.clear();
        let mut add = |n: u32, f: [f64; 3]| ledger.add(force, v, n, f);
        for (j, _, p) in self.flow.face_pressures() {
            let wet = wet_points(joints, j as usize, self.config.network);
            push_faces_apart(&joints.joints()[j as usize], x, p, wet, &mut add);
        }
        for (d, faces) in &self.walls {
            let p = self.flow.pressure[*d as usize];
            if p == 0.0 {
                continue;
            }
            for f in faces {
                let [a, b, c] = f.map(|n| x[n as usize]);
                // a third of p times the area vector ½ (b − a) × (c − a) (outward) to each
                // corner, inwards
                let s = -p / 6.0;
                let fv = hfdem_geom::area_vector(a, b, c).map(|x| s * x);
                for &n in f {
                    add(n, fv);
                }
            }
        }
        self.ledger = ledger;
    }

    /// Books this step's pressure forces' work once the solid has stepped to the velocities
    /// `v`: dt times the forces' power at the mean of the velocities before and after, as the
    /// integrator books its external loads (so the energy account closes the same way).
    pub(crate) fn book_fluid_work(&mut self, v: &[[f64; 3]], dt: f64) {
        self.fluid_work += self.ledger.book(v, dt);
    }
}

/// Adds to `force` the consistent nodal forces F_a = A(2p_a + p_b + p_c)/12 of a linear pressure
/// `p` (Pa, at the joint's three corners) on both faces of joint `jt`, along its normal, pushing
/// the faces apart, at the corners `wet` (the others' storage does not follow their faces, so
/// the pressure does no work there). Nothing for a zero pressure.
pub(crate) fn push_faces_apart(
    jt: &Joint,
    x: &[[f64; 3]],
    p: [f64; 3],
    wet: [bool; 3],
    add: &mut impl FnMut(u32, [f64; 3]),
) {
    if p.iter().all(|&q| q == 0.0) {
        return;
    }
    let frame = kinematics(jt, x);
    let (n, area) = (frame.normal, frame.area);
    for i in (0..3).filter(|&i| wet[i]) {
        let f = area / 12.0 * (2.0 * p[i] + p[(i + 1) % 3] + p[(i + 2) % 3]);
        add(jt.a[i], n.map(|c| -f * c));
        add(jt.b[i], n.map(|c| f * c));
    }
}
