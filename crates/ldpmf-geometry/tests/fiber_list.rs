//! Fiber lists read from CSV (a CT scan; formulation.md §4.1) and their typed errors
//! (issue #3 acceptance "unreadable fiber list"). Data: `data/fibers_lists/`, `data/bad/`.

use ldpmf_geometry::fiber::{
    DistributionSpec, FiberError, FiberSpec, InsidePolicy, generate_fibers, read_fiber_list,
    write_fiber_list,
};
use ldpmf_geometry::specimen::{Prism, Specimen};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use std::path::{Path, PathBuf};

fn data(rel: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../data")
        .join(rel)
}

fn list_spec(path: PathBuf, inside: InsidePolicy) -> FiberSpec {
    FiberSpec {
        distribution: DistributionSpec::List { path },
        inside,
        ..FiberSpec::isotropic(50.0, 1.0, 0.01)
    }
}

#[test]
fn example_list_is_read_and_placed() {
    let path = data("fibers_lists/example_cube100.csv");
    let fibers = read_fiber_list(&path).expect("read");
    assert_eq!(fibers.len(), 12);
    // First data line of the file.
    assert_eq!(
        [fibers[0].a.x, fibers[0].a.y, fibers[0].a.z],
        [39.816, 64.415, 36.343]
    );
    assert_eq!(
        [fibers[0].b.x, fibers[0].b.y, fibers[0].b.z],
        [18.258, 42.661, 42.850]
    );
    let cube = Prism::new(100.0, 100.0, 100.0);
    let spec = list_spec(path, InsidePolicy::Reject);
    let placed = generate_fibers(&spec, &cube, &mut ChaCha8Rng::seed_from_u64(0)).unwrap();
    assert_eq!(
        placed, fibers,
        "the list is used as is (count and lengths from the file)"
    );
}

#[test]
fn fiber_list_round_trip_is_bit_exact() {
    let fibers = read_fiber_list(&data("fibers_lists/example_cube100.csv")).unwrap();
    let mut moved = fibers.clone();
    for f in &mut moved {
        *f = ldpmf_geometry::fiber::Fiber::new(f.a / 3.0, f.b / 7.0).unwrap();
    }
    let out = Path::new(env!("CARGO_TARGET_TMPDIR")).join("fiber_list_round_trip.csv");
    write_fiber_list(&out, &moved).unwrap();
    assert_eq!(read_fiber_list(&out).unwrap(), moved);
}

#[test]
fn fiber_list_columns_in_any_order_with_extra_columns() {
    let out = Path::new(env!("CARGO_TARGET_TMPDIR")).join("fiber_list_reordered.csv");
    std::fs::write(
        &out,
        "id, X2, y2, z2, x1, y1, z1, diameter\n7, 1, 2, 3, 4, 5, 6, 0.8\n",
    )
    .unwrap();
    let f = read_fiber_list(&out).unwrap();
    assert_eq!(f.len(), 1);
    assert_eq!([f[0].a.x, f[0].a.y, f[0].a.z], [4.0, 5.0, 6.0]);
    assert_eq!([f[0].b.x, f[0].b.y, f[0].b.z], [1.0, 2.0, 3.0]);
}

#[test]
fn bad_fiber_lists_give_typed_errors_with_file_line_and_field() {
    let cases = [
        ("fiberlist_no_header.csv", 1, "header"),
        ("fiberlist_missing_column.csv", 1, "header"),
        ("fiberlist_bad_number.csv", 3, "y2"),
        ("fiberlist_not_finite.csv", 2, "y2"),
        ("fiberlist_wrong_count.csv", 4, "line"),
        ("fiberlist_zero_length.csv", 3, "line"),
        ("fiberlist_empty.csv", 1, "header"),
    ];
    for (file, want_line, want_field) in cases {
        let path = data(&format!("bad/{file}"));
        let err = read_fiber_list(&path).unwrap_err();
        match &err {
            FiberError::ListParse {
                path: p,
                line,
                field,
                ..
            } => {
                assert_eq!(p, &path);
                assert_eq!(
                    (*line, field.as_str()),
                    (want_line, want_field),
                    "{file}: {err}"
                );
            }
            other => panic!("{file}: expected ListParse, got {other}"),
        }
        let msg = err.to_string();
        assert!(
            msg.contains(file) && msg.contains(&format!("line {want_line}")),
            "{msg}"
        );
    }
}

#[test]
fn unreadable_fiber_list_is_a_typed_error() {
    let path = data("bad/does_not_exist.csv");
    let spec = list_spec(path.clone(), InsidePolicy::Reject);
    let cube = Prism::new(100.0, 100.0, 100.0);
    let err = generate_fibers(&spec, &cube, &mut ChaCha8Rng::seed_from_u64(0)).unwrap_err();
    assert!(
        matches!(&err, FiberError::ListIo { path: p, .. } if *p == path),
        "{err}"
    );
    assert!(err.to_string().contains("does_not_exist.csv"));
}

#[test]
fn listed_fiber_outside_the_specimen_reject_or_trim() {
    let path = data("bad/fiberlist_outside.csv");
    let cube = Prism::new(100.0, 100.0, 100.0);
    let mut r = ChaCha8Rng::seed_from_u64(0);
    let err = generate_fibers(
        &list_spec(path.clone(), InsidePolicy::Reject),
        &cube,
        &mut r,
    )
    .unwrap_err();
    assert!(
        matches!(err, FiberError::ListOutside { line: 3, .. }),
        "{err}"
    );
    // Trim: the fiber from (50,50,50) to (120,50,50) is cut at x = 100.
    let f = generate_fibers(&list_spec(path, InsidePolicy::Trim), &cube, &mut r).unwrap();
    assert_eq!(f.len(), 2);
    let cut = &f[1];
    assert!(cube.contains(&cut.a) && cube.contains(&cut.b));
    assert!((cut.a.x.max(cut.b.x) - 100.0).abs() < 1e-9, "{cut:?}");
    assert!((cut.length - 50.0).abs() < 1e-9);
}

#[test]
fn relative_list_path_is_resolved_against_the_scenario_directory() {
    let spec = list_spec(PathBuf::from("example_cube100.csv"), InsidePolicy::Reject)
        .with_base_dir(&data("fibers_lists"));
    let cube = Prism::new(100.0, 100.0, 100.0);
    let f = generate_fibers(&spec, &cube, &mut ChaCha8Rng::seed_from_u64(0)).unwrap();
    assert_eq!(f.len(), 12);
    assert!(cube.volume() > 0.0);
    // The resolved path is absolute and canonical: it does not depend on the working directory.
    let DistributionSpec::List { path } = &spec.distribution else {
        panic!("a List distribution");
    };
    assert!(path.is_absolute(), "{}", path.display());
    assert_eq!(
        path,
        &data("fibers_lists/example_cube100.csv")
            .canonicalize()
            .unwrap()
    );
    // A missing file still gets an absolute path (the read error then names it).
    let missing = list_spec(PathBuf::from("no_such.csv"), InsidePolicy::Reject)
        .with_base_dir(Path::new("relative/dir"));
    let DistributionSpec::List { path } = &missing.distribution else {
        panic!("a List distribution");
    };
    assert!(path.is_absolute() && path.ends_with("relative/dir/no_such.csv"));
}
