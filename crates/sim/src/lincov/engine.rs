//! The propagation: the joint mean and covariance from update to update,
//! with transition matrices over whole numbers of cycles (one `Φ(nΔt)`,
//! `Q(nΔt)` per distinct n, by Van Loan's matrix exponential), the updates
//! with the flight software's gains, the time statistics over the steady
//! window and the envelopes; the state split into blocks that never
//! correlate (pitch, roll–yaw, ω0E: [`blocks`]).

use super::gains::{es_rows, Gains, StepGains};
use super::kernels;
use super::model::{Model, Term, ATT, E0, RATE};
use super::schedule::Step;
use super::windowed::{BlockWindows, Sample, WindowSpec};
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

/// `Φ(t)`, `Q(t)` of `(a, qc)` by Van Loan: `exp([[−A, Qc], [0, Aᵀ]] τ) =
/// [[·, Φ⁻¹Q], [0, Φᵀ]]` over `τ = t / 2^k` with `‖A‖ τ ≤ 1` (the `−A` block
/// grows as `e^{‖A‖τ}`), then `k` doublings `Q ← Φ Q Φᵀ + Q`, `Φ ← Φ²`.
pub fn discretise(a: &DMatrix<f64>, qc: &DMatrix<f64>, t: f64) -> (DMatrix<f64>, DMatrix<f64>) {
    let n = a.nrows();
    let norm = a.iter().map(|v| v.abs()).fold(0.0, f64::max) * n as f64;
    let mut k = 0;
    let mut tau = t;
    while norm * tau > 1.0 && k < 60 {
        tau *= 0.5;
        k += 1;
    }
    let mut m = DMatrix::zeros(2 * n, 2 * n);
    m.view_mut((0, 0), (n, n)).copy_from(&(-a * tau));
    m.view_mut((0, n), (n, n)).copy_from(&(qc * tau));
    m.view_mut((n, n), (n, n)).copy_from(&(a.transpose() * tau));
    let e = m.exp();
    let mut phi: DMatrix<f64> = e.view((n, n), (n, n)).transpose();
    let mut q = &phi * e.view((0, n), (n, n));
    for _ in 0..k {
        q = &phi * &q * phi.transpose() + &q;
        phi = &phi * &phi;
    }
    let q = (&q + q.transpose()) * 0.5;
    (phi, q)
}

/// Connected groups of states: two states are in one block when the
/// dynamics (A) or a measurement row couples them (the filter's gain then
/// couples nothing else: its own covariance has the same blocks, from its
/// system matrix and its rows). Cross-block terms of P0 and Qc are dropped:
/// they do not change any block's own mean and covariance, which is all
/// LinCov reports.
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
    // Only the dynamics and the measurements move covariance between states: a block's
    // marginal mean and covariance do not depend on its initial or noise correlation with
    // another block (each is propagated and updated by its own rows of Φ, Q, U and C), so the
    // blocks follow from A and the measurement rows alone.
    for i in 0..n {
        for j in 0..n {
            if m.a[(i, j)] != 0.0 {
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

/// One block's discrete model over n cycles: the dynamic part of Φ (the
/// random constants have Φ = I and no noise) and Q, padded
/// ([`kernels::padded`]: zero rows and columns for the padding states).
pub struct Disc {
    /// Φ, column-major, padded.
    pub phi: DMatrix<f64>,
    /// Q, padded.
    pub q: DMatrix<f64>,
    /// Per row of Φ's real (unpadded) part, its non-zero columns.
    row_nz: Vec<Vec<usize>>,
}

impl Disc {
    /// Van Loan's `Φ(t)`, `Q(t)` of the unpadded `(a, qc)`, embedded in `np × np`.
    fn new(a: &DMatrix<f64>, qc: &DMatrix<f64>, t: f64, np: usize) -> Disc {
        let (phi0, q0) = discretise(a, qc, t);
        let n = a.nrows();
        let pad = |m: &DMatrix<f64>| {
            DMatrix::from_fn(np, np, |i, j| if i < n && j < n { m[(i, j)] } else { 0.0 })
        };
        let (phi, q) = (pad(&phi0), pad(&q0));
        let row_nz = (0..n)
            .map(|j| (0..n).filter(|&l| phi[(j, l)] != 0.0).collect())
            .collect();
        Disc { phi, q, row_nz }
    }
}

/// Per-step-length values (discrete models), built once per number of
/// cycles: a direct table for the short lengths every step uses, a map for
/// the rest (an outage's long gap).
pub struct ByCycles<T> {
    short: Vec<Option<T>>,
    long: HashMap<u32, T>,
}

/// Lengths up to this many cycles go to the direct table.
const SHORT_CYCLES: usize = 256;

impl<T> Default for ByCycles<T> {
    fn default() -> Self {
        ByCycles {
            short: Vec::new(),
            long: HashMap::new(),
        }
    }
}

impl<T> ByCycles<T> {
    /// The value for `n` cycles, built by `f` the first time.
    pub fn get_or_insert_with(&mut self, n: u32, f: impl FnOnce() -> T) -> &T {
        let i = n as usize;
        if i < SHORT_CYCLES {
            if self.short.len() <= i {
                self.short.resize_with(i + 1, || None);
            }
            self.short[i].get_or_insert_with(f)
        } else {
            self.long.entry(n).or_insert_with(f)
        }
    }

    /// The value for `n` cycles, once built.
    pub fn get(&self, n: u32) -> Option<&T> {
        match self.short.get(n as usize) {
            Some(v) => v.as_ref(),
            None => self.long.get(&n),
        }
    }
}

/// The global index of a padding state ([`kernels::padded`]): zero in every
/// matrix, never measured, never reported.
const PAD: usize = usize::MAX;

/// One block: its states (global indices; the dynamic ones first, then the
/// random constants), its sub-model and its running mean and covariance.
struct Block {
    states: Vec<usize>,
    /// Dynamic states: `0..nd` (the last `nd − a.nrows()` of them padding,
    /// [`PAD`]); random constants `nd..`.
    nd: usize,
    /// The dynamic part's A and Qc (unpadded).
    a: DMatrix<f64>,
    qc: DMatrix<f64>,
    x: DVector<f64>,
    p: DMatrix<f64>,
    cache: ByCycles<Disc>,
    /// Local index of each global one (None: another block's).
    local: Vec<Option<usize>>,
    /// The local filter-error states (the rows a gain touches).
    e_rows: Vec<(usize, usize)>,
    /// `Φ [P_dd P_dc]` (`nd × k`).
    tmp: DMatrix<f64>,
    tmp_x: DVector<f64>,
    scratch: Scratch,
    /// The windowed sums of its pointing-error axes (RPE, PDE), when asked.
    win: Option<BlockWindows>,
}

/// The update's reused buffers.
#[derive(Default)]
struct Scratch {
    u: Vec<(usize, [f64; 2])>,
    cl: [Vec<(usize, f64)>; 2],
    cp: [Vec<f64>; 2],
    d: Vec<f64>,
}

impl Block {
    fn new(m: &Model, states: Vec<usize>, spec: Option<&WindowSpec>) -> Block {
        // A state is a random constant when A and Qc have nothing on its row and column.
        let constant = |g: usize| {
            (0..m.names.len())
                .all(|j| m.a[(g, j)] == 0.0 && m.a[(j, g)] == 0.0 && m.qc[(g, j)] == 0.0)
        };
        // The upstream states first (the kernels skip the zero rows this leaves in Φ).
        let plant = plant_split(m, &states).map_or(Vec::new(), |s| s.1);
        let (mut states, consts): (Vec<usize>, Vec<usize>) =
            states.into_iter().partition(|&g| !constant(g));
        states.sort_by_key(|g| (plant.contains(g), *g));
        let n_dyn = states.len();
        let nd = kernels::padded(n_dyn);
        states.resize(nd, PAD);
        states.extend(consts);
        let k = states.len();
        let sub = |mat: &DMatrix<f64>| {
            DMatrix::from_fn(k, k, |i, j| match (states[i], states[j]) {
                (PAD, _) | (_, PAD) => 0.0,
                (gi, gj) => mat[(gi, gj)],
            })
        };
        let win = spec.map(|sp| {
            let axes = (0..3)
                .filter_map(|ax| states.iter().position(|&g| g == ATT + ax).map(|l| (ax, l)))
                .collect();
            BlockWindows::new(sp, axes, k, nd)
        });
        let e_rows = states
            .iter()
            .enumerate()
            .filter(|(_, &g)| (E0..E0 + idx::N).contains(&g))
            .map(|(l, &g)| (l, g - E0))
            .collect();
        Block {
            a: sub(&m.a).view((0, 0), (n_dyn, n_dyn)).into_owned(),
            qc: sub(&m.qc).view((0, 0), (n_dyn, n_dyn)).into_owned(),
            p: sub(&m.p0),
            x: DVector::from_fn(k, |i, _| {
                if states[i] == PAD {
                    0.0
                } else {
                    m.x0[states[i]]
                }
            }),
            local: {
                let mut v = vec![None; m.names.len()];
                for (l, &g) in states.iter().enumerate().filter(|(_, &g)| g != PAD) {
                    v[g] = Some(l);
                }
                v
            },
            nd,
            e_rows,
            tmp: DMatrix::zeros(nd, k),
            tmp_x: DVector::zeros(nd),
            scratch: Scratch::default(),
            win,
            states,
            cache: ByCycles::default(),
        }
    }

    /// `P ← Φ P Φᵀ + Q`, `x ← Φ x` over `n` cycles, by blocks: the dynamic
    /// part dense, its coupling to the constants `Φ_dd P_dc`, the constants'
    /// block unchanged ([`kernels::propagate_cov`]).
    fn propagate(&mut self, n: u32, cycle_s: f64) {
        if n == 0 {
            return;
        }
        let (a, qc, nd) = (&self.a, &self.qc, self.nd);
        for c in [n, 1] {
            self.cache
                .get_or_insert_with(c, || Disc::new(a, qc, f64::from(c) * cycle_s, nd));
        }
        let (Some(d), Some(d1)) = (self.cache.get(n), self.cache.get(1)) else {
            return;
        };
        if let Some(w) = self.win.as_mut() {
            w.propagate(n, d1, d, &self.p, &self.x);
        }
        kernels::propagate_cov(
            d.phi.as_slice(),
            d.q.as_slice(),
            &d.row_nz,
            nd,
            self.states.len(),
            self.p.as_mut_slice(),
            self.tmp.as_mut_slice(),
        );
        let xs = self.x.as_mut_slice();
        let tx = self.tmp_x.as_mut_slice();
        kernels::mat_vec(d.phi.as_slice(), nd, &xs[..nd], tx);
        xs[..nd].copy_from_slice(tx);
    }

    /// `X ← X + U ν`, `ν = C X + v`: `U` puts the gain columns `k` on the
    /// filter-error states, `C` the rows (global index, coefficient), `r` the
    /// noise variances: `P ← P + U C P + (U C P)ᵀ + U (C P Cᵀ + R) Uᵀ`.
    /// A measurement that has neither a coefficient on the block's states nor
    /// a gain on its rows is left out (its terms are exact zeros).
    /// Allocation-free after the first call (the block's scratch buffers).
    fn update(&mut self, k: &[nalgebra::SVector<f64, 12>], c: &[Vec<(usize, f64)>], r: &[f64]) {
        let nb = self.states.len();
        let sc = &mut self.scratch;
        // U's non-zero rows: (local row, gains per column).
        sc.u.clear();
        for &(l, i) in &self.e_rows {
            let mut g = [0.0; 2];
            for (gj, kj) in g.iter_mut().zip(k) {
                *gj = kj[i];
            }
            if g != [0.0; 2] {
                sc.u.push((l, g));
            }
        }
        if sc.u.is_empty() {
            return;
        }
        for a in 0..k.len() {
            sc.cl[a].clear();
            for &(g, v) in &c[a] {
                if let Some(l) = self.local[g] {
                    sc.cl[a].push((l, v));
                }
            }
        }
        // The measurements that reach the block, first.
        let (mut m, mut rm) = (0, [0.0; 2]);
        for a in 0..k.len() {
            if sc.cl[a].is_empty() && sc.u.iter().all(|(_, g)| g[a] == 0.0) {
                continue;
            }
            if m != a {
                sc.cl.swap(m, a);
                for (_, g) in sc.u.iter_mut() {
                    g[m] = g[a];
                    g[a] = 0.0;
                }
            }
            rm[m] = r[a];
            m += 1;
        }
        if let Some(w) = self.win.as_mut() {
            w.update(&sc.u, &sc.cl[..m]);
        }
        let (p, x) = (self.p.as_mut_slice(), self.x.as_mut_slice());
        // CP (m × nb: row l of P is its column l, P symmetric), C x, S = C P Cᵀ + R.
        let mut cx = [0.0; 2];
        for a in 0..m {
            sc.cp[a].clear();
            sc.cp[a].resize(nb, 0.0);
            for &(l, v) in &sc.cl[a] {
                for (o, &pv) in sc.cp[a].iter_mut().zip(&p[l * nb..(l + 1) * nb]) {
                    *o += v * pv;
                }
                cx[a] += v * x[l];
            }
        }
        let mut s = [[0.0; 2]; 2];
        for a in 0..m {
            for b in 0..m {
                s[a][b] = sc.cl[b].iter().map(|&(l, v)| v * sc.cp[a][l]).sum::<f64>();
            }
            s[a][a] += rm[a];
        }
        // D = U CP on U's rows; P += D + Dᵀ + U S Uᵀ.
        sc.d.resize(sc.u.len() * nb, 0.0);
        for ((_, g), d) in sc.u.iter().zip(sc.d.chunks_exact_mut(nb)) {
            if m == 1 {
                for (o, &c) in d.iter_mut().zip(&sc.cp[0]) {
                    *o = g[0] * c;
                }
            } else {
                for (j, o) in d.iter_mut().enumerate() {
                    *o = g[0] * sc.cp[0][j] + g[1] * sc.cp[1][j];
                }
            }
        }
        for (ri, (li, _)) in sc.u.iter().enumerate() {
            let d = &sc.d[ri * nb..(ri + 1) * nb];
            for (o, &v) in p[li * nb..(li + 1) * nb].iter_mut().zip(d) {
                *o += v;
            }
            for (j, &v) in d.iter().enumerate() {
                p[j * nb + li] += v;
            }
        }
        for (li, gi) in &sc.u {
            for (lj, gj) in &sc.u {
                let mut v = 0.0;
                for a in 0..m {
                    for b in 0..m {
                        v += gi[a] * s[a][b] * gj[b];
                    }
                }
                p[lj * nb + li] += v;
            }
        }
        for (li, g) in &sc.u {
            x[*li] += (0..m).map(|a| g[a] * cx[a]).sum::<f64>();
        }
    }

    fn redraw(&mut self, g: usize, var: f64) {
        if let Some(l) = self.local[g] {
            if let Some(w) = self.win.as_mut() {
                w.redraw(l);
            }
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

    /// Pooled (mean, σ) over the window: the Monte Carlo's mixed statistic
    /// (NaN for both when the window holds nothing: no sample, no time).
    pub fn mean_sigma(&self) -> (f64, f64) {
        if self.t == 0.0 {
            return (f64::NAN, f64::NAN);
        }
        let mu = self.m / self.t;
        (mu, (self.s / self.t - mu * mu).max(0.0).sqrt())
    }

    /// One point sample of weight 1 (a windowed index's): mean and variance.
    pub fn sample(&mut self, mean: f64, var: f64) {
        self.m += mean;
        self.s += var + mean * mean;
        self.t += 1.0;
    }

    /// Samples (windowed indices) or window time, s (the others).
    pub fn weight(&self) -> f64 {
        self.t
    }
}

/// (mean, σ) per quantity and axis, SI.
pub type Values = [[(f64, f64); 3]; 4];

/// One envelope row: time and per quantity and axis (mean, σ), SI.
#[derive(Clone, Debug)]
pub struct EnvelopeRow {
    /// s.
    pub t_s: f64,
    /// `[quantity][axis] = (mean, σ)`, rad or rad/s.
    pub values: Values,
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
    /// (t, the flight software's own 1σ per state) at every envelope row.
    pub filter_sigma: Vec<(f64, [f64; idx::N])>,
    /// The flight software's P after the last update.
    pub filter_p_end: nadir_fsw::kf::Mat12,
    /// Per RPE window, then PDE (when asked: [`PassOptions::windows`]): the
    /// samples' statistics per axis ([`Acc::sample`]).
    pub windowed: Vec<[Acc; 3]>,
    /// With [`PassOptions::window_only`]: the time the plant joined the
    /// pass (before it, the upstream states ran alone), s.
    pub plant_from_s: Option<f64>,
}

/// Options of a pass.
#[derive(Clone, Debug)]
pub struct PassOptions {
    /// Cycle length, s.
    pub cycle_s: f64,
    /// Steady window, s.
    pub window_s: [f64; 2],
    /// Envelope interval, s (0: none).
    pub envelope_interval_s: f64,
    /// Record the flight software's P and LinCov's filter block at every envelope row.
    pub compare_p: bool,
    /// RPE and PDE of the pointing error over these windows ([`super::windowed`]).
    pub windows: Option<WindowSpec>,
    /// Only the window's statistics are wanted: before the window the plant
    /// (the states nothing upstream depends on) is left out until it has
    /// settled ([`plant_split`]); envelope rows start there.
    pub window_only: bool,
}

/// ES axis `a`'s row at `t` into `out`: the filter's `−h` on its error states and the truth's terms.
fn row_coeffs(m: &Model, h: &[(usize, f64)], a: usize, t: f64, out: &mut Vec<(usize, f64)>) {
    out.clear();
    out.extend_from_slice(h);
    push_terms(&m.es[a].terms, m.omega0_rad_s, t, out);
}

/// The filter's part of ES axis `a`'s row: `−h` on its error states.
fn filter_row(a: usize) -> Vec<(usize, f64)> {
    let h = es_rows()[a];
    (0..idx::N)
        .filter(|&j| h[j] != 0.0)
        .map(|j| (E0 + j, -h[j]))
        .collect()
}

/// The truth's terms of a row at `t` (their coefficients), appended to `out`.
fn push_terms(terms: &[(usize, Term)], w: f64, t: f64, out: &mut Vec<(usize, f64)>) {
    out.extend(terms.iter().map(|&(s, term)| {
        let v = match term {
            Term::Direct => 1.0,
            Term::Sin(k) => (k * w * t).sin(),
            Term::Cos(k) => (k * w * t).cos(),
            Term::Sin2Phase(p) => (2.0 * w * t + p).sin(),
        };
        (s, v)
    }));
}

/// A block's states split into the upstream ones (the filter error, the
/// sources and every state they depend on: nothing among them depends on
/// another state, so they propagate and update alone, exactly) and the
/// plant (the rest: the attitude, its rate, the controller's low-pass, the
/// frame's yaw error), with the plant's settling time: `40 / σ`, σ the
/// slowest decay rate of the plant's own dynamics (`A_pp`), after which a
/// wrong start of the plant has decayed by `e^{−40}` ≈ 4e-18 — below
/// double precision. `None` when the block has no plant or it does not decay.
pub fn plant_split(m: &Model, states: &[usize]) -> Option<(Vec<usize>, Vec<usize>, f64)> {
    let mut up: Vec<bool> = states
        .iter()
        .map(|&g| (E0..E0 + idx::N).contains(&g))
        .collect();
    let h = es_rows();
    let mut measured: Vec<usize> =
        m.es.iter()
            .chain([&m.dss])
            .flat_map(|r| r.terms.iter().map(|t| t.0))
            .collect();
    for row in &h {
        measured.extend((0..idx::N).filter(|&j| row[j] != 0.0).map(|j| E0 + j));
    }
    for (i, g) in states.iter().enumerate() {
        up[i] |= measured.contains(g);
    }
    loop {
        let mut grew = false;
        for i in 0..states.len() {
            if !up[i] {
                continue;
            }
            for j in 0..states.len() {
                if !up[j] && m.a[(states[i], states[j])] != 0.0 {
                    up[j] = true;
                    grew = true;
                }
            }
        }
        if !grew {
            break;
        }
    }
    let (u, p): (Vec<usize>, Vec<usize>) = (0..states.len()).partition(|&i| up[i]);
    if p.is_empty() {
        return None;
    }
    let app = DMatrix::from_fn(p.len(), p.len(), |i, j| m.a[(states[p[i]], states[p[j]])]);
    let sigma = app
        .complex_eigenvalues()
        .iter()
        .map(|l| -l.re)
        .fold(f64::INFINITY, f64::min);
    (sigma > 0.0).then(|| {
        (
            u.iter().map(|&i| states[i]).collect(),
            p.iter().map(|&i| states[i]).collect(),
            40.0 / sigma,
        )
    })
}

/// The full block of `states` from its upstream part `red` (propagated
/// alone until now): the upstream mean and covariance `red`'s, the plant's
/// as the model starts it, their cross-covariance zero (a wrong start the
/// settling time decays, [`plant_split`]).
fn expand(m: &Model, states: Vec<usize>, red: &Block, spec: Option<&WindowSpec>) -> Block {
    let mut b = Block::new(m, states, spec);
    let k = b.states.len();
    let upstream: Vec<Option<usize>> = b
        .states
        .iter()
        .map(|&g| if g == PAD { None } else { red.local[g] })
        .collect();
    for i in 0..k {
        for j in 0..k {
            b.p[(i, j)] = match (upstream[i], upstream[j]) {
                (Some(a), Some(c)) => red.p[(a, c)],
                (None, None) => b.p[(i, j)],
                _ => 0.0,
            };
        }
        if let Some(a) = upstream[i] {
            b.x[i] = red.x[a];
        }
    }
    b
}

/// Steps per batch of gains sent between the threads.
const GAIN_BATCH: usize = 2048;

/// Where a pass's gains come from: its own recursion (sending each step's
/// columns on, in batches, when another thread needs them), or that stream.
/// `cur` holds the step's gains.
struct Feed<'a> {
    src: Source<'a>,
    cur: StepGains,
}

enum Source<'a> {
    Own(
        &'a mut Gains,
        Option<(std::sync::mpsc::SyncSender<Vec<StepGains>>, Vec<StepGains>)>,
    ),
    Stream(
        std::sync::mpsc::Receiver<Vec<StepGains>>,
        std::vec::IntoIter<StepGains>,
    ),
}

impl<'a> Feed<'a> {
    fn own(g: &'a mut Gains, tx: Option<std::sync::mpsc::SyncSender<Vec<StepGains>>>) -> Self {
        Feed {
            src: Source::Own(g, tx.map(|t| (t, Vec::with_capacity(GAIN_BATCH)))),
            cur: StepGains::default(),
        }
    }

    fn stream(rx: std::sync::mpsc::Receiver<Vec<StepGains>>) -> Self {
        Feed {
            src: Source::Stream(rx, Vec::new().into_iter()),
            cur: StepGains::default(),
        }
    }

    /// The gains of step `s`, `n` cycles after the previous one; `last`: the run's last step.
    fn step(&mut self, s: &Step, n: u32, last: bool) -> &StepGains {
        match &mut self.src {
            Source::Own(g, out) => {
                self.cur = g.step(s, n);
                if let Some((tx, batch)) = out {
                    batch.push(self.cur);
                    if batch.len() == GAIN_BATCH || last {
                        // A closed receiver (its thread panicked) is reported by its join.
                        let _ = tx.send(std::mem::replace(batch, Vec::with_capacity(GAIN_BATCH)));
                    }
                }
            }
            Source::Stream(rx, it) => {
                let cols = it.next().or_else(|| {
                    *it = rx.recv().unwrap_or_default().into_iter();
                    it.next()
                });
                self.cur = cols.unwrap_or_default();
            }
        }
        &self.cur
    }

    /// The flight software's covariance after the last step (zero on a
    /// stream: its thread does not read it).
    fn p_post(&self) -> nadir_fsw::kf::Mat12 {
        match &self.src {
            Source::Own(g, _) => *g.filter().p(),
            Source::Stream(..) => nadir_fsw::kf::Mat12::zeros(),
        }
    }
}

/// Run the model over the schedule with the filter's gains from `gains`.
///
/// The blocks never interact, so the largest one (roll–yaw) runs on a
/// second thread beside the others; the gain recursion runs on the others'
/// thread and streams its gains to it ([`Feed`]): the results are the
/// serial pass's, bit for bit (not when `compare_p` asks for the whole
/// filter block).
pub fn run(m: &Model, steps: &[Step], gains: &mut Gains, o: &PassOptions) -> Pass {
    let all = blocks(m);
    if all.len() < 2 || o.compare_p {
        return run_blocks(m, all, steps, &mut Feed::own(gains, None), o);
    }
    let big = (0..all.len()).max_by_key(|&i| all[i].len()).unwrap_or(0);
    let mut rest = all.clone();
    let first = vec![rest.remove(big)];
    let owned_by_first = |g: usize| first[0].contains(&g);
    // The gain recursion runs once, beside the smaller blocks; its gains reach the big block's
    // thread in batches.
    let (tx, rx) = std::sync::mpsc::sync_channel(4);
    let (pa, pb) = std::thread::scope(|sc| {
        let h = sc.spawn(|| run_blocks(m, first.clone(), steps, &mut Feed::stream(rx), o));
        let pb = run_blocks(m, rest, steps, &mut Feed::own(gains, Some(tx)), o);
        (
            h.join().unwrap_or_else(|e| std::panic::resume_unwind(e)),
            pb,
        )
    });
    // Per quantity and axis, the thread whose blocks hold the state.
    let mut out = pb;
    out.plant_from_s = match (out.plant_from_s, pa.plant_from_s) {
        (Some(a), Some(b)) => Some(a.min(b)),
        (a, b) => a.or(b),
    };
    for (q, (_, start)) in QUANTITIES.iter().enumerate() {
        for ax in 0..3 {
            if owned_by_first(start + ax) {
                out.acc[q][ax] = pa.acc[q][ax];
                for (r, ra) in out.envelopes.iter_mut().zip(&pa.envelopes) {
                    r.values[q][ax] = ra.values[q][ax];
                }
            }
        }
    }
    for ax in 0..3 {
        if owned_by_first(ATT + ax) {
            for (w, wa) in out.windowed.iter_mut().zip(&pa.windowed) {
                w[ax] = wa[ax];
            }
        }
    }
    out
}

/// [`run`] over the blocks `which` only (the others' quantities are not computed).
fn run_blocks(
    m: &Model,
    which: Vec<Vec<usize>>,
    steps: &[Step],
    gains: &mut Feed<'_>,
    o: &PassOptions,
) -> Pass {
    let spec = o.windows.as_ref();
    // Window only: each block's upstream part alone until its plant has settled before the
    // window (per block, so that the result does not depend on how blocks share threads).
    let splits: Vec<_> = which.iter().map(|s| plant_split(m, s)).collect();
    let mut switch: Vec<Option<u64>> = splits
        .iter()
        .map(|sp| {
            sp.as_ref()
                .filter(|_| o.window_only)
                .map(|x| ((o.window_s[0] - x.2) / o.cycle_s).floor())
                .filter(|&c| c > 0.0)
                .map(|c| c as u64)
        })
        .collect();
    let plant_from_s = switch.iter().flatten().min().map(|&c| c as f64 * o.cycle_s);
    let mut blocks: Vec<Block> = which
        .iter()
        .zip(&splits)
        .zip(&switch)
        .map(|((s, sp), sw)| match (sw, sp) {
            (Some(_), Some((up, _, _))) => Block::new(m, up.clone(), None),
            _ => Block::new(m, s.clone(), spec),
        })
        .collect();
    let mut reduced = switch.iter().any(Option::is_some);
    let last = steps.last().map_or(0, |s| s.cycle);
    let n_windowed = spec.map_or(0, |w| w.rpe.len() + 1);
    let mut windowed = vec![[Acc::default(); 3]; n_windowed];
    let mut samples: Vec<Sample> = Vec::new();
    let mut rows = Rows::new();
    let mut at = locate(m, &blocks);
    let mut acc = [[Acc::default(); 3]; 4];
    let mut prev: Option<(f64, Values)> = None;
    let mut envelopes = Vec::new();
    let mut p_compare = Vec::new();
    let mut filter_sigma = Vec::new();
    let mut next_env = 0.0;
    let mut last_cycle = steps.first().map_or(0, |s| s.cycle);
    let mut orbit = 0i64;
    for s in steps {
        if reduced {
            for (bi, sw) in switch.iter_mut().enumerate() {
                if sw.is_some_and(|c| s.cycle >= c) {
                    *sw = None;
                    blocks[bi] = expand(m, which[bi].clone(), &blocks[bi], spec);
                }
            }
            if switch.iter().all(Option::is_none) {
                reduced = false;
                at = locate(m, &blocks);
            }
        }
        let n = (s.cycle - last_cycle) as u32;
        let t = s.cycle as f64 * o.cycle_s;
        let g: &StepGains = gains.step(s, n, std::ptr::eq(s, steps.last().unwrap_or(s)));
        match spec {
            None => {
                for b in blocks.iter_mut() {
                    b.propagate(n, o.cycle_s);
                }
            }
            Some(sp) => {
                // Piecewise, stopping at every window boundary to read and restart the sums.
                let mut cur = last_cycle;
                while cur < s.cycle {
                    let nb = sp.next_boundary(cur);
                    let stop = nb.min(s.cycle);
                    for b in blocks.iter_mut() {
                        b.propagate((stop - cur) as u32, o.cycle_s);
                    }
                    cur = stop;
                    if cur == nb {
                        for b in blocks.iter_mut() {
                            if let Some(w) = b.win.as_mut() {
                                w.boundary(sp, cur, last, &b.p, &b.x, &mut samples);
                            }
                        }
                        for (ax, w, mean, var) in samples.drain(..) {
                            windowed[w][ax].sample(mean, var);
                        }
                    }
                }
            }
        }
        last_cycle = s.cycle;
        let k_orbit = (t / m.orbit_period_s).floor() as i64;
        if k_orbit != orbit {
            orbit = k_orbit;
            for &(st, var) in &m.per_orbit {
                for b in blocks.iter_mut() {
                    b.redraw(st, var);
                }
            }
        }
        if reduced {
            rows.apply(m, &mut blocks, g, s, t);
            continue;
        }
        let before = values(&blocks, &at);
        accumulate(&mut acc, prev.as_ref(), (t, &before), o.window_s);
        rows.apply(m, &mut blocks, g, s, t);
        let after = values(&blocks, &at);
        // A window-only pass's envelopes cover the window (before it the plant is settling).
        let env_on = !o.window_only || t >= o.window_s[0];
        if o.envelope_interval_s > 0.0 && env_on && t >= next_env {
            envelopes.push(EnvelopeRow {
                t_s: t,
                values: after,
            });
            while next_env <= t {
                next_env += o.envelope_interval_s;
            }
            let p_post = gains.p_post();
            if o.compare_p {
                p_compare.push((t, p_post, filter_block(&blocks)));
            }
            filter_sigma.push((t, std::array::from_fn(|i| p_post[(i, i)].max(0.0).sqrt())));
        }
        prev = Some((t, after));
    }
    Pass {
        acc,
        envelopes,
        steps: steps.len(),
        p_compare,
        filter_sigma,
        // The flight software's P after the last update.
        filter_p_end: gains.p_post(),
        windowed,
        plant_from_s,
    }
}

/// A step's measurement rows (buffers reused from step to step).
struct Rows {
    /// The filter's part of each ES row ([`filter_row`]).
    h: [Vec<(usize, f64)>; 2],
    es: [Vec<(usize, f64)>; 2],
    one: Vec<(usize, f64)>,
}

impl Rows {
    fn new() -> Rows {
        Rows {
            h: [filter_row(0), filter_row(1)],
            es: Default::default(),
            one: Vec::new(),
        }
    }

    /// The step's ES, DSS and SPS updates on every block, in the flight software's order.
    fn apply(&mut self, m: &Model, blocks: &mut [Block], g: &StepGains, s: &Step, t: f64) {
        row_coeffs(m, &self.h[0], 0, t, &mut self.es[0]);
        row_coeffs(m, &self.h[1], 1, t, &mut self.es[1]);
        let k_es = [g.es.column(0).into_owned(), g.es.column(1).into_owned()];
        let r_es = [m.es[0].noise_var, m.es[1].noise_var];
        for b in blocks.iter_mut() {
            b.update(&k_es, &self.es, &r_es);
        }
        if let (true, Some(k)) = (s.dss, g.dss) {
            self.one.clear();
            self.one.push((E0 + idx::ATT.start + 2, -1.0));
            push_terms(&m.dss.terms, m.omega0_rad_s, t, &mut self.one);
            for b in blocks.iter_mut() {
                b.update(&[k], std::slice::from_ref(&self.one), &[m.dss.noise_var]);
            }
        }
        if let (true, Some(k)) = (s.sps, g.sps) {
            // ν = −e_ω0E + v, the truth's noise the filter's own (module docs).
            self.one.clear();
            self.one.push((E0 + idx::OMEGA0E.start, -1.0));
            for b in blocks.iter_mut() {
                b.update(&[k], std::slice::from_ref(&self.one), &[m.sps_noise_var]);
            }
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

/// (block, local index, the local index of the orbit-frame error it is
/// offset by) of every quantity and axis: the knowledge error is `e_att − δ`
/// ([`Model::frame_error`]; δ couples to the attitude, so one block holds both).
type Where = [[(usize, usize, Option<usize>); 3]; 4];

fn locate(m: &Model, blocks: &[Block]) -> Where {
    let mut w = [[(0, 0, None); 3]; 4];
    for (q, (_, start)) in QUANTITIES.iter().enumerate() {
        for (ax, slot) in w[q].iter_mut().enumerate() {
            for (bi, b) in blocks.iter().enumerate() {
                if let Some(l) = b.local[start + ax] {
                    let off = if q == 0 { m.frame_error[ax] } else { None };
                    *slot = (bi, l, off.and_then(|g| b.local[g]));
                }
            }
        }
    }
    w
}

/// (mean, σ) of every quantity and axis.
fn values(blocks: &[Block], w: &Where) -> Values {
    w.map(|q| {
        q.map(|(bi, l, off)| {
            let b = &blocks[bi];
            let (mut mean, mut var) = (b.x[l], b.p[(l, l)]);
            if let Some(d) = off {
                mean -= b.x[d];
                var += b.p[(d, d)] - 2.0 * b.p[(l, d)];
            }
            (mean, var.max(0.0).sqrt())
        })
    })
}

/// Trapezoid from the previous step's posterior to this step's prior, clipped to the window.
fn accumulate(
    acc: &mut [[Acc; 3]; 4],
    prev: Option<&(f64, Values)>,
    now: (f64, &Values),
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
