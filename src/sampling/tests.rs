//! Unit tests of every distribution: bounds, reproducibility with a seed, proportions within
//! sampling error (tests that fail when a draw is biased), and load-time refusals.

use std::num::NonZeroUsize;
use std::sync::Arc;

use super::*;
use crate::config::num::{Bounds, Finite, Positive, Share};
use crate::error::ErrorKind;
use crate::geometry::{Interval, Point, Rect};
use crate::partition::{Partition, PartitionSpec, SplitSpec};
use crate::rng;

fn field() -> Rect {
    Rect::new(Interval::new(-5.5, 5.5), Interval::new(-4.0, 4.0))
}

fn partitions() -> Vec<Arc<Partition>> {
    let q = PartitionSpec {
        name: "quadrants".into(),
        split: SplitSpec::Quadrants {
            x_m: Finite::new(0.0).unwrap(),
            y_m: Finite::new(0.0).unwrap(),
        },
    };
    let g = PartitionSpec {
        name: "grid".into(),
        split: SplitSpec::Grid {
            nx: NonZeroUsize::new(4).unwrap(),
            ny: NonZeroUsize::new(1).unwrap(),
            names: None,
        },
    };
    vec![
        Arc::new(Partition::resolve(&q, &field()).unwrap()),
        Arc::new(Partition::resolve(&g, &field()).unwrap()),
    ]
}

fn with_ctx<T>(robot_yaw_deg: f64, f: impl FnOnce(&SamplingContext<'_>) -> T) -> T {
    let parts = partitions();
    let ctx = SamplingContext {
        field: field(),
        robot: Point::new(-1.3, 0.0),
        robot_yaw_rad: robot_yaw_deg.to_radians(),
        goal: Point::new(7.0, 0.0),
        goal_facing_rad: std::f64::consts::PI,
        partitions: &parts,
    };
    f(&ctx)
}

fn draw(d: &Distribution, n: usize, seed: u64) -> Vec<Point> {
    with_ctx(0.0, |ctx| {
        let mut s = d.resolve(ctx).expect("resolves");
        s.draw(n, &mut rng::stream(seed, rng::BALL_STREAM))
            .expect("draws")
    })
}

fn refusal(d: &Distribution) -> String {
    match with_ctx(0.0, |ctx| d.resolve(ctx)) {
        Ok(_) => panic!("{d:?} should be refused"),
        Err(p) => p.kind.to_string(),
    }
}

fn b(lo: f64, hi: f64) -> Bounds {
    Bounds::new(lo, hi).unwrap()
}

fn rect(x: (f64, f64), y: (f64, f64)) -> Region {
    Region::Rect {
        x_m: b(x.0, x.1),
        y_m: b(y.0, y.1),
    }
}

fn ring(around: Anchor, r: (f64, f64), bearing: Option<(f64, f64)>) -> Region {
    Region::Ring {
        around,
        radius_m: b(r.0, r.1),
        bearing_deg: bearing.map(|(l, h)| b(l, h)),
    }
}

fn cells(partition: &str, names: &[&str]) -> Region {
    Region::Cells {
        partition: partition.into(),
        cells: names.iter().map(|s| s.to_string()).collect(),
    }
}

fn pos(v: f64) -> Positive {
    Positive::new(v).unwrap()
}

fn in_field(points: &[Point]) -> bool {
    points.iter().all(|&p| field().contains_closed(p))
}

/// Asserts that `hits` of `n` Bernoulli draws match probability `p` within 4.5 standard errors.
fn assert_share(hits: usize, n: usize, p: f64, what: &str) {
    let share = hits as f64 / n as f64;
    let se = (p * (1.0 - p) / n as f64).sqrt();
    assert!(
        (share - p).abs() < 4.5 * se,
        "{what}: share {share:.4}, expected {p} ± {:.4}",
        4.5 * se
    );
}

#[test]
fn uniform_field_stays_in_bounds_and_is_reproducible() {
    let d = Distribution::Uniform(Region::Field);
    let a = draw(&d, 2000, 1);
    assert!(in_field(&a));
    assert_eq!(a, draw(&d, 2000, 1), "same seed, same points");
    assert_ne!(a, draw(&d, 2000, 2), "another seed, other points");
    // Uniform: the x < 0 half holds half of the draws.
    assert_share(
        a.iter().filter(|p| p.x < 0.0).count(),
        a.len(),
        0.5,
        "x < 0",
    );
}

#[test]
fn uniform_rect_is_clipped_to_the_field() {
    let d = Distribution::Uniform(rect((4.0, 9.0), (-1.0, 1.0)));
    let pts = draw(&d, 1000, 3);
    assert!(
        pts.iter()
            .all(|p| (4.0..=5.5).contains(&p.x) && (-1.0..=1.0).contains(&p.y))
    );
    assert!(
        refusal(&Distribution::Uniform(rect((6.0, 8.0), (-1.0, 1.0))))
            .contains("no area inside the field")
    );
}

#[test]
fn ring_in_front_of_the_robot_follows_its_heading() {
    let d = Distribution::Uniform(ring(Anchor::Robot, (0.4, 1.2), Some((-30.0, 30.0))));
    for yaw in [0.0_f64, 90.0] {
        let pts = with_ctx(yaw, |ctx| {
            d.resolve(ctx)
                .unwrap()
                .draw(2000, &mut rng::stream(4, rng::BALL_STREAM))
                .unwrap()
        });
        for p in &pts {
            let (dx, dy) = (p.x + 1.3, p.y);
            let r = dx.hypot(dy);
            assert!((0.4 - 1e-9..=1.2 + 1e-9).contains(&r), "radius {r}");
            let bearing = dy.atan2(dx).to_degrees() - yaw;
            assert!(
                bearing.abs() <= 30.0 + 1e-9,
                "bearing {bearing} at yaw {yaw}"
            );
        }
        // Uniform in area: the inner half of the radius range, (0.4, 0.8), holds
        // (0.8² - 0.4²) / (1.2² - 0.4²) = 0.375 of the draws.
        let inner = pts.iter().filter(|p| (p.x + 1.3).hypot(p.y) < 0.8).count();
        assert_share(inner, pts.len(), 0.375, "inner ring");
    }
}

#[test]
fn ring_around_the_goal_points_into_the_field() {
    let d = Distribution::Uniform(ring(Anchor::Goal, (2.0, 4.0), Some((-60.0, 60.0))));
    let pts = draw(&d, 2000, 5);
    assert!(in_field(&pts));
    assert!(pts.iter().all(|p| p.x <= 5.5 && p.x >= 7.0 - 4.0 - 1e-9));
    let disc = Distribution::Uniform(ring(
        Anchor::At {
            x_m: Finite::new(0.0).unwrap(),
            y_m: Finite::new(0.0).unwrap(),
        },
        (0.0, 1.0),
        None,
    ));
    let pts = draw(&disc, 2000, 6);
    assert!(pts.iter().all(|p| p.x.hypot(p.y) <= 1.0 + 1e-12));
    assert_share(
        pts.iter().filter(|p| p.y >= 0.0).count(),
        pts.len(),
        0.5,
        "disc upper half",
    );
    let outside = Distribution::Uniform(ring(Anchor::Goal, (0.0, 1.0), None));
    assert!(refusal(&outside).contains("no area inside the field"));
}

#[test]
fn cells_are_sampled_uniformly_over_their_union() {
    let d = Distribution::Uniform(cells("quadrants", &["lower_right"]));
    let pts = draw(&d, 1000, 7);
    assert!(
        pts.iter()
            .all(|p| p.x < 0.0 && p.y < 0.0 && field().contains_closed(*p))
    );
    // Two cells of equal area: each holds half.
    let d = Distribution::Uniform(cells("grid", &["x0", "x3"]));
    let pts = draw(&d, 4000, 8);
    assert!(pts.iter().all(|p| p.x < -2.75 || p.x >= 2.75));
    assert_share(
        pts.iter().filter(|p| p.x < 0.0).count(),
        pts.len(),
        0.5,
        "x0 of x0+x3",
    );
    assert!(
        refusal(&Distribution::Uniform(cells("quadrants", &["middle"]))).contains("unknown cell")
    );
    assert!(
        refusal(&Distribution::Uniform(cells("quadrnts", &["upper_left"])))
            .contains("unknown partition: `quadrnts`")
    );
}

#[test]
fn fixed_points_come_in_order_or_at_random() {
    let pts: Vec<NamedPoint> = [(2.2, 0.0), (3.39, 2.23), (-1.06, -3.15)]
        .iter()
        .map(|&(x, y)| NamedPoint {
            name: None,
            x_m: Finite::new(x).unwrap(),
            y_m: Finite::new(y).unwrap(),
        })
        .collect();
    let d = Distribution::Points {
        points: pts.clone(),
        order: PointOrder::InOrder,
    };
    let got = draw(&d, 7, 9);
    assert_eq!(got[0], Point::new(2.2, 0.0));
    assert_eq!(got[3], got[0], "cycles round after round");
    assert_eq!(got[5], Point::new(-1.06, -3.15));
    let r = Distribution::Points {
        points: pts.clone(),
        order: PointOrder::Random,
    };
    let got = draw(&r, 3000, 10);
    assert_share(
        got.iter().filter(|p| p.x == 2.2).count(),
        got.len(),
        1.0 / 3.0,
        "first point",
    );
    let mut out = pts;
    out.push(NamedPoint {
        name: Some("P9".into()),
        x_m: Finite::new(6.0).unwrap(),
        y_m: Finite::new(0.0).unwrap(),
    });
    assert!(
        refusal(&Distribution::Points {
            points: out,
            order: PointOrder::InOrder
        })
        .contains("point P9 (6, 0) lies outside")
    );
}

#[test]
fn gaussian_is_truncated_to_the_field() {
    let d = Distribution::Gaussian {
        mean_m: (1.0, -1.0).try_into().unwrap(),
        std_m: (pos(0.5), pos(0.25)),
    };
    let pts = draw(&d, 4000, 11);
    assert!(in_field(&pts));
    let mean_x = pts.iter().map(|p| p.x).sum::<f64>() / pts.len() as f64;
    assert!(
        (mean_x - 1.0).abs() < 4.5 * 0.5 / (pts.len() as f64).sqrt(),
        "mean x {mean_x}"
    );
    // Within one standard deviation: Φ(1) - Φ(-1) = 0.6827.
    assert_share(
        pts.iter().filter(|p| (p.x - 1.0).abs() < 0.5).count(),
        pts.len(),
        0.6827,
        "±1σ on x",
    );
    // Far outside the field: refused, not looped on.
    let far = Distribution::Gaussian {
        mean_m: (40.0, 0.0).try_into().unwrap(),
        std_m: (pos(1.0), pos(1.0)),
    };
    assert!(refusal(&far).contains("lies inside the field"));
    // Inside the field, but only 1.3e-4 of it (a corner 4σ out): a bounded cost is refused.
    let corner = Distribution::Gaussian {
        mean_m: (9.5, 0.0).try_into().unwrap(),
        std_m: (pos(1.0), pos(1.0)),
    };
    let why = refusal(&corner);
    assert!(why.contains("keeps only 3.17e-3 % of its draws"), "{why}");
    assert!(why.contains("at most 1000 draws per position"), "{why}");
}

#[test]
fn normal_cdf_matches_tabulated_values() {
    for (z, phi) in [
        (0.0, 0.5),
        (1.0, 0.841_344_746),
        (-1.96, 0.024_997_895),
        (3.0, 0.998_650_102),
    ] {
        assert!(
            (normal_cdf(z) - phi).abs() < 1e-6,
            "Φ({z}) = {} vs {phi}",
            normal_cdf(z)
        );
    }
}

#[test]
fn mixture_weights_hold_within_sampling_error() {
    let d = Distribution::Mixture(vec![
        Component {
            weight: pos(0.7),
            of: Distribution::Uniform(rect((-5.5, -4.0), (-4.0, 4.0))),
        },
        Component {
            weight: pos(0.3),
            of: Distribution::Uniform(rect((4.0, 5.5), (-4.0, 4.0))),
        },
    ]);
    let pts = draw(&d, 20_000, 12);
    assert_share(
        pts.iter().filter(|p| p.x < 0.0).count(),
        pts.len(),
        0.7,
        "first component",
    );
    // Weights need not sum to one.
    let d = Distribution::Mixture(vec![
        Component {
            weight: pos(3.0),
            of: Distribution::Uniform(rect((-5.5, -4.0), (-4.0, 4.0))),
        },
        Component {
            weight: pos(1.0),
            of: Distribution::Uniform(rect((4.0, 5.5), (-4.0, 4.0))),
        },
    ]);
    let pts = draw(&d, 20_000, 13);
    assert_share(
        pts.iter().filter(|p| p.x < 0.0).count(),
        pts.len(),
        0.75,
        "3:1 mixture",
    );
    assert!(refusal(&Distribution::Mixture(vec![])).contains("no components"));
}

#[test]
fn difference_rejects_the_removed_region() {
    let d = Distribution::Difference {
        from: Box::new(Distribution::Uniform(Region::Field)),
        minus: ring(Anchor::Robot, (0.0, 2.0), None),
    };
    let pts = draw(&d, 3000, 14);
    assert!(in_field(&pts));
    assert!(pts.iter().all(|p| (p.x + 1.3).hypot(p.y) > 2.0));
    let d = Distribution::Difference {
        from: Box::new(Distribution::Uniform(Region::Field)),
        minus: cells("quadrants", &["upper_left", "upper_right"]),
    };
    assert!(draw(&d, 1000, 15).iter().all(|p| p.x < 0.0));
    let all = Distribution::Difference {
        from: Box::new(Distribution::Uniform(cells("quadrants", &["lower_right"]))),
        minus: rect((-6.0, 0.0), (-5.0, 0.0)),
    };
    assert!(refusal(&all).contains("removes everything"));
}

#[test]
fn sampling_cost_is_measured_and_bounded() {
    let cost = |d: &Distribution| with_ctx(0.0, |ctx| d.draws_per_point(ctx).unwrap());
    // A strip of 0.1 m of the 11 m field: about 110 draws per point, accepted.
    let strip = Distribution::Difference {
        from: Box::new(Distribution::Uniform(Region::Field)),
        minus: rect((-5.4, 6.0), (-5.0, 5.0)),
    };
    let c = cost(&strip);
    assert!((c / 110.0 - 1.0).abs() < 0.1, "strip costs {c}");
    assert!(draw(&strip, 200, 3).iter().all(|p| p.x <= -5.4));
    // Cutting 95 % of that strip again: the costs multiply (about 2,200) and it is refused with
    // the measured share, although each step alone would pass.
    let nested = Distribution::Difference {
        from: Box::new(strip.clone()),
        minus: rect((-6.0, 6.0), (-3.6, 5.0)),
    };
    let why = refusal(&nested);
    assert!(
        why.contains("`Difference` keeps only 4.9 % of its draws (979 of 20000"),
        "{why}"
    );
    assert!(why.contains("would cost about 2"), "{why}");
    // A mixture averages its components' costs by weight.
    let mix = Distribution::Mixture(vec![
        Component {
            weight: pos(1.0),
            of: strip,
        },
        Component {
            weight: pos(1.0),
            of: Distribution::Uniform(Region::Field),
        },
    ]);
    let m = cost(&mix);
    assert!((m - (c + 1.0) / 2.0).abs() < 1e-9, "mixture costs {m}");
    // A frozen dataset is bounded by its points times the cost of one.
    let frozen = |n| Distribution::Frozen {
        n: NonZeroUsize::new(n).unwrap(),
        seed: 1,
        from: Box::new(mix.clone()),
    };
    assert_eq!(cost(&frozen(1000)), 1.0);
    assert!(refusal(&frozen(1_000_000)).contains("would cost about"));
    // Many costly parts, each allowed alone: the checks together are bounded.
    let costly = Distribution::Difference {
        from: Box::new(Distribution::Difference {
            from: Box::new(Distribution::Uniform(Region::Field)),
            minus: rect((-5.4, 6.0), (-5.0, 5.0)),
        }),
        minus: rect((-6.0, 6.0), (-5.0, -3.9)),
    };
    let many = Distribution::Mixture(
        (0..100)
            .map(|_| Component {
                weight: pos(1.0),
                of: costly.clone(),
            })
            .collect(),
    );
    assert!(refusal(&many).contains("checking this distribution would take more than 5e7 draws"));
}

#[test]
fn a_thin_rest_cell_is_refused_with_its_share() {
    let field = field();
    let zones = PartitionSpec {
        name: "zones".into(),
        split: SplitSpec::Rects {
            // Everything but a strip 1 mm wide at the far end.
            cells: vec![crate::partition::NamedRect {
                name: "most".into(),
                x_m: b(-9.0, 5.499),
                y_m: b(-9.0, 9.0),
            }],
            rest: "sliver".into(),
        },
    };
    let parts = vec![Arc::new(Partition::resolve(&zones, &field).unwrap())];
    let ctx = SamplingContext {
        field,
        robot: Point::new(-1.3, 0.0),
        robot_yaw_rad: 0.0,
        goal: Point::new(7.0, 0.0),
        goal_facing_rad: std::f64::consts::PI,
        partitions: &parts,
    };
    let e = Distribution::Uniform(cells("zones", &["sliver"]))
        .resolve(&ctx)
        .unwrap_err();
    let why = e.kind.to_string();
    assert!(
        why.contains(
            "cell `sliver` of partition `zones` (the rest of the field) keeps only 9.09e-3 %"
        ),
        "{why}"
    );
    // The rectangle cell is drawn directly, at no extra cost.
    let most = Distribution::Uniform(cells("zones", &["most"]));
    assert_eq!(most.draws_per_point(&ctx).unwrap(), 1.0);
}

#[test]
fn frozen_dataset_is_drawn_once_with_its_own_seed() {
    let frozen = |seed| Distribution::Frozen {
        n: NonZeroUsize::new(50).unwrap(),
        seed,
        from: Box::new(Distribution::Uniform(Region::Field)),
    };
    let a = draw(&frozen(202_608), 50, 1);
    // The sampling stream does not matter: the points are fixed by the dataset's seed.
    assert_eq!(a, draw(&frozen(202_608), 50, 999));
    assert_ne!(a, draw(&frozen(202_609), 50, 1));
    assert!(in_field(&a));
    let twice = draw(&frozen(202_608), 100, 1);
    assert_eq!(&twice[..50], &twice[50..], "reused in the same order");
    assert_eq!(frozen(1).with_frozen_seed(2), frozen(2));
}

#[test]
fn chosen_is_refused_outside_a_curriculum() {
    let d = Distribution::Chosen {
        diagnosis: "diagnose".into(),
        other_cells_share: Share::new(0.0).unwrap(),
    };
    assert!(refusal(&d).contains("only valid in a curriculum Train stage"));
    assert_eq!(d.chosen_refs(), ["diagnose"]);
}

#[test]
fn refusals_are_invalid_or_unknown_names() {
    let e = with_ctx(0.0, |ctx| {
        Distribution::Uniform(cells("nope", &["a"])).resolve(ctx)
    })
    .unwrap_err();
    assert!(
        matches!(e.kind, ErrorKind::UnknownName { ref known, .. } if known == &["quadrants", "grid"])
    );
}
