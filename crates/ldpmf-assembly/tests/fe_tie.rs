//! Hanging-node ties: exact reproduction of linear fields, Tᵀ keeps force and moment
//! resultants, the sparse T agrees with the per-tie operations, point location on faces,
//! edges and corners, errors.

mod fe_common;

use fe_common::{dense, flatten};
use ldpmf_assembly::fe::{
    ElasticMaterial, FeError, FeMesh, RotationTie, TieOptions, TieSet, structured_box,
};
use nalgebra::{DVector, Matrix3, Point3, Vector3};

const CONCRETE: ElasticMaterial = ElasticMaterial::TPB_BEAM_CONCRETE;

fn block() -> FeMesh {
    structured_box(
        Point3::new(-40.0, 0.0, 0.0),
        Point3::new(0.0, 100.0, 200.0),
        [3, 4, 6],
        CONCRETE,
    )
    .unwrap()
}

/// Slave points: pseudo-random on the interface face x = 0, plus nodes, edges and interior.
fn slaves() -> Vec<(usize, Point3<f64>)> {
    let mut v = Vec::new();
    for k in 0..60 {
        let s = k as f64;
        let y = 50.0 + 50.0 * (1.7 * s).sin();
        let z = 100.0 + 100.0 * (2.3 * s + 0.4).cos();
        v.push((1000 + k, Point3::new(0.0, y, z)));
    }
    // Exactly on FE nodes, edges and corners of the face, and inside.
    v.push((2000, Point3::new(0.0, 0.0, 0.0)));
    v.push((2001, Point3::new(0.0, 100.0, 200.0)));
    v.push((2002, Point3::new(0.0, 25.0, 100.0)));
    v.push((2003, Point3::new(0.0, 12.5, 200.0)));
    v.push((2004, Point3::new(-13.0, 61.0, 77.0)));
    v
}

fn field(p: &Point3<f64>) -> Vector3<f64> {
    let h: Matrix3<f64> = Matrix3::new(1e-3, 2e-4, -3e-4, 5e-4, -7e-4, 1e-4, 2e-4, 6e-4, 4e-4);
    Vector3::new(0.01, -0.02, 0.03) + h * p.coords
}

#[test]
fn tie_reproduces_a_linear_field_at_the_slaves() {
    let m = block();
    let s = slaves();
    let ties = TieSet::locate(&m, &s, &TieOptions::default()).unwrap();
    assert_eq!(ties.len(), s.len());
    let u_fe: Vec<Vector3<f64>> = m.nodes().iter().map(field).collect();
    let mut u_s = vec![Vector3::zeros(); ties.len()];
    ties.slave_translations(&u_fe, &mut u_s).unwrap();
    for ((slave, p), (t, u)) in s.iter().zip(ties.ties().iter().zip(&u_s)) {
        assert_eq!(t.slave, *slave);
        assert!(
            (u - field(p)).norm() < 1e-15,
            "slave {slave}: {u} vs {}",
            field(p)
        );
        assert!(t.weights.iter().all(|w| *w > -1e-12), "{:?}", t.weights);
    }
    // The half-curl rotation of a linear field is the skew part of H, everywhere.
    let mut th: Vec<Vector3<f64>> = vec![Vector3::zeros(); ties.len()];
    ties.slave_rotations(&u_fe, &mut th).unwrap();
    let h: Matrix3<f64> = Matrix3::new(1e-3, 2e-4, -3e-4, 5e-4, -7e-4, 1e-4, 2e-4, 6e-4, 4e-4);
    let w: Matrix3<f64> = (h - h.transpose()) * 0.5;
    let axial = Vector3::new(w[(2, 1)], w[(0, 2)], w[(1, 0)]);
    assert!(th.iter().all(|t| (t - axial).norm() < 1e-17));
}

#[test]
fn transpose_keeps_force_and_moment_resultants() {
    let m = block();
    let s = slaves();
    for rotation in [RotationTie::Free, RotationTie::HalfCurl] {
        let opts = TieOptions {
            rotation,
            ..TieOptions::default()
        };
        let ties = TieSet::locate(&m, &s, &opts).unwrap();
        let forces: Vec<Vector3<f64>> = (0..ties.len())
            .map(|k| {
                let q = k as f64;
                Vector3::new(q.sin(), (2.0 * q).cos(), 0.5 - (0.3 * q).sin()) * 100.0
            })
            .collect();
        let mut f_fe = vec![Vector3::zeros(); m.n_nodes()];
        ties.add_transpose_forces(&forces, &mut f_fe).unwrap();
        let r_slave: Vector3<f64> = forces.iter().sum();
        let m_slave: Vector3<f64> = s
            .iter()
            .zip(&forces)
            .map(|((_, p), f)| p.coords.cross(f))
            .sum();
        let r_fe: Vector3<f64> = f_fe.iter().sum();
        let m_fe: Vector3<f64> = m
            .nodes()
            .iter()
            .zip(&f_fe)
            .map(|(p, f)| p.coords.cross(f))
            .sum();
        assert!((r_fe - r_slave).norm() <= 1e-12 * r_slave.norm());
        assert!(
            (m_fe - m_slave).norm() <= 1e-12 * m_slave.norm(),
            "{m_fe} vs {m_slave}"
        );
        if rotation == RotationTie::HalfCurl {
            // A pure moment at a slave becomes a self-equilibrated set of FE forces with the
            // same moment.
            let moments: Vec<Vector3<f64>> = (0..ties.len())
                .map(|k| Vector3::new(1.0, -2.0, 0.5) * (k as f64 + 1.0))
                .collect();
            let mut g = vec![Vector3::zeros(); m.n_nodes()];
            ties.add_transpose_moments(&moments, &mut g).unwrap();
            let r: Vector3<f64> = g.iter().sum();
            let mm: Vector3<f64> = m
                .nodes()
                .iter()
                .zip(&g)
                .map(|(p, f)| p.coords.cross(f))
                .sum();
            let m_sum: Vector3<f64> = moments.iter().sum();
            let fscale = g.iter().map(|v| v.norm()).fold(0.0, f64::max);
            assert!(r.norm() <= 1e-12 * fscale * m.n_nodes() as f64);
            assert!(
                (mm - m_sum).norm() <= 1e-10 * m_sum.norm(),
                "{mm} vs {m_sum}"
            );
        } else {
            let mut g = vec![Vector3::zeros(); m.n_nodes()];
            assert!(ties.add_transpose_moments(&forces, &mut g).is_err());
        }
    }
}

#[test]
fn sparse_t_matches_per_tie_operations_and_its_transpose() {
    let m = block();
    let s = slaves();
    for rotation in [RotationTie::Free, RotationTie::HalfCurl] {
        let opts = TieOptions {
            rotation,
            ..TieOptions::default()
        };
        let ties = TieSet::locate(&m, &s, &opts).unwrap();
        let t = dense(&ties.transformation().unwrap());
        let d = ties.slave_dofs_per_tie();
        assert_eq!((t.nrows(), t.ncols()), (d * ties.len(), m.n_dofs()));
        let u_fe: Vec<Vector3<f64>> = (0..m.n_nodes())
            .map(|i| {
                let q = i as f64;
                Vector3::new((0.7 * q).sin(), (0.2 * q).cos(), (1.1 * q).sin()) * 1e-2
            })
            .collect();
        let q = &t * flatten(&u_fe);
        for (k, tie) in ties.ties().iter().enumerate() {
            let u = tie.translation(&u_fe);
            for i in 0..3 {
                assert!((q[d * k + i] - u[i]).abs() < 1e-15);
            }
            if d == 6 {
                let th = tie.rotation(&u_fe);
                for i in 0..3 {
                    assert!((q[d * k + 3 + i] - th[i]).abs() < 1e-15);
                }
            }
        }
        // Tᵀ f equals add_transpose_*.
        let fs: Vec<Vector3<f64>> = (0..ties.len())
            .map(|k| Vector3::new(1.0, 2.0, -1.0) * (k as f64 - 7.0))
            .collect();
        let ms: Vec<Vector3<f64>> = (0..ties.len())
            .map(|k| Vector3::new(-3.0, 1.0, 2.0) * (k as f64 * 0.1))
            .collect();
        let mut slave = DVector::zeros(d * ties.len());
        for k in 0..ties.len() {
            for i in 0..3 {
                slave[d * k + i] = fs[k][i];
                if d == 6 {
                    slave[d * k + 3 + i] = ms[k][i];
                }
            }
        }
        let tt = t.transpose() * &slave;
        let mut f_fe = vec![Vector3::zeros(); m.n_nodes()];
        ties.add_transpose_forces(&fs, &mut f_fe).unwrap();
        if d == 6 {
            ties.add_transpose_moments(&ms, &mut f_fe).unwrap();
        }
        assert!((flatten(&f_fe) - &tt).abs().max() < 1e-11 * tt.abs().max());
        // Virtual work: f_slave · (T u) = (Tᵀ f_slave) · u.
        assert!((slave.dot(&q) - tt.dot(&flatten(&u_fe))).abs() < 1e-12 * slave.norm());
    }
}

#[test]
fn lumped_mass_goes_back_by_row_sums_of_tt_m_t() {
    let m = block();
    let s = slaves();
    let ties = TieSet::locate(&m, &s, &TieOptions::default()).unwrap();
    let ms: Vec<f64> = (0..ties.len()).map(|k| 1e-6 * (1.0 + k as f64)).collect();
    let mut m_fe = vec![0.0; m.n_nodes()];
    ties.add_lumped_masses(&ms, &mut m_fe).unwrap();
    let total: f64 = ms.iter().sum();
    assert!((m_fe.iter().sum::<f64>() - total).abs() < 1e-14 * total);
    let t = dense(&ties.transformation().unwrap());
    let md = DVector::from_fn(3 * ties.len(), |i, _| ms[i / 3]);
    let tmt = t.transpose() * nalgebra::DMatrix::from_diagonal(&md) * &t;
    for a in 0..m.n_nodes() {
        let row: f64 = (0..m.n_dofs()).map(|j| tmt[(3 * a, j)]).sum();
        assert!((row - m_fe[a]).abs() < 1e-15 * total);
    }
}

#[test]
fn located_element_agrees_with_given_element() {
    let m = block();
    let s = slaves();
    let a = TieSet::locate(&m, &s, &TieOptions::default()).unwrap();
    let with_elems: Vec<(usize, Point3<f64>, usize)> = s
        .iter()
        .zip(a.ties())
        .map(|((n, p), t)| (*n, *p, t.element))
        .collect();
    let b = TieSet::from_elements(&m, &with_elems, &TieOptions::default()).unwrap();
    assert_eq!(a, b);
}

#[test]
fn errors_name_the_node_and_the_fix() {
    let m = block();
    let far = [(7usize, Point3::new(5.0, 50.0, 50.0))];
    match TieSet::locate(&m, &far, &TieOptions::default()) {
        Err(e @ FeError::NotInMesh { slave: 7, .. }) => {
            assert!(e.to_string().contains("tolerance"), "{e}");
        }
        other => panic!("expected NotInMesh, got {other:?}"),
    }
    // Just outside within the tolerance is accepted, with extrapolated weights.
    let near = [(8usize, Point3::new(1e-4, 50.0, 50.0))];
    let t = TieSet::locate(&m, &near, &TieOptions::default()).unwrap();
    let u_fe: Vec<Vector3<f64>> = m.nodes().iter().map(field).collect();
    assert!((t.ties()[0].translation(&u_fe) - field(&near[0].1)).norm() < 1e-15);
    let wrong = [(9usize, Point3::new(0.0, 50.0, 50.0), 0usize)];
    match TieSet::from_elements(&m, &wrong, &TieOptions::default()) {
        Err(
            e @ FeError::OutsideElement {
                slave: 9,
                element: 0,
                ..
            },
        ) => {
            assert!(e.to_string().contains("offset"), "{e}");
        }
        other => panic!("expected OutsideElement, got {other:?}"),
    }
    let missing = [(9usize, Point3::new(0.0, 50.0, 50.0), 1_000_000usize)];
    assert!(matches!(
        TieSet::from_elements(&m, &missing, &TieOptions::default()),
        Err(FeError::ElementIndex { .. })
    ));
    let bad = TieOptions {
        tolerance_mm: -1.0,
        ..TieOptions::default()
    };
    assert!(TieSet::locate(&m, &far, &bad).is_err());
}

#[test]
fn ldpm_indexed_adapters_agree_with_tie_ordered_operations() {
    use ldpmf_assembly::kinematics::{NodeDofs, NodeLoad};
    let m = block();
    let s = slaves();
    let n_ldpm = 2100;
    for rotation in [RotationTie::Free, RotationTie::HalfCurl] {
        let opts = TieOptions {
            rotation,
            ..TieOptions::default()
        };
        let ties = TieSet::locate(&m, &s, &opts).unwrap();
        let u_fe: Vec<Vector3<f64>> = m.nodes().iter().map(field).collect();
        let theta0 = Vector3::new(9.0, 9.0, 9.0);
        let mut q = vec![NodeDofs::new(Vector3::zeros(), theta0); n_ldpm];
        ties.impose_on_ldpm(&u_fe, &mut q).unwrap();
        for (i, qi) in q.iter().enumerate() {
            match ties.ties().iter().find(|t| t.slave == i) {
                Some(t) => {
                    assert_eq!(qi.u, t.translation(&u_fe));
                    let expect = if rotation == RotationTie::Free {
                        theta0
                    } else {
                        t.rotation(&u_fe)
                    };
                    assert_eq!(qi.theta, expect);
                }
                None => assert_eq!(qi.u, Vector3::zeros()),
            }
        }
        let mut loads = vec![NodeLoad::ZERO; n_ldpm];
        let mut forces = Vec::new();
        let mut moments = Vec::new();
        for (k, t) in ties.ties().iter().enumerate() {
            let f = Vector3::new(1.0, -1.0, 2.0) * (k as f64);
            let mo = Vector3::new(0.5, 0.2, -0.1) * (k as f64);
            loads[t.slave] = NodeLoad {
                force: f,
                moment: mo,
            };
            forces.push(f);
            moments.push(mo);
        }
        let mut a = vec![Vector3::zeros(); m.n_nodes()];
        ties.gather_from_ldpm(&loads, &mut a).unwrap();
        let mut b = vec![Vector3::zeros(); m.n_nodes()];
        ties.add_transpose_forces(&forces, &mut b).unwrap();
        if rotation == RotationTie::HalfCurl {
            ties.add_transpose_moments(&moments, &mut b).unwrap();
        }
        // Same sums (the order of the additions differs with moments: per tie vs all forces
        // first).
        let scale = b.iter().map(|v| v.norm()).fold(0.0, f64::max);
        assert!(
            a.iter()
                .zip(&b)
                .all(|(x, y)| (x - y).norm() <= 1e-14 * scale)
        );
        let mut ml = vec![0.0; n_ldpm];
        for t in ties.ties() {
            ml[t.slave] = 1e-7 * (1 + t.slave % 7) as f64;
        }
        let per_tie: Vec<f64> = ties.ties().iter().map(|t| ml[t.slave]).collect();
        let mut ma = vec![0.0; m.n_nodes()];
        let mut mb = vec![0.0; m.n_nodes()];
        ties.gather_masses_from_ldpm(&ml, &mut ma).unwrap();
        ties.add_lumped_masses(&per_tie, &mut mb).unwrap();
        assert_eq!(ma, mb);
        // A too-short LDPM array is an error naming the slave.
        assert!(ties.impose_on_ldpm(&u_fe, &mut q[..10]).is_err());
    }
}
