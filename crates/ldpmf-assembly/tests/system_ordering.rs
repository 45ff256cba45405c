//! The fill-reducing ordering of the unknowns (`system::ordering`, nested dissection by
//! recursive coordinate bisection, George 1973): on the shared hybrid LDPM + FE cube with a
//! rigid loading plate (`system::fixtures::hybrid_cube`) the result is a permutation of the
//! unknowns, keeps every node's unknowns together with the governing node last, is
//! deterministic, and gives a Cholesky factor (faer's symbolic analysis) smaller than the one
//! of faer's approximate minimum degree and far below the natural order; small and
//! degenerate systems do not panic.

mod model_common;

use ldpmf_assembly::faer::Side;
use ldpmf_assembly::faer::perm::Perm;
use ldpmf_assembly::faer::sparse::SparseColMat;
use ldpmf_assembly::faer::sparse::linalg::cholesky::{
    SymmetricOrdering, factorize_symbolic_cholesky,
};
use ldpmf_assembly::model::Model;
use ldpmf_assembly::model::dofs::Dof;
use ldpmf_assembly::system::ordering::NestedDissection;
use ldpmf_assembly::system::{
    LoadedDof, StiffnessPattern, StructuralSystem, SystemDof, SystemNode, SystemSpec,
};
use model_common::crosscode_params;

/// The shared hybrid LDPM + FE cube with a loading plate (`system::fixtures`).
fn hybrid() -> StructuralSystem {
    ldpmf_assembly::system::fixtures::hybrid_cube(3).expect("hybrid cube")
}

/// The lower triangle of the elastic stiffness of `sys` (the matrix the quasi-static solver
/// factorizes).
fn elastic_lower(sys: &StructuralSystem) -> SparseColMat<usize, f64> {
    let e = sys.model.elastic_facet_moduli();
    StiffnessPattern::new(sys)
        .assemble(sys, &vec![e; sys.model.n_facets()])
        .expect("assembly")
}

/// The nested-dissection permutation of `sys` for the pattern of `k` (lower triangle).
fn nd_order(
    nd: &NestedDissection,
    sys: &StructuralSystem,
    k: &SparseColMat<usize, f64>,
) -> Vec<usize> {
    let s = k.symbolic();
    nd.order(sys, (0..k.ncols()).map(|j| (j, s.row_idx_of_col_raw(j))))
}

/// The system node of every unknown.
fn node_of_unknowns(sys: &StructuralSystem) -> Vec<SystemNode> {
    (0..sys.n_unknowns())
        .map(|j| sys.layout().dof_at(sys.map.unknown_dof(j)).node)
        .collect()
}

/// True when `perm` holds every index of 0..n exactly once.
fn is_permutation(perm: &[usize], n: usize) -> bool {
    let mut seen = vec![false; n];
    perm.len() == n
        && perm.iter().all(|&i| {
            if i >= n || seen[i] {
                false
            } else {
                seen[i] = true;
                true
            }
        })
}

/// Entries of the Cholesky factor L of the lower triangle `k` with `ordering`.
fn factor_entries(k: &SparseColMat<usize, f64>, ordering: SymmetricOrdering<'_, usize>) -> usize {
    factorize_symbolic_cholesky(k.symbolic(), Side::Lower, ordering, Default::default())
        .expect("symbolic Cholesky")
        .len_val()
}

/// faer's permutation (forward new → old, inverse old → new) of a forward order.
fn perm_of(fwd: &[usize]) -> Perm<usize> {
    let n = fwd.len();
    let mut inv = vec![0usize; n];
    for (new, &old) in fwd.iter().enumerate() {
        inv[old] = new;
    }
    Perm::new_checked(fwd.to_vec().into_boxed_slice(), inv.into_boxed_slice(), n)
}

/// Checks the structural properties of an order of `sys`: a permutation of 0..n; the
/// unknowns of every node one consecutive run; the governing nodes' unknowns after all
/// others. Returns the number of governing unknowns.
fn check_structure(sys: &StructuralSystem, perm: &[usize], what: &str) -> usize {
    let n = sys.n_unknowns();
    assert!(
        is_permutation(perm, n),
        "{what}: not a permutation of 0..{n} (length {})",
        perm.len()
    );
    let node = node_of_unknowns(sys);
    let mut finished = std::collections::HashSet::new();
    let mut current: Option<SystemNode> = None;
    for (pos, &j) in perm.iter().enumerate() {
        let nd = node[j];
        if current != Some(nd) {
            if let Some(c) = current {
                finished.insert(c);
            }
            assert!(
                !finished.contains(&nd),
                "{what}: the unknowns of {nd} are split (again at position {pos})"
            );
            current = Some(nd);
        }
    }
    let is_gov = |j: usize| matches!(node[j], SystemNode::Governing(_));
    let first_gov = perm.iter().position(|&j| is_gov(j)).unwrap_or(n);
    assert!(
        perm[first_gov..].iter().all(|&j| is_gov(j)),
        "{what}: a non-governing unknown after the first governing one (position {first_gov})"
    );
    n - first_gov
}

/// (1) + (2): on the hybrid cube (LDPM nodes, FE nodes, one governing node with two free
/// rotations) the order is a permutation of the unknowns, each node's unknowns are
/// consecutive and the governing node's come last; for several leaf sizes (1 = dissect down
/// to single nodes). Reference: the contract of `NestedDissection::order` (module doc).
#[test]
fn nested_dissection_is_a_node_blocked_permutation_with_governing_last() {
    let sys = hybrid();
    let k = elastic_lower(&sys);
    let node = node_of_unknowns(&sys);
    let gov = node
        .iter()
        .filter(|n| matches!(n, SystemNode::Governing(_)))
        .count();
    assert!(gov > 0, "the fixture must have governing unknowns");
    for leaf in [0, 1, 5, 24, 100_000] {
        let perm = nd_order(&NestedDissection { leaf_nodes: leaf }, &sys, &k);
        let last = check_structure(&sys, &perm, &format!("leaf {leaf}"));
        assert_eq!(last, gov, "leaf {leaf}: every governing unknown comes last");
    }
    eprintln!(
        "hybrid cube: {} unknowns, {} LDPM nodes, {} FE nodes, {gov} governing unknowns",
        sys.n_unknowns(),
        sys.layout().n_ldpm,
        sys.layout().n_fe
    );
}

/// (3): the same system and pattern give the same order, bit for bit, on repeated calls and
/// on a clone; and the order depends only on the graph, so the full symmetric pattern (both
/// triangles) gives the same order as the lower triangle. Reference: determinism rule of the
/// workspace (deterministic median with index tie-break, module doc).
#[test]
fn nested_dissection_is_deterministic_and_side_independent() {
    let sys = hybrid();
    let k = elastic_lower(&sys);
    let nd = NestedDissection::default();
    let a = nd_order(&nd, &sys, &k);
    let b = nd_order(&nd, &sys, &k);
    let c = nd_order(&nd, &sys.clone(), &k);
    assert_eq!(a, b);
    assert_eq!(a, c);
    // Both triangles: column j lists the rows i of the lower entries (i, j) and the columns
    // of the lower entries (j, c) of row j.
    let n = k.ncols();
    let s = k.symbolic();
    let mut full: Vec<Vec<usize>> = vec![Vec::new(); n];
    for j in 0..n {
        for &i in s.row_idx_of_col_raw(j) {
            full[j].push(i);
            if i != j {
                full[i].push(j);
            }
        }
    }
    for col in &mut full {
        col.sort_unstable();
    }
    let both = nd.order(
        &sys,
        full.iter().enumerate().map(|(j, r)| (j, r.as_slice())),
    );
    assert_eq!(
        a, both,
        "lower triangle and full pattern give different orders"
    );
}

/// (4): size of the Cholesky factor L (entries of faer's symbolic factor) of the elastic
/// stiffness of the hybrid cube with the natural order, faer's AMD and nested dissection
/// (default leaf 8). References: nested dissection and minimum degree are both far below
/// the natural (banded) order on a 3D mesh (George 1973; Amestoy, Davis and Duff 1996).
/// Measured with faer 0.24 (hybrid cube seed 3: 2726 unknowns, 549 LDPM + 75 FE nodes,
/// lower-triangle nnz 89 988): natural 4 377 172, AMD 600 898; nested dissection with the
/// one-sided boundary as separator at the median of the widest axis 667 084 (ND/AMD 1.110),
/// with the minimum vertex cover of the cut and the best of several cuts (module doc)
/// 536 098 (0.892; leaf 1: 0.891, leaf 64: 1.101). The bound ND <= AMD holds with an 11 %
/// margin and fails for the former separator; ND <= 0.6 natural (measured 0.122) is a loose
/// check that the dissection orders at all. Both sizes are printed.
#[test]
fn nested_dissection_factor_is_below_amd() {
    let sys = hybrid();
    let k = elastic_lower(&sys);
    let n = k.ncols();
    let identity: Vec<usize> = (0..n).collect();
    let natural = factor_entries(&k, SymmetricOrdering::Custom(perm_of(&identity).as_ref()));
    let amd = factor_entries(&k, SymmetricOrdering::Amd);
    let fwd = nd_order(&NestedDissection::default(), &sys, &k);
    let nd = factor_entries(&k, SymmetricOrdering::Custom(perm_of(&fwd).as_ref()));
    let ratio = nd as f64 / amd as f64;
    eprintln!(
        "hybrid cube, {n} unknowns, lower-triangle nnz {}: factor entries natural {natural}, \
         AMD {amd}, nested dissection {nd} (ND/AMD {ratio:.3}, ND/natural {:.3})",
        k.val().len(),
        nd as f64 / natural as f64
    );
    for leaf in [1, 8, 64] {
        let f = nd_order(&NestedDissection { leaf_nodes: leaf }, &sys, &k);
        let e = factor_entries(&k, SymmetricOrdering::Custom(perm_of(&f).as_ref()));
        eprintln!("  leaf {leaf}: {e} ({:.3} AMD)", e as f64 / amd as f64);
    }
    assert!(
        ratio <= 1.0,
        "nested dissection factor {nd} > AMD {amd} (ratio {ratio:.3})"
    );
    assert!(
        (nd as f64) <= 0.6 * natural as f64,
        "nested dissection factor {nd} not below 0.6 x natural {natural}"
    );
}

/// One tetrahedron (mm) and its 12 facets (`model_common::single_tet`).
fn single_tet_model() -> Model {
    let (x, tets, facets) = model_common::single_tet();
    Model::new(&x, &tets, &facets, crosscode_params()).expect("model")
}

/// (5): small and degenerate systems do not panic and still give a valid order: a single
/// tetrahedron (four mutually coupled nodes: a clique that no bisection separates) with any
/// leaf size, and the same tetrahedron with three nodes fixed (one free node). Reference:
/// the contract of `NestedDissection::order` (a permutation, nodes consecutive).
#[test]
fn nested_dissection_handles_tiny_and_single_node_systems() {
    let load = LoadedDof {
        dof: SystemDof::new(SystemNode::Ldpm(0), Dof::Ux),
        weight: 1.0,
    };
    // Four free nodes (node 0's ux loaded).
    let spec = SystemSpec {
        loaded: vec![load],
        ..Default::default()
    };
    let sys = StructuralSystem::new(single_tet_model(), None, spec).expect("system");
    let k = elastic_lower(&sys);
    for leaf in [0, 1, 2, 3, 24] {
        let perm = nd_order(&NestedDissection { leaf_nodes: leaf }, &sys, &k);
        check_structure(&sys, &perm, &format!("tet, leaf {leaf}"));
        assert_eq!(perm.len(), 23);
    }
    // No pattern at all (an empty column iterator): every node is isolated.
    for leaf in [1, 24] {
        let perm = NestedDissection { leaf_nodes: leaf }.order(&sys, std::iter::empty());
        check_structure(&sys, &perm, &format!("tet without pattern, leaf {leaf}"));
    }
    // One free node: nodes 1..3 fixed in all six DOFs.
    let fixed = (1..4)
        .flat_map(|i| Dof::ALL.map(|d| SystemDof::new(SystemNode::Ldpm(i), d)))
        .collect();
    let spec = SystemSpec {
        loaded: vec![load],
        fixed,
        ..Default::default()
    };
    let sys = StructuralSystem::new(single_tet_model(), None, spec).expect("system");
    let k = elastic_lower(&sys);
    for leaf in [0, 1, 24] {
        let perm = nd_order(&NestedDissection { leaf_nodes: leaf }, &sys, &k);
        assert_eq!(
            perm,
            vec![0, 1, 2, 3, 4],
            "leaf {leaf}: one node, natural order"
        );
    }
}
