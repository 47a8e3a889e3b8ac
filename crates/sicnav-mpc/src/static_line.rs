//! The authors' agent–static-segment ORCA line (sicnav-controller spec §1.5, "Agent–static
//! segment"; `orca_casadi_new.py` `init_get_ORCA_humstatic_fns`), generic over
//! [`sicnav_orca::Real`] so that running it on [`sicnav_orca::Dual2`] gives exact first and
//! second derivatives.
//!
//! It is RVO2's obstacle line for **one** segment treated as convex at both ends, with
//! exactly one line per segment: there is no "already covered by a previous line" skip (unlike
//! [`sicnav_orca::obstacle_lines`]) and no foreign-leg replacement, so the number of rows of
//! the MPC never changes. Divisions are plain (the reference's `safe_divide` adds 1e-6 to
//! squared denominators; the difference is below 1e-6 relative away from degenerate
//! geometry).

use sicnav_orca::{det, Line, Real, Vector2};

/// Which vertices the legs start from ([`static_segment_line`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Legs {
    /// Both legs from the first vertex (the segment seen obliquely past its first end).
    First,
    /// Both legs from the second vertex.
    Second,
    /// The left leg from the first vertex, the right leg from the second.
    Both,
}

/// The formula that gives the line ([`static_segment_line`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Branch {
    /// Collision with the first vertex: a line through the origin.
    CollisionFirst,
    /// Collision with the second vertex.
    CollisionSecond,
    /// Collision with the segment's interior.
    CollisionSegment,
    /// Projection on the left cut-off circle.
    LeftCircle(Legs),
    /// Projection on the right cut-off circle.
    RightCircle(Legs),
    /// Projection on the cut-off segment.
    CutoffSegment(Legs),
    /// Projection on the left leg.
    LeftLeg(Legs),
    /// Projection on the right leg.
    RightLeg(Legs),
}

/// The ORCA half-plane of an agent at `position` with current velocity `velocity` and radius
/// `radius` induced by the segment `[a, b]`, with `inv_tau = 1/τ_obst` (full responsibility).
///
/// * The end points are ordered so that `det(p1 − p2, p1 − p_A) < 0`.
/// * Collision (a vertex or the interior within `radius`): a line through the origin.
/// * Otherwise the legs (from the nearer vertex alone when viewed obliquely), the cut-off
///   circles and the cut-off segment, chosen by RVO2's `t`, `t_left`, `t_right` tests.
///
/// The tests read only values, so they are made once in `f64` ([`classify`]); the scalar `T`
/// then evaluates only the chosen formula ([`build`]) with the same operations in the same
/// order as the full evaluation, so the value and, on [`sicnav_orca::Dual2`], the derivatives
/// are those of running every intermediate on `T` (tested against that evaluation). This
/// matters for the jets: most intermediates (both legs, the three projection distances) are
/// not part of the line. (The MPC uses it on `f64` and on dual numbers over `f64`; on `f32`
/// the tests would be made in `f64` precision, unlike RVO2.)
pub fn static_segment_line<T: Real>(
    position: Vector2<T>,
    velocity: Vector2<T>,
    a: [f64; 2],
    b: [f64; 2],
    radius: f64,
    inv_tau: f64,
) -> Line<T> {
    let value = |v: Vector2<T>| Vector2::new(v.x.to_f64(), v.y.to_f64());
    let (swap, branch) = classify(value(position), value(velocity), a, b, radius, inv_tau);
    let (a, b) = if swap { (b, a) } else { (a, b) };
    build(position, velocity, a, b, radius, inv_tau, branch)
}

/// The end-point order (`true`: `b` is the first vertex) and the branch of the line, on values.
fn classify(
    position: Vector2<f64>,
    velocity: Vector2<f64>,
    a: [f64; 2],
    b: [f64; 2],
    radius: f64,
    inv_tau: f64,
) -> (bool, Branch) {
    let (mut p1, mut p2) = (Vector2::new(a[0], a[1]), Vector2::new(b[0], b[1]));
    let swap = det(p1 - p2, p1 - position) >= 0.0;
    if swap {
        std::mem::swap(&mut p1, &mut p2);
    }
    let rel1 = p1 - position;
    let rel2 = p2 - position;
    let obstacle_vector = p2 - p1;
    let dist_sq1 = rel1.abs_sq();
    let dist_sq2 = rel2.abs_sq();
    let radius_sq = radius * radius;
    let s = (-rel1).dot(obstacle_vector) / obstacle_vector.abs_sq();
    let dist_sq_line = (-rel1 - obstacle_vector.scale(s)).abs_sq();

    if s < 0.0 && dist_sq1 <= radius_sq {
        return (swap, Branch::CollisionFirst);
    }
    if s > 1.0 && dist_sq2 <= radius_sq {
        return (swap, Branch::CollisionSecond);
    }
    if (0.0..1.0).contains(&s) && dist_sq_line <= radius_sq {
        return (swap, Branch::CollisionSegment);
    }
    let legs = if s < 0.0 && dist_sq_line <= radius_sq {
        Legs::First
    } else if s > 1.0 && dist_sq_line <= radius_sq {
        Legs::Second
    } else {
        Legs::Both
    };
    let single = legs != Legs::Both;
    let (left_rel, right_rel) = leg_vertices(rel1, rel2, legs);
    let (left_leg, right_leg) = (left_leg(left_rel, radius), right_leg(right_rel, radius));
    let left_cutoff = left_rel.scale(inv_tau);
    let right_cutoff = right_rel.scale(inv_tau);
    let cutoff_vec = right_cutoff - left_cutoff;
    let t = if single {
        0.5
    } else {
        (velocity - left_cutoff).dot(cutoff_vec) / cutoff_vec.abs_sq()
    };
    let t_left = (velocity - left_cutoff).dot(left_leg);
    let t_right = (velocity - right_cutoff).dot(right_leg);
    if (t < 0.0 && t_left < 0.0) || (single && t_left < 0.0 && t_right < 0.0) {
        return (swap, Branch::LeftCircle(legs));
    }
    if t > 1.0 && t_right < 0.0 {
        return (swap, Branch::RightCircle(legs));
    }
    // Not `!(0.0..=1.0).contains(&t)`: a NaN `t` takes the distance, as on `T`.
    #[allow(clippy::manual_range_contains)]
    let dist_sq_cutoff = if t < 0.0 || t > 1.0 || single {
        f64::INFINITY
    } else {
        (velocity - (left_cutoff + cutoff_vec.scale(t))).abs_sq()
    };
    let dist_sq_left = if t_left < 0.0 {
        f64::INFINITY
    } else {
        (velocity - (left_cutoff + left_leg.scale(t_left))).abs_sq()
    };
    let dist_sq_right = if t_right < 0.0 {
        f64::INFINITY
    } else {
        (velocity - (right_cutoff + right_leg.scale(t_right))).abs_sq()
    };
    let branch = if dist_sq_cutoff <= dist_sq_left && dist_sq_cutoff <= dist_sq_right {
        Branch::CutoffSegment(legs)
    } else if dist_sq_left <= dist_sq_right {
        Branch::LeftLeg(legs)
    } else {
        Branch::RightLeg(legs)
    };
    (swap, branch)
}

/// The vertices (relative to the agent) of the left and the right leg.
fn leg_vertices<T: Real>(
    rel1: Vector2<T>,
    rel2: Vector2<T>,
    legs: Legs,
) -> (Vector2<T>, Vector2<T>) {
    match legs {
        Legs::First => (rel1, rel1),
        Legs::Second => (rel2, rel2),
        Legs::Both => (rel1, rel2),
    }
}

/// The left leg direction from the vertex `rel`: `(rel·l − rel⊥·r)/‖rel‖²`, `l = √(‖rel‖² − r²)`.
fn left_leg<T: Real>(rel: Vector2<T>, radius: T) -> Vector2<T> {
    let d2 = rel.abs_sq();
    let leg = (d2 - radius * radius).sqrt();
    Vector2::new(rel.x * leg - rel.y * radius, rel.x * radius + rel.y * leg).div_scalar(d2)
}

/// The right leg direction from the vertex `rel` (the mirror image of [`left_leg`]).
fn right_leg<T: Real>(rel: Vector2<T>, radius: T) -> Vector2<T> {
    let d2 = rel.abs_sq();
    let leg = (d2 - radius * radius).sqrt();
    Vector2::new(rel.x * leg + rel.y * radius, -rel.x * radius + rel.y * leg).div_scalar(d2)
}

/// The line of `branch`, evaluated on `T` (the end points already in order).
fn build<T: Real>(
    position: Vector2<T>,
    velocity: Vector2<T>,
    a: [f64; 2],
    b: [f64; 2],
    radius: f64,
    inv_tau: f64,
    branch: Branch,
) -> Line<T> {
    let c = |p: [f64; 2]| Vector2::new(T::from_f64(p[0]), T::from_f64(p[1]));
    let (p1, p2) = (c(a), c(b));
    let rel1 = p1 - position;
    let rel2 = p2 - position;
    // The segment's direction is data: computed on values, it has no derivatives.
    let seg_dir = {
        let ov = Vector2::new(b[0] - a[0], b[1] - a[1]).normalize();
        Vector2::new(T::from_f64(ov.x), T::from_f64(ov.y))
    };
    let r_scaled = T::from_f64(radius) * T::from_f64(inv_tau);
    let inv_tau = T::from_f64(inv_tau);
    // Projection on the cut-off circle of the vertex `rel` (`−rel` where `w` has no direction).
    let circle = |rel: Vector2<T>| {
        let cutoff = rel.scale(inv_tau);
        let w = (velocity - cutoff).normalize();
        let unit_w = if w.is_finite() { w } else { (-rel).normalize() };
        Line::new(
            cutoff + unit_w.scale(r_scaled),
            Vector2::new(unit_w.y, -unit_w.x),
        )
    };
    // The line of direction `direction` through the cut-off point of the vertex `rel`.
    let on = |rel: Vector2<T>, direction: Vector2<T>| {
        Line::new(
            rel.scale(inv_tau) + Vector2::new(-direction.y, direction.x).scale(r_scaled),
            direction,
        )
    };
    match branch {
        Branch::CollisionFirst => {
            Line::new(Vector2::ZERO, Vector2::new(-rel1.y, rel1.x).normalize())
        }
        Branch::CollisionSecond => {
            Line::new(Vector2::ZERO, Vector2::new(-rel2.y, rel2.x).normalize())
        }
        Branch::CollisionSegment => Line::new(Vector2::ZERO, -seg_dir),
        Branch::LeftCircle(legs) => circle(leg_vertices(rel1, rel2, legs).0),
        Branch::RightCircle(legs) => circle(leg_vertices(rel1, rel2, legs).1),
        Branch::CutoffSegment(legs) => on(leg_vertices(rel1, rel2, legs).0, -seg_dir),
        Branch::LeftLeg(legs) => {
            let (left_rel, _) = leg_vertices(rel1, rel2, legs);
            on(left_rel, left_leg(left_rel, T::from_f64(radius)))
        }
        Branch::RightLeg(legs) => {
            let (_, right_rel) = leg_vertices(rel1, rel2, legs);
            on(right_rel, -right_leg(right_rel, T::from_f64(radius)))
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use sicnav_orca::Dual2;

    /// The line with every intermediate evaluated on `T` (the implementation before the
    /// branch was chosen on values), the reference of the tests below.
    #[allow(clippy::too_many_lines)]
    fn full_evaluation<T: Real>(
        position: Vector2<T>,
        velocity: Vector2<T>,
        a: [f64; 2],
        b: [f64; 2],
        radius: f64,
        inv_tau: f64,
    ) -> Line<T> {
        let c = |p: [f64; 2]| Vector2::new(T::from_f64(p[0]), T::from_f64(p[1]));
        let (mut p1, mut p2) = (c(a), c(b));
        if det(p1 - p2, p1 - position) >= T::ZERO {
            std::mem::swap(&mut p1, &mut p2);
        }
        let radius = T::from_f64(radius);
        let inv_tau = T::from_f64(inv_tau);
        let rel1 = p1 - position;
        let rel2 = p2 - position;
        let obstacle_vector = p2 - p1;
        let seg_dir = obstacle_vector.normalize();
        let dist_sq1 = rel1.abs_sq();
        let dist_sq2 = rel2.abs_sq();
        let radius_sq = radius * radius;
        let s = (-rel1).dot(obstacle_vector) / obstacle_vector.abs_sq();
        let dist_sq_line = (-rel1 - obstacle_vector.scale(s)).abs_sq();

        // Collisions: a line through the origin.
        if s < T::ZERO && dist_sq1 <= radius_sq {
            return Line::new(Vector2::ZERO, Vector2::new(-rel1.y, rel1.x).normalize());
        }
        if s > T::ONE && dist_sq2 <= radius_sq {
            return Line::new(Vector2::ZERO, Vector2::new(-rel2.y, rel2.x).normalize());
        }
        if s >= T::ZERO && s < T::ONE && dist_sq_line <= radius_sq {
            return Line::new(Vector2::ZERO, -seg_dir);
        }

        // Legs.
        let left = |rel: Vector2<T>, leg: T, d2: T| {
            Vector2::new(rel.x * leg - rel.y * radius, rel.x * radius + rel.y * leg).div_scalar(d2)
        };
        let right = |rel: Vector2<T>, leg: T, d2: T| {
            Vector2::new(rel.x * leg + rel.y * radius, -rel.x * radius + rel.y * leg).div_scalar(d2)
        };
        let (left_leg, right_leg, left_rel, right_rel, single) =
            if s < T::ZERO && dist_sq_line <= radius_sq {
                let leg = (dist_sq1 - radius_sq).sqrt();
                (
                    left(rel1, leg, dist_sq1),
                    right(rel1, leg, dist_sq1),
                    rel1,
                    rel1,
                    true,
                )
            } else if s > T::ONE && dist_sq_line <= radius_sq {
                let leg = (dist_sq2 - radius_sq).sqrt();
                (
                    left(rel2, leg, dist_sq2),
                    right(rel2, leg, dist_sq2),
                    rel2,
                    rel2,
                    true,
                )
            } else {
                let leg1 = (dist_sq1 - radius_sq).sqrt();
                let leg2 = (dist_sq2 - radius_sq).sqrt();
                (
                    left(rel1, leg1, dist_sq1),
                    right(rel2, leg2, dist_sq2),
                    rel1,
                    rel2,
                    false,
                )
            };

        let left_cutoff = left_rel.scale(inv_tau);
        let right_cutoff = right_rel.scale(inv_tau);
        let cutoff_vec = right_cutoff - left_cutoff;
        let t = if single {
            T::HALF
        } else {
            (velocity - left_cutoff).dot(cutoff_vec) / cutoff_vec.abs_sq()
        };
        let t_left = (velocity - left_cutoff).dot(left_leg);
        let t_right = (velocity - right_cutoff).dot(right_leg);
        let r_scaled = radius * inv_tau;
        let unit_or = |w: Vector2<T>, fallback: Vector2<T>| {
            let u = w.normalize();
            if u.is_finite() {
                u
            } else {
                fallback
            }
        };

        if (t < T::ZERO && t_left < T::ZERO) || (single && t_left < T::ZERO && t_right < T::ZERO) {
            let unit_w = unit_or(velocity - left_cutoff, (-left_rel).normalize());
            return Line::new(
                left_cutoff + unit_w.scale(r_scaled),
                Vector2::new(unit_w.y, -unit_w.x),
            );
        }
        if t > T::ONE && t_right < T::ZERO {
            let unit_w = unit_or(velocity - right_cutoff, (-right_rel).normalize());
            return Line::new(
                right_cutoff + unit_w.scale(r_scaled),
                Vector2::new(unit_w.y, -unit_w.x),
            );
        }
        let dist_sq_cutoff = if t < T::ZERO || t > T::ONE || single {
            T::INFINITY
        } else {
            (velocity - (left_cutoff + cutoff_vec.scale(t))).abs_sq()
        };
        let dist_sq_left = if t_left < T::ZERO {
            T::INFINITY
        } else {
            (velocity - (left_cutoff + left_leg.scale(t_left))).abs_sq()
        };
        let dist_sq_right = if t_right < T::ZERO {
            T::INFINITY
        } else {
            (velocity - (right_cutoff + right_leg.scale(t_right))).abs_sq()
        };
        let on = |cutoff: Vector2<T>, direction: Vector2<T>| {
            Line::new(
                cutoff + Vector2::new(-direction.y, direction.x).scale(r_scaled),
                direction,
            )
        };
        if dist_sq_cutoff <= dist_sq_left && dist_sq_cutoff <= dist_sq_right {
            on(left_cutoff, -seg_dir)
        } else if dist_sq_left <= dist_sq_right {
            on(left_cutoff, left_leg)
        } else {
            on(right_cutoff, -right_leg)
        }
    }
    use sicnav_orca::{obstacle_lines, ObstacleAgent, ObstacleSet};

    fn v(x: f64, y: f64) -> Vector2<f64> {
        Vector2::new(x, y)
    }

    #[test]
    fn standing_still_is_permitted_when_not_colliding() {
        let (a, b) = ([-0.875, -3.0], [-0.875, 3.0]);
        for (px, vx, vy) in [(-0.3, -1.0, 0.5), (0.5, 0.0, 1.0), (-0.5, -2.0, 0.0)] {
            let line = static_segment_line(v(px, 0.2), v(vx, vy), a, b, 0.26, 1.0 / 1.5);
            assert!(line.is_finite());
            assert!(line.violation(v(0.0, 0.0)) <= 1e-12, "{px} {line:?}");
        }
    }

    #[test]
    fn either_end_point_order_gives_the_same_line() {
        let (a, b) = ([0.875, -3.0], [0.875, 3.0]);
        for (px, py) in [(0.3, 0.0), (0.6, 2.9), (0.2, -3.4), (0.7, 0.1)] {
            let l1 = static_segment_line(v(px, py), v(1.0, 0.3), a, b, 0.26, 1.0 / 1.5);
            let l2 = static_segment_line(v(px, py), v(1.0, 0.3), b, a, 0.26, 1.0 / 1.5);
            assert!((l1.point - l2.point).abs() < 1e-12);
            assert!((l1.direction - l2.direction).abs() < 1e-12);
        }
    }

    /// Where RVO2 builds a line for a lone segment, it is the same line (RVO2 treats the
    /// segment as a two-vertex obstacle; its legs may be "foreign", where it builds none).
    #[test]
    fn matches_rvo2_obstacle_line_of_a_single_segment() {
        let (a, b) = ([0.875, -3.0], [0.875, 3.0]);
        let set = ObstacleSet::from_polygons(&[vec![v(a[0], a[1]), v(b[0], b[1])]])
            .expect("obstacle set");
        let mut compared = 0;
        for (px, py, vx, vy) in [
            (0.3, 0.0, 1.0, 0.0),
            (0.4, 1.0, 0.5, 1.0),
            (0.0, -3.5, 1.0, 1.0),
            (-0.2, 3.4, 1.2, -0.8),
            (0.5, 0.5, 0.0, 0.0),
        ] {
            let agent = ObstacleAgent {
                position: v(px, py),
                velocity: v(vx, vy),
                radius: 0.26,
                inv_time_horizon_obst: 1.0 / 1.5,
            };
            let mut neighbors = Vec::new();
            set.neighbors(agent.position, 100.0, &mut neighbors);
            let mut lines = Vec::new();
            obstacle_lines(&agent, &set, &neighbors, &mut lines);
            let ours = static_segment_line(v(px, py), v(vx, vy), a, b, 0.26, 1.0 / 1.5);
            if let Some(l) = lines.first() {
                assert!((l.point - ours.point).abs() < 1e-9, "{l:?} vs {ours:?}");
                assert!((l.direction - ours.direction).abs() < 1e-9);
                compared += 1;
            }
        }
        assert!(compared >= 3);
    }

    /// Equal (bit for bit up to the sign of zero) or both NaN.
    fn same(p: f64, q: f64) -> bool {
        p == q || (p.is_nan() && q.is_nan())
    }

    /// The branch-first evaluation gives the full evaluation's value and jets, bit for bit,
    /// over a grid of positions and velocities around a wall (every branch is visited).
    #[test]
    fn branch_first_evaluation_matches_the_full_one() {
        let walls = [
            ([0.875, -3.0], [0.875, 3.0]),
            ([-0.875, 3.0], [-0.875, -3.0]),
            ([-1.0, 0.4], [1.2, 0.9]),
        ];
        let mut branches = std::collections::BTreeSet::new();
        let mut cases = 0;
        for (a, b) in walls {
            for i in 0..25 {
                for j in 0..21 {
                    for k in 0..12 {
                        let px = -1.2 + 0.1 * i as f64;
                        let py = -4.0 + 0.4 * j as f64;
                        let ang = k as f64 * 0.55;
                        let speed = 0.2 + 0.15 * k as f64;
                        let (vx, vy) = (speed * ang.cos(), speed * ang.sin());
                        let pos = v(px, py);
                        let vel = v(vx, vy);
                        let (_, branch) = classify(pos, vel, a, b, 0.26, 1.0 / 1.5);
                        branches.insert(format!("{branch:?}"));
                        let fast = static_segment_line(pos, vel, a, b, 0.26, 1.0 / 1.5);
                        let full = full_evaluation(pos, vel, a, b, 0.26, 1.0 / 1.5);
                        for (x, y) in [
                            (fast.point.x, full.point.x),
                            (fast.point.y, full.point.y),
                            (fast.direction.x, full.direction.x),
                            (fast.direction.y, full.direction.y),
                        ] {
                            assert!(same(x, y), "{px} {py} {vx} {vy} {branch:?}: {x} vs {y}");
                        }
                        let th = [px, py, vx, vy];
                        let d: [Dual2<4>; 4] = std::array::from_fn(|n| Dual2::variable(th[n], n));
                        let dp = Vector2::new(d[0], d[1]);
                        let dv = Vector2::new(d[2], d[3]);
                        let fast = static_segment_line(dp, dv, a, b, 0.26, 1.0 / 1.5);
                        let full = full_evaluation(dp, dv, a, b, 0.26, 1.0 / 1.5);
                        for (x, y) in [
                            (fast.point.x, full.point.x),
                            (fast.point.y, full.point.y),
                            (fast.direction.x, full.direction.x),
                            (fast.direction.y, full.direction.y),
                        ] {
                            assert!(same(x.re, y.re), "{branch:?}: {} vs {}", x.re, y.re);
                            for n in 0..4 {
                                assert!(
                                    same(x.du[n], y.du[n]),
                                    "{branch:?} du: {:?} vs {:?}",
                                    x.du,
                                    y.du
                                );
                                for m in 0..4 {
                                    assert!(same(x.hess[n][m], y.hess[n][m]), "{branch:?} hess");
                                }
                            }
                        }
                        cases += 1;
                    }
                }
            }
        }
        assert!(cases > 10_000);
        // Every branch is visited (a single-vertex view has no cut-off segment).
        let expected = [
            "CollisionFirst",
            "CollisionSecond",
            "CollisionSegment",
            "CutoffSegment(Both)",
            "LeftCircle(Both)",
            "LeftCircle(First)",
            "LeftCircle(Second)",
            "LeftLeg(Both)",
            "LeftLeg(First)",
            "LeftLeg(Second)",
            "RightCircle(Both)",
            "RightLeg(Both)",
            "RightLeg(First)",
            "RightLeg(Second)",
        ];
        let visited: Vec<&str> = branches.iter().map(String::as_str).collect();
        assert_eq!(visited, expected);
    }
}
