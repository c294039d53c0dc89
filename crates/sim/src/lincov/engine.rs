//! The propagation: the joint mean and covariance from update to update,
//! with transition matrices over whole numbers of cycles (one `Φ(nΔt)`,
//! `Q(nΔt)` per distinct n, by Van Loan's matrix exponential), the updates
//! with the flight software's gains, the time statistics over the steady
//! window and the envelopes; the state split into blocks that never
//! correlate (pitch, roll–yaw, ω0E: [`blocks`]).

use super::gains::{es_rows, Gains, StepGains};
use super::model::{Model, Term, ATT, E0, RATE};
use super::schedule::Step;
use nadir_fsw::kf::idx;
use nalgebra::{DMatrix, DVector};
use std::collections::HashMap;

/// The quantities LinCov reports, per axis: knowledge error (`e_att`),
/// pointing error (`att`), drift rate (`rate`, the attitude's rate w.r.t.
/// the orbit frame), residual drift (`e_drift`).
pub const QUANTITIES: [(&str, usize); 4] = [
    ("knowledge_error", E0),
    ("pointing_error", ATT),
    ("drift_rate", RATE),
    ("residual_drift", E0 + 3),
];

/// `Φ(t)`, `Q(t)` of `(a, qc)` by Van Loan: `exp([[−A, Qc], [0, Aᵀ]] t) =
/// [[·, Φ⁻¹Q], [0, Φᵀ]]`.
pub fn discretise(a: &DMatrix<f64>, qc: &DMatrix<f64>, t: f64) -> (DMatrix<f64>, DMatrix<f64>) {
    let n = a.nrows();
    let mut m = DMatrix::zeros(2 * n, 2 * n);
    m.view_mut((0, 0), (n, n)).copy_from(&(-a * t));
    m.view_mut((0, n), (n, n)).copy_from(&(qc * t));
    m.view_mut((n, n), (n, n)).copy_from(&(a.transpose() * t));
    let e = m.exp();
    let phi = e.view((n, n), (n, n)).transpose();
    let q = &phi * e.view((0, n), (n, n));
    let q = (&q + q.transpose()) * 0.5;
    (phi, q)
}

/// Connected groups of states: two states are in one block when the model
/// (A, Qc, P0, a measurement row) or the filter's gain couples them. The
/// filter's own blocks follow from its system matrix and its ES rows.
pub fn blocks(m: &Model) -> Vec<Vec<usize>> {
    let n = m.names.len();
    let mut parent: Vec<usize> = (0..n).collect();
    fn find(p: &mut [usize], i: usize) -> usize {
        let mut r = i;
        while p[r] != r {
            r = p[r];
        }
        let mut j = i;
        while p[j] != r {
            let k = p[j];
            p[j] = r;
            j = k;
        }
        r
    }
    let join = |p: &mut Vec<usize>, i: usize, j: usize| {
        let (a, b) = (find(p, i), find(p, j));
        if a != b {
            p[a] = b;
        }
    };
    // A correlation below 1e-9 (round-off of the drift's central differences) couples nothing.
    let coupled = |mat: &DMatrix<f64>, i: usize, j: usize| {
        let v = mat[(i, j)];
        v != 0.0 && (i == j || v.abs() > 1e-9 * (mat[(i, i)] * mat[(j, j)]).abs().sqrt())
    };
    for i in 0..n {
        for j in 0..n {
            if m.a[(i, j)] != 0.0 || coupled(&m.qc, i, j) || coupled(&m.p0, i, j) {
                join(&mut parent, i, j);
            }
        }
    }
    let h = es_rows();
    for (a, row) in m.es.iter().enumerate() {
        for j in 0..idx::N {
            if h[a][j] != 0.0 {
                join(&mut parent, E0 + idx::ATT.start + a, E0 + j);
            }
        }
        for &(s, _) in &row.terms {
            join(&mut parent, E0 + idx::ATT.start + a, s);
        }
    }
    for &(s, _) in &m.dss.terms {
        join(&mut parent, E0 + idx::ATT.start + 2, s);
    }
    let mut groups: HashMap<usize, Vec<usize>> = HashMap::new();
    for i in 0..n {
        let r = find(&mut parent, i);
        groups.entry(r).or_default().push(i);
    }
    let mut v: Vec<Vec<usize>> = groups.into_values().collect();
    v.sort();
    v
}

/// One block: its states (global indices), its sub-model and its running mean and covariance.
struct Block {
    states: Vec<usize>,
    a: DMatrix<f64>,
    qc: DMatrix<f64>,
    x: DVector<f64>,
    p: DMatrix<f64>,
    cache: HashMap<u32, (DMatrix<f64>, DMatrix<f64>)>,
    /// Local index of each global one.
    local: HashMap<usize, usize>,
}

impl Block {
    fn new(m: &Model, states: Vec<usize>) -> Block {
        let k = states.len();
        let sub = |mat: &DMatrix<f64>| DMatrix::from_fn(k, k, |i, j| mat[(states[i], states[j])]);
        Block {
            a: sub(&m.a),
            qc: sub(&m.qc),
            p: sub(&m.p0),
            x: DVector::from_fn(k, |i, _| m.x0[states[i]]),
            local: states.iter().enumerate().map(|(l, &g)| (g, l)).collect(),
            states,
            cache: HashMap::new(),
        }
    }

    fn propagate(&mut self, n: u32, cycle_s: f64) {
        if n == 0 {
            return;
        }
        let (a, qc) = (&self.a, &self.qc);
        let (phi, q) = self
            .cache
            .entry(n)
            .or_insert_with(|| discretise(a, qc, f64::from(n) * cycle_s));
        self.p = &*phi * &self.p * phi.transpose() + &*q;
        self.x = &*phi * &self.x;
    }

    /// `X ← X + U ν`, `ν = C X + v`: `U` puts the gain columns `k` on the
    /// filter-error states, `C` the rows (global index, coefficient), `r` the
    /// noise variances.
    fn update(&mut self, k: &[nalgebra::SVector<f64, 12>], c: &[Vec<(usize, f64)>], r: &[f64]) {
        let nb = self.states.len();
        let m = k.len();
        let mut u = DMatrix::zeros(nb, m);
        let mut cm = DMatrix::zeros(m, nb);
        let mut any = false;
        for j in 0..m {
            for i in 0..idx::N {
                if let Some(&l) = self.local.get(&(E0 + i)) {
                    u[(l, j)] = k[j][i];
                    any |= k[j][i] != 0.0;
                }
            }
            for &(g, v) in &c[j] {
                if let Some(&l) = self.local.get(&g) {
                    cm[(j, l)] += v;
                }
            }
        }
        if !any {
            return;
        }
        let cp = &cm * &self.p;
        let s = &cp * cm.transpose() + DMatrix::from_diagonal(&DVector::from_column_slice(r));
        let ucp = &u * &cp;
        self.p += &ucp + ucp.transpose() + &u * s * u.transpose();
        self.x += &u * (&cm * &self.x);
    }

    fn redraw(&mut self, g: usize, var: f64) {
        if let Some(&l) = self.local.get(&g) {
            self.p.row_mut(l).fill(0.0);
            self.p.column_mut(l).fill(0.0);
            self.p[(l, l)] = var;
            self.x[l] = 0.0;
        }
    }
}

/// Time statistics of one scalar over the window: ∫ mean, ∫ (var + mean²), ∫ 1.
#[derive(Clone, Copy, Debug, Default)]
pub struct Acc {
    m: f64,
    s: f64,
    t: f64,
}

impl Acc {
    /// Window time covered, s.
    pub fn duration_s(&self) -> f64 {
        self.t
    }

    /// Pooled (mean, σ) over the window: the Monte Carlo's mixed statistic.
    pub fn mean_sigma(&self) -> (f64, f64) {
        let mu = self.m / self.t;
        (mu, (self.s / self.t - mu * mu).max(0.0).sqrt())
    }
}

/// One envelope row: time and per quantity and axis (mean, σ), SI.
#[derive(Clone, Debug)]
pub struct EnvelopeRow {
    /// s.
    pub t_s: f64,
    /// `[quantity][axis] = (mean, σ)`, rad or rad/s.
    pub values: [[(f64, f64); 3]; 4],
}

/// What one pass computed.
#[derive(Clone, Debug)]
pub struct Pass {
    /// Window statistics per quantity and axis.
    pub acc: [[Acc; 3]; 4],
    /// Envelope rows at the output interval.
    pub envelopes: Vec<EnvelopeRow>,
    /// Updates made.
    pub steps: usize,
    /// (t, the flight software's P after the step, LinCov's filter-error block), when asked.
    pub p_compare: Vec<(f64, nadir_fsw::kf::Mat12, DMatrix<f64>)>,
}

/// Options of a pass.
#[derive(Clone, Copy, Debug)]
pub struct PassOptions {
    /// Cycle length, s.
    pub cycle_s: f64,
    /// Steady window, s.
    pub window_s: [f64; 2],
    /// Envelope interval, s (0: none).
    pub envelope_interval_s: f64,
    /// Record the flight software's P and LinCov's filter block at every envelope row.
    pub compare_p: bool,
}

fn row_coeffs(m: &Model, a: usize, t: f64) -> Vec<(usize, f64)> {
    let w = m.omega0_rad_s;
    let mut c: Vec<(usize, f64)> = es_rows()[a]
        .iter()
        .enumerate()
        .filter(|(_, v)| **v != 0.0)
        .map(|(j, v)| (E0 + j, -v))
        .collect();
    c.extend(term_coeffs(&m.es[a].terms, w, t));
    c
}

fn term_coeffs(terms: &[(usize, Term)], w: f64, t: f64) -> Vec<(usize, f64)> {
    terms
        .iter()
        .map(|&(s, term)| {
            let v = match term {
                Term::Direct => 1.0,
                Term::Sin(k) => (k * w * t).sin(),
                Term::Cos(k) => (k * w * t).cos(),
                Term::Sin2Phase(p) => (2.0 * w * t + p).sin(),
            };
            (s, v)
        })
        .collect()
}

/// Run the model over the schedule with the filter's gains from `gains`.
pub fn run(m: &Model, steps: &[Step], gains: &mut Gains, o: &PassOptions) -> Pass {
    let mut blocks: Vec<Block> = blocks(m).into_iter().map(|s| Block::new(m, s)).collect();
    let mut acc = [[Acc::default(); 3]; 4];
    let mut prev: Option<(f64, [[(f64, f64); 3]; 4])> = None;
    let mut envelopes = Vec::new();
    let mut p_compare = Vec::new();
    let mut next_env = 0.0;
    let mut last_cycle = steps.first().map_or(0, |s| s.cycle);
    let mut orbit = 0i64;
    for s in steps {
        let n = (s.cycle - last_cycle) as u32;
        last_cycle = s.cycle;
        let t = s.cycle as f64 * o.cycle_s;
        let g: StepGains = gains.step(s, n);
        for b in blocks.iter_mut() {
            b.propagate(n, o.cycle_s);
        }
        let k_orbit = (t / m.orbit_period_s).floor() as i64;
        if k_orbit != orbit {
            orbit = k_orbit;
            for &(st, var) in &m.per_orbit {
                for b in blocks.iter_mut() {
                    b.redraw(st, var);
                }
            }
        }
        let before = values(&blocks);
        accumulate(&mut acc, prev.as_ref(), (t, &before), o.window_s);
        apply_updates(m, &mut blocks, &g, s, t);
        let after = values(&blocks);
        if o.envelope_interval_s > 0.0 && t >= next_env {
            envelopes.push(EnvelopeRow {
                t_s: t,
                values: after,
            });
            while next_env <= t {
                next_env += o.envelope_interval_s;
            }
            if o.compare_p {
                p_compare.push((t, g.p_post, filter_block(&blocks)));
            }
        }
        prev = Some((t, after));
    }
    Pass {
        acc,
        envelopes,
        steps: steps.len(),
        p_compare,
    }
}

fn apply_updates(m: &Model, blocks: &mut [Block], g: &StepGains, s: &Step, t: f64) {
    let c_es = [row_coeffs(m, 0, t), row_coeffs(m, 1, t)];
    let k_es = [g.es.column(0).into_owned(), g.es.column(1).into_owned()];
    let r_es = [m.es[0].noise_var, m.es[1].noise_var];
    for b in blocks.iter_mut() {
        b.update(&k_es, &c_es, &r_es);
    }
    if let (true, Some(k)) = (s.dss, g.dss) {
        let mut c = vec![(E0 + idx::ATT.start + 2, -1.0)];
        c.extend(term_coeffs(&m.dss.terms, m.omega0_rad_s, t));
        for b in blocks.iter_mut() {
            b.update(&[k], &[c.clone()], &[m.dss.noise_var]);
        }
    }
    if let (true, Some(k)) = (s.sps, g.sps) {
        // ν = −e_ω0E + v, the truth's noise the filter's own (module docs).
        let c = vec![(E0 + idx::OMEGA0E.start, -1.0)];
        let r = m.sps_noise_var;
        for b in blocks.iter_mut() {
            b.update(&[k], &[c.clone()], &[r]);
        }
    }
}

/// The filter-error block of the joint covariance (12×12).
fn filter_block(blocks: &[Block]) -> DMatrix<f64> {
    let mut out = DMatrix::zeros(idx::N, idx::N);
    for b in blocks {
        for (li, &gi) in b.states.iter().enumerate() {
            for (lj, &gj) in b.states.iter().enumerate() {
                if gi < E0 + idx::N && gj < E0 + idx::N {
                    out[(gi - E0, gj - E0)] = b.p[(li, lj)];
                }
            }
        }
    }
    out
}

/// (mean, σ) of every quantity and axis.
fn values(blocks: &[Block]) -> [[(f64, f64); 3]; 4] {
    let mut v = [[(0.0, 0.0); 3]; 4];
    for (q, (_, start)) in QUANTITIES.iter().enumerate() {
        for (ax, slot) in v[q].iter_mut().enumerate() {
            let g = start + ax;
            for b in blocks {
                if let Some(&l) = b.local.get(&g) {
                    *slot = (b.x[l], b.p[(l, l)].max(0.0).sqrt());
                }
            }
        }
    }
    v
}

/// Trapezoid from the previous step's posterior to this step's prior, clipped to the window.
fn accumulate(
    acc: &mut [[Acc; 3]; 4],
    prev: Option<&(f64, [[(f64, f64); 3]; 4])>,
    now: (f64, &[[(f64, f64); 3]; 4]),
    w: [f64; 2],
) {
    let Some((t0, v0)) = prev else {
        return;
    };
    let (t1, v1) = now;
    let dt = (t1.min(w[1]) - t0.max(w[0])).max(0.0);
    if dt == 0.0 {
        return;
    }
    for q in 0..4 {
        for ax in 0..3 {
            let (m0, s0) = v0[q][ax];
            let (m1, s1) = v1[q][ax];
            let a = &mut acc[q][ax];
            a.m += dt * 0.5 * (m0 + m1);
            a.s += dt * 0.5 * (s0 * s0 + m0 * m0 + s1 * s1 + m1 * m1);
            a.t += dt;
        }
    }
}
