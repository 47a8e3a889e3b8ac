//! The agent–agent ORCA half-plane (van den Berg et al. 2011, RVO2 `computeNewVelocity`).

use crate::{det, CollisionBranch, Line, OrcaOptions, Real, Vector2};

/// Which piece of the velocity-obstacle boundary an agent line was built from.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum AgentLineKind {
    /// Projection on the cut-off circle (centre `p/τ`, radius `R/τ`).
    CutoffCircle,
    /// Projection on the left leg of the truncated cone.
    LeftLeg,
    /// Projection on the right leg of the truncated cone.
    RightLeg,
    /// The agents already overlap; the collision branch was used.
    Collision,
}

/// Inputs of one agent line, relative to agent A.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct AgentPair<T> {
    /// `p = p_B − p_A` (m).
    pub relative_position: Vector2<T>,
    /// `v = v_A − v_B` (m/s).
    pub relative_velocity: Vector2<T>,
    /// A's own current velocity `v_A` (m/s), through which the line passes (plus ½u).
    pub velocity: Vector2<T>,
    /// `R = r_A + r_B` (m).
    pub combined_radius: T,
}

/// Builds A's ORCA half-plane induced by B.
///
/// With `w = v − p/τ`:
/// * not colliding (`|p|² > R²`): project on the cut-off circle if `w·p < 0` and
///   `(w·p)² > R²|w|²`, giving `d = (ŵ_y, −ŵ_x)`, `u = (R/τ − |w|)ŵ`; otherwise on the left leg
///   (if `det(p, w) > 0`) or the right leg, `u = (v·d)d − v`;
/// * colliding: the cut-off circle of one time step (see [`CollisionBranch`]).
///
/// The line is `{point: v_A + ½u, direction: d}` (reciprocal half responsibility).
///
/// `inv_time_horizon = 1/τ` and `inv_time_step = 1/Δt` are passed precomputed, as in RVO2.
/// Where RVO2 would produce NaN (`w = 0` in a cut-off branch, i.e. coincident agents with equal
/// velocities), this port uses `ŵ = −p̂`, or `ŵ = (1, 0)` when `p = 0`: a documented difference.
#[inline]
pub fn agent_line<T: Real>(
    pair: &AgentPair<T>,
    inv_time_horizon: T,
    time_step: T,
    inv_time_step: T,
    options: &OrcaOptions<T>,
) -> (Line<T>, AgentLineKind) {
    let rel_pos = pair.relative_position;
    let rel_vel = pair.relative_velocity;
    let combined_radius = pair.combined_radius;
    let combined_radius_sq = combined_radius * combined_radius;
    // The branch tests read only values: on dual numbers they are made on the real parts,
    // so that the derivatives are carried only through the chosen formula (the values, and
    // for `f64` the operations, are those of testing on `T`).
    let value = |v: Vector2<T>| Vector2::new(v.x.to_f64(), v.y.to_f64());
    let (p_v, v_v) = (value(rel_pos), value(rel_vel));
    let r_sq_v = combined_radius.to_f64() * combined_radius.to_f64();

    let (direction, u, kind) = if p_v.abs_sq() > r_sq_v {
        // No collision: w is the vector from the cut-off centre to the relative velocity.
        let w_v = v_v - p_v.scale(inv_time_horizon.to_f64());
        let dot_product1 = w_v.dot(p_v);
        if dot_product1 < 0.0 && dot_product1 * dot_product1 > r_sq_v * w_v.abs_sq() {
            // Project on the cut-off circle.
            let w = rel_vel - rel_pos.scale(inv_time_horizon);
            let w_length = w.abs_sq().sqrt();
            let unit_w = w.div_scalar(w_length);
            let unit_w = if unit_w.is_finite() {
                unit_w
            } else {
                fallback_unit(rel_pos)
            };
            let direction = Vector2::new(unit_w.y, -unit_w.x);
            let u = unit_w.scale(combined_radius * inv_time_horizon - w_length);
            (direction, u, AgentLineKind::CutoffCircle)
        } else {
            // Project on the legs.
            let dist_sq = rel_pos.abs_sq();
            let leg = (dist_sq - combined_radius_sq).sqrt();
            let (direction, kind) = if det(p_v, w_v) > 0.0 {
                (
                    Vector2::new(
                        rel_pos.x * leg - rel_pos.y * combined_radius,
                        rel_pos.x * combined_radius + rel_pos.y * leg,
                    )
                    .div_scalar(dist_sq),
                    AgentLineKind::LeftLeg,
                )
            } else {
                (
                    (-Vector2::new(
                        rel_pos.x * leg + rel_pos.y * combined_radius,
                        -rel_pos.x * combined_radius + rel_pos.y * leg,
                    ))
                    .div_scalar(dist_sq),
                    AgentLineKind::RightLeg,
                )
            };
            let dot_product2 = rel_vel.dot(direction);
            let u = direction.scale(dot_product2) - rel_vel;
            (direction, u, kind)
        }
    } else {
        match options.collision_branch {
            CollisionBranch::Rvo2 => {
                // Project on the cut-off circle of time `time_step`.
                let w = rel_vel - rel_pos.scale(inv_time_step);
                let w_length = w.abs();
                let unit_w = w.div_scalar(w_length);
                let unit_w = if unit_w.is_finite() {
                    unit_w
                } else {
                    fallback_unit(rel_pos)
                };
                let direction = Vector2::new(unit_w.y, -unit_w.x);
                let u = unit_w.scale(combined_radius * inv_time_step - w_length);
                (direction, u, AgentLineKind::Collision)
            }
            CollisionBranch::ProtrusionSquared => {
                let dist = rel_pos.abs_sq().sqrt();
                let n_hat = (-rel_pos).div_scalar(dist);
                let n_hat = if n_hat.is_finite() {
                    n_hat
                } else {
                    -Vector2::new(T::ONE, T::ZERO)
                };
                let protrusion = combined_radius - dist;
                let cutoff = n_hat.scale(protrusion * protrusion / time_step);
                let direction = Vector2::new(n_hat.y, -n_hat.x);
                let u = cutoff + direction.scale((rel_vel - cutoff).dot(direction)) - rel_vel;
                (direction, u, AgentLineKind::Collision)
            }
        }
    };

    let mut line = Line::new(pair.velocity + u.scale(T::HALF), direction);
    if let Some(rho) = options.line_invalidation_radius {
        invalidate_if_outside(&mut line, rho);
    }
    (line, kind)
}

/// The authors' line invalidation (sicnav-controller spec §1.5): a line that misses the disc of
/// radius `rho` is moved to `−1.15·ρ·n`, where it cannot constrain any velocity of the disc.
#[inline]
pub fn invalidate_if_outside<T: Real>(line: &mut Line<T>, rho: T) {
    let dot = line.direction.dot(line.point);
    if dot * dot + rho * rho - line.point.abs_sq() < T::ZERO {
        line.point = line.normal().scale(-(T::from_f64(1.15) * rho));
    }
}

/// Unit vector used where RVO2 would divide by a zero `|w|`: away from the neighbour.
#[inline]
fn fallback_unit<T: Real>(rel_pos: Vector2<T>) -> Vector2<T> {
    let n = (-rel_pos).normalize();
    if n.is_finite() {
        n
    } else {
        Vector2::new(T::ONE, T::ZERO)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn pair(p: (f64, f64), v: (f64, f64), r: f64) -> AgentPair<f64> {
        AgentPair {
            relative_position: Vector2::new(p.0, p.1),
            relative_velocity: Vector2::new(v.0, v.1),
            velocity: Vector2::new(v.0, v.1),
            combined_radius: r,
        }
    }

    #[test]
    fn head_on_forbids_current_velocity_and_permits_stopping_short() {
        // B 4 m ahead, closing at 2 m/s, tau 2: current relative velocity is inside the VO.
        let (line, _) = agent_line(
            &pair((4.0, 0.0), (2.0, 0.0), 1.0),
            0.5,
            0.25,
            4.0,
            &OrcaOptions::default(),
        );
        assert!(line.violation(Vector2::new(2.0, 0.0)) > 0.0);
        assert!(line.violation(Vector2::new(0.0, 0.0)) <= 0.0);
    }

    #[test]
    fn coincident_agents_give_finite_line() {
        let (line, kind) = agent_line(
            &pair((0.0, 0.0), (0.0, 0.0), 1.0),
            0.5,
            0.25,
            4.0,
            &OrcaOptions::default(),
        );
        assert_eq!(kind, AgentLineKind::Collision);
        assert!(line.is_finite());
        let opts = OrcaOptions::<f64>::sicnav_reference();
        let (line, _) = agent_line(&pair((0.0, 0.0), (0.0, 0.0), 1.0), 0.5, 0.25, 4.0, &opts);
        assert!(line.is_finite());
    }

    #[test]
    fn invalidation_moves_far_lines_out_of_the_disc() {
        let mut line = Line::new(Vector2::new(0.0, 30.0), Vector2::new(1.0, 0.0));
        invalidate_if_outside(&mut line, 20.0);
        // Permits all of the 20 m/s disc.
        assert!(line.violation(Vector2::new(0.0, -20.0)) <= 0.0);
        let mut near = Line::new(Vector2::new(0.0, 3.0), Vector2::new(1.0, 0.0));
        invalidate_if_outside(&mut near, 20.0);
        assert_eq!(near.point, Vector2::new(0.0, 3.0));
    }

    /// [`agent_line`] before the branch tests were moved to values: every intermediate on
    /// `T`. The reference of the test below.
    fn full_evaluation<T: Real>(
        pair: &AgentPair<T>,
        inv_time_horizon: T,
        time_step: T,
        inv_time_step: T,
        options: &OrcaOptions<T>,
    ) -> (Line<T>, AgentLineKind) {
        let rel_pos = pair.relative_position;
        let rel_vel = pair.relative_velocity;
        let combined_radius = pair.combined_radius;
        let dist_sq = rel_pos.abs_sq();
        let combined_radius_sq = combined_radius * combined_radius;

        let (direction, u, kind) = if dist_sq > combined_radius_sq {
            // No collision: w is the vector from the cut-off centre to the relative velocity.
            let w = rel_vel - rel_pos.scale(inv_time_horizon);
            let w_length_sq = w.abs_sq();
            let dot_product1 = w.dot(rel_pos);
            if dot_product1 < T::ZERO
                && dot_product1 * dot_product1 > combined_radius_sq * w_length_sq
            {
                // Project on the cut-off circle.
                let w_length = w_length_sq.sqrt();
                let unit_w = w.div_scalar(w_length);
                let unit_w = if unit_w.is_finite() {
                    unit_w
                } else {
                    fallback_unit(rel_pos)
                };
                let direction = Vector2::new(unit_w.y, -unit_w.x);
                let u = unit_w.scale(combined_radius * inv_time_horizon - w_length);
                (direction, u, AgentLineKind::CutoffCircle)
            } else {
                // Project on the legs.
                let leg = (dist_sq - combined_radius_sq).sqrt();
                let (direction, kind) = if det(rel_pos, w) > T::ZERO {
                    (
                        Vector2::new(
                            rel_pos.x * leg - rel_pos.y * combined_radius,
                            rel_pos.x * combined_radius + rel_pos.y * leg,
                        )
                        .div_scalar(dist_sq),
                        AgentLineKind::LeftLeg,
                    )
                } else {
                    (
                        (-Vector2::new(
                            rel_pos.x * leg + rel_pos.y * combined_radius,
                            -rel_pos.x * combined_radius + rel_pos.y * leg,
                        ))
                        .div_scalar(dist_sq),
                        AgentLineKind::RightLeg,
                    )
                };
                let dot_product2 = rel_vel.dot(direction);
                let u = direction.scale(dot_product2) - rel_vel;
                (direction, u, kind)
            }
        } else {
            match options.collision_branch {
                CollisionBranch::Rvo2 => {
                    // Project on the cut-off circle of time `time_step`.
                    let w = rel_vel - rel_pos.scale(inv_time_step);
                    let w_length = w.abs();
                    let unit_w = w.div_scalar(w_length);
                    let unit_w = if unit_w.is_finite() {
                        unit_w
                    } else {
                        fallback_unit(rel_pos)
                    };
                    let direction = Vector2::new(unit_w.y, -unit_w.x);
                    let u = unit_w.scale(combined_radius * inv_time_step - w_length);
                    (direction, u, AgentLineKind::Collision)
                }
                CollisionBranch::ProtrusionSquared => {
                    let dist = dist_sq.sqrt();
                    let n_hat = (-rel_pos).div_scalar(dist);
                    let n_hat = if n_hat.is_finite() {
                        n_hat
                    } else {
                        -Vector2::new(T::ONE, T::ZERO)
                    };
                    let protrusion = combined_radius - dist;
                    let cutoff = n_hat.scale(protrusion * protrusion / time_step);
                    let direction = Vector2::new(n_hat.y, -n_hat.x);
                    let u = cutoff + direction.scale((rel_vel - cutoff).dot(direction)) - rel_vel;
                    (direction, u, AgentLineKind::Collision)
                }
            }
        };

        let mut line = Line::new(pair.velocity + u.scale(T::HALF), direction);
        if let Some(rho) = options.line_invalidation_radius {
            invalidate_if_outside(&mut line, rho);
        }
        (line, kind)
    }

    /// Equal (up to the sign of zero) or both NaN.
    fn same(p: f64, q: f64) -> bool {
        p == q || (p.is_nan() && q.is_nan())
    }

    /// Testing the branches on values gives the same line, kind and (on [`crate::Dual2`])
    /// derivatives, bit for bit, as testing them on `T`, in every branch and both collision
    /// treatments.
    #[test]
    fn branch_tests_on_values_match_the_full_evaluation() {
        use crate::Dual2;
        let mut kinds = std::collections::BTreeSet::new();
        let mut seed = 5u64;
        let mut rnd = || {
            seed = seed
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            (seed >> 11) as f64 / (1u64 << 53) as f64 - 0.5
        };
        let options = [
            OrcaOptions::<f64>::default(),
            OrcaOptions::<f64>::sicnav_reference(),
        ];
        for case in 0..4000 {
            let scale = if case % 4 == 0 { 0.6 } else { 4.0 };
            let th: [f64; 6] = [
                scale * rnd(),
                scale * rnd(),
                3.0 * rnd(),
                3.0 * rnd(),
                2.0 * rnd(),
                2.0 * rnd(),
            ];
            let radius = 0.52;
            let opt = &options[case % 2];
            let f = AgentPair {
                relative_position: Vector2::new(th[0], th[1]),
                relative_velocity: Vector2::new(th[2], th[3]),
                velocity: Vector2::new(th[4], th[5]),
                combined_radius: radius,
            };
            let (fast, kind) = agent_line(&f, 0.4, 0.25, 4.0, opt);
            let (full, full_kind) = full_evaluation(&f, 0.4, 0.25, 4.0, opt);
            assert_eq!(kind, full_kind);
            assert_eq!(fast, full);
            kinds.insert(format!("{kind:?}"));
            let d: [Dual2<6>; 6] = std::array::from_fn(|i| Dual2::variable(th[i], i));
            let dual_opt = if case % 2 == 0 {
                OrcaOptions::<Dual2<6>>::default()
            } else {
                OrcaOptions::<Dual2<6>>::sicnav_reference()
            };
            let pair = AgentPair {
                relative_position: Vector2::new(d[0], d[1]),
                relative_velocity: Vector2::new(d[2], d[3]),
                velocity: Vector2::new(d[4], d[5]),
                combined_radius: Dual2::constant(radius),
            };
            let c = Dual2::constant;
            let (fast, kind) = agent_line(&pair, c(0.4), c(0.25), c(4.0), &dual_opt);
            let (full, full_kind) = full_evaluation(&pair, c(0.4), c(0.25), c(4.0), &dual_opt);
            assert_eq!(kind, full_kind);
            for (x, y) in [
                (fast.point.x, full.point.x),
                (fast.point.y, full.point.y),
                (fast.direction.x, full.direction.x),
                (fast.direction.y, full.direction.y),
            ] {
                assert!(same(x.re, y.re), "{kind:?}: {} vs {}", x.re, y.re);
                for i in 0..6 {
                    assert!(same(x.du[i], y.du[i]), "{kind:?}: {:?} vs {:?}", x.du, y.du);
                    for j in 0..6 {
                        assert!(same(x.hess[i][j], y.hess[i][j]), "{kind:?}: Hessian");
                    }
                }
            }
        }
        let visited: Vec<&str> = kinds.iter().map(String::as_str).collect();
        assert_eq!(
            visited,
            ["Collision", "CutoffCircle", "LeftLeg", "RightLeg"]
        );
    }
}
