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
    let dist_sq = rel_pos.abs_sq();
    let combined_radius_sq = combined_radius * combined_radius;

    let (direction, u, kind) = if dist_sq > combined_radius_sq {
        // No collision: w is the vector from the cut-off centre to the relative velocity.
        let w = rel_vel - rel_pos.scale(inv_time_horizon);
        let w_length_sq = w.abs_sq();
        let dot_product1 = w.dot(rel_pos);
        if dot_product1 < T::ZERO && dot_product1 * dot_product1 > combined_radius_sq * w_length_sq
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
}
