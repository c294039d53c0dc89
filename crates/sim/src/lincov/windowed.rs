//! The windowed indices by LinCov: RPE and PDE of the pointing error
//! (docs/model.md#lincov), the same definitions as the Monte Carlo's
//! ([`crate::metrics::windowed`]), from the joint covariance and its
//! cross-covariances with window sums, exactly (no spectral approximation).
//!
//! ## Window sums as states
//!
//! For one axis of the pointing error `α = c X` (c picks the state) and a
//! window of n cycles, the sum `z = Σ_{j} α(t_j)` over the window's cycles
//! is carried as an extra scalar beside the block's state, through its mean
//! `m_z`, variance `V_z` and cross-covariance row `C_z = Cov(z, X)` (never
//! a dense augmentation). Over m cycles without update, with
//! `X ← Φ_m X + w` (the block's `Φ`, dynamic part `d`; the random constants
//! have `Φ = I`) and `z ← z + G_m X + ω`:
//!
//! ```text
//! G_m = Σ_{j=1..m} c Φ_1^j                    (the samples of the m cycles)
//! R_m = Cov(ω, w),  V_m = Var(ω)              by the per-cycle recursion
//!   n_j = Φ_1 n_{j−1} + w_j,  s_j = s_{j−1} + c n_j:
//!   Q_j = Φ_1 Q_{j−1} Φ_1ᵀ + Q_1,  R_j = R_{j−1} Φ_1ᵀ + c Q_j,
//!   V_j = V_{j−1} + 2 R_{j−1} Φ_1ᵀ cᵀ + c Q_j cᵀ
//! C_z,d ← (C_z,d + G P_dd) Φᵀ + R_m,   C_z,c ← C_z,c + G P_dc
//! V_z   ← V_z + 2 G C_z,dᵀ + G P_dd Gᵀ + V_m,   m_z ← m_z + G x_d
//! ```
//!
//! (P, x before the propagation). An update `X⁺ = X + U (C X + v)` leaves
//! z alone and moves its cross-covariance: `C_z ← C_z + (C_z Cᵀ) Uᵀ`; a
//! state redrawn at an orbit boundary zeroes its column.
//!
//! ## RPE (trailing window of n cycles)
//!
//! `RPE = α(t) − z/n` at the window's last cycle:
//! `E = c x − m_z/n`, `Var = c P cᵀ − 2 C_z cᵀ / n + V_z / n²`. The windows
//! are laid back to back from the first steady-state cycle; each window's
//! last cycle gives one sample, and the samples are pooled as the Monte
//! Carlo pools its cycles (`μ = ⟨E⟩`, `σ² = ⟨Var + E²⟩ − μ²`): the time
//! average over the window's end times, sampled every F-th window (F the
//! largest that leaves [`RPE_SAMPLES`] samples; the sums of the windows in
//! between are not run). Measured on the paper's scenario against every
//! window (F = 1): see docs/model.md#lincov.
//!
//! ## PDE (block means L blocks apart)
//!
//! Blocks of n_w cycles from the first steady-state cycle, `ē_b = z/n_w`.
//! At the end of every F-th block a copy `y = ē_b` is frozen (a random
//! constant: `C_y,d ← C_y,d Φᵀ`, its row moved by updates like any other),
//! with `E_y = Cov(z, y)` kept while z runs (`E_y ← E_y + G C_y,dᵀ`, 0 at
//! each reset of z). At the end of block b + L:
//! `PDE = ē_{b+L} − y`, `E = m_z/n_w − ȳ`,
//! `Var = V_z/n_w² − 2 E_y/n_w + V_y`. F = ⌈L/4⌉ (+1 when it divides L, so
//! the sampled orbit phases drift from orbit to orbit): at most 5 copies
//! alive, and the time average over b is sampled every F blocks (4 per
//! separation) instead of every block — a quadrature of a smooth function
//! of the orbit phase. Measured on the paper's scenario against every 8th
//! block: within 0.5 % (yaw), 0.04 % (pitch), 0.01 % (roll); F = 1 is exact
//! (the random-walk closed form, `tests/lincov.rs`).

use super::engine::{ByCycles, Disc};
use super::kernels;
use nalgebra::{DMatrix, DVector};

/// The windows, in flight-software cycles, and where they start.
#[derive(Clone, Debug, PartialEq)]
pub struct WindowSpec {
    /// RPE window lengths, cycles.
    pub rpe: Vec<usize>,
    /// PDE block length, cycles.
    pub pde_block: usize,
    /// PDE separation, blocks.
    pub pde_lag_blocks: usize,
    /// Freeze a PDE copy every this many blocks (0: [`default_stride`]).
    pub pde_stride: usize,
    /// Sample every this many RPE windows (0: [`WindowSpec::rpe_stride`]'s default).
    pub rpe_stride: usize,
    /// The first steady-state cycle.
    pub start_cycle: u64,
    /// The last cycle of the run (for the default RPE stride).
    pub end_cycle: u64,
}

/// RPE samples per window length over the steady window, at least (the
/// default stride): the time average of a window's variance, a smooth
/// function of the orbit phase, sampled every F-th window (the orbit period
/// is not a multiple of it, so the sampled phases drift from orbit to orbit).
pub const RPE_SAMPLES: u64 = 4000;

/// PDE samples per separation.
pub const PDE_SAMPLES_PER_LAG: usize = 4;

/// The PDE stride F for a lag of L blocks: ⌈L/4⌉, plus 1 when it divides L
/// (and is not 1: every block).
pub fn default_stride(lag: usize) -> usize {
    let f = lag.div_ceil(PDE_SAMPLES_PER_LAG).max(1);
    if f > 1 && lag.is_multiple_of(f) {
        f + 1
    } else {
        f
    }
}

impl WindowSpec {
    /// The RPE stride for windows of `n` cycles: `rpe_stride`, or the
    /// largest F that leaves [`RPE_SAMPLES`] samples.
    pub fn rpe_stride(&self, n: u64) -> u64 {
        if self.rpe_stride != 0 {
            return self.rpe_stride as u64;
        }
        let windows = self.end_cycle.saturating_sub(self.start_cycle) / n.max(1);
        (windows / RPE_SAMPLES).max(1)
    }

    fn stride(&self) -> usize {
        if self.pde_stride == 0 {
            default_stride(self.pde_lag_blocks)
        } else {
            self.pde_stride
        }
    }

    /// Window lengths: the RPE windows, then the PDE block.
    fn lengths(&self) -> impl Iterator<Item = u64> + '_ {
        self.rpe
            .iter()
            .chain(std::iter::once(&self.pde_block))
            .map(|&n| n.max(1) as u64)
    }

    /// The first window boundary after `cycle` that matters (boundaries at
    /// `start − 1 + j n` for every length n): of an RPE window with stride F
    /// only those that end or start a sampled window, j mod F ∈ {0, 1}; of
    /// the PDE blocks only those that end or start a block whose sum is
    /// needed (it freezes a copy, j mod F = 0, or reads one, j − L mod F = 0:
    /// [`BlockWindows::boundary`]), j mod F ∈ {0, 1} or j − L mod F ∈ {0, 1}.
    pub fn next_boundary(&self, cycle: u64) -> u64 {
        let origin = self.start_cycle.saturating_sub(1);
        if cycle < origin {
            return origin;
        }
        let n_rpe = self.rpe.len();
        let lag = self.pde_lag_blocks as u64;
        self.lengths()
            .enumerate()
            .map(|(w, n)| {
                let j = (cycle - origin) / n + 1;
                let next = if w < n_rpe {
                    next_in_classes(j, self.rpe_stride(n), &[0, 1])
                } else {
                    next_in_classes(j, self.stride() as u64, &[0, 1, lag, lag + 1])
                };
                origin + next * n
            })
            .min()
            .unwrap_or(u64::MAX)
    }
}

/// The smallest `j' ≥ j` with `j' ≥ o` and `j' ≡ o (mod f)` for some offset `o`.
fn next_in_classes(j: u64, f: u64, offsets: &[u64]) -> u64 {
    let f = f.max(1);
    offsets
        .iter()
        .map(|&o| {
            if j <= o {
                o
            } else {
                o + (j - o).div_ceil(f) * f
            }
        })
        .min()
        .unwrap_or(j)
}

/// A window sum (or a frozen copy): mean, variance, cross-covariance row.
#[derive(Clone, Debug)]
struct Sum {
    c: DVector<f64>,
    v: f64,
    m: f64,
}

impl Sum {
    fn zero(k: usize) -> Sum {
        Sum {
            c: DVector::zeros(k),
            v: 0.0,
            m: 0.0,
        }
    }
    fn reset(&mut self) {
        self.c.fill(0.0);
        self.v = 0.0;
        self.m = 0.0;
    }
}

/// A frozen PDE block mean, per axis of the block: the copy and `Cov(z_pde, y)`.
#[derive(Clone, Debug)]
struct Slot {
    block: u64,
    y: Vec<Sum>,
    e: Vec<f64>,
}

/// One block's accumulation matrices over m cycles, per axis: `G_m`, `R_m` (dynamic part), `V_m`.
struct AccDisc {
    g: Vec<DVector<f64>>,
    r: Vec<DVector<f64>>,
    v: Vec<f64>,
}

/// A sample of an index on one axis: (axis, index slot, mean, variance).
pub type Sample = (usize, usize, f64, f64);

/// The windowed sums of one block.
pub struct BlockWindows {
    /// (global axis, local state index) of the pointing-error axes in the block.
    axes: Vec<(usize, usize)>,
    /// Per window (RPE windows, then the PDE block), per axis.
    sums: Vec<Vec<Sum>>,
    slots: Vec<Slot>,
    cache: ByCycles<AccDisc>,
    /// Whether the sums run (from the first boundary at or after the one before the first
    /// steady cycle).
    active: bool,
    /// Per window: a boundary of its own has restarted its sum (its next boundary reads it).
    started: Vec<bool>,
    /// Per window: its current window is sampled (RPE: every F-th; PDE: always), so its sums run.
    live: Vec<bool>,
    k: usize,
    nd: usize,
    scratch: DVector<f64>,
    scratch_c: DVector<f64>,
    tmp: Vec<f64>,
}

fn dot(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(x, y)| x * y).sum()
}

impl BlockWindows {
    /// For a block of `k` states (`nd` dynamic) whose pointing-error axes are `axes`.
    pub fn new(spec: &WindowSpec, axes: Vec<(usize, usize)>, k: usize, nd: usize) -> Self {
        let n_win = spec.rpe.len() + 1;
        BlockWindows {
            sums: vec![vec![Sum::zero(k); axes.len()]; n_win],
            axes,
            slots: Vec::new(),
            cache: ByCycles::default(),
            active: false,
            started: vec![false; n_win],
            live: vec![true; n_win],
            k,
            nd,
            scratch: DVector::zeros(nd),
            scratch_c: DVector::zeros(k.saturating_sub(nd)),
            tmp: vec![0.0; nd],
        }
    }

    /// Whether the block holds a pointing-error axis.
    pub fn any(&self) -> bool {
        !self.axes.is_empty()
    }

    /// `G_m`, `R_m`, `V_m` per axis by the per-cycle recursion from the
    /// block's one-cycle `Φ_1`, `Q_1` (`d1`), once per m.
    fn disc(&mut self, m: u32, d1: &Disc) -> &AccDisc {
        let (nd, axes) = (self.nd, &self.axes);
        let (phi1, q1) = (&d1.phi, &d1.q);
        self.cache.get_or_insert_with(m, || {
            let mut out = AccDisc {
                g: Vec::new(),
                r: Vec::new(),
                v: Vec::new(),
            };
            for &(_, l) in axes {
                let mut phi_j = DMatrix::<f64>::identity(nd, nd);
                let mut q_j = DMatrix::<f64>::zeros(nd, nd);
                let mut g = DVector::<f64>::zeros(nd);
                let mut r = DVector::<f64>::zeros(nd);
                let mut v = 0.0;
                for _ in 0..m {
                    phi_j = phi1 * &phi_j;
                    q_j = phi1 * &q_j * phi1.transpose() + q1;
                    // R_{j−1} Φ_1ᵀ (a row: Φ_1 R_{j−1}ᵀ as a column).
                    let rp = phi1 * &r;
                    v += 2.0 * rp[l] + q_j[(l, l)];
                    r = rp + q_j.column(l);
                    g += phi_j.row(l).transpose();
                }
                out.g.push(g);
                out.r.push(r);
                out.v.push(v);
            }
            out
        })
    }

    /// Before the block's `P ← Φ P Φᵀ + Q` over `m` cycles (`p`, `x` the
    /// values before it, `dm` the block's model over the m cycles, `d1` over
    /// one): move the sums and copies. Allocation-free after the first call
    /// per m (column-major kernels, [`kernels`]).
    pub fn propagate(&mut self, m: u32, d1: &Disc, dm: &Disc, p: &DMatrix<f64>, x: &DVector<f64>) {
        if !self.active || self.axes.is_empty() || m == 0 {
            return;
        }
        let (nd, k) = (self.nd, self.k);
        self.disc(m, d1);
        let Some(d) = self.cache.get(m) else {
            return;
        };
        let ps = p.as_slice();
        let phs = dm.phi.as_slice();
        let gp = self.scratch.as_mut_slice();
        let gpc = self.scratch_c.as_mut_slice();
        let any_live = self.live.iter().any(|l| *l);
        // E is read at the end of a PDE block whose sum runs (and reset at its start).
        let pde_live = self.live.last().copied().unwrap_or(false);
        for (j, _) in self.axes.iter().enumerate() {
            let g = d.g[j].as_slice();
            // The copies: E ← E + G C_y,dᵀ, then C_y,d ← Φ C_y,d.
            for slot in self.slots.iter_mut() {
                let c = slot.y[j].c.as_mut_slice();
                if pde_live {
                    slot.e[j] += dot(g, &c[..nd]);
                }
                kernels::mat_vec(phs, nd, &c[..nd], &mut self.tmp);
                c[..nd].copy_from_slice(&self.tmp);
            }
            if !any_live {
                continue;
            }
            // G P_dd (P symmetric: Σ_l P[:, l] g_l), G P_dc, G x_d, G P_dd Gᵀ.
            kernels::row_times(ps, k, nd, g, gp);
            for (c, o) in gpc.iter_mut().enumerate() {
                let col = &ps[(nd + c) * k..(nd + c) * k + nd];
                *o = dot(col, g);
            }
            let gx = dot(g, &x.as_slice()[..nd]);
            let gpg = dot(g, gp);
            let r = d.r[j].as_slice();
            for (sums, _) in self.sums.iter_mut().zip(&self.live).filter(|(_, l)| **l) {
                let s = &mut sums[j];
                let c = s.c.as_mut_slice();
                s.v += 2.0 * dot(g, &c[..nd]) + gpg + d.v[j];
                s.m += gx;
                kernels::add(c, gp, nd);
                // C_d ← Φ C_d + R (as a column).
                kernels::mat_vec(phs, nd, &c[..nd], &mut self.tmp);
                c[..nd].copy_from_slice(&self.tmp);
                kernels::add(c, r, nd);
                for (ci, &v) in c[nd..].iter_mut().zip(gpc.iter()) {
                    *ci += v;
                }
            }
        }
    }

    /// After an update `X⁺ = X + U (C X + v)`: `B ← B + (B Cᵀ) Uᵀ` for every
    /// row B. `u`: (local row, gain per measurement), `cl`: per measurement (local, coefficient).
    pub fn update(&mut self, u: &[(usize, [f64; 2])], cl: &[Vec<(usize, f64)>]) {
        if !self.active {
            return;
        }
        let apply = |b: &mut DVector<f64>| {
            let mut bc = [0.0; 2];
            for (a, row) in cl.iter().enumerate() {
                bc[a] = row.iter().map(|&(l, v)| v * b[l]).sum();
            }
            for &(li, g) in u {
                b[li] += (0..cl.len()).map(|a| g[a] * bc[a]).sum::<f64>();
            }
        };
        for (sums, _) in self.sums.iter_mut().zip(&self.live).filter(|(_, l)| **l) {
            for s in sums.iter_mut() {
                apply(&mut s.c);
            }
        }
        for slot in self.slots.iter_mut() {
            for y in slot.y.iter_mut() {
                apply(&mut y.c);
            }
        }
    }

    /// A state redrawn (independent of everything before): its column.
    pub fn redraw(&mut self, l: usize) {
        for sums in self.sums.iter_mut() {
            for s in sums.iter_mut() {
                s.c[l] = 0.0;
            }
        }
        for slot in self.slots.iter_mut() {
            for y in slot.y.iter_mut() {
                y.c[l] = 0.0;
            }
        }
    }

    /// Whether PDE block `b` freezes a copy: every F-th block whose partner,
    /// L blocks on, ends by the last cycle.
    fn freezes(&self, spec: &WindowSpec, b: u64, origin: u64, last_cycle: u64) -> bool {
        let (n, lag) = (spec.pde_block.max(1) as u64, spec.pde_lag_blocks as u64);
        b.is_multiple_of(spec.stride() as u64) && origin + (b + 1 + lag) * n <= last_cycle
    }

    /// At window boundary `cycle` (after the propagation to it): read the
    /// windows that end there, freeze and release PDE copies, restart the
    /// sums. Samples go to `out` as (axis, index, mean, var), index `w` for
    /// RPE window w, `rpe.len()` for PDE. `last_cycle`: no copy is frozen
    /// whose partner block would end after it.
    pub fn boundary(
        &mut self,
        spec: &WindowSpec,
        cycle: u64,
        last_cycle: u64,
        p: &DMatrix<f64>,
        x: &DVector<f64>,
        out: &mut Vec<Sample>,
    ) {
        if self.axes.is_empty() {
            return;
        }
        let origin = spec.start_cycle.saturating_sub(1);
        if cycle < origin {
            return;
        }
        self.active = true;
        let n_rpe = spec.rpe.len();
        for (w, n) in spec.lengths().enumerate() {
            if !(cycle - origin).is_multiple_of(n) {
                continue;
            }
            let j_win = (cycle - origin) / n;
            if self.started[w] && j_win >= 1 && self.live[w] {
                let nf = n as f64;
                if w < n_rpe {
                    for (j, &(ax, l)) in self.axes.iter().enumerate() {
                        let s = &self.sums[w][j];
                        let mean = x[l] - s.m / nf;
                        let var = p[(l, l)] - 2.0 * s.c[l] / nf + s.v / (nf * nf);
                        out.push((ax, w, mean, var.max(0.0)));
                    }
                } else {
                    let b = j_win - 1;
                    let lag = spec.pde_lag_blocks as u64;
                    if let Some(pos) = self.slots.iter().position(|s| s.block + lag == b) {
                        let slot = self.slots.swap_remove(pos);
                        for (j, &(ax, _)) in self.axes.iter().enumerate() {
                            let s = &self.sums[w][j];
                            let y = &slot.y[j];
                            let mean = s.m / nf - y.m;
                            let var = s.v / (nf * nf) - 2.0 * slot.e[j] / nf + y.v;
                            out.push((ax, w, mean, var.max(0.0)));
                        }
                    }
                    if self.freezes(spec, b, origin, last_cycle) {
                        let y = self.sums[w]
                            .iter()
                            .map(|s| Sum {
                                c: &s.c / nf,
                                v: s.v / (nf * nf),
                                m: s.m / nf,
                            })
                            .collect();
                        self.slots.push(Slot {
                            block: b,
                            y,
                            e: vec![0.0; self.axes.len()],
                        });
                    }
                    for slot in self.slots.iter_mut() {
                        slot.e.fill(0.0);
                    }
                }
            }
            for s in self.sums[w].iter_mut() {
                s.reset();
            }
            self.started[w] = true;
            self.live[w] = if w < n_rpe {
                j_win.is_multiple_of(spec.rpe_stride(n))
            } else {
                // Block j_win's sum is needed when it freezes a copy or a copy is read at its end.
                let lag = spec.pde_lag_blocks as u64;
                self.freezes(spec, j_win, origin, last_cycle)
                    || self.slots.iter().any(|s| s.block + lag == j_win)
            };
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn boundaries_of_every_window_from_the_cycle_before_the_start() {
        let spec = WindowSpec {
            rpe: vec![3, 5],
            pde_block: 4,
            pde_lag_blocks: 2,
            pde_stride: 0,
            rpe_stride: 0,
            start_cycle: 10,
            end_cycle: 10 + 3 * 4000 * 7 + 2,
        };
        // Every window sampled: every boundary.
        let every = WindowSpec {
            rpe_stride: 1,
            ..spec.clone()
        };
        assert_eq!(every.next_boundary(0), 9);
        assert_eq!(every.next_boundary(9), 12);
        assert_eq!(every.next_boundary(12), 13);
        assert_eq!(every.next_boundary(13), 14);
        assert_eq!(every.next_boundary(14), 15);
        // Strides 7 and 4: of the RPE windows only the boundaries j mod F ∈ {0, 1}
        // (3-cycle: 12, 30, 33; 5-cycle: 14, 29, 34), the PDE blocks' all (13, 17, …).
        assert_eq!(spec.next_boundary(9), 12);
        assert_eq!(spec.next_boundary(13), 14);
        assert_eq!(spec.next_boundary(14), 17);
        assert_eq!(spec.next_boundary(25), 29);
        assert_eq!(spec.next_boundary(29), 30);
        assert_eq!(spec.next_boundary(30), 33);
        assert_eq!(spec.rpe_stride(3), 7);
        assert_eq!(spec.rpe_stride(5), 4);
        assert_eq!(spec.rpe_stride(100_000), 1);
        assert_eq!(default_stride(608), 153);
        assert_eq!(default_stride(1), 1);
        assert_eq!(default_stride(3), 1);
        assert_eq!(default_stride(8), 3);
    }
}
