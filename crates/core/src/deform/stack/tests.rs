use std::sync::Arc;

use glam::{Mat3, Quat, Vec3};

use super::*;
use crate::deform::testing::{Rng, STEP, TOLERANCE, check_jacobian};
use crate::deform::{
    Falloff, GridWeights, Joint, KelvinletBrush, NewtonOptions, Pose, Skin, SkinMode, invert,
};

/// The weight grid every random skin uses: 3 joints over `[-2, 2]³`, cells of 1.
fn grid() -> GridWeights {
    let mut rng = Rng::new(40);
    GridWeights::from_fn(Vec3::splat(-2.0), Vec3::splat(2.0), [5, 5, 5], 3, |_, w| {
        let raw = [
            rng.range(0.2, 1.0),
            rng.range(0.2, 1.0),
            rng.range(0.2, 1.0),
        ];
        let sum: f32 = raw.iter().sum();
        for (out, r) in w.iter_mut().zip(raw) {
            *out = r / sum;
        }
    })
    .unwrap()
}

/// A random deformer of modest strength, so stacks of four stay free of fold-overs near the origin.
fn random_deformer(rng: &mut Rng) -> Deformer {
    match (rng.range(0.0, 5.0) as u32).min(4) {
        0 => Deformer::Twist(Twist {
            id: Default::default(),
            origin: rng.cube(0.5),
            axis: rng.unit(),
            rate: rng.range(-0.8, 0.8),
        }),
        1 => Deformer::Bend(Bend {
            id: Default::default(),
            origin: rng.cube(0.5),
            axis: rng.unit(),
            towards: rng.unit(),
            rate: rng.range(-0.3, 0.3),
            range: [rng.range(-1.5, -0.5), rng.range(0.5, 1.5)],
        }),
        2 => {
            let brush = match (rng.range(0.0, 4.0) as u32).min(3) {
                0 => KelvinletBrush::Grab {
                    displacement: rng.cube(0.3),
                },
                1 => KelvinletBrush::Twist {
                    rotation: rng.cube(0.8),
                },
                2 => KelvinletBrush::Scale {
                    rate: rng.range(-0.2, 0.2),
                },
                _ => {
                    let (a, b, c) = (
                        rng.range(-0.1, 0.1),
                        rng.range(-0.1, 0.1),
                        rng.range(-0.1, 0.1),
                    );
                    KelvinletBrush::Pinch {
                        matrix: Mat3::from_cols(
                            Vec3::new(a, b, c),
                            Vec3::new(b, -a * 0.5, 0.0),
                            Vec3::new(c, 0.0, -a * 0.5),
                        ),
                    }
                }
            };
            let radius = rng.range(0.5, 1.0);
            let falloff = match (rng.range(0.0, 3.0) as u32).min(2) {
                0 => Falloff::Single,
                1 => Falloff::BiScale {
                    outer_radius: radius * 1.5,
                },
                _ => Falloff::TriScale {
                    middle_radius: radius * 1.4,
                    outer_radius: radius * 2.0,
                },
            };
            Deformer::Kelvinlet(Kelvinlet {
                centre: rng.cube(0.5),
                brush,
                radius,
                falloff,
                poisson_ratio: rng.range(0.0, 0.5),
                ..Kelvinlet::default()
            })
        }
        3 => {
            let n = if rng.range(0.0, 1.0) < 0.5 { 4 } else { 5 };
            let mut ffd = Ffd::at_rest(Vec3::splat(-1.5), Vec3::splat(1.5), [n, n, n]);
            for k in 0..n as usize {
                for j in 0..n as usize {
                    for i in 0..n as usize {
                        if !ffd.is_boundary(i, j, k) {
                            let index = ffd.index(i, j, k);
                            ffd.offsets[index] = rng.cube(0.15);
                        }
                    }
                }
            }
            Deformer::Ffd(ffd)
        }
        _ => {
            let pose = |rng: &mut Rng| Pose {
                translation: rng.cube(0.2),
                rotation: Quat::from_axis_angle(rng.unit(), rng.range(-0.4, 0.4)),
            };
            let joints = (0..3)
                .map(|i| Joint {
                    id: Default::default(),
                    name: format!("j{i}"),
                    parent: if i == 0 { None } else { Some(i - 1) },
                    rest: Pose {
                        translation: Vec3::new(0.0, 0.5, 0.0),
                        rotation: Quat::IDENTITY,
                    },
                    posed: {
                        let mut p = pose(rng);
                        p.translation += Vec3::new(0.0, 0.5, 0.0);
                        p
                    },
                })
                .collect();
            let mode = if rng.range(0.0, 1.0) < 0.5 {
                SkinMode::Lbs
            } else {
                SkinMode::Dqs
            };
            Deformer::Skin(Skin {
                joints,
                mode,
                clips: Vec::new(),
                ..Skin::default()
            })
        }
    }
}

/// Whether the stencil around `p` could straddle a place where `d` is not smooth: a bend's range
/// ends, an FFD's faces or knot planes, a weight grid's cell faces.
fn near_kink(d: &Deformer, p: Vec3) -> bool {
    let reach = 2.5 * STEP * 1.5; // The stencil's reach, grown for stretching by earlier layers.
    let near_plane = |coord: f32, spacing: f32, origin: f32| {
        let g = (coord - origin) / spacing;
        (g - g.round()).abs() * spacing < reach
    };
    match d {
        Deformer::Twist(_) | Deformer::Kelvinlet(_) => false,
        Deformer::Bend(b) => {
            let y = (p - b.origin).dot(b.axis.normalize());
            b.range.iter().any(|end| (y - end).abs() < reach)
        }
        Deformer::Ffd(f) => {
            let spans = (f.resolution[0] - 3) as f32;
            let spacing = (f.max.x - f.min.x) / spans;
            (0..3).any(|a| near_plane(p[a], spacing, f.min[a]))
        }
        Deformer::Skin(_) => (0..3).any(|a| near_plane(p[a], 1.0, -2.0)),
    }
}

#[test]
fn random_stacks_have_chain_rule_jacobians() {
    let weights: SharedWeights = Arc::new(grid());
    let mut rng = Rng::new(41);
    let mut worst = 0.0f64;
    for stack_index in 0..60 {
        let count = 1 + (stack_index % 4);
        let deformers: Vec<Deformer> = (0..count).map(|_| random_deformer(&mut rng)).collect();
        let skins = deformers
            .iter()
            .filter(|d| matches!(d, Deformer::Skin(_)))
            .count();
        let fields = vec![Arc::clone(&weights); skins];
        let stack = DeformerStack::new(&deformers, &fields).unwrap();
        assert_eq!(stack.len(), count);
        let mut points = Vec::new();
        while points.len() < 200 {
            let p = rng.cube(1.4);
            // Follow the point through the layers and skip it if any layer sees a kink.
            let mut x = p;
            let mut smooth = true;
            for (i, d) in deformers.iter().enumerate() {
                smooth &= !near_kink(d, x);
                x = stack.layer(i).forward(x);
            }
            if smooth {
                points.push(p);
            }
        }
        let name = format!("stack {stack_index}: {deformers:?}");
        worst = worst.max(check_jacobian(&name, &stack, points, STEP, TOLERANCE));
    }
    eprintln!("random stacks: max Jacobian error {worst:.2e}");
}

#[test]
fn composes_in_list_order() {
    let first = Twist {
        axis: Vec3::Z,
        rate: 0.5,
        ..Twist::default()
    };
    let second = Kelvinlet {
        brush: KelvinletBrush::Grab {
            displacement: Vec3::X,
        },
        ..Kelvinlet::default()
    };
    let stack = DeformerStack::new(
        &[
            Deformer::Twist(first.clone()),
            Deformer::Kelvinlet(second.clone()),
        ],
        &[],
    )
    .unwrap();
    let p = Vec3::new(0.3, -0.2, 0.8);
    let e = stack.eval(p);
    let mid = first.eval(p);
    let last = second.eval(mid.position);
    assert_eq!(e.position, last.position);
    assert!(e.jacobian.abs_diff_eq(last.jacobian * mid.jacobian, 1e-6));
    assert!(e.det() > 0.0 && !e.is_fold_over());
}

#[test]
fn newton_inverts_random_stacks() {
    let weights: SharedWeights = Arc::new(grid());
    let mut rng = Rng::new(42);
    for _ in 0..40 {
        let deformers: Vec<Deformer> = (0..4).map(|_| random_deformer(&mut rng)).collect();
        let skins = deformers
            .iter()
            .filter(|d| matches!(d, Deformer::Skin(_)))
            .count();
        let stack = DeformerStack::new(&deformers, &vec![Arc::clone(&weights); skins]).unwrap();
        for _ in 0..50 {
            let p = rng.cube(1.0);
            if stack.eval(p).det() < 0.2 {
                continue;
            }
            let x = stack.forward(p);
            // Start a little off, as a tracer starting from an interpolated hull point would.
            let found = invert(&stack, x, p + rng.cube(0.02), &NewtonOptions::default())
                .unwrap_or_else(|e| panic!("{e} for {p} through {deformers:?}"));
            assert!((stack.forward(found.point) - x).length() <= 2e-5 * x.length().max(1.0));
            assert!(
                (found.point - p).length() < 1e-3,
                "found {} for {p} through {deformers:?}",
                found.point
            );
        }
    }
}

#[test]
fn support_covers_every_layer() {
    let grab = Kelvinlet {
        centre: Vec3::new(5.0, 0.0, 0.0),
        brush: KelvinletBrush::Grab {
            displacement: Vec3::Y,
        },
        radius: 0.5,
        falloff: Falloff::TriScale {
            middle_radius: 0.7,
            outer_radius: 1.0,
        },
        ..Kelvinlet::default()
    };
    let mut ffd = Ffd::at_rest(Vec3::splat(-1.0), Vec3::splat(1.0), [4, 4, 4]);
    let inner = ffd.index(1, 1, 1);
    ffd.offsets[inner] = Vec3::splat(0.2);
    let stack = DeformerStack::new(
        &[Deformer::Ffd(ffd), Deformer::Kelvinlet(grab.clone())],
        &[],
    )
    .unwrap();
    let support = stack.support();
    let Support::Decaying { bounds, tolerance } = support else {
        panic!("a Kelvinlet decays: {support:?}");
    };
    assert!(bounds.contains(Vec3::splat(-1.0)) && bounds.contains(Vec3::splat(1.0)));
    assert!(bounds.contains(grab.centre));
    assert_eq!(tolerance, crate::deform::DEFAULT_DECAY_TOLERANCE);
    let mut rng = Rng::new(43);
    for _ in 0..500 {
        let p = grab.centre + rng.unit() * rng.range(1.0, 4.0) * bounds.size().length();
        assert!((stack.forward(p) - p).length() <= tolerance, "moved {p}");
    }
    let with_twist = DeformerStack::new(
        &[Deformer::Twist(Twist {
            rate: 1.0,
            ..Twist::default()
        })],
        &[],
    )
    .unwrap();
    assert_eq!(with_twist.support(), Support::Everywhere);
    assert_eq!(
        DeformerStack::default().support(),
        Support::Bounded(crate::bounds::Aabb::empty())
    );
}

#[test]
fn errors_name_the_deformer() {
    let bad = Deformer::Kelvinlet(Kelvinlet {
        poisson_ratio: 0.7,
        ..Kelvinlet::default()
    });
    let error = DeformerStack::new(&[Deformer::Twist(Twist::default()), bad], &[]).unwrap_err();
    assert_eq!(
        error.to_string(),
        "deformers[1].poisson_ratio: must be in (-1, 0.5], found 0.7"
    );
    let skin = Deformer::Skin(Skin::default());
    assert!(matches!(
        DeformerStack::new(std::slice::from_ref(&skin), &[]),
        Err(StackError::MissingWeights { index: 0, given: 0 })
    ));
    let weights: SharedWeights = Arc::new(grid());
    assert!(matches!(
        DeformerStack::new(&[], std::slice::from_ref(&weights)),
        Err(StackError::ExtraWeights { given: 1, skins: 0 })
    ));
    assert!(matches!(
        DeformerStack::new(&[skin], &[weights]),
        Err(StackError::Skin {
            index: 0,
            source: crate::deform::SkinError::JointCount { .. }
        })
    ));
}

#[test]
fn deformer_lists_round_trip_through_ron() {
    let mut rng = Rng::new(44);
    let deformers: Vec<Deformer> = (0..20).map(|_| random_deformer(&mut rng)).collect();
    let text = ron::ser::to_string_pretty(&deformers, ron::ser::PrettyConfig::default()).unwrap();
    let back: Vec<Deformer> = ron::from_str(&text).unwrap();
    assert_eq!(back, deformers);
    let authored: Vec<Deformer> = ron::from_str(
        "[Twist((axis: (0.0, 0.0, 1.0), rate: 0.5)), \
          Kelvinlet((brush: Scale(rate: 0.2), radius: 0.4, falloff: BiScale(outer_radius: 0.8)))]",
    )
    .unwrap();
    assert_eq!(authored.len(), 2);
    let stack = DeformerStack::new(&authored, &[]).unwrap();
    assert_eq!(stack.len(), 2);
}

#[test]
fn fold_layer_names_the_layer_that_folds() {
    // A twist about z keeps the z axis in place, so the scale brush centred on it receives its
    // own centre, where its det J = (1 − 1.5)³ < 0.
    let centre = Vec3::new(0.0, 0.0, 0.8);
    let twist = Deformer::Twist(Twist {
        axis: Vec3::Z,
        rate: 0.5,
        ..Twist::default()
    });
    let scale = |rate| {
        Deformer::Kelvinlet(Kelvinlet {
            centre,
            brush: KelvinletBrush::Scale { rate },
            radius: 0.4,
            ..Kelvinlet::default()
        })
    };
    let stack = DeformerStack::new(&[twist.clone(), scale(-1.5), twist], &[]).unwrap();
    assert!(stack.eval(centre).is_fold_over());
    assert_eq!(stack.fold_layer(centre), 1);
    // Without a folding layer, the one that squeezes space most is named.
    let squeeze = DeformerStack::new(&[Deformer::Twist(Twist::default()), scale(-0.9)], &[]);
    let squeeze = squeeze.unwrap();
    assert!(!squeeze.eval(centre).is_fold_over());
    assert_eq!(squeeze.fold_layer(centre), 1);
}
