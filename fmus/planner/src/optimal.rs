//! Optimal planner: a receding-horizon convex QP on a prior bathymetric map (docs/planner.md,
//! "Optimal planner"). Pure Rust, no FFI; solved by clarabel (interior point).
//!
//! Model: piecewise-constant jerk `j_k` on a grid of step `h`, states `(z, v, a)` integrated
//! exactly. Objective: `λ · h Σ (f ∗ j)_k²` (jerk low-passed by a windowed-sinc FIR `f` at the
//! reduction's cut-off, i.e. eq 8's in-band path noise) `+ ε h Σ j_k²` (regularisation)
//! `+ mean(z_floor_k − z_k)` (eq 5's signal: mean altitude above the lowest allowed altitude).
//! Constraints: initial state, dynamics, `z_k ≤ z_floor_k`, `|v_k| ≤ v_max`, `|a_k| ≤ a_max`,
//! `|j_k| ≤ j_max`.

use crate::smooth::Kinematics;
use clarabel::algebra::CscMatrix;
use clarabel::solver::{
    DefaultSettingsBuilder, DefaultSolver, IPSolver, SolverStatus, SupportedConeT,
};
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};
use thiserror::Error;

/// Errors reading a prior map.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum MapError {
    /// The file cannot be read.
    #[error("prior map `{path}`: {message}")]
    Io { path: PathBuf, message: String },
    /// A line of the file is malformed.
    #[error("prior map `{path}` line {line}: {message}")]
    Line {
        path: PathBuf,
        line: u64,
        message: String,
    },
    /// The map as a whole is unusable.
    #[error("prior map `{path}`: {message}")]
    Invalid { path: PathBuf, message: String },
}

/// A prior bathymetric profile: depth (m, positive down) at strictly increasing x (m).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PriorMap {
    xs: Vec<f64>,
    depths: Vec<f64>,
}

impl PriorMap {
    /// A map from nodes; `path` only names the source in errors.
    pub fn new(xs: Vec<f64>, depths: Vec<f64>, path: &Path) -> Result<Self, MapError> {
        let invalid = |message: String| MapError::Invalid {
            path: path.to_path_buf(),
            message,
        };
        if xs.len() < 2 || xs.len() != depths.len() {
            return Err(invalid(format!(
                "needs at least 2 rows of (x, depth), got {}",
                xs.len().min(depths.len())
            )));
        }
        if let Some(i) = (1..xs.len()).find(|&i| xs[i] <= xs[i - 1]) {
            return Err(invalid(format!(
                "x must increase strictly (row {}: {} after {})",
                i + 1,
                xs[i],
                xs[i - 1]
            )));
        }
        Ok(PriorMap { xs, depths })
    }

    /// A map from nodes given as numbers (the FMI 3.0 arrays): every value finite, as the
    /// CSV reader requires of its rows, then the rules of [`PriorMap::new`].
    pub fn from_nodes(xs: &[f64], depths: &[f64], path: &Path) -> Result<Self, MapError> {
        let bad = xs.iter().chain(depths).position(|v| !v.is_finite());
        if let Some(i) = bad {
            let (col, row) = if i < xs.len() {
                ("x", i)
            } else {
                ("depth", i - xs.len())
            };
            return Err(MapError::Invalid {
                path: path.to_path_buf(),
                message: format!("non-finite {col} at node {row}"),
            });
        }
        Self::new(xs.to_vec(), depths.to_vec(), path)
    }

    /// Read a CSV of `x, depth` rows (m): optional header line, `#` comments and blank lines
    /// skipped; anything else that is not two finite numbers is an error naming the line.
    pub fn from_csv_path(path: &Path) -> Result<Self, MapError> {
        let text = std::fs::read_to_string(path).map_err(|e| MapError::Io {
            path: path.to_path_buf(),
            message: e.to_string(),
        })?;
        Self::from_csv_str(&text, path)
    }

    /// Parse CSV text (see [`PriorMap::from_csv_path`]).
    pub fn from_csv_str(text: &str, path: &Path) -> Result<Self, MapError> {
        let (xs, depths) =
            drape_world::seafloor::parse_x_depth_csv(text).map_err(|(line, message)| {
                MapError::Line {
                    path: path.to_path_buf(),
                    line,
                    message,
                }
            })?;
        Self::new(xs, depths, path)
    }

    /// Depth at `x` by linear interpolation; the end value outside the map (the measured-
    /// altitude safety layer still guards there).
    pub fn depth_at(&self, x: f64) -> f64 {
        let n = self.xs.len();
        if x <= self.xs[0] {
            return self.depths[0];
        }
        if x >= self.xs[n - 1] {
            return self.depths[n - 1];
        }
        let i = self.xs.partition_point(|&v| v <= x).clamp(1, n - 1);
        let (x0, x1) = (self.xs[i - 1], self.xs[i]);
        let (d0, d1) = (self.depths[i - 1], self.depths[i]);
        d0 + (d1 - d0) * (x - x0) / (x1 - x0)
    }

    /// Shallowest depth of the map (constant depth's prior rule).
    pub fn shallowest(&self) -> f64 {
        self.depths.iter().copied().fold(f64::INFINITY, f64::min)
    }
}

/// Everything one QP needs (all SI).
#[derive(Debug, Clone, PartialEq)]
pub struct QpProblem {
    /// Grid step h, s.
    pub h: f64,
    /// Initial state (position, velocity, acceleration) at the plan start.
    pub start: Kinematics,
    /// Deepest allowed depth at samples 1..=N (length N = number of jerk intervals), m.
    pub z_floor: Vec<f64>,
    /// λ: weight of the in-band jerk energy, s⁵/m.
    pub lambda: f64,
    /// ε: weight of the full-band jerk energy (regularisation), s⁵/m.
    pub epsilon: f64,
    /// FIR taps applied to the jerk sequence (pass band of the reduction).
    pub fir: Vec<f64>,
    pub v_max: f64,
    pub a_max: f64,
    pub j_max: f64,
}

/// Why a QP gave no plan.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum QpError {
    /// The constraints cannot all hold (e.g. the map rises faster than the vehicle can climb).
    #[error("infeasible horizon ({0})")]
    Infeasible(String),
    /// The solver could not finish.
    #[error("solver failed ({0})")]
    Solver(String),
}

/// A solved plan: jerks on the grid from `t0`, states re-integrated exactly from `start`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Plan {
    pub t0: f64,
    pub h: f64,
    /// (z, v, a) at samples 0..=N.
    pub states: Vec<[f64; 3]>,
    /// Jerk on each interval, m/s³.
    pub jerks: Vec<f64>,
}

fn integrate(s: [f64; 3], j: f64, tau: f64) -> [f64; 3] {
    let [z, v, a] = s;
    [
        z + v * tau + a * tau * tau / 2.0 + j * tau.powi(3) / 6.0,
        v + a * tau + j * tau * tau / 2.0,
        a + j * tau,
    ]
}

impl Plan {
    /// Re-integrate the states from `start` with `jerks` (exact for piecewise-constant jerk),
    /// so the plan is C2 inside and starts exactly at `start`.
    pub fn from_jerks(t0: f64, h: f64, start: Kinematics, jerks: Vec<f64>) -> Plan {
        let mut states = Vec::with_capacity(jerks.len() + 1);
        let mut s = [start.z, start.v, start.a];
        states.push(s);
        for &j in &jerks {
            s = integrate(s, j, h);
            states.push(s);
        }
        Plan {
            t0,
            h,
            states,
            jerks,
        }
    }

    /// Position, velocity, acceleration at time `t` (after the horizon: constant velocity).
    pub fn eval(&self, t: f64) -> Kinematics {
        let n = self.jerks.len();
        let tau = (t - self.t0).max(0.0);
        let k = ((tau / self.h).floor() as usize).min(n);
        let s = if k < n {
            integrate(self.states[k], self.jerks[k], tau - k as f64 * self.h)
        } else {
            let [z, v, _] = self.states[n];
            [z + v * (tau - n as f64 * self.h), v, 0.0]
        };
        Kinematics {
            z: s[0],
            v: s[1],
            a: s[2],
        }
    }

    /// End time of the planned horizon, s.
    pub fn t_end(&self) -> f64 {
        self.t0 + self.jerks.len() as f64 * self.h
    }
}

/// Low-pass FIR: Hamming-windowed sinc at `fc` (Hz) for step `h` (s), `taps` (odd) long,
/// unit DC gain. Approximates the reduction's pass band for the jerk penalty.
pub fn lowpass_fir(fc: f64, h: f64, taps: usize) -> Vec<f64> {
    let taps = taps.max(1) | 1;
    let m = (taps - 1) as f64 / 2.0;
    let wc = 2.0 * fc * h; // cut-off as a fraction of Nyquist
    let mut f: Vec<f64> = (0..taps)
        .map(|i| {
            let x = i as f64 - m;
            let sinc = if x == 0.0 {
                wc
            } else {
                (std::f64::consts::PI * wc * x).sin() / (std::f64::consts::PI * x)
            };
            let w = if taps == 1 {
                1.0
            } else {
                0.54 - 0.46 * (2.0 * std::f64::consts::PI * i as f64 / (taps - 1) as f64).cos()
            };
            sinc * w
        })
        .collect();
    let s: f64 = f.iter().sum();
    if s != 0.0 {
        f.iter_mut().for_each(|x| *x /= s);
    }
    f
}

/// The QP keeps this much (m) inside the floor, so the exactly re-integrated plan keeps the
/// floor itself despite the solver's tolerance (measured violations without it: < 1 mm).
pub const FLOOR_BACKOFF: f64 = 0.01;

/// Solve the QP of `p` (variables relative to `start.z` for conditioning) with a fresh solver.
pub fn solve(p: &QpProblem, t0: f64) -> Result<Plan, QpError> {
    QpSolver::default().solve(p, t0)
}

/// What fixes a QP's matrices (P, A, q and the cones): everything but the right-hand side.
#[derive(Debug, Clone, PartialEq)]
struct Structure {
    n: usize,
    h: f64,
    lambda: f64,
    epsilon: f64,
    fir: Vec<f64>,
    j_max: f64,
}

impl Structure {
    fn of(p: &QpProblem) -> Structure {
        Structure {
            n: p.z_floor.len(),
            h: p.h,
            lambda: p.lambda,
            epsilon: p.epsilon,
            fir: p.fir.clone(),
            j_max: p.j_max,
        }
    }
}

/// A clarabel solver kept between receding-horizon updates. Successive updates of one
/// planner differ only in the right-hand side `b` (start state, floor, limits), so the
/// solver's setup (equilibration, AMD ordering, symbolic factorisation, allocation) is done
/// once and each update only overwrites `b` (clarabel's data updating). clarabel starts every
/// solve from its default point (no warm start), so a kept solver returns the same plan, to
/// the bit, as a fresh one (`kept_solver_equals_fresh_solver_to_the_bit`); a clone starts
/// empty, which changes nothing but the time of its next solve.
#[derive(Default)]
pub struct QpSolver {
    kept: Option<Kept>,
}

impl Clone for QpSolver {
    fn clone(&self) -> Self {
        QpSolver::default()
    }
}

impl PartialEq for QpSolver {
    /// A cache: never part of a planner's state.
    fn eq(&self, _: &Self) -> bool {
        true
    }
}

impl std::fmt::Debug for QpSolver {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("QpSolver")
            .field("kept", &self.kept.as_ref().map(|k| k.structure.n))
            .finish()
    }
}

/// Variable layout: states (z, v, a) at samples 0..=n, then the n scaled jerks.
fn zi(k: usize) -> usize {
    3 * k
}
fn vi(k: usize) -> usize {
    3 * k + 1
}
fn ai(k: usize) -> usize {
    3 * k + 2
}
fn ji(n: usize, k: usize) -> usize {
    3 * (n + 1) + k
}

/// The right-hand side `b` of `p` (equalities, then inequalities, in the rows' order).
fn rhs(p: &QpProblem) -> Vec<f64> {
    let n = p.z_floor.len();
    let h = p.h;
    let mut b = Vec::with_capacity(3 + 3 * n + 7 * n);
    b.extend([0.0, p.start.v, p.start.a]);
    b.extend(std::iter::repeat_n(0.0, 3 * n));
    for k in 1..=n {
        b.push(p.z_floor[k - 1] - FLOOR_BACKOFF - p.start.z);
        // A start faster than the limits (after an emergency climb) may slow down at a_max.
        let tk = k as f64 * h;
        let v_lim = p.v_max.max(p.start.v.abs() - p.a_max * tk);
        let a_lim = p.a_max.max(p.start.a.abs() - p.j_max * tk);
        b.extend([v_lim, v_lim, a_lim, a_lim]);
    }
    b.extend(std::iter::repeat_n(1.0, 2 * n));
    b
}

/// A new clarabel solver for `p` (all of P, q, A, b and the cones), and P's and A's values.
fn new_solver(p: &QpProblem, structure: Structure) -> Result<Kept, QpError> {
    let n = p.z_floor.len();
    let h = p.h;
    let nv = 3 * (n + 1) + n;
    let ji = |k: usize| ji(n, k);
    // The jerk variables are u = j / j_max (|u| ≤ 1) for conditioning.
    let js = p.j_max;

    // P (upper triangle): jerk block = 2 (λ h FᵀF + ε h I); FᵀF of the full convolution is
    // Toeplitz with the taps' autocorrelation r.
    let l = p.fir.len();
    let r: Vec<f64> = (0..l)
        .map(|lag| (0..l - lag).map(|i| p.fir[i] * p.fir[i + lag]).sum())
        .collect();
    let (mut pi, mut pj, mut pv) = (Vec::new(), Vec::new(), Vec::new());
    for a in 0..n {
        for (lag, &rv) in r.iter().enumerate() {
            let b = a + lag;
            if b >= n {
                break;
            }
            let mut val = 2.0 * p.lambda * h * rv * js * js;
            if lag == 0 {
                val += 2.0 * p.epsilon * h * js * js;
            }
            pi.push(ji(a));
            pj.push(ji(b));
            pv.push(val);
        }
    }
    // Scale the objective so the largest Hessian entry is ≤ 1 (same minimiser; the
    // interior-point tolerances are relative to it).
    let scale = pv.iter().fold(1.0f64, |m, v| m.max(v.abs()));
    pv.iter_mut().for_each(|v| *v /= scale);
    let pm = CscMatrix::new_from_triplets(nv, nv, pi, pj, pv);
    // Signal: minimise mean(z_floor − z) ⇒ linear term −1/n on z_1..z_n.
    let mut q = vec![0.0; nv];
    for k in 1..=n {
        q[zi(k)] = -1.0 / (n as f64 * scale);
    }

    let (mut ai_, mut aj, mut av) = (Vec::new(), Vec::new(), Vec::new());
    let mut row = 0usize;
    let mut push = |r: usize, c: usize, v: f64| {
        ai_.push(r);
        aj.push(c);
        av.push(v);
    };
    // Equalities: initial state (z relative to start.z), then dynamics.
    for c in [zi(0), vi(0), ai(0)] {
        push(row, c, 1.0);
        row += 1;
    }
    for k in 0..n {
        // z_{k+1} − z_k − h v_k − h²/2 a_k − h³/6 j_k = 0, etc.
        let rows: [&[(usize, f64)]; 3] = [
            &[
                (zi(k + 1), 1.0),
                (zi(k), -1.0),
                (vi(k), -h),
                (ai(k), -h * h / 2.0),
                (ji(k), -js * h.powi(3) / 6.0),
            ],
            &[
                (vi(k + 1), 1.0),
                (vi(k), -1.0),
                (ai(k), -h),
                (ji(k), -js * h * h / 2.0),
            ],
            &[(ai(k + 1), 1.0), (ai(k), -1.0), (ji(k), -js * h)],
        ];
        for entries in rows {
            for &(c, v) in entries {
                push(row, c, v);
            }
            row += 1;
        }
    }
    let n_eq = row;
    // Inequalities A x ≤ b: floor, ±v, ±a at samples 1..=n, then ±u.
    for k in 1..=n {
        push(row, zi(k), 1.0);
        row += 1;
        for c in [vi(k), ai(k)] {
            for s in [1.0, -1.0] {
                push(row, c, s);
                row += 1;
            }
        }
    }
    for k in 0..n {
        for s in [1.0, -1.0] {
            push(row, ji(k), s);
            row += 1;
        }
    }
    let am = CscMatrix::new_from_triplets(row, nv, ai_, aj, av);
    let b = rhs(p);
    debug_assert_eq!(b.len(), row);
    let cones = [
        SupportedConeT::ZeroConeT(n_eq),
        SupportedConeT::NonnegativeConeT(row - n_eq),
    ];
    let settings = DefaultSettingsBuilder::default()
        .verbose(false)
        // Tight tolerances without iterative refinement: as accurate on these problems (the
        // plans' tests hold to 0.1 mm) and cheaper than refining each step
        // (docs/planner.md, "Solver settings").
        .iterative_refinement_enable(false)
        .tol_gap_abs(1e-10)
        .tol_gap_rel(1e-10)
        .tol_feas(1e-10)
        // Presolve would only drop rows with infinite bounds (there are none); off, so the
        // kept solver may take data updates.
        .presolve_enable(false)
        .build()
        .map_err(|e| QpError::Solver(e.to_string()))?;
    let solver = DefaultSolver::new(&pm, &q, &am, &b, &cones, settings)
        .map_err(|e| QpError::Solver(e.to_string()))?;
    Ok(Kept {
        structure,
        p_values: pm.nzval,
        a_values: am.nzval,
        solver: Box::new(solver),
    })
}

/// A solver and the unscaled values it was built from.
struct Kept {
    structure: Structure,
    p_values: Vec<f64>,
    a_values: Vec<f64>,
    solver: Box<DefaultSolver<f64>>,
}

impl QpSolver {
    /// Solve the QP of `p`, reusing the kept solver when only the right-hand side changed.
    pub fn solve(&mut self, p: &QpProblem, t0: f64) -> Result<Plan, QpError> {
        let n = p.z_floor.len();
        if n == 0 {
            return Err(QpError::Solver("empty horizon".to_string()));
        }
        let structure = Structure::of(p);
        let kept = match self.kept.take() {
            Some(k) if k.structure == structure => k,
            _ => new_solver(p, structure)?,
        };
        let kept = self.kept.insert(kept);
        // Every solve starts from the same data: P and A re-applied, then this update's b.
        // With b alone the plans differed from a fresh solver's by ~40 ulps (measured):
        // some KKT data carries over between solves.
        let solver = &mut kept.solver;
        let e = |e: clarabel::solver::DataUpdateError| QpError::Solver(e.to_string());
        solver.update_P(&kept.p_values).map_err(e)?;
        solver.update_A(&kept.a_values).map_err(e)?;
        solver.update_b(&rhs(p)).map_err(e)?;
        solver.solve();
        match solver.solution.status {
            SolverStatus::Solved | SolverStatus::AlmostSolved => {}
            SolverStatus::PrimalInfeasible | SolverStatus::AlmostPrimalInfeasible => {
                return Err(QpError::Infeasible(format!("{:?}", solver.solution.status)))
            }
            s => return Err(QpError::Solver(format!("{s:?}"))),
        }
        let js = p.j_max;
        let jerks: Vec<f64> = (0..n)
            .map(|k| js * solver.solution.x[ji(n, k)].clamp(-1.0, 1.0))
            .collect();
        if jerks.iter().any(|j| !j.is_finite()) {
            return Err(QpError::Solver("non-finite solution".to_string()));
        }
        Ok(Plan::from_jerks(t0, p.h, p.start, jerks))
    }
}
