use glam::{Quat, Vec3};

use super::bbw::BbwSolution;
use super::*;
use crate::brush::{Brush, Shape};
use crate::deform::{Deform, Joint, Pose, Skin, SkinDeformer, WeightField};
use crate::ir::{Program, compile_brushes};
use crate::validate::FieldPath;

fn capsule(a: Vec3, b: Vec3, radius: f32) -> Program {
    compile_brushes(
        &[Brush::new(Shape::Capsule { a, b, radius })],
        &FieldPath::root(),
    )
    .expect("a capsule compiles")
}

/// A chain of joints at `points`, each the child of the one before.
fn chain(points: &[Vec3]) -> Skin {
    let joints = points
        .iter()
        .enumerate()
        .map(|(i, &p)| Joint {
            id: Default::default(),
            name: format!("j{i}"),
            parent: i.checked_sub(1).map(|p| p as u32),
            rest: Pose {
                translation: if i == 0 { p } else { p - points[i - 1] },
                ..Pose::default()
            },
            posed: Pose {
                translation: if i == 0 { p } else { p - points[i - 1] },
                ..Pose::default()
            },
        })
        .collect();
    Skin {
        joints,
        ..Skin::default()
    }
}

fn arm() -> (Program, Skin) {
    let program = capsule(Vec3::new(-1.5, 0.0, 0.0), Vec3::new(1.5, 0.0, 0.0), 0.35);
    let skin = chain(&[
        Vec3::new(-1.2, 0.0, 0.0),
        Vec3::new(0.0, 0.0, 0.0),
        Vec3::new(1.0, 0.0, 0.0),
    ]);
    (program, skin)
}

fn settings(enforce_bounds: bool) -> BbwSettings {
    BbwSettings {
        resolution: 22,
        enforce_bounds,
        ..BbwSettings::default()
    }
}

/// Active nodes that are strict local maxima of joint `j`'s weight and lie more than one cell
/// (in every axis) from all of `j`'s handles.
fn spurious_maxima(s: &BbwSolution, j: usize) -> Vec<Vec3> {
    let joints = s.report.handle_nodes.len();
    let w = |a: usize| s.values[a * joints + j];
    let handles: Vec<[usize; 3]> = (0..s.grid.active.len())
        .filter(|&a| s.handle[a] == Some(j as u32))
        .map(|a| s.grid.coords(s.grid.active[a]))
        .collect();
    (0..s.grid.active.len())
        .filter(|&a| {
            let nb = s.grid.neighbours(a);
            !nb.is_empty() && nb.iter().all(|&b| w(a) > w(b as usize) + 1e-9)
        })
        .filter(|&a| {
            let c = s.grid.coords(s.grid.active[a]);
            !handles
                .iter()
                .any(|h| (0..3).all(|k| c[k].abs_diff(h[k]) <= 1))
        })
        .map(|a| s.grid.position(s.grid.active[a]))
        .collect()
}

fn range(s: &BbwSolution) -> (f64, f64) {
    s.values
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), &v| {
            (lo.min(v), hi.max(v))
        })
}

#[test]
fn arm_weights_are_bounded_partitioned_and_one_on_their_bones() {
    let (program, skin) = arm();
    let mut calls = Vec::new();
    let s = solve_bbw(&program, &skin, &settings(true), &mut |f| calls.push(f)).unwrap();
    assert!(s.report.converged.iter().all(|&c| c), "{:?}", s.report);
    assert!(s.report.handle_nodes.iter().all(|&h| h > 0));
    assert_eq!(calls.first(), Some(&0.0));
    assert_eq!(calls.last(), Some(&1.0));
    assert!(calls.windows(2).all(|p| p[0] <= p[1]), "{calls:?}");
    let joints = skin.joints.len();
    for (a, row) in s.values.chunks(joints).enumerate() {
        assert!(
            row.iter().all(|&w| (-1e-6..=1.0 + 1e-6).contains(&w)),
            "{row:?}"
        );
        assert!((row.iter().sum::<f64>() - 1.0).abs() < 1e-6, "{row:?}");
        if let Some(h) = s.handle[a] {
            assert_eq!(row[h as usize], 1.0, "handle of {h}: {row:?}");
        }
    }
    // The sampled field agrees: in [0, 1], summing to one, gradients summing to zero.
    for x in [-1.4f32, -0.6, 0.0, 0.3, 0.9, 1.4] {
        let p = Vec3::new(x, 0.1, -0.05);
        let (mut sum, mut grad) = (0.0, Vec3::ZERO);
        s.weights.weights(p, &mut |w| {
            assert!((-1e-6..=1.0 + 1e-6).contains(&w.weight), "{w:?}");
            sum += w.weight;
            grad += w.gradient;
        });
        assert!(
            (sum - 1.0).abs() < 1e-5 && grad.length() < 1e-3,
            "{sum} {grad}"
        );
    }
}

#[test]
fn bounded_weights_have_no_spurious_maxima_while_unbounded_ones_leave_the_range() {
    let (program, skin) = arm();
    let bounded = solve_bbw(&program, &skin, &settings(true), &mut |_| {}).unwrap();
    for j in 0..skin.joints.len() {
        let bad = spurious_maxima(&bounded, j);
        assert!(bad.is_empty(), "joint {j}: spurious maxima at {bad:?}");
    }
    let (lo, hi) = range(&bounded);
    assert!(lo >= -1e-9 && hi <= 1.0 + 1e-9);
    // Plain biharmonic weights (same energy, no bounds) overshoot [0, 1].
    let free = solve_bbw(&program, &skin, &settings(false), &mut |_| {}).unwrap();
    let (lo, hi) = range(&free);
    let spurious: usize = (0..skin.joints.len())
        .map(|j| spurious_maxima(&free, j).len())
        .sum();
    eprintln!("unbounded range {lo} to {hi}, {spurious} spurious maxima");
    assert!(lo < -1e-4 || hi > 1.0 + 1e-4 || spurious > 0);
    // The active set changed the solution: it needed more than one solve somewhere.
    assert!(bounded.report.iterations.iter().any(|&i| i > 1));
}

#[test]
fn far_end_of_a_bent_arm_moves_rigidly_with_its_bone() {
    let (program, mut skin) = arm();
    let weights =
        bounded_biharmonic_weights(&program, &skin, &settings(true), &mut |_| {}).unwrap();
    skin.joints[1].posed.rotation = Quat::from_rotation_z(1.0);
    let deformer = SkinDeformer::new(&skin, &weights).unwrap();
    let (matrix, translation) = deformer.joint_transform(1);
    for p in [Vec3::new(1.3, 0.0, 0.0), Vec3::new(1.2, 0.15, 0.1)] {
        let moved = deformer.eval(p).position;
        let rigid = matrix * p + translation;
        assert!((moved - rigid).length() < 1e-2, "{p}: {moved} vs {rigid}");
    }
    // The root end stays put.
    let p = Vec3::new(-1.35, 0.0, 0.1);
    assert!((deformer.eval(p).position - p).length() < 1e-2);
}

#[test]
fn reports_a_bone_outside_the_shape() {
    let (program, mut skin) = arm();
    skin.joints.push(Joint {
        name: "stray".into(),
        parent: None,
        rest: Pose {
            translation: Vec3::new(0.0, 5.0, 0.0),
            ..Pose::default()
        },
        ..Joint::default()
    });
    let err = solve_bbw(&program, &skin, &settings(true), &mut |_| {}).unwrap_err();
    assert!(
        matches!(&err, BbwError::NoHandle { joint: 3, name } if name == "stray"),
        "{err}"
    );
}

#[test]
fn progress_follows_every_active_set_iteration_and_never_goes_back() {
    let (program, skin) = arm();
    let mut calls = Vec::new();
    let s = solve_bbw_cancellable(
        &program,
        &skin,
        &settings(true),
        &mut |f| calls.push(f),
        &|| false,
    )
    .unwrap();
    // 0, the setup's end, one call before each iteration and one at each bone's end, then 1.
    let iterations: u32 = s.report.iterations.iter().sum();
    assert!(iterations > skin.joints.len() as u32, "{:?}", s.report);
    assert_eq!(
        calls.len(),
        3 + iterations as usize + skin.joints.len(),
        "{calls:?}"
    );
    assert!(calls.windows(2).all(|p| p[0] <= p[1]), "{calls:?}");
    assert_eq!((calls[0], *calls.last().unwrap()), (0.0, 1.0));
}

#[test]
fn a_cancel_stops_the_solve_within_an_iteration() {
    let (program, skin) = arm();
    let full = solve_bbw(&program, &skin, &settings(true), &mut |_| {}).unwrap();
    let total: u32 = full.report.iterations.iter().sum();
    // Cancelled from the progress callback once the first bone is done: the very next check
    // stops the solve, and no iteration of the later bones runs.
    let cancel = std::sync::atomic::AtomicBool::new(false);
    let (mut calls, mut after) = (0usize, 0usize);
    let err = solve_bbw_cancellable(
        &program,
        &skin,
        &settings(true),
        &mut |f| {
            calls += 1;
            if cancel.load(std::sync::atomic::Ordering::Relaxed) {
                after += 1;
            }
            if f >= 0.05 + 0.9 / skin.joints.len() as f32 {
                cancel.store(true, std::sync::atomic::Ordering::Relaxed);
            }
        },
        &|| cancel.load(std::sync::atomic::Ordering::Relaxed),
    )
    .unwrap_err();
    assert_eq!(err, BbwError::Cancelled);
    // The bone's end set the flag; the next bone's first iteration reported and then stopped.
    assert_eq!(after, 1, "progress went on after the cancel");
    let first_bone = full.report.iterations[0] as usize;
    assert_eq!(calls, 2 + first_bone + 1 + 1, "of {total} iterations");
    // Cancelled from the start: nothing is solved.
    let err = solve_bbw_cancellable(&program, &skin, &settings(true), &mut |_| {}, &|| true);
    assert_eq!(err.unwrap_err(), BbwError::Cancelled);
}

/// The solve budget is a meter on the real factorizations: with a budget just under what the
/// arm's solve did, the same solve is refused partway, naming the resolution to lower; with the
/// exact work it passes, and the report counts that work.
#[test]
fn a_solve_over_its_work_budget_is_refused_naming_the_resolution() {
    let (program, skin) = arm();
    let done = solve_bbw(&program, &skin, &settings(true), &mut |_| {}).unwrap();
    let work = done.report.solve_work;
    let first = factorization_work(done.report.active_nodes);
    assert!(
        work > 3 * first,
        "several factorizations: {work} vs {first}"
    );
    let exact = BbwSettings {
        max_solve_work: work,
        ..settings(true)
    };
    solve_bbw(&program, &skin, &exact, &mut |_| {}).expect("the exact work fits");
    let short = BbwSettings {
        max_solve_work: work - 1,
        ..settings(true)
    };
    let err = solve_bbw(&program, &skin, &short, &mut |_| {}).unwrap_err();
    assert!(
        matches!(err, BbwError::SolveTooLarge { joints: 3, limit, .. } if limit == work - 1),
        "{err}"
    );
    let message = err.to_string();
    assert!(
        message.contains("weights.resolution (now 22)") && message.contains("fewer joints"),
        "{message}"
    );
    // Under one factorization a bone, it is refused before any solve.
    let tiny = BbwSettings {
        max_solve_work: first,
        ..settings(true)
    };
    let mut calls = 0;
    let err = solve_bbw(&program, &skin, &tiny, &mut |_| calls += 1).unwrap_err();
    assert!(matches!(err, BbwError::SolveTooLarge { .. }), "{err}");
    assert_eq!(
        calls, 1,
        "refused after the grid, before the first bone's solve"
    );
}

/// A grid whose solve would hold more than the memory budget is refused after the grid is
/// sampled, before any factorization, naming the resolution; the estimate reproduces the
/// peaks it was fitted to.
#[test]
fn a_weight_solve_over_its_memory_budget_is_refused_before_solving() {
    let (program, skin) = arm();
    // At 112 the three bones' first factorizations are within the work budget, their memory
    // not.
    let fine = BbwSettings {
        resolution: 112,
        ..settings(true)
    };
    let mut calls = 0;
    let err = solve_bbw(&program, &skin, &fine, &mut |_| calls += 1).unwrap_err();
    let BbwError::SolveMemoryTooLarge { bytes, .. } = err else {
        panic!("{err}");
    };
    assert!(bytes > MAX_SOLVE_BYTES, "{bytes}");
    assert!(
        err.to_string().contains("weights.resolution (now 112)"),
        "{err}"
    );
    assert_eq!(
        calls, 1,
        "refused after the grid, before the first bone's solve"
    );
    // The default resolution is far under it.
    solve_bbw(&program, &skin, &settings(true), &mut |_| {}).expect("a coarse grid solves");
    // The measured peaks of the scene arm (docs/limits.md) within 5 %.
    for (nodes, mb) in [(19_458, 126.0), (40_769, 343.0)] {
        let estimate = (solve_bytes(nodes) >> 20) as f64;
        assert!((estimate / mb - 1.0).abs() < 0.05, "{nodes}: {estimate} MB");
    }
}

/// The largest weight grid of a shape of 300 brushes samples past the build budget, and is
/// refused (before the grid is allocated), naming the resolution.
#[test]
fn a_weight_grid_over_the_sampling_budget_is_refused_before_sampling() {
    let brushes: Vec<Brush> = (0..300)
        .map(|i| {
            let mut b = Brush::new(Shape::Sphere { radius: 0.5 });
            b.transform.translation = Vec3::splat(i as f32 * 0.01);
            b
        })
        .collect();
    let program = compile_brushes(&brushes, &FieldPath::root()).unwrap();
    let skin = chain(&[Vec3::ZERO, Vec3::new(1.0, 1.0, 1.0)]);
    let settings = BbwSettings {
        resolution: crate::rig::MAX_WEIGHT_RESOLUTION,
        ..BbwSettings::default()
    };
    let err = solve_bbw(&program, &skin, &settings, &mut |_| {}).unwrap_err();
    assert!(matches!(err, BbwError::GridTooLarge { .. }), "{err}");
    assert!(
        err.to_string().contains("weights.resolution (now 128)"),
        "{err}"
    );
}
