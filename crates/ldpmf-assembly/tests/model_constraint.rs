//! Rigid plates, prescribed histories and the master–slave transformation
//! (`ldpmf_assembly::constraint`).

mod model_common;

use ldpmf_assembly::constraint::*;
use ldpmf_assembly::kinematics::{NodeDofs, NodeLoad};
use ldpmf_assembly::model::Dof;
use ldpmf_assembly::nalgebra::{Point3, Vector3};
use model_common::*;
use proptest::prelude::*;

#[test]
fn piecewise_linear_values_and_errors() {
    let f = PiecewiseLinear::new(0, vec![0.0, 1.0, 1.0, 3.0], vec![0.0, 2.0, 5.0, 1.0]).unwrap();
    assert_eq!(f.value(-1.0), 0.0);
    assert_eq!(f.value(0.5), 1.0);
    assert_eq!(f.value(1.0), 5.0); // jump: the later point wins
    assert_eq!(f.value(2.0), 3.0);
    assert_eq!(f.value(9.0), 1.0);
    assert!(PiecewiseLinear::new(3, vec![0.0, -1.0], vec![0.0, 1.0]).is_err());
    assert!(PiecewiseLinear::new(3, vec![0.0], vec![0.0, 1.0]).is_err());
    let e = PiecewiseLinear::new(7, vec![0.0, f64::NAN], vec![0.0, 1.0]).unwrap_err();
    assert!(e.to_string().contains("history 7"));
}

fn plate_spec(nodes: &[Point3<f64>], dofs: DofSet) -> ConstraintSpec {
    let top = Constraints::nodes_in_box(
        nodes,
        &Point3::new(-1.0, -1.0, 49.0),
        &Point3::new(51.0, 51.0, 51.0),
    );
    ConstraintSpec {
        governing: vec![Point3::new(25.0, 25.0, 50.0)],
        plates: vec![RigidPlate {
            governing: 0,
            slaves: top,
            dofs,
        }],
        ..Default::default()
    }
}

#[test]
fn conflicting_definitions_are_errors() {
    let m = prism(50.0, 50.0, 50.0, 11);
    let nodes: Vec<_> = m.nodes.iter().map(|n| n.position).collect();
    let mut spec = plate_spec(&nodes, DofSet::ALL);
    let s = spec.plates[0].slaves[0];
    spec.histories.push(PiecewiseLinear::constant(0.0));
    spec.prescribed.push(PrescribedDof {
        node: NodeRef::Node(s),
        dof: Dof::Uz,
        history: 0,
        scale: 1.0,
    });
    let e = Constraints::new(spec, &nodes).unwrap_err();
    assert!(matches!(e, ConstraintError::Conflict { .. }), "{e}");
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(16))]
    /// A governing motion moves the tied slaves rigidly: the internal forces vanish when the
    /// whole specimen is one plate; and the gathered load is the resultant force and moment
    /// about the governing node (Tᵀ f, module doc of `constraint`).
    #[test]
    fn plate_motion_is_rigid_and_gather_is_resultant(
        a in prop::array::uniform3(-1e-3f64..1e-3),
        w in prop::array::uniform3(-1e-5f64..1e-5),
    ) {
        let m = prism(50.0, 50.0, 50.0, 12);
        let mut model = model_of(&m, crosscode_params());
        let nodes = model.nodes.clone();
        let all: Vec<usize> = (0..nodes.len()).collect();
        let spec = ConstraintSpec {
            governing: vec![Point3::new(25.0, 25.0, 50.0)],
            plates: vec![RigidPlate { governing: 0, slaves: all, dofs: DofSet::ALL }],
            ..Default::default()
        };
        let c = Constraints::new(spec, &nodes).unwrap();
        let gov = [NodeDofs::new(Vector3::from(a), Vector3::from(w))];
        let mut u = vec![NodeDofs::ZERO; nodes.len()];
        c.apply_ties(&nodes, &gov, &mut u);
        let mut f = vec![NodeLoad::ZERO; nodes.len()];
        model.trial_forces(&u, &mut f).unwrap();
        let fmax = f.iter().map(|l| l.force.norm().max(l.moment.norm())).fold(0.0, f64::max);
        prop_assert!(fmax < 1e-6, "rigid plate motion gives internal force {fmax:e}");
        // Gather of arbitrary loads = resultant about the governing node.
        let loads: Vec<NodeLoad> = nodes.iter().map(|p| NodeLoad {
            force: Vector3::new(p.y, -p.x, 1.0) * 1e-2,
            moment: Vector3::new(0.0, p.z, 0.5) * 1e-3,
        }).collect();
        let mut g = [NodeLoad::ZERO];
        c.gather_to_governing(&loads, &mut g);
        let xg = Point3::new(25.0, 25.0, 50.0);
        let mut fr = Vector3::zeros();
        let mut mr = Vector3::zeros();
        for (p, l) in nodes.iter().zip(&loads) {
            fr += l.force;
            mr += (p - xg).cross(&l.force) + l.moment;
        }
        prop_assert!((g[0].force - fr).norm() < 1e-9 * fr.norm());
        prop_assert!((g[0].moment - mr).norm() < 1e-9 * mr.norm());
        // Governing mass: translational block = total tied mass.
        let diag = model.lumped_diagonal();
        let mg = c.governing_masses(&diag);
        let mt = model.total_mass();
        prop_assert!((mg[0][(0, 0)] - mt).abs() < 1e-12 * mt);
    }
}
