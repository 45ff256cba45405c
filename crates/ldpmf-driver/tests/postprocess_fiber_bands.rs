//! Fibers bridging the crack per third of the ligament (Jin et al. 2016, §4.2, Tables 5–6,
//! Fig. 6): a fiber crossing the crack twice counts once, in the band of its widest-open
//! crossing; "active" means opening > 2 v_d and still bridging.

use ldpmf_driver::postprocess::PointMm;
use ldpmf_driver::postprocess::fiber_bands::{
    Band, CrackLigament, FiberBandError, FiberCrackCrossing, FiberFate, PlaneCounts, count_fibers,
    counts_of, crack_fibers, plane_counts,
};

/// SF: 2 v_d = 0.094 mm for L_e = L_f / 2 (paper §4.3), so v_d = 0.047 mm.
const VD_SF: f64 = 0.047;

fn crossing(fiber: usize, x: f64, y: f64, opening: f64, fate: FiberFate) -> FiberCrackCrossing {
    FiberCrackCrossing {
        fiber,
        point: PointMm::new(x, y, 75.0),
        opening_mm: opening,
        debond_slip_mm: VD_SF,
        fate,
    }
}

#[test]
fn jin2016_fiber_bands_count_once_per_fiber() {
    use FiberFate::*;
    // Ligament 25..150 mm: thirds at 66.67 and 108.33 mm; crack plane x = 275 mm ± 10 mm.
    let lig = CrackLigament::en14651_prism(275.0, 10.0);
    let c = [
        // Fiber 0 crosses twice: bottom (opening 0.05) and middle (0.2): counts once, middle,
        // active (0.2 > 0.094).
        crossing(0, 274.0, 50.0, 0.05, Bridging),
        crossing(0, 276.0, 80.0, 0.2, Bridging),
        // Fiber 1: bottom, opening 0.09 < 0.094: crossing, not active.
        crossing(1, 270.0, 30.0, 0.09, Bridging),
        // Fiber 2: bottom, 0.5 mm open: active.
        crossing(2, 280.0, 40.0, 0.5, Bridging),
        // Fiber 3: top, ruptured: crossing, not active.
        crossing(3, 275.0, 140.0, 1.0, Ruptured),
        // Fiber 4: top, pulled out.
        crossing(4, 275.0, 120.0, 1.0, PulledOut),
        // Fiber 5: outside the half-width (x = 290): not in the crack.
        crossing(5, 290.0, 80.0, 1.0, Bridging),
        // Fiber 6: in the notch (y = 10 < 25): not on the ligament.
        crossing(6, 275.0, 10.0, 1.0, Bridging),
        // Fiber 7: closed facet (opening 0): not in the crack with min_opening 0.
        crossing(7, 275.0, 80.0, 0.0, Bridging),
    ];
    let n = count_fibers(&c, &lig).unwrap();
    assert_eq!(n.crossings_given, 9);
    assert_eq!(n.crossings_in_crack, 6);
    assert_eq!(n.fibers_in_crack(), 5);
    assert_eq!((n.bottom.crossing, n.bottom.active), (2, 1));
    assert_eq!((n.middle.crossing, n.middle.active), (1, 1));
    assert_eq!(
        (
            n.top.crossing,
            n.top.active,
            n.top.ruptured,
            n.top.pulled_out
        ),
        (2, 0, 1, 1)
    );
    assert_eq!(n.active_bottom_plus_middle(), 2);
    // A threshold on the opening removes fiber 1 (0.09 mm) and fiber 0's bottom crossing.
    let lig = CrackLigament {
        min_opening_mm: 0.1,
        ..lig
    };
    let n = count_fibers(&c, &lig).unwrap();
    assert_eq!(
        (n.bottom.crossing, n.middle.crossing, n.top.crossing),
        (1, 1, 2)
    );
}

#[test]
fn jin2016_fiber_bands_rows_per_fiber_match_the_counts() {
    use FiberFate::*;
    let lig = CrackLigament::en14651_prism(275.0, 10.0);
    // Given out of fiber order; fiber 9 crosses three times (two in the crack, the widest in
    // the top third), fiber 2 once.
    let c = [
        crossing(9, 274.0, 50.0, 0.05, Bridging),
        crossing(2, 280.0, 40.0, 0.5, Bridging),
        crossing(9, 276.0, 130.0, 0.3, Bridging),
        crossing(9, 300.0, 80.0, 2.0, Bridging), // outside the half-width
        crossing(4, 275.0, 120.0, 0.05, Ruptured),
    ];
    let (rows, in_crack) = crack_fibers(&c, &lig).unwrap();
    assert_eq!(in_crack, 4);
    let fibers: Vec<usize> = rows.iter().map(|r| r.crossing.fiber).collect();
    assert_eq!(fibers, [2, 4, 9], "rows in increasing fiber index");
    assert_eq!(rows[2].band, Band::Top);
    assert_eq!(rows[2].crossings_in_crack, 2);
    assert_eq!(rows[2].crossing.opening_mm, 0.3);
    assert!(rows[2].is_active() && rows[0].is_active() && !rows[1].is_active());
    assert_eq!(
        counts_of(&rows, c.len(), in_crack),
        count_fibers(&c, &lig).unwrap()
    );
}

#[test]
fn jin2016_fiber_bands_flat_plane_count() {
    // Crack plane x = 275 mm; ligament z (here y) 25..150 mm, thirds at 66.67 and 108.33 mm.
    let lig = CrackLigament::en14651_prism(275.0, 10.0);
    let seg = |x1: f64, y1: f64, x2: f64, y2: f64| {
        (PointMm::new(x1, y1, 75.0), PointMm::new(x2, y2, 75.0))
    };
    let s = [
        seg(250.0, 40.0, 300.0, 40.0),   // bottom
        seg(300.0, 60.0, 260.0, 100.0),  // crosses at y = 85: middle
        seg(270.0, 20.0, 280.0, 30.0),   // crosses at y = 25 (the notch tip): bottom
        seg(270.0, 10.0, 280.0, 20.0),   // crosses at y = 15: in the notch, not counted
        seg(276.0, 80.0, 320.0, 80.0),   // one side only
        seg(250.0, 140.0, 275.0, 140.0), // end on the plane: counts (x >= x_c side)
        seg(275.0, 120.0, 300.0, 120.0), // end on the plane, other end x > x_c: not counted
        seg(275.0, 90.0, 275.0, 130.0),  // in the plane: not counted
    ];
    let c = plane_counts(&s, &lig).unwrap();
    assert_eq!(
        c,
        PlaneCounts {
            bottom: 2,
            middle: 1,
            top: 1
        }
    );
    assert_eq!(c.total(), 4);
    // The half-width and opening threshold play no part.
    let wide = CrackLigament {
        half_width_mm: 0.0,
        min_opening_mm: 5.0,
        ..lig
    };
    assert_eq!(plane_counts(&s, &wide).unwrap(), c);
    let bad = [(
        PointMm::new(f64::NAN, 0.0, 0.0),
        PointMm::new(1.0, 1.0, 1.0),
    )];
    assert!(plane_counts(&bad, &lig).is_err());
}

#[test]
fn jin2016_fiber_bands_bad_input_is_a_typed_error() {
    let lig = CrackLigament::en14651_prism(275.0, 10.0);
    let mut c = crossing(9, 275.0, 80.0, 0.2, FiberFate::Bridging);
    c.opening_mm = f64::NAN;
    let e = count_fibers(&[c], &lig).unwrap_err();
    assert!(matches!(
        e,
        FiberBandError::Crossing {
            index: 0,
            fiber: 9,
            field: "opening_mm",
            ..
        }
    ));
    let bad = CrackLigament {
        top_mm: 20.0,
        ..lig
    };
    let e = count_fibers(&[], &bad).unwrap_err();
    assert!(e.to_string().contains("top_mm = 20"), "{e}");
}
