//! What a run writes of a model, as the output files hold it: the tetrahedron fields
//! (`fields_NNNNN.vtu`), the crack surfaces (`cracks_NNNNN.vtu`) and the break catalogue
//! (`events.csv`).

use hfdem_coupling::Model;
use hfdem_io::{Cells, DataArray, Grid};

/// The tetrahedron fields of a model as a VTU grid: reference points with displacement and
/// velocity; stress (9 components), von Mises stress and region per cell.
pub fn fields_grid(m: &Model) -> Grid<'_> {
    let n = m.state.len();
    let mut disp = Vec::with_capacity(3 * n);
    for i in 0..n {
        disp.extend_from_slice(&m.state.displacement(i));
    }
    let vel: Vec<f64> = m.state.velocity.iter().flatten().copied().collect();
    let stress = m.tets.cauchy_stress(&m.state.position);
    let mut full = Vec::with_capacity(9 * stress.len());
    let mut mises = Vec::with_capacity(stress.len());
    for s in &stress {
        full.extend_from_slice(&[s[0], s[5], s[4], s[5], s[1], s[3], s[4], s[3], s[2]]);
        let d = (s[0] - s[1]).powi(2) + (s[1] - s[2]).powi(2) + (s[2] - s[0]).powi(2);
        mises.push((0.5 * d + 3.0 * (s[3] * s[3] + s[4] * s[4] + s[5] * s[5])).sqrt());
    }
    let region: Vec<i32> = m.mesh.tet_region.iter().map(|&r| r as i32).collect();
    let mut point_data = vec![
        DataArray::f64("displacement", 3, disp),
        DataArray::f64("velocity", 3, vel),
    ];
    let mut cell_data = vec![
        DataArray::f64("stress", 9, full),
        DataArray::f64("von_mises", 1, mises),
        DataArray::i32("region", 1, region),
    ];
    if let Some(s) = &m.seepage {
        // pressure lives on the mesh vertices; split nodes show their vertex's value
        let p: Vec<f64> = (0..n)
            .map(|i| {
                let v = m.fdem.as_ref().map_or(i, |f| f.node_vertex[i] as usize);
                s.solver.pressure[v]
            })
            .collect();
        point_data.push(DataArray::f64("pore_pressure", 1, p));
        let q = s.solver.darcy_velocity(
            &m.mesh.vertices,
            &m.mesh.tets,
            &s.config.media,
            s.config.gravity,
        );
        cell_data.push(DataArray::f64(
            "darcy_velocity",
            3,
            q.into_iter().flatten().collect(),
        ));
    }
    Grid {
        points: &m.state.reference,
        cells: Cells::Tetra(&m.tets.nodes),
        point_data,
        cell_data,
    }
}

/// The break catalogue as CSV: time, joint, centroid, area, mode, energy.
pub fn events_csv(events: &[hfdem_joint::BreakEvent]) -> String {
    let mut s = String::from("time,joint,x,y,z,area,mode,energy\n");
    for e in events {
        s.push_str(&format!(
            "{:.10e},{},{:.10e},{:.10e},{:.10e},{:.10e},{},{:.10e}\n",
            e.time,
            e.joint,
            e.centroid[0],
            e.centroid[1],
            e.centroid[2],
            e.area,
            e.mode.name(),
            e.energy
        ));
    }
    s
}

/// The hydraulic aperture and fluid flux of each network face, by joint (none without
/// fracture flow), the flux taken on the joints' current mid-surfaces.
fn network_face_fields(
    m: &Model,
    set: &hfdem_joint::JointSet,
) -> std::collections::HashMap<u32, (f64, [f64; 3])> {
    m.fracture
        .as_ref()
        .map(|f| {
            f.flow
                .face_fields(|j| {
                    let jt = &set.joints()[j as usize];
                    std::array::from_fn(|i| {
                        let (a, b) = (
                            m.state.position[jt.a[i] as usize],
                            m.state.position[jt.b[i] as usize],
                        );
                        std::array::from_fn(|k| 0.5 * (a[k] + b[k]))
                    })
                })
                .into_iter()
                .map(|(j, _, a, q)| (j, (a, q)))
                .collect()
        })
        .unwrap_or_default()
}

/// A joint's three mid-surface points (the reference points' midpoints) and their mean
/// displacement, appended.
fn mid_surface(
    m: &Model,
    joint: &hfdem_joint::Joint,
    points: &mut Vec<[f64; 3]>,
    disp: &mut Vec<f64>,
) {
    for i in 0..3 {
        let (a, b) = (joint.a[i] as usize, joint.b[i] as usize);
        let (ra, rb) = (m.state.reference[a], m.state.reference[b]);
        points.push([
            0.5 * (ra[0] + rb[0]),
            0.5 * (ra[1] + rb[1]),
            0.5 * (ra[2] + rb[2]),
        ]);
        let (ua, ub) = (m.state.displacement(a), m.state.displacement(b));
        disp.extend_from_slice(&[
            0.5 * (ua[0] + ub[0]),
            0.5 * (ua[1] + ub[1]),
            0.5 * (ua[2] + ub[2]),
        ]);
    }
}

/// The crack surfaces of a model: every joint that is damaged or broken, as a triangle on its
/// mid-surface (reference points with the mid-surface displacement), with damage, broken flag,
/// mean normal opening and slip, mode (0 intact, 1 I, 2 II, 3 mixed), break time and initial
/// aperture per cell; with fracture flow also the fluid pressure and saturation per point and the
/// hydraulic aperture and fluid flux (m²/s, volume per time per width) per cell. Returns the points and triangles the grid borrows, and the grid's arrays.
pub fn cracks_grid(m: &Model) -> (Vec<[f64; 3]>, Vec<[u32; 3]>, Grid<'static>) {
    let empty = || Grid {
        points: &[],
        cells: Cells::Triangle(&[]),
        point_data: Vec::new(),
        cell_data: Vec::new(),
    };
    let Some(set) = &m.joints else {
        return (Vec::new(), Vec::new(), empty());
    };
    let (mut points, mut tris, mut disp) = (Vec::new(), Vec::new(), Vec::new());
    let (mut damage, mut broken, mut opening, mut slip, mut mode, mut time, mut aperture) =
        (vec![], vec![], vec![], vec![], vec![], vec![], vec![]);
    let (mut separation, mut point_damage) = (Vec::new(), Vec::new());
    let flow_of = network_face_fields(m, set);
    let saturation = m.fracture.as_ref().map(|f| f.flow.saturation());
    let (mut fluid_p, mut fluid_s, mut hyd, mut flux) = (vec![], vec![], vec![], vec![]);
    let mode_of: std::collections::HashMap<u32, i32> = set
        .events()
        .iter()
        .map(|e| (e.joint, e.mode.code()))
        .collect();
    for (j, joint) in set.joints().iter().enumerate() {
        let d = set.states()[j].iter().map(|s| s.damage).sum::<f64>() / 3.0;
        if d <= 0.0 && !set.broken()[j] {
            continue;
        }
        let hfdem_joint::JointFrame { points: pts, .. } =
            hfdem_joint::kinematics(joint, &m.state.position);
        let base = points.len() as u32;
        mid_surface(m, joint, &mut points, &mut disp);
        tris.push([base, base + 1, base + 2]);
        if let (Some(f), Some(fd), Some(sat)) = (&m.fracture, &m.fdem, &saturation) {
            for i in 0..3 {
                let v = fd.node_vertex[joint.a[i] as usize];
                match f.flow.dof(v) {
                    Some(dof) => {
                        fluid_p.push(f.flow.pressure[dof as usize]);
                        fluid_s.push(sat[dof as usize]);
                    }
                    None => {
                        fluid_p.push(0.0);
                        fluid_s.push(0.0);
                    }
                }
            }
            let (a, q) = flow_of.get(&(j as u32)).copied().unwrap_or((0.0, [0.0; 3]));
            hyd.push(a);
            flux.extend_from_slice(&q);
        }
        damage.push(d);
        point_damage.extend(set.states()[j].iter().map(|s| s.damage));
        broken.push(i32::from(set.broken()[j]));
        opening.push(pts.iter().map(|p| p.opening).sum::<f64>() / 3.0);
        separation.push(set.separation(j, &m.state.position).iter().sum::<f64>() / 3.0);
        slip.push(
            pts.iter()
                .map(|p| {
                    (p.slip[0] * p.slip[0] + p.slip[1] * p.slip[1] + p.slip[2] * p.slip[2]).sqrt()
                })
                .sum::<f64>()
                / 3.0,
        );
        mode.push(*mode_of.get(&(j as u32)).unwrap_or(&0));
        time.push(set.break_time(j));
        aperture.push(set.aperture0(j));
    }
    // each triangle has its own three points, the joint's integration points: their damage is
    // what the fracture's broken and softened areas are measured from
    let mut point_data = vec![
        DataArray::f64("displacement", 3, disp),
        DataArray::f64("point_damage", 1, point_damage),
    ];
    let mut flow_cells = Vec::new();
    if m.fracture.is_some() {
        point_data.push(DataArray::f64("fluid_pressure", 1, fluid_p));
        point_data.push(DataArray::f64("saturation", 1, fluid_s));
        flow_cells.push(DataArray::f64("hydraulic_aperture", 1, hyd));
        flow_cells.push(DataArray::f64("fluid_flux", 3, flux));
    }
    let mut cell_data = vec![
        DataArray::f64("damage", 1, damage),
        DataArray::i32("broken", 1, broken),
        DataArray::f64("opening", 1, opening),
        DataArray::f64("separation", 1, separation),
        DataArray::f64("slip", 1, slip),
        DataArray::i32("mode", 1, mode),
        DataArray::f64("break_time", 1, time),
        DataArray::f64("initial_aperture", 1, aperture),
    ];
    cell_data.extend(flow_cells);
    let grid = Grid {
        point_data,
        cell_data,
        ..empty()
    };
    (points, tris, grid)
}
