//! The problem as the algorithm sees it: scaled, bounds relaxed, fixed variables and free
//! rows marked, evaluations counted and timed, non-finite values detected.

use std::time::{Duration, Instant};

use super::kkt::KktPattern;
use super::nlp::Nlp;
use super::settings::Settings;

/// How an index of `x` or a row of `c` enters the barrier problem.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum Kind {
    /// Finite lower bound only.
    Lower,
    /// Finite upper bound only.
    Upper,
    /// Both bounds finite (and different).
    Both,
    /// No finite bound (variables: free; rows: no constraint at all).
    Free,
    /// Lower = upper (variables: fixed; rows: equality).
    Fixed,
}

impl Kind {
    fn of(lower: f64, upper: f64) -> Kind {
        match (lower.is_finite(), upper.is_finite()) {
            _ if lower == upper => Kind::Fixed,
            (true, true) => Kind::Both,
            (true, false) => Kind::Lower,
            (false, true) => Kind::Upper,
            (false, false) => Kind::Free,
        }
    }
    pub(crate) fn has_lower(self) -> bool {
        matches!(self, Kind::Lower | Kind::Both)
    }
    pub(crate) fn has_upper(self) -> bool {
        matches!(self, Kind::Upper | Kind::Both)
    }
}

/// Evaluation counters and timers.
#[derive(Debug, Clone, Copy, Default)]
pub(crate) struct EvalStats {
    pub(crate) objective_evals: usize,
    pub(crate) function_time: Duration,
    pub(crate) hessian_time: Duration,
}

/// The scaled problem.
pub(crate) struct ProblemData<'a> {
    pub(crate) nlp: &'a dyn Nlp,
    pub(crate) n: usize,
    pub(crate) m: usize,
    /// The Jacobian and Hessian structure (that of the KKT backend, validated).
    pub(crate) jac_rows: &'a [usize],
    pub(crate) jac_cols: &'a [usize],
    pub(crate) hess_rows: &'a [usize],
    /// Objective factor: scaling times −1 for a maximisation.
    pub(crate) obj_scale: f64,
    /// Row factors.
    pub(crate) con_scale: Vec<f64>,
    /// Relaxed variable bounds.
    pub(crate) xl: Vec<f64>,
    pub(crate) xu: Vec<f64>,
    /// Relaxed, scaled row bounds.
    pub(crate) cl: Vec<f64>,
    pub(crate) cu: Vec<f64>,
    /// `cl[i] / con_scale[i]` and `cu[i] / con_scale[i]` (the unscaled relaxed bounds, as the
    /// unscaled violation divides them), kept up to date by [`ProblemData::set_scaling`].
    pub(crate) cl_unscaled: Vec<f64>,
    pub(crate) cu_unscaled: Vec<f64>,
    pub(crate) xkind: Vec<Kind>,
    pub(crate) ckind: Vec<Kind>,
    /// Unrelaxed, unscaled bounds (for the reported violation).
    pub(crate) xl0: Vec<f64>,
    pub(crate) xu0: Vec<f64>,
    pub(crate) cl0: Vec<f64>,
    pub(crate) cu0: Vec<f64>,
    /// Hessian / Jacobian entries that touch a fixed variable or a free row (zeroed).
    pub(crate) hess_inactive: Vec<bool>,
    pub(crate) jac_inactive: Vec<bool>,
    pub(crate) stats: EvalStats,
    scratch_lambda: Vec<f64>,
}

/// A problem whose bounds contradict each other.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct BoundError {
    pub(crate) what: &'static str,
    pub(crate) index: usize,
    pub(crate) lower: f64,
    pub(crate) upper: f64,
}

impl<'a> ProblemData<'a> {
    /// Reads bounds and the (validated) pattern of `nlp` (scaling is set later with
    /// [`ProblemData::set_scaling`]).
    pub(crate) fn new(
        nlp: &'a dyn Nlp,
        pattern: &'a KktPattern,
        settings: &Settings,
    ) -> Result<Self, BoundError> {
        let (n, m) = (nlp.num_vars(), nlp.num_cons());
        let (mut xl, mut xu) = (vec![f64::NEG_INFINITY; n], vec![f64::INFINITY; n]);
        let (mut cl, mut cu) = (vec![f64::NEG_INFINITY; m], vec![f64::INFINITY; m]);
        nlp.variable_bounds(&mut xl, &mut xu);
        nlp.constraint_bounds(&mut cl, &mut cu);
        let check = |what, l: &[f64], u: &[f64]| {
            for i in 0..l.len() {
                if l[i].is_nan()
                    || u[i].is_nan()
                    || l[i] > u[i]
                    || l[i] == f64::INFINITY
                    || u[i] == f64::NEG_INFINITY
                {
                    return Err(BoundError {
                        what,
                        index: i,
                        lower: l[i],
                        upper: u[i],
                    });
                }
            }
            Ok(())
        };
        check("variable", &xl, &xu)?;
        check("constraint", &cl, &cu)?;
        let xkind: Vec<Kind> = xl.iter().zip(&xu).map(|(&l, &u)| Kind::of(l, u)).collect();
        let ckind: Vec<Kind> = cl.iter().zip(&cu).map(|(&l, &u)| Kind::of(l, u)).collect();
        let hess_inactive = pattern
            .hess_rows
            .iter()
            .zip(&pattern.hess_cols)
            .map(|(&r, &c)| xkind[r] == Kind::Fixed || xkind[c] == Kind::Fixed)
            .collect();
        let jac_inactive = pattern
            .jac_rows
            .iter()
            .zip(&pattern.jac_cols)
            .map(|(&r, &c)| ckind[r] == Kind::Free || xkind[c] == Kind::Fixed)
            .collect();
        let relax = |v: f64, dir: f64| {
            if v.is_finite() {
                v + dir * settings.bound_relax_factor * v.abs().max(1.0)
            } else {
                v
            }
        };
        let (xl0, xu0, cl0, cu0) = (xl.clone(), xu.clone(), cl.clone(), cu.clone());
        for j in 0..n {
            if xkind[j] != Kind::Fixed {
                xl[j] = relax(xl[j], -1.0);
                xu[j] = relax(xu[j], 1.0);
            }
        }
        for i in 0..m {
            if ckind[i] != Kind::Fixed {
                cl[i] = relax(cl[i], -1.0);
                cu[i] = relax(cu[i], 1.0);
            }
        }
        Ok(ProblemData {
            nlp,
            n,
            m,
            jac_rows: &pattern.jac_rows,
            jac_cols: &pattern.jac_cols,
            hess_rows: &pattern.hess_rows,
            obj_scale: if nlp.maximize() { -1.0 } else { 1.0 },
            con_scale: vec![1.0; m],
            xl,
            xu,
            // x / 1 is x exactly: the unscaled bounds before any scaling.
            cl_unscaled: cl.clone(),
            cu_unscaled: cu.clone(),
            cl,
            cu,
            xkind,
            ckind,
            xl0,
            xu0,
            cl0,
            cu0,
            hess_inactive,
            jac_inactive,
            stats: EvalStats::default(),
            scratch_lambda: vec![0.0; m],
        })
    }

    /// Gradient-based scaling at `x` (IPOPT's `gradient-based`): factors
    /// `min(1, g_max / ‖∇f‖∞)` and `min(1, g_max / ‖∇c_i‖∞)`.
    pub(crate) fn set_scaling(&mut self, x: &[f64], g_max: f64) {
        if g_max <= 0.0 {
            return;
        }
        let mut g = vec![0.0; self.n];
        self.nlp.gradient(x, &mut g);
        let gn = g.iter().fold(0.0f64, |a, v| a.max(v.abs()));
        if gn.is_finite() && gn > g_max {
            self.obj_scale *= g_max / gn;
        }
        let mut jv = vec![0.0; self.jac_rows.len()];
        self.nlp.jacobian_values(x, &mut jv);
        let mut rowmax = vec![0.0f64; self.m];
        for (k, &r) in self.jac_rows.iter().enumerate() {
            rowmax[r] = rowmax[r].max(jv[k].abs());
        }
        for i in 0..self.m {
            if rowmax[i].is_finite() && rowmax[i] > g_max {
                let s = g_max / rowmax[i];
                self.con_scale[i] = s;
                self.cl[i] *= s;
                self.cu[i] *= s;
            }
        }
        self.unscale_bounds();
    }

    /// Recomputes [`ProblemData::cl_unscaled`] and [`ProblemData::cu_unscaled`].
    fn unscale_bounds(&mut self) {
        for (i, &scale) in self.con_scale.iter().enumerate() {
            self.cl_unscaled[i] = self.cl[i] / scale;
            self.cu_unscaled[i] = self.cu[i] / scale;
        }
    }

    /// Scaled objective, `None` if not finite.
    pub(crate) fn objective(&mut self, x: &[f64]) -> Option<f64> {
        let t = Instant::now();
        let f = self.nlp.objective(x) * self.obj_scale;
        self.stats.objective_evals += 1;
        self.stats.function_time += t.elapsed();
        f.is_finite().then_some(f)
    }

    /// Scaled gradient; `false` if not finite.
    pub(crate) fn gradient(&mut self, x: &[f64], g: &mut [f64]) -> bool {
        let t = Instant::now();
        self.nlp.gradient(x, g);
        g.iter_mut().for_each(|v| *v *= self.obj_scale);
        for j in 0..self.n {
            if self.xkind[j] == Kind::Fixed {
                g[j] = 0.0;
            }
        }
        self.stats.function_time += t.elapsed();
        g.iter().all(|v| v.is_finite())
    }

    /// Scaled constraints; `false` if not finite (free rows are set to 0).
    pub(crate) fn constraints(&mut self, x: &[f64], c: &mut [f64]) -> bool {
        let t = Instant::now();
        self.nlp.constraints(x, c);
        for i in 0..self.m {
            c[i] = if self.ckind[i] == Kind::Free {
                0.0
            } else {
                c[i] * self.con_scale[i]
            };
        }
        self.stats.function_time += t.elapsed();
        c.iter().all(|v| v.is_finite())
    }

    /// Scaled Jacobian values (entries of fixed variables and free rows zeroed).
    pub(crate) fn jacobian(&mut self, x: &[f64], vals: &mut [f64]) -> bool {
        let t = Instant::now();
        self.nlp.jacobian_values(x, vals);
        for (k, v) in vals.iter_mut().enumerate() {
            *v = if self.jac_inactive[k] {
                0.0
            } else {
                *v * self.con_scale[self.jac_rows[k]]
            };
        }
        self.stats.function_time += t.elapsed();
        vals.iter().all(|v| v.is_finite())
    }

    /// Hessian of the scaled Lagrangian `obj_scale·f + Σ y_i s_i c_i`.
    pub(crate) fn hessian(
        &mut self,
        x: &[f64],
        obj_factor: f64,
        y: &[f64],
        vals: &mut [f64],
    ) -> bool {
        let t = Instant::now();
        for i in 0..self.m {
            self.scratch_lambda[i] = if self.ckind[i] == Kind::Free {
                0.0
            } else {
                y[i] * self.con_scale[i]
            };
        }
        self.nlp
            .hessian_values(x, obj_factor * self.obj_scale, &self.scratch_lambda, vals);
        for (k, v) in vals.iter_mut().enumerate() {
            if self.hess_inactive[k] {
                *v = 0.0;
            }
        }
        self.stats.hessian_time += t.elapsed();
        vals.iter().all(|v| v.is_finite())
    }

    /// `out += J x` for Jacobian values `jac`.
    pub(crate) fn jac_mul_add(&self, jac: &[f64], x: &[f64], out: &mut [f64]) {
        for (k, (&r, &c)) in self.jac_rows.iter().zip(self.jac_cols).enumerate() {
            out[r] += jac[k] * x[c];
        }
    }

    /// `out += Jᵀ y`.
    pub(crate) fn jac_t_mul_add(&self, jac: &[f64], y: &[f64], out: &mut [f64]) {
        for (k, (&r, &c)) in self.jac_rows.iter().zip(self.jac_cols).enumerate() {
            out[c] += jac[k] * y[r];
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::ampl::parse_model;
    use crate::check::NlpCallbacks;
    use crate::NlProblem;

    /// After the gradient-based scaling, the unscaled bounds are bitwise the quotients the
    /// unscaled violation used to compute (`cl / con_scale`, `cu / con_scale`), on a problem
    /// with one scaled row (gradient 1000 > 100, bounds that `(b·s)/s` moves by an ulp) and
    /// one unscaled one.
    #[test]
    fn unscaled_bounds_are_the_quotients_of_the_scaled_ones() {
        let f = parse_model(
            "var x := 1; var y := 1;
             minimize f: x^2 + y^2;
             s.t. steep: 1.7 <= 1000 * x + 700 * y <= 123.456;
             s.t. flat: 0.1 <= x - y <= 0.7;",
            None,
        )
        .unwrap();
        let p = NlProblem::new(&f).unwrap();
        let (jac_rows, jac_cols) = p.jacobian_structure();
        let (hess_rows, hess_cols) = p.hessian_structure();
        let pattern = KktPattern {
            n: p.num_vars(),
            m: p.num_cons(),
            hess_rows,
            hess_cols,
            jac_rows,
            jac_cols,
        };
        let settings = Settings::default();
        let mut data = ProblemData::new(&p, &pattern, &settings).unwrap();
        let (cl_before, cu_before) = (data.cl.clone(), data.cu.clone());
        data.set_scaling(&[1.0, 1.0], 100.0);
        assert!(
            data.con_scale.iter().any(|&s| s < 1.0),
            "{:?}",
            data.con_scale
        );
        assert!(
            data.con_scale.iter().any(|&s| s == 1.0),
            "{:?}",
            data.con_scale
        );
        for (i, &scale) in data.con_scale.iter().enumerate() {
            let (l, u) = (data.cl[i] / scale, data.cu[i] / scale);
            assert_eq!(data.cl_unscaled[i].to_bits(), l.to_bits(), "row {i}");
            assert_eq!(data.cu_unscaled[i].to_bits(), u.to_bits(), "row {i}");
        }
        // Scaling and unscaling moved these bounds by an ulp: the unscaled bounds are not
        // simply the bounds before scaling.
        assert_ne!(data.cl_unscaled[0].to_bits(), cl_before[0].to_bits());
        assert_ne!(data.cu_unscaled[0].to_bits(), cu_before[0].to_bits());
    }
}
