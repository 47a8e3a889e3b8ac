//! The MPC as a sparse NLP ([`sicnav_ipm::Nlp`]).
//!
//! # Variables (stage blocks, `k = 0..N−1`)
//! `[v_k, ω_k | x_{k+1} (8: x, y, sinθ, cosθ, v_prev, ω_prev, v̇, ω̇) | slacks of stage k |
//! humans]`; the slacks are those of the two speed-change rows of stage `k` and of the `H`
//! separation and `W` wall rows at `x_{k+1}`. The initial state `x_0` is data. With the ORCA-KKT
//! human model ([`HumanModel::OrcaKkt`]) each stage block ends with, per human `i`,
//! `[p_{i,k+1} (2), v_i (2), ξ_i, ξ2_i, λ_i (n_λ = H + W + 4)]` (§1.2 "u", §1.4): the lower-level
//! solution `v_i` is the human's velocity state `v_{i,k+1}`. The humans' stage-0 states are
//! data.
//!
//! # Rows
//! Per stage: 8 dynamics equalities `x_{k+1} = f(x_k, u_k)` (§1.3), the speed-change rows on
//! `(v_k, v_prev,k)`, the separation rows `d_j² − ‖p_{k+1} − h_{j,k+1}‖² ≤ s` and the wall rows
//! `ρ² − dist²(p_{k+1}, wall) ≤ s` (§1.7; rows on `x_0` alone are constants and are left out).
//! With constant-velocity humans `h_{j,k+1}` is data; with the ORCA-KKT model it is the
//! variable `p_{j,k+1}`. After the rows of all stages come, for the ORCA-KKT model, the rows of
//! each human's lower-level KKT conditions per stage ([`crate::kkt`]), stage-major, and the
//! complementarity pairs `λ_j ⊥ g_j` ([`Nlp::complementarity_pairs`]); the relaxations
//! `ξ, ξ2` and their multipliers are eliminated ([`MpcProblem::relaxations`]).
//!
//! # Sample-based goals (SICNav-JMID / iMID, §1.8, §4.2)
//! With prediction samples ([`MpcData::samples`]) the goals of stages `k ≥ 1` are variables:
//! after the stage blocks come, per update `m = 1..N−1`, the log-weights `logw_m` and the
//! log-normaliser `L_m` of every sample set (one set of `S` for joint samples, `H` sets for
//! individual ones) and the goals `g_{i,m}` (2 per human)
//! ([`crate::sample_rows::UpdateBlock`]), then the slacks of the "stay near the predictions"
//! rows of every stage and human ([`crate::sample_rows::NearBlock`]). Their rows follow the
//! lower-level rows: the updates (`S` weight rows, one normalisation row and 2 goal rows per
//! human of each set, equalities), then the near rows (inequalities).
//!
//! # Cost (§1.6)
//! `Σ_{k<N} w_s·(½ r_kᵀ Q r_k + ½ r_ω ω_k²) + ½ r_Nᵀ Q_N r_N + Σ w·(½ Z s² + z s)`, with
//! `w_s = Δt` for stage terms when [`MpcConfig::scale_stage_costs_by_dt`] is set (slacks of
//! the terminal rows unscaled), `r = (x − g_x, y − g_y, s, c, v_prev, ω_prev, v̇, ω̇)` and
//! `Q = diag(q_x, q_y, q_θ, q_θ, q_v, 0, q_v̇, q_ω̇)`,
//! `Q_N = diag(75 q_x, 75 q_y, 150 q_θ, 150 q_θ, 187.5 q_v... )` as in the reference.

use std::collections::BTreeMap;

use std::cell::RefCell;

use sicnav_ipm::{ComplementarityPair, ComplementaritySide, Nlp, NlpCallbacks};

use sicnav_weights::{Samples, UpdateConfig, WeightForm};

use crate::config::{HumanModel, MpcConfig};
use crate::human_lines::LineParams;
use crate::kkt::{CachedJets, GroupScratch, GroupShape, KktGroup, KktParams, PA, VA};
use crate::rows::{Row, MAX_LOCAL};
use crate::sample_rows::{NearBlock, SampleBlock, UpdateBlock};

/// Where a local input of a row comes from.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) enum Slot {
    /// A decision variable.
    Var(usize),
    /// A component of the initial state `x_0`.
    Initial(usize),
    /// A constant (an observed human state).
    Value(f64),
}

/// One constraint row: the local function, its inputs, its slack.
#[derive(Debug, Clone)]
pub(crate) struct RowSpec {
    pub(crate) row: Row,
    pub(crate) inputs: Vec<Slot>,
    pub(crate) slack: Option<usize>,
    pub(crate) equality: bool,
}

/// Sizes of the transcription.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Layout {
    /// Stages `N`.
    pub horizon: usize,
    /// Humans `H`.
    pub humans: usize,
    /// Wall segments `W`.
    pub walls: usize,
    /// Whether the humans are modelled by their lower-level ORCA KKT conditions.
    pub lower_level: bool,
    /// Prediction samples `S` of the sample-based goal model (0: fixed CVG goals).
    pub samples: usize,
    /// Individual (iMID) sample sets, one per human, instead of one joint set.
    pub individual: bool,
    /// Whether the "stay near the predictions" rows are present.
    pub near: bool,
}

/// Components of the robot state.
pub(crate) const NX: usize = 8;
const IX: usize = 0;
const IY: usize = 1;
const IS: usize = 2;
const IC: usize = 3;
const IVP: usize = 4;
const IWP: usize = 5;
const IVD: usize = 6;
const IWD: usize = 7;

impl Layout {
    /// The layout of the transcription of `data` under `config`.
    pub fn of(config: &MpcConfig, data: &MpcData) -> Self {
        let humans = data.separation.len();
        let lower_level = config.human_model == HumanModel::OrcaKkt && humans > 0;
        let samples = data.samples.as_ref().filter(|_| lower_level);
        Layout {
            horizon: config.horizon,
            humans,
            walls: data.walls.len(),
            lower_level,
            samples: samples.map_or(0, |s| s.samples.n_samples()),
            individual: samples.is_some_and(|s| s.samples.form() == WeightForm::Individual),
            near: samples.is_some_and(|s| s.near_predictions),
        }
    }
    /// Sample sets: 0 without samples, 1 joint, `H` individual.
    pub fn weight_sets(&self) -> usize {
        match (self.samples, self.individual) {
            (0, _) => 0,
            (_, false) => 1,
            (_, true) => self.humans,
        }
    }
    /// Variables (and rows) of one weight-and-goal update: per set `S` log-weights and the
    /// log-normaliser, then 2 goal components per human (`sets·(S + 1) + 2H`, 0 without
    /// samples).
    pub fn update_vars(&self) -> usize {
        if self.samples == 0 {
            0
        } else {
            self.weight_sets() * (self.samples + 1) + 2 * self.humans
        }
    }
    fn stage_vars(&self) -> usize {
        self.horizon * self.block()
    }
    /// Index of `logw_{m,q}` of sample set `set` (`m = 1..N−1`; `q = 0..S` follows, then the
    /// set's log-normaliser `L_m = LSE(u)`).
    pub fn log_weights(&self, m: usize, set: usize) -> usize {
        self.stage_vars() + (m - 1) * self.update_vars() + set * (self.samples + 1)
    }
    /// Index of the goal `g_{i,m}` (`m = 1..N−1`; 2 components).
    pub fn goal(&self, m: usize, i: usize) -> usize {
        self.stage_vars()
            + (m - 1) * self.update_vars()
            + self.weight_sets() * (self.samples + 1)
            + 2 * i
    }
    /// Index of the slack of the "stay near the predictions" row of human `i` at stage `k`.
    pub fn near_slack(&self, k: usize, i: usize) -> usize {
        self.stage_vars()
            + self.horizon.saturating_sub(1) * self.update_vars()
            + k * self.humans
            + i
    }
    fn near_rows(&self) -> usize {
        if self.near {
            self.horizon * self.humans
        } else {
            0
        }
    }
    pub(crate) fn shape(&self) -> GroupShape {
        GroupShape {
            humans: self.humans,
            walls: self.walls,
        }
    }
    fn robot_block(&self) -> usize {
        2 + NX + 2 + self.humans + self.walls
    }
    /// Variables of one human per stage (0 without the lower level).
    pub fn human_vars(&self) -> usize {
        if self.lower_level {
            self.shape().vars_per_human()
        } else {
            0
        }
    }
    /// Multipliers `n_λ` of one lower-level problem.
    pub fn lambdas(&self) -> usize {
        self.shape().lambdas()
    }
    /// Variables per stage block.
    pub fn block(&self) -> usize {
        self.robot_block() + self.humans * self.human_vars()
    }
    /// Robot rows per stage (the lower-level rows follow those of all stages).
    pub fn rows_per_stage(&self) -> usize {
        NX + 2 + self.humans + self.walls
    }
    /// Lower-level rows of one human at one stage.
    pub fn kkt_rows(&self) -> usize {
        if self.lower_level {
            self.shape().rows()
        } else {
            0
        }
    }
    /// Number of variables.
    pub fn num_vars(&self) -> usize {
        self.stage_vars() + self.horizon.saturating_sub(1) * self.update_vars() + self.near_rows()
    }
    /// Number of rows.
    pub fn num_rows(&self) -> usize {
        self.horizon * (self.rows_per_stage() + self.humans * self.kkt_rows())
            + self.horizon.saturating_sub(1) * self.update_vars()
            + self.near_rows()
    }
    /// Index of the first variable of human `i` at stage `k`: `p_{i,k+1}`, then `v_i`, `λ`
    /// (the relaxations `ξ, ξ2` are functions of `λ`: [`MpcProblem::relaxations`]).
    pub fn human(&self, k: usize, i: usize) -> usize {
        k * self.block() + self.robot_block() + i * self.human_vars()
    }
    /// Index of `λ_j` of human `i` at stage `k`.
    pub fn lambda(&self, k: usize, i: usize, j: usize) -> usize {
        self.human(k, i) + 4 + j
    }
    /// First row of the lower level of human `i` at stage `k`.
    pub fn kkt_row(&self, k: usize, i: usize) -> usize {
        self.horizon * self.rows_per_stage() + (k * self.humans + i) * self.kkt_rows()
    }
    /// Index of `v_k` (`ω_k` follows).
    pub fn control(&self, k: usize) -> usize {
        k * self.block()
    }
    /// Index of the first component of `x_{k+1}`.
    pub fn state_after(&self, k: usize) -> usize {
        k * self.block() + 2
    }
    /// Index of the first slack of stage `k`.
    pub fn slacks(&self, k: usize) -> usize {
        k * self.block() + 2 + NX
    }
}

/// Data of one MPC solve: initial state, goal, predicted human positions, walls.
#[derive(Debug, Clone, PartialEq)]
pub struct MpcData {
    /// Initial robot state `(x, y, sinθ, cosθ, v_prev, ω_prev, v̇, ω̇)`.
    pub initial: [f64; NX],
    /// Goal (m).
    pub goal: [f64; 2],
    /// Predicted human positions `humans[k][j]` at `t + (k+1)Δt`, `k = 0..N−1` (constant
    /// velocity model only).
    pub humans: Vec<Vec<[f64; 2]>>,
    /// Observed human states `(p_x, p_y, v_x, v_y)` (the ORCA-KKT model's stage-0 states).
    pub human_states: Vec<[f64; 4]>,
    /// Human goals `g_i` (CVG: `p + 3 v`, §1.8), fixed over the horizon.
    pub human_goals: Vec<[f64; 2]>,
    /// Separation distance `d_j` of each human (m).
    pub separation: Vec<f64>,
    /// Wall segments `(a, b)` (m).
    pub walls: Vec<([f64; 2], [f64; 2])>,
    /// Prediction samples for the sample-based goals (SICNav-JMID / iMID); `None`: the fixed
    /// goals `human_goals`. With samples, `human_goals` are the stage-0 goals (the unweighted
    /// mean of the first predicted positions, §1.8).
    pub samples: Option<SampleGoals>,
}

/// Prediction samples of the humans with their initial log-weights, and how the MPC updates
/// them (§1.8, §4.2).
#[derive(Debug, Clone, PartialEq)]
pub struct SampleGoals {
    /// `S` samples of the `H` observed humans (same order), step `j` at `t + (j+1)Δt`; at
    /// least `N` steps. Joint (JMID) or individual (iMID) weights.
    pub samples: Samples,
    /// The weight update's constants (κ, floors, stateful).
    pub update: UpdateConfig,
    /// Add the slacked "stay near the predictions" rows (§1.7).
    pub near_predictions: bool,
}

impl SampleGoals {
    /// The unweighted mean of every human's first predicted position (the stage-0 goals, §1.8).
    pub fn initial_goals(&self) -> Vec<[f64; 2]> {
        self.samples.first_step_mean()
    }
}

/// The MPC NLP.
#[derive(Debug, Clone)]
pub struct MpcProblem {
    config: MpcConfig,
    layout: Layout,
    data: MpcData,
    rows: Vec<RowSpec>,
    /// Objective: `(variable, weight, target)` of `½ w (z − t)²` terms.
    quad: Vec<(usize, f64, f64)>,
    /// Objective: `(variable, coefficient)` linear terms.
    lin: Vec<(usize, f64)>,
    jac_rows: Vec<usize>,
    jac_cols: Vec<usize>,
    /// Per row: Jacobian slot of each local input (`usize::MAX` for constants), then the slack's.
    jac_slots: Vec<(Vec<usize>, Option<usize>)>,
    hess_rows: Vec<usize>,
    hess_cols: Vec<usize>,
    /// Per row: `(local i, local j, hessian slot)`.
    hess_slots: Vec<Vec<(usize, usize, usize)>>,
    /// Hessian slot of each objective quadratic term.
    quad_slots: Vec<usize>,
    start: Vec<f64>,
    /// Lower-level KKT blocks, one per human and stage (stage-major), with their local inputs.
    groups: Vec<(KktGroup, Vec<Slot>)>,
    kkt: KktParams,
    /// Per group: Jacobian slots `(local row, local input, slot)`.
    group_jac: Vec<Vec<(usize, usize, usize)>>,
    /// Per group: Hessian slots `(local i, local j, slot)`.
    group_hess: Vec<Vec<(usize, usize, usize)>>,
    /// Sample-model blocks with their local inputs and first row.
    blocks: Vec<(SampleBlock, Vec<Slot>, usize)>,
    /// Per block: Jacobian slots `(local row, local input, slot)`.
    block_jac: Vec<Vec<(usize, usize, usize)>>,
    /// Per block: Hessian slots `(local i, local j, slot)`.
    block_hess: Vec<Vec<(usize, usize, usize)>>,
    scratch: RefCell<GroupScratch>,
    /// Per group: its line jets at the last point evaluated (shared by the Jacobian and the
    /// Hessian at one point; rebuilt with the groups).
    jets: RefCell<Vec<CachedJets>>,
    /// The local inputs of the group or block being evaluated (no allocation per call).
    local_buf: RefCell<Vec<f64>>,
}

impl MpcProblem {
    /// Builds the transcription for `data` (the number of humans and walls fixes the layout).
    ///
    /// # Panics
    /// If `data.samples` (with the ORCA-KKT model and humans present) has fewer than `N`
    /// steps or fewer humans than `data.separation` ([`MpcPlanner`](crate::MpcPlanner)
    /// checks predictor output before it gets here).
    pub fn new(config: &MpcConfig, data: MpcData) -> Self {
        let layout = Layout::of(config, &data);
        let m = &config.orca;
        let kkt = KktParams {
            line: LineParams::new(m, config.dt),
            dt: config.dt,
            sigma: m.ksi_scaling,
            v_max: m.max_speed,
            acc2: (config.dt * m.max_acceleration).powi(2),
        };
        let mut p = MpcProblem {
            config: config.clone(),
            layout,
            data,
            rows: Vec::new(),
            quad: Vec::new(),
            lin: Vec::new(),
            jac_rows: Vec::new(),
            jac_cols: Vec::new(),
            jac_slots: Vec::new(),
            hess_rows: Vec::new(),
            hess_cols: Vec::new(),
            hess_slots: Vec::new(),
            quad_slots: Vec::new(),
            start: vec![0.0; layout.num_vars()],
            groups: Vec::new(),
            kkt,
            group_jac: Vec::new(),
            group_hess: Vec::new(),
            blocks: Vec::new(),
            block_jac: Vec::new(),
            block_hess: Vec::new(),
            scratch: RefCell::new(GroupScratch::default()),
            jets: RefCell::new(Vec::new()),
            local_buf: RefCell::new(Vec::new()),
        };
        p.build_rows();
        p.build_objective();
        p.build_structure();
        p
    }

    /// The layout.
    pub fn layout(&self) -> Layout {
        self.layout
    }

    /// The data.
    pub fn data(&self) -> &MpcData {
        &self.data
    }

    /// Replaces the data with data of the same layout (same numbers of humans, walls and
    /// samples).
    ///
    /// # Panics
    /// If the layout or the weight update's constants differ (the derivative structure
    /// depends on them), or as [`MpcProblem::new`].
    pub fn set_data(&mut self, data: MpcData) {
        assert_eq!(
            Layout::of(&self.config, &data),
            self.layout,
            "layout changed (numbers of humans, walls or samples)"
        );
        let update = |d: &MpcData| d.samples.as_ref().map(|s| s.update);
        assert_eq!(
            update(&data),
            update(&self.data),
            "the weight update's constants changed"
        );
        self.data = data;
        self.build_rows();
        self.build_objective();
    }

    /// The configuration.
    pub fn config(&self) -> &MpcConfig {
        &self.config
    }

    pub(crate) fn kkt_params(&self) -> &KktParams {
        &self.kkt
    }

    /// The lower-level groups with their local inputs.
    pub(crate) fn groups(&self) -> &[(KktGroup, Vec<Slot>)] {
        &self.groups
    }

    /// The sample-model blocks with their local inputs and first row.
    #[cfg(test)]
    pub(crate) fn sample_blocks(&self) -> &[(SampleBlock, Vec<Slot>, usize)] {
        &self.blocks
    }

    /// The current starting point.
    pub fn start(&self) -> &[f64] {
        &self.start
    }

    /// Sets the starting point of the next solve.
    pub fn set_start(&mut self, z: &[f64]) {
        self.start.copy_from_slice(z);
    }

    fn state_slot(&self, k: usize, c: usize) -> Slot {
        if k == 0 {
            Slot::Initial(c)
        } else {
            Slot::Var(self.layout.state_after(k - 1) + c)
        }
    }

    fn build_rows(&mut self) {
        let l = self.layout;
        let dt = self.config.dt;
        let a2 = (self.config.max_acceleration * dt).powi(2);
        let d2 = (self.config.max_deceleration * dt).powi(2);
        let rho2 = self.config.wall_clearance().powi(2);
        let mut rows = Vec::with_capacity(l.num_rows());
        for k in 0..l.horizon {
            let x = |c| self.state_slot(k, c);
            let x1 = |c| Slot::Var(l.state_after(k) + c);
            let v = Slot::Var(l.control(k));
            let w = Slot::Var(l.control(k) + 1);
            let eq = |row, inputs: Vec<Slot>| RowSpec {
                row,
                inputs,
                slack: None,
                equality: true,
            };
            rows.push(eq(Row::X { dt }, vec![x(IX), x(IS), x(IC), v, w, x1(IX)]));
            rows.push(eq(Row::Y { dt }, vec![x(IY), x(IS), x(IC), v, w, x1(IY)]));
            rows.push(eq(Row::Sin { dt }, vec![x(IS), x(IC), w, x1(IS)]));
            rows.push(eq(Row::Cos { dt }, vec![x(IS), x(IC), w, x1(IC)]));
            rows.push(eq(Row::Copy, vec![v, x1(IVP)]));
            rows.push(eq(Row::Copy, vec![w, x1(IWP)]));
            rows.push(eq(Row::Rate { dt }, vec![v, x(IVP), x1(IVD)]));
            rows.push(eq(Row::Rate { dt }, vec![w, x(IWP), x1(IWD)]));
            let s0 = l.slacks(k);
            let soft = |row, inputs: Vec<Slot>, s| RowSpec {
                row,
                inputs,
                slack: Some(s),
                equality: false,
            };
            rows.push(soft(Row::SpeedChange { a2 }, vec![v, x(IVP)], s0));
            rows.push(soft(Row::SpeedStep { a2, d2 }, vec![v, x(IVP)], s0 + 1));
            for j in 0..l.humans {
                let d = self.data.separation[j];
                if l.lower_level {
                    let h = l.human(k, j);
                    rows.push(soft(
                        Row::SeparationVar { d2: d * d },
                        vec![x1(IX), x1(IY), Slot::Var(h), Slot::Var(h + 1)],
                        s0 + 2 + j,
                    ));
                } else {
                    let center = self.data.humans[k][j];
                    rows.push(soft(
                        Row::Separation { center, d2: d * d },
                        vec![x1(IX), x1(IY)],
                        s0 + 2 + j,
                    ));
                }
            }
            for (i, &(a, b)) in self.data.walls.iter().enumerate() {
                rows.push(soft(
                    Row::Wall { a, b, rho2 },
                    vec![x1(IX), x1(IY)],
                    s0 + 2 + l.humans + i,
                ));
            }
        }
        debug_assert!(rows.iter().all(|r| r.inputs.len() == r.row.arity()));
        self.rows = rows;
        self.build_groups();
    }

    /// The lower-level blocks (§1.4): human `i` at stage `k` reads the stage-`k` states of
    /// all humans (observations at `k = 0`) and of the robot.
    fn build_groups(&mut self) {
        let l = self.layout;
        self.groups.clear();
        if !l.lower_level {
            return;
        }
        let shape = l.shape();
        let human_state = |k: usize, h: usize, c: usize| -> Slot {
            if k == 0 {
                Slot::Value(self.data.human_states[h][c])
            } else {
                // p at offset 0..2, v at 2..4 of the previous stage's human block.
                Slot::Var(l.human(k - 1, h) + c)
            }
        };
        let mut groups = Vec::with_capacity(l.horizon * l.humans);
        for k in 0..l.horizon {
            for i in 0..l.humans {
                let group = KktGroup::new(l.humans, &self.data.walls);
                let mut inputs = vec![Slot::Value(0.0); shape.len()];
                for c in 0..2 {
                    inputs[shape.goal() + c] = if k > 0 && l.samples > 0 {
                        Slot::Var(l.goal(k, i) + c)
                    } else {
                        Slot::Value(self.data.human_goals[i][c])
                    };
                }
                for c in 0..4 {
                    inputs[PA + c] = human_state(k, i, c);
                }
                for (s, h) in (0..l.humans).filter(|&h| h != i).enumerate() {
                    for c in 0..4 {
                        inputs[shape.other(s) + c] = human_state(k, h, c);
                    }
                }
                for (c, comp) in [IX, IY, IS, IC, IVP].into_iter().enumerate() {
                    inputs[shape.robot() + c] = self.state_slot(k, comp);
                }
                let base = l.human(k, i);
                for c in 0..2 + shape.lambdas() {
                    inputs[shape.v() + c] = Slot::Var(base + 2 + c);
                }
                inputs[shape.p_next()] = Slot::Var(base);
                inputs[shape.p_next() + 1] = Slot::Var(base + 1);
                debug_assert_eq!(VA, 2);
                groups.push((group, inputs));
            }
        }
        self.jets = RefCell::new(vec![CachedJets::default(); groups.len()]);
        self.groups = groups;
        self.build_sample_blocks();
    }

    /// The humans of sample set `set`.
    fn set_humans(&self, set: usize) -> Vec<usize> {
        if self.layout.individual {
            vec![set]
        } else {
            (0..self.layout.humans).collect()
        }
    }

    /// The weight-and-goal updates and the near rows (§1.8, §1.7), rows after the groups.
    fn build_sample_blocks(&mut self) {
        let l = self.layout;
        self.blocks.clear();
        let Some(sg) = self.data.samples.as_ref().filter(|_| l.samples > 0) else {
            return;
        };
        let mut row = self.rows.len() + self.groups.len() * l.kkt_rows();
        let mut blocks = Vec::new();
        for m in 1..l.horizon {
            for set in 0..l.weight_sets() {
                let humans = self.set_humans(set);
                let b = UpdateBlock::new(&sg.samples, &humans, m - 1, sg.update);
                let mut inputs = vec![Slot::Value(0.0); b.len()];
                let prior = &sg.samples.log_weights_raw()[set * l.samples..(set + 1) * l.samples];
                for q in 0..l.samples {
                    inputs[b.prev(q)] = if m == 1 {
                        Slot::Value(prior[q])
                    } else {
                        Slot::Var(l.log_weights(m - 1, set) + q)
                    };
                    inputs[b.new_weight(q)] = Slot::Var(l.log_weights(m, set) + q);
                }
                inputs[b.normaliser()] = Slot::Var(l.log_weights(m, set) + l.samples);
                for (j, &h) in humans.iter().enumerate() {
                    for c in 0..2 {
                        inputs[b.position(j, c)] = Slot::Var(l.human(m - 1, h) + c);
                        inputs[b.goal(j, c)] = Slot::Var(l.goal(m, h) + c);
                    }
                }
                let rows = b.rows();
                blocks.push((SampleBlock::Update(b), inputs, row));
                row += rows;
            }
        }
        if l.near {
            for k in 0..l.horizon {
                for i in 0..l.humans {
                    let b = NearBlock::new(&sg.samples, i, k);
                    let h = l.human(k, i);
                    let inputs = vec![
                        Slot::Var(h),
                        Slot::Var(h + 1),
                        Slot::Var(l.near_slack(k, i)),
                    ];
                    blocks.push((SampleBlock::Near(b), inputs, row));
                    row += 1;
                }
            }
        }
        self.blocks = blocks;
    }

    /// Fills `logw_m` and `g_m` of update `m` from the humans' positions already in `z`
    /// (the warm start; the rows of the update then hold exactly).
    pub(crate) fn fill_update(&self, m: usize, z: &mut [f64]) {
        for (block, inputs, _) in &self.blocks {
            let SampleBlock::Update(b) = block else {
                continue;
            };
            if b.slice + 1 != m {
                continue;
            }
            let zl = self.group_local(inputs, z);
            let (logw, goals, lse) = b.apply(&zl);
            if let Slot::Var(j) = inputs[b.normaliser()] {
                z[j] = lse;
            }
            for (s, w) in logw.into_iter().enumerate() {
                if let Slot::Var(j) = inputs[b.new_weight(s)] {
                    z[j] = w;
                }
            }
            for (j, g) in goals.into_iter().enumerate() {
                for (c, gc) in g.into_iter().enumerate() {
                    if let Slot::Var(v) = inputs[b.goal(j, c)] {
                        z[v] = gc;
                    }
                }
            }
        }
    }

    /// Sets the near rows' slacks to their violations (plus a margin), as for the other rows.
    pub(crate) fn fill_near_slacks(&self, z: &mut [f64]) {
        for (block, inputs, _) in &self.blocks {
            if let SampleBlock::Near(b) = block {
                if let Slot::Var(s) = inputs[2] {
                    z[s] = 0.0;
                    let zl = self.group_local(inputs, z);
                    z[s] = b.eval(&zl).0.max(0.0) + 1e-3;
                }
            }
        }
    }

    pub(crate) fn group_local(&self, inputs: &[Slot], z: &[f64]) -> Vec<f64> {
        let mut out = Vec::with_capacity(inputs.len());
        self.fill_group_local(inputs, z, &mut out);
        out
    }

    /// [`MpcProblem::group_local`] into `out` (cleared first).
    fn fill_group_local(&self, inputs: &[Slot], z: &[f64], out: &mut Vec<f64>) {
        out.clear();
        out.extend(inputs.iter().map(|s| match *s {
            Slot::Var(j) => z[j],
            Slot::Initial(c) => self.data.initial[c],
            Slot::Value(v) => v,
        }));
    }

    fn build_objective(&mut self) {
        let l = self.layout;
        let c = &self.config;
        let w = &c.weights;
        let ws = if c.scale_stage_costs_by_dt { c.dt } else { 1.0 };
        let g = self.data.goal;
        let stage_q = [
            w.position,
            w.position,
            w.heading,
            w.heading,
            w.speed,
            0.0,
            w.acceleration,
            w.angular_acceleration,
        ];
        let t = w.terminal;
        let th = w.terminal * w.terminal_heading;
        let term_q = [
            t * w.position,
            t * w.position,
            th * w.heading,
            th * w.heading,
            t * w.speed,
            0.0,
            w.acceleration,
            w.angular_acceleration,
        ];
        let target = [g[0], g[1], 0.0, 0.0, 0.0, 0.0, 0.0, 0.0];
        let mut quad = Vec::new();
        let mut lin = Vec::new();
        for k in 0..l.horizon {
            quad.push((l.control(k) + 1, ws * w.turn_rate, 0.0));
            let terminal = k + 1 == l.horizon;
            let qk = if terminal { term_q } else { stage_q };
            let scale = if terminal { 1.0 } else { ws };
            for comp in 0..NX {
                if qk[comp] != 0.0 {
                    quad.push((l.state_after(k) + comp, scale * qk[comp], target[comp]));
                }
            }
            // Slacks: speed-change rows belong to stage k (scaled); rows at x_{k+1} are terminal
            // rows when k + 1 = N (unscaled).
            let s0 = l.slacks(k);
            for i in 0..2 + l.humans + l.walls {
                let sc = if i < 2 || !terminal { ws } else { 1.0 };
                quad.push((s0 + i, sc * c.slack_quadratic, 0.0));
                lin.push((s0 + i, sc * c.slack_linear));
            }
        }
        if l.near {
            for k in 0..l.horizon {
                for i in 0..l.humans {
                    quad.push((l.near_slack(k, i), ws * c.slack_quadratic, 0.0));
                    lin.push((l.near_slack(k, i), ws * c.slack_linear));
                }
            }
        }
        self.quad = quad;
        self.lin = lin;
    }

    fn build_structure(&mut self) {
        let mut jr = Vec::new();
        let mut jc = Vec::new();
        let mut jac_slots = Vec::new();
        let mut hess: BTreeMap<(usize, usize), usize> = BTreeMap::new();
        let mut pending: Vec<Vec<(usize, usize, (usize, usize))>> = Vec::new();
        for (r, spec) in self.rows.iter().enumerate() {
            let mut slots = Vec::with_capacity(spec.inputs.len());
            for s in &spec.inputs {
                match *s {
                    Slot::Var(j) => {
                        slots.push(jr.len());
                        jr.push(r);
                        jc.push(j);
                    }
                    Slot::Initial(_) | Slot::Value(_) => slots.push(usize::MAX),
                }
            }
            let slack = spec.slack.map(|s| {
                jr.push(r);
                jc.push(s);
                jr.len() - 1
            });
            jac_slots.push((slots, slack));
            let mut hs = Vec::new();
            for &(i, j) in spec.row.hessian_pattern() {
                if let (Slot::Var(a), Slot::Var(b)) = (spec.inputs[i], spec.inputs[j]) {
                    let key = (a.max(b), a.min(b));
                    hess.entry(key).or_insert(0);
                    hs.push((i, j, key));
                }
            }
            pending.push(hs);
        }
        let mut group_jac = Vec::with_capacity(self.groups.len());
        let mut group_pending = Vec::with_capacity(self.groups.len());
        for (g, (group, inputs)) in self.groups.iter().enumerate() {
            let first = self
                .layout
                .kkt_row(g / self.layout.humans, g % self.layout.humans);
            let (js, hs) = dense_block_structure(
                first,
                inputs,
                group.supports(),
                group.hessian_pattern(),
                (&mut jr, &mut jc),
                &mut hess,
            );
            group_jac.push(js);
            group_pending.push(hs);
        }
        let mut block_jac = Vec::with_capacity(self.blocks.len());
        let mut block_pending = Vec::with_capacity(self.blocks.len());
        for (block, inputs, first) in &self.blocks {
            let (js, hs) = dense_block_structure(
                *first,
                inputs,
                block.supports(),
                block.hessian_pattern(),
                (&mut jr, &mut jc),
                &mut hess,
            );
            block_jac.push(js);
            block_pending.push(hs);
        }
        for &(v, _, _) in &self.quad {
            hess.entry((v, v)).or_insert(0);
        }
        for (slot, value) in hess.values_mut().enumerate() {
            *value = slot;
        }
        self.hess_rows = hess.keys().map(|k| k.0).collect();
        self.hess_cols = hess.keys().map(|k| k.1).collect();
        self.hess_slots = pending
            .into_iter()
            .map(|hs| {
                hs.into_iter()
                    .map(|(i, j, key)| (i, j, hess[&key]))
                    .collect()
            })
            .collect();
        self.quad_slots = self.quad.iter().map(|&(v, _, _)| hess[&(v, v)]).collect();
        let resolve = |pending: Vec<PendingHessian>| -> Vec<Vec<(usize, usize, usize)>> {
            pending
                .into_iter()
                .map(|hs| {
                    hs.into_iter()
                        .map(|(i, j, key)| (i, j, hess[&key]))
                        .collect()
                })
                .collect()
        };
        self.group_hess = resolve(group_pending);
        self.block_hess = resolve(block_pending);
        self.block_jac = block_jac;
        self.group_jac = group_jac;
        self.jac_rows = jr;
        self.jac_cols = jc;
        self.jac_slots = jac_slots;
    }

    fn local(&self, spec: &RowSpec, z: &[f64]) -> [f64; MAX_LOCAL] {
        let mut out = [0.0; MAX_LOCAL];
        for (o, s) in out.iter_mut().zip(&spec.inputs) {
            *o = match *s {
                Slot::Var(j) => z[j],
                Slot::Initial(c) => self.data.initial[c],
                Slot::Value(v) => v,
            };
        }
        out
    }

    /// Largest violation of the rows at `z` (equalities: `|h|`; inequalities: `max(h − s, 0)`)
    /// and of the variable bounds.
    pub fn max_violation(&self, z: &[f64]) -> f64 {
        let mut c = vec![0.0; self.num_cons()];
        self.constraints(z, &mut c);
        self.violation_at(z, &c)
    }

    /// [`MpcProblem::max_violation`] and [`MpcProblem::complementarity_products`] at `z`
    /// from one evaluation of the rows (the acceptance test's two measures).
    pub fn violation_and_complementarity(&self, z: &[f64]) -> (f64, f64) {
        let mut c = vec![0.0; self.num_cons()];
        self.constraints(z, &mut c);
        let pairs = self.complementarity_pairs();
        (self.violation_at(z, &c), products_at(z, &c, &pairs))
    }

    /// The largest violation at `z` whose row values are `c`.
    fn violation_at(&self, z: &[f64], c: &[f64]) -> f64 {
        let (mut cl, mut cu) = (vec![0.0; c.len()], vec![0.0; c.len()]);
        self.constraint_bounds(&mut cl, &mut cu);
        let mut worst = 0.0f64;
        for r in 0..c.len() {
            worst = worst.max(cl[r] - c[r]).max(c[r] - cu[r]);
        }
        let (mut lo, mut hi) = (vec![0.0; z.len()], vec![0.0; z.len()]);
        self.variable_bounds(&mut lo, &mut hi);
        for j in 0..z.len() {
            worst = worst.max(lo[j] - z[j]).max(z[j] - hi[j]);
        }
        worst
    }

    /// The lower-level relaxations `(ξ, ξ2)` of human `i` at stage `k` in the solution `z`
    /// (spec §1.4). The transcription eliminates them (the `kkt` module's docs):
    /// `σξ = Σ_{agent j} λ_j / 200` and `σξ2 = λ_acc / 100`, with `σ` the
    /// `orca_ksi_scaling`. `None` without the lower level or for `k`, `i` out of range.
    pub fn relaxations(&self, z: &[f64], k: usize, i: usize) -> Option<(f64, f64)> {
        let l = self.layout;
        if !l.lower_level || k >= l.horizon || i >= l.humans || z.len() != l.num_vars() {
            return None;
        }
        let first = l.lambda(k, i, 0);
        Some(crate::kkt::relaxations(
            l.shape(),
            &z[first..first + l.lambdas()],
            self.kkt.sigma,
        ))
    }

    /// Largest `|a·b|` over the complementarity pairs at `z` (0 without the lower level):
    /// `λ_j·(−g_j)`.
    pub fn complementarity_products(&self, z: &[f64]) -> f64 {
        let pairs = self.complementarity_pairs();
        if pairs.is_empty() {
            return 0.0;
        }
        let mut c = vec![0.0; self.num_cons()];
        self.constraints(z, &mut c);
        products_at(z, &c, &pairs)
    }

    /// Row values without slacks: `h_r(z)` (for the debug verification of solutions).
    pub fn row_values_without_slacks(&self, z: &[f64]) -> Vec<f64> {
        self.rows
            .iter()
            .map(|spec| {
                spec.row
                    .eval(&self.local(spec, z)[..spec.inputs.len()])
                    .value
            })
            .collect()
    }
}

/// The largest `|a·b|` of the complementarity `pairs` at `z` whose row values are `c` (0
/// without pairs).
fn products_at(z: &[f64], c: &[f64], pairs: &[ComplementarityPair]) -> f64 {
    let side = |s: ComplementaritySide| match s {
        ComplementaritySide::Variable(j) => z[j],
        ComplementaritySide::Constraint(i) => -c[i],
    };
    pairs
        .iter()
        .map(|p| (side(p.a) * side(p.b)).abs())
        .fold(0.0, f64::max)
}

/// Hessian entries of one block before slot numbering: `(local i, local j, (row, col))`.
type PendingHessian = Vec<(usize, usize, (usize, usize))>;

/// Jacobian and Hessian structure of a dense block of rows starting at row `first`: appends
/// the Jacobian entries of its variable inputs to `(rows, cols)` and returns their
/// `(local row, local input, slot)`; registers its Hessian entries in `hess` and returns them
/// by position (numbered once every block is known).
fn dense_block_structure(
    first: usize,
    inputs: &[Slot],
    supports: Vec<Vec<usize>>,
    pattern: Vec<(usize, usize)>,
    (rows, cols): (&mut Vec<usize>, &mut Vec<usize>),
    hess: &mut BTreeMap<(usize, usize), usize>,
) -> (Vec<(usize, usize, usize)>, PendingHessian) {
    let mut js = Vec::new();
    for (r, support) in supports.into_iter().enumerate() {
        for c in support {
            if let Slot::Var(j) = inputs[c] {
                js.push((r, c, rows.len()));
                rows.push(first + r);
                cols.push(j);
            }
        }
    }
    let mut hs = Vec::new();
    for (i, j) in pattern {
        if let (Slot::Var(a), Slot::Var(b)) = (inputs[i], inputs[j]) {
            let key = (a.max(b), a.min(b));
            hess.entry(key).or_insert(0);
            hs.push((i, j, key));
        }
    }
    (js, hs)
}

impl NlpCallbacks for MpcProblem {
    fn num_vars(&self) -> usize {
        self.layout.num_vars()
    }
    fn num_cons(&self) -> usize {
        self.layout.num_rows()
    }
    fn objective(&self, z: &[f64]) -> f64 {
        let q: f64 = self
            .quad
            .iter()
            .map(|&(v, w, t)| 0.5 * w * (z[v] - t).powi(2))
            .sum();
        let l: f64 = self.lin.iter().map(|&(v, c)| c * z[v]).sum();
        q + l
    }
    fn gradient(&self, z: &[f64], g: &mut [f64]) {
        g.iter_mut().for_each(|v| *v = 0.0);
        for &(v, w, t) in &self.quad {
            g[v] += w * (z[v] - t);
        }
        for &(v, c) in &self.lin {
            g[v] += c;
        }
    }
    fn constraints(&self, z: &[f64], c: &mut [f64]) {
        let mut zl = self.local_buf.borrow_mut();
        for (r, spec) in self.rows.iter().enumerate() {
            let loc = self.local(spec, z);
            let e = spec.row.eval(&loc[..spec.inputs.len()]);
            c[r] = e.value - spec.slack.map_or(0.0, |s| z[s]);
        }
        let nr = self.layout.kkt_rows();
        let first = self.rows.len();
        for (g, (group, inputs)) in self.groups.iter().enumerate() {
            self.fill_group_local(inputs, z, &mut zl);
            let at = first + g * nr;
            group.values(&zl, &self.kkt, &mut c[at..at + nr]);
        }
        for (block, inputs, first) in &self.blocks {
            self.fill_group_local(inputs, z, &mut zl);
            block.values(&zl, &mut c[*first..*first + block.rows()]);
        }
    }
    fn jacobian_structure(&self) -> (Vec<usize>, Vec<usize>) {
        (self.jac_rows.clone(), self.jac_cols.clone())
    }
    fn jacobian_values(&self, z: &[f64], vals: &mut [f64]) {
        let mut zl = self.local_buf.borrow_mut();
        for (spec, (slots, slack)) in self.rows.iter().zip(&self.jac_slots) {
            let loc = self.local(spec, z);
            let e = spec.row.eval(&loc[..spec.inputs.len()]);
            for (i, &slot) in slots.iter().enumerate() {
                if slot != usize::MAX {
                    vals[slot] = e.grad[i];
                }
            }
            if let Some(s) = slack {
                vals[*s] = -1.0;
            }
        }
        let mut scratch = self.scratch.borrow_mut();
        let mut jets = self.jets.borrow_mut();
        for (((group, inputs), slots), cached) in
            self.groups.iter().zip(&self.group_jac).zip(jets.iter_mut())
        {
            self.fill_group_local(inputs, z, &mut zl);
            cached.refresh(group, &zl, &self.kkt);
            group.jacobian_with(&zl, &self.kkt, &cached.jets, &mut scratch);
            let len = group.shape.len();
            for &(r, c, slot) in slots {
                vals[slot] = scratch.jac[r * len + c];
            }
        }
        for ((block, inputs, _), slots) in self.blocks.iter().zip(&self.block_jac) {
            self.fill_group_local(inputs, z, &mut zl);
            block.jacobian(&zl, &mut scratch.jac);
            let len = block.len();
            for &(r, c, slot) in slots {
                vals[slot] = scratch.jac[r * len + c];
            }
        }
    }
    fn hessian_structure(&self) -> (Vec<usize>, Vec<usize>) {
        (self.hess_rows.clone(), self.hess_cols.clone())
    }
    fn hessian_values(&self, z: &[f64], sigma: f64, lambda: &[f64], vals: &mut [f64]) {
        let mut zl = self.local_buf.borrow_mut();
        vals.iter_mut().for_each(|v| *v = 0.0);
        for (k, &(_, w, _)) in self.quad.iter().enumerate() {
            vals[self.quad_slots[k]] += sigma * w;
        }
        for (r, (spec, hs)) in self.rows.iter().zip(&self.hess_slots).enumerate() {
            if hs.is_empty() || lambda[r] == 0.0 {
                continue;
            }
            let loc = self.local(spec, z);
            let e = spec.row.eval(&loc[..spec.inputs.len()]);
            for &(i, j, slot) in hs {
                vals[slot] += lambda[r] * e.hess[i][j];
            }
        }
        let nr = self.layout.kkt_rows();
        let first = self.rows.len();
        let mut scratch = self.scratch.borrow_mut();
        let mut jets = self.jets.borrow_mut();
        for (g, (((group, inputs), slots), cached)) in self
            .groups
            .iter()
            .zip(&self.group_hess)
            .zip(jets.iter_mut())
            .enumerate()
        {
            let mu = &lambda[first + g * nr..first + (g + 1) * nr];
            if mu.iter().all(|&m| m == 0.0) {
                continue;
            }
            self.fill_group_local(inputs, z, &mut zl);
            cached.refresh(group, &zl, &self.kkt);
            group.hessian_with(&zl, &self.kkt, mu, &cached.jets, &mut scratch);
            let len = group.shape.len();
            for &(i, j, slot) in slots {
                vals[slot] += scratch.hess[i * len + j];
            }
        }
        for ((block, inputs, first), slots) in self.blocks.iter().zip(&self.block_hess) {
            let mu = &lambda[*first..*first + block.rows()];
            if mu.iter().all(|&m| m == 0.0) {
                continue;
            }
            self.fill_group_local(inputs, z, &mut zl);
            block.hessian(&zl, mu, &mut scratch.hess);
            let len = block.len();
            for &(i, j, slot) in slots {
                vals[slot] += scratch.hess[i * len + j];
            }
        }
    }
}

impl Nlp for MpcProblem {
    fn variable_bounds(&self, lower: &mut [f64], upper: &mut [f64]) {
        lower.iter_mut().for_each(|v| *v = f64::NEG_INFINITY);
        upper.iter_mut().for_each(|v| *v = f64::INFINITY);
        let l = self.layout;
        for k in 0..l.horizon {
            let u = l.control(k);
            lower[u] = self.config.v_bounds[0];
            upper[u] = self.config.v_bounds[1];
            lower[u + 1] = self.config.omega_bounds[0];
            upper[u + 1] = self.config.omega_bounds[1];
            for i in 0..2 + l.humans + l.walls {
                lower[l.slacks(k) + i] = 0.0;
            }
            if l.lower_level {
                for i in 0..l.humans {
                    let h = l.human(k, i);
                    // λ ≥ 0.
                    for v in &mut lower[h + 4..h + 4 + l.lambdas()] {
                        *v = 0.0;
                    }
                    if l.near {
                        lower[l.near_slack(k, i)] = 0.0;
                    }
                }
            }
        }
    }
    fn constraint_bounds(&self, lower: &mut [f64], upper: &mut [f64]) {
        for (r, spec) in self.rows.iter().enumerate() {
            lower[r] = if spec.equality {
                0.0
            } else {
                f64::NEG_INFINITY
            };
            upper[r] = 0.0;
        }
        let l = self.layout;
        let shape = l.shape();
        for g in 0..self.groups.len() {
            let first = self.rows.len() + g * l.kkt_rows();
            for r in 0..l.kkt_rows() {
                let equality = r < shape.primal_row(0);
                lower[first + r] = if equality { 0.0 } else { f64::NEG_INFINITY };
                upper[first + r] = 0.0;
            }
        }
        for (block, _, first) in &self.blocks {
            let equality = matches!(block, SampleBlock::Update(_));
            for r in *first..*first + block.rows() {
                lower[r] = if equality { 0.0 } else { f64::NEG_INFINITY };
                upper[r] = 0.0;
            }
        }
    }
    fn complementarity_pairs(&self) -> Vec<ComplementarityPair> {
        let l = self.layout;
        if !l.lower_level {
            return Vec::new();
        }
        let shape = l.shape();
        let mut pairs = Vec::with_capacity(l.horizon * l.humans * shape.lambdas());
        for k in 0..l.horizon {
            for i in 0..l.humans {
                let first = l.kkt_row(k, i);
                for j in 0..shape.lambdas() {
                    pairs.push(ComplementarityPair {
                        a: ComplementaritySide::Variable(l.lambda(k, i, j)),
                        b: ComplementaritySide::Constraint(first + shape.primal_row(j)),
                    });
                }
            }
        }
        pairs
    }
    fn initial_point(&self, x: &mut [f64]) {
        x.copy_from_slice(&self.start);
    }
}
