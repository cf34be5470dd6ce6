//! In-plane shear of one shell: two axial cracks at the shear plane, F_II close to 8 f_II*.

use shellcrush::protocols::shear::{ShearConfig, run};

#[test]
fn shear_peak_is_eight_link_strengths_when_tension_cannot_interfere() {
    let mut cfg = ShearConfig::default();
    cfg.links.strength_normal = 1e6;
    let s = run(&cfg, None, false).unwrap();
    assert!(
        (s.peak_force_n / (8.0 * 250.0) - 1.0).abs() < 0.01,
        "peak {}",
        s.peak_force_n
    );
    let angles = s.broken_angles_deg();
    assert_eq!(
        angles,
        vec![0.0, 180.0],
        "the two cracks lie on the shear plane"
    );
    assert_eq!(s.fragments, 2);
}

#[test]
fn with_the_paper_tensile_strength_the_geometric_tension_lowers_the_peak_slightly() {
    // Shearing by u stretches each link by sqrt(u^2 + (2r)^2) - 2r, a tension of about 5 N at u = 44 um:
    // phi = 5.3/85 + (f_II/250)^2 - 1 = 0 gives f_II = 242 N, 8 f_II = 1937 N.
    let s = run(&ShearConfig::default(), None, false).unwrap();
    let u = s.displacement_at_peak_m;
    let tension = 5.5e6 * ((u * u + 1e-6f64).sqrt() - 1e-3);
    let predicted = 8.0 * 250.0 * (1.0 - tension / 85.0).sqrt();
    assert!(
        (s.peak_force_n / predicted - 1.0).abs() < 0.01,
        "peak {} vs {predicted}",
        s.peak_force_n
    );
    assert!(s.peak_force_n < 2000.0 && s.peak_force_n > 1900.0);
}
