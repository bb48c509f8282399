use glam::{Mat3, Vec3};

use super::*;
use crate::deform::testing::{Rng, STEP, TOLERANCE, check_jacobian};
use crate::deform::{Deform, NewtonOptions, invert};

fn pinch_matrix() -> Mat3 {
    // Symmetric, traceless.
    Mat3::from_cols(
        Vec3::new(0.3, 0.1, -0.05),
        Vec3::new(0.1, -0.2, 0.08),
        Vec3::new(-0.05, 0.08, -0.1),
    )
}

fn brushes() -> Vec<KelvinletBrush> {
    vec![
        KelvinletBrush::Grab {
            displacement: Vec3::new(0.3, -0.2, 0.4),
        },
        KelvinletBrush::Twist {
            rotation: Vec3::new(0.2, 0.9, -0.4),
        },
        KelvinletBrush::Scale { rate: 0.35 },
        KelvinletBrush::Pinch {
            matrix: pinch_matrix(),
        },
    ]
}

fn falloffs() -> Vec<Falloff> {
    vec![
        Falloff::Single,
        Falloff::BiScale { outer_radius: 1.1 },
        Falloff::TriScale {
            middle_radius: 0.9,
            outer_radius: 1.4,
        },
    ]
}

/// Every brush with every falloff, at a compressible and an incompressible Poisson ratio and in
/// both normalizations.
fn all_brushes() -> Vec<Kelvinlet> {
    let mut out = Vec::new();
    for brush in brushes() {
        for falloff in falloffs() {
            for (poisson_ratio, normalization) in [
                (0.5, Normalization::Centre),
                (0.2, Normalization::Centre),
                (-0.4, Normalization::Physical),
            ] {
                out.push(Kelvinlet {
                    id: Default::default(),
                    centre: Vec3::new(0.1, 0.2, -0.3),
                    brush: brush.clone(),
                    radius: 0.6,
                    falloff: falloff.clone(),
                    shear_modulus: 1.0,
                    poisson_ratio,
                    normalization,
                });
            }
        }
    }
    out
}

#[test]
fn jacobian_matches_central_differences() {
    for (i, brush) in all_brushes().iter().enumerate() {
        assert!(brush.validate(&FieldPath::root()).is_ok(), "{brush:?}");
        let mut rng = Rng::new(100 + i as u64);
        let points: Vec<Vec3> = (0..1000).map(|_| brush.centre + rng.cube(2.0)).collect();
        check_jacobian(
            &format!(
                "kelvinlet {:?} {:?} ν={}",
                brush.brush, brush.falloff, brush.poisson_ratio
            ),
            brush,
            points,
            STEP,
            TOLERANCE,
        );
    }
}

#[test]
fn grab_moves_the_centre_by_exactly_the_displacement() {
    for falloff in falloffs() {
        for poisson_ratio in [0.5, 0.3, 0.0, -0.9] {
            let displacement = Vec3::new(0.7, -0.3, 1.1);
            let brush = Kelvinlet {
                centre: Vec3::new(1.0, 2.0, 3.0),
                brush: KelvinletBrush::Grab { displacement },
                radius: 0.5,
                falloff: falloff.clone(),
                poisson_ratio,
                ..Kelvinlet::default()
            };
            let moved = brush.forward(brush.centre) - brush.centre;
            assert!(
                (moved - displacement).length() < 1e-5,
                "{falloff:?} ν={poisson_ratio}: centre moved by {moved}"
            );
        }
    }
}

#[test]
fn affine_brushes_have_the_authored_jacobian_at_the_centre() {
    let centre = Vec3::new(-0.4, 0.3, 0.2);
    let at_centre = |brush: KelvinletBrush, falloff: Falloff| {
        Kelvinlet {
            centre,
            brush,
            radius: 0.8,
            falloff,
            poisson_ratio: 0.25,
            ..Kelvinlet::default()
        }
        .jacobian(centre)
    };
    for falloff in falloffs() {
        let scale = at_centre(KelvinletBrush::Scale { rate: 0.4 }, falloff.clone());
        assert!(scale.abs_diff_eq(Mat3::IDENTITY * 1.4, 1e-5), "{scale}");
        let pinch = at_centre(
            KelvinletBrush::Pinch {
                matrix: pinch_matrix(),
            },
            falloff.clone(),
        );
        assert!(
            pinch.abs_diff_eq(Mat3::IDENTITY + pinch_matrix(), 1e-5),
            "{pinch}"
        );
        let rotation = Vec3::new(0.0, 0.0, 1.2);
        let twist = at_centre(KelvinletBrush::Twist { rotation }, falloff);
        assert!(
            twist.abs_diff_eq(Mat3::from_axis_angle(Vec3::Z, 1.2), 1e-5),
            "{twist}"
        );
    }
}

#[test]
fn far_field_decays_at_the_falloffs_rate() {
    // Grab decays as 1/r, bi-scale as 1/r³, tri-scale as 1/r⁵: doubling the distance from 3 to 6
    // divides the displacement by 2, 8 and 32, up to the next term of the expansion, relatively
    // (ε_max / r)² times a small coefficient: a few per cent here. f32 cancellation between the
    // scales adds about 2 % to the tri-scale value at r = 6 (10⁻⁶, summed from terms of 10⁻¹).
    let displacement = Vec3::new(0.0, 1.0, 0.0);
    let falloffs = [
        Falloff::Single,
        Falloff::BiScale { outer_radius: 0.3 },
        Falloff::TriScale {
            middle_radius: 0.2,
            outer_radius: 0.3,
        },
    ];
    for (falloff, power) in falloffs.into_iter().zip([1, 3, 5]) {
        let brush = Kelvinlet {
            brush: KelvinletBrush::Grab { displacement },
            radius: 0.1,
            falloff,
            ..Kelvinlet::default()
        };
        let dir = Vec3::new(0.6, 0.0, 0.8);
        let u = |r: f32| (brush.forward(dir * r) - dir * r).length();
        let ratio = u(3.0) / u(6.0);
        let want = 2f32.powi(power);
        assert!(
            (ratio / want - 1.0).abs() < 0.15,
            "{:?}: ratio {ratio}, want {want}",
            brush.falloff
        );
    }
}

#[test]
fn support_radius_bounds_the_displacement() {
    for (i, brush) in all_brushes().iter().enumerate() {
        let tolerance = 1e-3;
        let radius = brush.support_radius(tolerance);
        assert!(radius.is_finite() && radius > 0.0, "{brush:?}: {radius}");
        let mut rng = Rng::new(200 + i as u64);
        for _ in 0..200 {
            let r = rng.unit() * radius * rng.range(1.0, 3.0);
            let u = (brush.forward(brush.centre + r) - (brush.centre + r)).length();
            assert!(
                u <= tolerance,
                "{brush:?}: |u| = {u} at distance {} beyond {radius}",
                r.length()
            );
        }
        // The bound is not wildly loose: just inside it something still moves by a tenth of the
        // tolerance.
        let inside = (0..2000)
            .map(|_| {
                let r = rng.unit() * radius * 0.8;
                (brush.forward(brush.centre + r) - (brush.centre + r)).length()
            })
            .fold(0.0f32, f32::max);
        assert!(
            inside > 0.1 * tolerance,
            "{brush:?}: {inside} inside {radius}"
        );
    }
}

#[test]
fn twist_keeps_volume_and_has_a_closed_form_inverse() {
    for falloff in falloffs() {
        let brush = Kelvinlet {
            brush: KelvinletBrush::Twist {
                rotation: Vec3::new(0.5, 2.0, 0.0),
            },
            radius: 0.7,
            falloff,
            poisson_ratio: 0.5,
            ..Kelvinlet::default()
        };
        let mut rng = Rng::new(7);
        for _ in 0..1000 {
            let p = rng.cube(2.0);
            let det = brush.eval(p).det();
            assert!((det - 1.0).abs() < 1e-4, "det J = {det} at {p}");
            let x = brush.forward(p);
            let back = brush.inverse(x).unwrap();
            assert!((back - p).length() < 1e-5, "D⁻¹(D({p})) = {back}");
            let newton = invert(&brush, x, x, &NewtonOptions::default()).unwrap();
            assert!(
                (newton.point - p).length() < 1e-4,
                "{} vs {p}",
                newton.point
            );
        }
    }
}

#[test]
fn scale_changes_volume_as_its_formula_says() {
    // u = σ T(ρ) r: the Jacobian has eigenvalue 1 + σ T twice (across r) and
    // 1 + σ (T + |r|² T′/ρ) once (along r), so det J is their product; (1 + σ)³ at the centre.
    let sigma = 0.3;
    let brush = Kelvinlet {
        brush: KelvinletBrush::Scale { rate: sigma },
        radius: 0.5,
        ..Kelvinlet::default()
    };
    assert!((brush.eval(Vec3::ZERO).det() - 1.3f32.powi(3)).abs() < 1e-5);
    let mut rng = Rng::new(8);
    for _ in 0..500 {
        let r = rng.cube(2.0);
        let (r2, e2) = (f64::from(r.length_squared()), 0.25f64);
        let rho = (r2 + e2).sqrt();
        let t = (rho.powi(-3) + 1.5 * e2 * rho.powi(-5)) / (2.5 / 0.125);
        let t_r = (-3.0 * rho.powi(-5) - 7.5 * e2 * rho.powi(-7)) / (2.5 / 0.125);
        let s = f64::from(sigma);
        let want = (1.0 + s * t).powi(2) * (1.0 + s * (t + r2 * t_r));
        let det = f64::from(brush.eval(r).det());
        assert!(
            (det - want).abs() < 1e-5,
            "det J = {det}, want {want} at {r}"
        );
    }
}

#[test]
fn physical_scale_does_nothing_to_incompressible_material() {
    let brush = Kelvinlet {
        brush: KelvinletBrush::Scale { rate: 5.0 },
        poisson_ratio: 0.5,
        normalization: Normalization::Physical,
        ..Kelvinlet::default()
    };
    let p = Vec3::new(0.3, 0.2, -0.1);
    assert_eq!(brush.forward(p), p);
}

#[test]
fn validation_names_the_bad_field() {
    let path = FieldPath::root().field("deformers").index(2);
    let bad_nu = Kelvinlet {
        poisson_ratio: 0.7,
        ..Kelvinlet::default()
    };
    let error = bad_nu.validate(&path).unwrap_err();
    assert_eq!(
        error.to_string(),
        "deformers[2].poisson_ratio: must be in (-1, 0.5], found 0.7"
    );
    let nan = Kelvinlet {
        brush: KelvinletBrush::Grab {
            displacement: Vec3::new(0.0, f32::NAN, 0.0),
        },
        ..Kelvinlet::default()
    };
    assert_eq!(
        nan.validate(&path).unwrap_err().path,
        "deformers[2].brush.displacement"
    );
    let inner_outer = Kelvinlet {
        falloff: Falloff::BiScale { outer_radius: 0.5 },
        ..Kelvinlet::default()
    };
    assert_eq!(
        inner_outer.validate(&path).unwrap_err().path,
        "deformers[2].falloff.outer_radius"
    );
    let traced = Kelvinlet {
        brush: KelvinletBrush::Pinch {
            matrix: Mat3::IDENTITY,
        },
        ..Kelvinlet::default()
    };
    assert_eq!(
        traced.validate(&path).unwrap_err().path,
        "deformers[2].brush.matrix"
    );
    let limp = Kelvinlet {
        radius: 0.0,
        ..Kelvinlet::default()
    };
    assert_eq!(
        limp.validate(&path).unwrap_err().path,
        "deformers[2].radius"
    );
}

#[test]
fn round_trips_through_ron() {
    for brush in all_brushes() {
        let text = ron::to_string(&brush).unwrap();
        let back: Kelvinlet = ron::from_str(&text).unwrap();
        assert_eq!(back, brush, "{text}");
    }
    // Omitted fields take their defaults.
    let short: Kelvinlet =
        ron::from_str("(brush: Grab(displacement: (0.0, 1.0, 0.0)), radius: 0.5)").unwrap();
    assert_eq!(short.poisson_ratio, 0.5);
    assert_eq!(short.falloff, Falloff::Single);
}

#[test]
fn physical_brushes_match_the_papers_formulas() {
    // The paper's fields, written out in f64 with its constants a = 1/(4πμ), b = a/(4(1 − ν)),
    // guard against the traps seen in public code (ε³ for ε² in pinch, a dropped from twist, ν
    // fixed at 0 in scale). The twist brush is applied as its exact flow, which agrees with the
    // paper's velocity to first order in the angle: the torque is chosen to give 10⁻³ rad, so the
    // two differ by about 10⁻³ relatively.
    let (mu, nu, eps) = (1.3f64, 0.3f64, 0.7f64);
    let a = 1.0 / (4.0 * std::f64::consts::PI * mu);
    let b = a / (4.0 * (1.0 - nu));
    let f = glam::DVec3::new(0.2, -0.5, 0.3);
    let q = glam::DVec3::new(0.1, 0.3, -0.2) * 1e-2;
    let s = 0.4f64;
    let pinch = pinch_matrix().as_dmat3();
    let paper = |brush: usize, r: glam::DVec3| -> glam::DVec3 {
        let re = (r.length_squared() + eps * eps).sqrt();
        let (re3, re5) = (re.powi(3), re.powi(5));
        match brush {
            0 => f * ((a - b) / re) + r * (b / re3 * r.dot(f)) + f * (a * eps * eps / (2.0 * re3)),
            1 => q.cross(r) * -(a * (1.0 / re3 + 1.5 * eps * eps / re5)),
            2 => r * ((2.0 * b - a) * (1.0 / re3 + 1.5 * eps * eps / re5) * s),
            _ => {
                pinch * r * ((2.0 * b - a) / re3)
                    - (r * (2.0 * b * r.dot(pinch * r)) + pinch * r * (a * eps * eps)) * (1.5 / re5)
            }
        }
    };
    let brushes = [
        KelvinletBrush::Grab {
            displacement: f.as_vec3(),
        },
        KelvinletBrush::Twist {
            rotation: q.as_vec3(),
        },
        KelvinletBrush::Scale { rate: s as f32 },
        KelvinletBrush::Pinch {
            matrix: pinch_matrix(),
        },
    ];
    let mut rng = Rng::new(9);
    for (index, brush) in brushes.into_iter().enumerate() {
        let kelvinlet = Kelvinlet {
            brush,
            radius: eps as f32,
            shear_modulus: mu as f32,
            poisson_ratio: nu as f32,
            normalization: Normalization::Physical,
            ..Kelvinlet::default()
        };
        for _ in 0..300 {
            let r = rng.cube(2.0);
            let got = (kelvinlet.forward(r) - r).as_dvec3();
            let want = paper(index, r.as_dvec3());
            let scale = (0..50)
                .map(|k| paper(index, glam::DVec3::splat(f64::from(k) * 0.04)).length())
                .fold(want.length(), f64::max);
            assert!(
                (got - want).length() <= 2e-3 * scale + 1e-7,
                "{:?} at {r}: {got} vs paper {want}",
                kelvinlet.brush
            );
        }
    }
}
