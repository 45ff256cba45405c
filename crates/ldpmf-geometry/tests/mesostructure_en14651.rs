//! The EN 14651 beam (150 x 150 x 550 mm, notch 25 x 4 mm) with the paper's mix (Table 3,
//! formulation.md §1.1) and SF-35 fibers (L_f 50 mm, d_f 1 mm, V_f 0.45 %): placed aggregate
//! volume within 1 % of the target, cells fill the notched volume, masses add up to rho V.

use ldpmf_geometry::fiber::FiberSpec;
use ldpmf_geometry::mesostructure::*;
use ldpmf_geometry::mix::MixDesign;
use ldpmf_geometry::specimen::*;

#[test]
fn en14651_beam_paper_mix_sf35() {
    for seed in [1u64, 2] {
        let spec = MesostructureSpec {
            specimen: SpecimenShape::NotchedPrism(NotchedPrism::en14651()),
            particle_region: None,
            mix: MixDesign::paper(),
            fibers: Some(FiberSpec::isotropic(50.0, 1.0, 0.0045)),
            seed,
            options: GenerationOptions::default(),
        };
        let m = Mesostructure::generate(&spec).unwrap();
        let s = &m.summary;
        let v = 550.0 * 150.0 * 150.0 - 4.0 * 25.0 * 150.0;
        assert_eq!(s.specimen_volume_mm3, v);
        // Aggregate: V_a0 = v_a0 V with v_a0 = 0.2221.
        assert!((s.target_aggregate_volume_mm3 / v - 0.222_110).abs() < 1e-6);
        let placed = s.placed_aggregate_volume_mm3 / s.target_aggregate_volume_mm3;
        assert!(
            placed <= 1.0 && placed > 0.99,
            "seed {seed}: placed/target = {placed}"
        );
        // Cells fill the notched beam, masses add up to rho V.
        let cells: f64 = m.cells.iter().map(|c| c.volume).sum();
        assert!(
            (cells - v).abs() / v < 1e-9,
            "seed {seed}: cells {cells} vs {v}"
        );
        let mass: f64 = m.masses.iter().map(|c| c.mass).sum();
        let rho_v = 2.4e-9 * v;
        assert!((mass - rho_v).abs() / rho_v < 1e-9);
        assert!(m.facets.iter().all(|f| f.projected_area > 0.0));
        assert!(s.removed_outside > 0);
        // Fibers: N_f = ceil(4 V_f V / (pi d_f^2 L_f)).
        let n_f = (4.0 * 0.0045 * v / (std::f64::consts::PI * 50.0)).ceil() as usize;
        assert_eq!(s.fibers, n_f);
        assert!(s.crossings > s.fibers);
    }
}
