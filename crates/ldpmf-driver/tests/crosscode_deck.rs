//! The OAS deck reader on excerpts of the cross-code benchmark decks (data/crosscode/, BSD-3):
//! units converted (m → mm, Pa → MPa, kg/m³ → t/mm³), plates, regions, BCs, functions, gauges.

use std::path::Path;

use ldpmf_assembly::model::Dof;
use ldpmf_assembly::nalgebra::Point3;
use ldpmf_driver::verify::crosscode::deck::*;

fn dir(t: &str) -> std::path::PathBuf {
    Path::new(concat!(env!("CARGO_MANIFEST_DIR"), "/../../data/crosscode")).join(t)
}

/// The excerpts leave out the large `nodes.inp` and `mechElems.inp` (data/crosscode/README.md).
fn read_excerpt(d: &Path) -> Result<OasDeck, DeckError> {
    OasDeck::read_allowing_missing(d, None, &["auxNodes.inp", "nodes.inp", "mechElems.inp"])
}

/// A deck in a temp folder with `master.inp` naming `functions.inp` (and `extra` files).
fn tmp_deck(name: &str, functions: &str, extra_master: &str) -> std::path::PathBuf {
    let tmp = std::env::temp_dir().join(name);
    std::fs::create_dir_all(&tmp).unwrap();
    std::fs::write(
        tmp.join("master.inp"),
        format!("Solver solver.inp\nFunctionFiles 1 functions.inp\n{extra_master}"),
    )
    .unwrap();
    std::fs::write(tmp.join("solver.inp"), "X\ntime_step 1e-3\ntotal_time 1\n").unwrap();
    std::fs::write(tmp.join("functions.inp"), functions).unwrap();
    tmp
}

#[test]
fn crosscode_deck_rejects_negative_count_nan_and_missing_file() {
    let e = OasDeck::read(
        &tmp_deck("ldpmf_deck_neg", "PWLFunction -1 0 1\n", ""),
        None,
    )
    .unwrap_err()
    .to_string();
    assert!(e.contains("functions.inp:1") && e.contains("`-1`"), "{e}");
    let e = OasDeck::read(
        &tmp_deck("ldpmf_deck_nan", "PWLFunction 1 0 NaN\n", ""),
        None,
    )
    .unwrap_err()
    .to_string();
    assert!(e.contains("functions.inp:1") && e.contains("finite"), "{e}");
    let e = OasDeck::read(
        &tmp_deck(
            "ldpmf_deck_missing",
            "PWLFunction 1 0 1\n",
            "MatFiles 1 materials.inp\n",
        ),
        None,
    )
    .unwrap_err()
    .to_string();
    assert!(e.contains("materials.inp") && e.contains("missing"), "{e}");
}

#[test]
fn crosscode_deck_uniaxial_strain() {
    let d = read_excerpt(&dir("uniaxial-strain")).expect("deck");
    assert_eq!(d.solver.time_step_s, 5e-4);
    assert_eq!(d.solver.total_time_s, 0.2);
    assert_eq!(d.governing.len(), 3);
    assert!((d.governing[0] - Point3::new(0.0, 0.0, 200.0)).norm() < 1e-9);
    assert_eq!(d.regions.len(), 3);
    match d.regions[2] {
        Region::Cylinder { radius, .. } => assert!((radius - 40.0).abs() < 1e-9),
        r => panic!("region 2 is {r:?}"),
    }
    assert!(d.regions[2].contains(&Point3::new(39.0, 0.0, 100.0)));
    assert!(!d.regions[2].contains(&Point3::new(41.0, 0.0, 100.0)));
    assert_eq!(d.plates.len(), 3);
    assert_eq!(d.plates[2].nodes, PlateNodes::Outside(2));
    assert!(d.plates[2].dofs.ux && d.plates[2].dofs.uy && !d.plates[2].dofs.uz);
    assert!(
        !d.plates[0].dofs.ux && d.plates[0].dofs.uz && d.plates[0].dofs.rx && !d.plates[0].dofs.rz
    );
    assert_eq!(d.bcs.len(), 3);
    assert_eq!(d.bcs[0].node, 327549);
    assert_eq!(d.bcs[0].kinematic[2], Some(1));
    assert_eq!(d.bcs[0].load, [None; 6]);
    // f1: u = -25 t^2 m up to 1 ms, then about -50 mm/s to 0.2 s (-9.98 mm; README).
    let f = &d.functions[1];
    assert!((f.value(0.2) * 1e3 + 9.98).abs() < 0.01, "{}", f.value(0.2));
    match &d.materials[0] {
        DeckMaterial::Ldpm(p) => {
            assert!((p.e0 - 60273.0).abs() < 1e-6);
            assert!((p.l_t - 500.0).abs() < 0.01);
            assert!((p.r_st - 2.6).abs() < 1e-3);
            assert!((p.density - 2.338e-9).abs() < 1e-15);
        }
        m => panic!("material 0 is {m:?}"),
    }
    assert!(d.gauges.iter().any(|g| g.name == "load[N]"
        && g.kind
            == GaugeKind::Force {
                node: 327549,
                dof: Dof::Uz
            }));
}

#[test]
fn crosscode_deck_dogbone_and_free_vibration() {
    let d = read_excerpt(&dir("dogbone")).expect("deck");
    assert_eq!(d.plates.len(), 2);
    match d.plates[1].nodes {
        PlateNodes::Box { min, max } => {
            assert!(
                (min.z - 149.0).abs() < 1e-9
                    && (max.z - 151.0).abs() < 1e-9
                    && (max.x - 151.0).abs() < 1e-9
            );
        }
        n => panic!("{n:?}"),
    }
    assert!(!d.plates[1].dofs.rz && d.plates[1].dofs.ry);
    let fv = read_excerpt(&dir("free-vibration")).expect("deck");
    assert_eq!(fv.governing.len(), 1); // the commented second MechDoF is skipped
    assert_eq!(fv.bcs[1].node, 346);
    assert_eq!(fv.bcs[1].load[0], Some(1));
    assert!((fv.functions[1].value(0.005) - 25.0).abs() < 1e-9);
    assert!(matches!(fv.materials[0], DeckMaterial::ElasticLattice(_)));
}

#[test]
fn crosscode_deck_errors_name_file_and_line() {
    let tmp = std::env::temp_dir().join("ldpmf_deck_bad");
    std::fs::create_dir_all(&tmp).unwrap();
    std::fs::write(
        tmp.join("master.inp"),
        "Solver solver.inp\nFunctionFiles 1 functions.inp\n",
    )
    .unwrap();
    std::fs::write(tmp.join("solver.inp"), "X\ntime_step 1e-3\ntotal_time 1\n").unwrap();
    std::fs::write(tmp.join("functions.inp"), "PWLFunction 2 0 1 0 abc\n").unwrap();
    let e = OasDeck::read(&tmp, None).unwrap_err().to_string();
    assert!(e.contains("functions.inp:1") && e.contains("abc"), "{e}");
}
