//! The horizon problem of `predictive` and a small dedicated solver for it: a primal-dual
//! interior-point method (Mehrotra's predictor-corrector, as in Nocedal & Wright, "Numerical
//! Optimization", 2nd ed., Alg. 16.4, and CVXOPT's `coneqp`) whose Newton steps are computed by
//! a Riccati recursion over the horizon (Rao, Wright & Rawlings, "Application of interior-point
//! methods to model predictive control", JOTA 1998): O(M) work per step, exact, no allocation,
//! a fixed iteration cap. Every array lives in [`Workspace`] or [`Iterates`].
//!
//! ## The problem (degrees, seconds)
//!
//! Knots `j = 1..M` every `h`; the cabin's acceleration is constant on each interval (`a_j`,
//! written `ã_j = a_j h` [deg/s], the rate change over it), so the path is exact for the drive
//! between knots. State per knot: the deviation from the forecast true angle
//! `e_j = theta_j - theta^_j` [deg] and the rate `v_j` [deg/s].
//!
//! ```text
//! minimise  sum_j h w_r (Om_j v_j)^2 + sum_j (w_a / h) ã_j^2 + sum_j h w_d (e_j - u_j)^2
//!           + w_T (e_M - u_M)^2 + sum_j h (w_t1 s_j + w_t2 s_j^2) + w_p p
//! s.t.      e_{j+1} = e_j + h v_j + (h/2) ã_j + (theta^_j - theta^_{j+1})   (dynamics; e_0, v_0
//!           v_{j+1} = v_j + ã_j                                             the cabin's state)
//!           |ã_j| <= A h,  |v_j| <= V                                       (tilt drive limits)
//!           |e_j| <= c_j + s_j,  s_j >= 0                                   (soft CAZ tube)
//!           |Om_j v_j| <= p                                                 (peak of Omega theta_dot)
//! ```
//!
//! `Om_j` is the forecast arm rate [rad/s], `u_j` the preferred deviation, `c_j` the tube's
//! half-width. The tube is soft (slack `s_j`, a large penalty), so the problem is feasible
//! whatever the forecast; the other constraints are always satisfiable (the cabin's present rate
//! is within `V`).
//!
//! ## The Newton step
//!
//! With the inequality multipliers eliminated, each step is an equality-constrained QP in the
//! stage form of optimal control: input `ã_j`, state `(e_j, v_j)`, dynamics as above. The slack
//! `s_j` is eliminated per stage (it meets only `e_j`); the peak variable `p` couples the stages
//! and is handled by bordering: the step is affine in `dp`, computed by two linear passes of the
//! same Riccati factorisation, and `dp` then solves one scalar equation.

// Index loops over several parallel per-knot arrays read more plainly than zipped iterators.
#![allow(clippy::needless_range_loop)]

/// Most knots a horizon holds.
pub const MAX_KNOTS: usize = 40;
/// Inequality rows per knot.
const NI: usize = 9;

/// Weights of the objective (all >= 0; see the module docs).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Weights {
    /// `w_r`: the squared cross-coupled product `Omega theta_dot`.
    pub rate: f64,
    /// `w_p`: its peak over the horizon.
    pub peak: f64,
    /// `w_a`: the squared acceleration.
    pub acc: f64,
    /// `w_d`: the squared distance from the preferred deviation.
    pub deviation: f64,
    /// `w_T`: the same at the end of the horizon.
    pub terminal: f64,
    /// `w_t1`: linear penalty per degree outside the tube (per second of horizon).
    pub tube_linear: f64,
    /// `w_t2`: quadratic penalty (must be > 0).
    pub tube_quadratic: f64,
}

/// One horizon problem.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Problem {
    /// Knots `M` (<= [`MAX_KNOTS`]).
    pub knots: usize,
    /// Knot interval `h` [s].
    pub h_s: f64,
    /// The cabin's present deviation `e_0` [deg] and rate `v_0` [deg/s].
    pub e0_deg: f64,
    /// See `e0_deg`.
    pub v0_deg_s: f64,
    /// `theta^_j - theta^_{j+1}`, j = 0..M-1 (`theta^_0` the present true angle) [deg].
    pub dtheta_deg: [f64; MAX_KNOTS],
    /// Forecast arm rate at knot `j + 1` [rad/s].
    pub omega_rad_s: [f64; MAX_KNOTS],
    /// Tube half-width at knot `j + 1` [deg].
    pub caz_deg: [f64; MAX_KNOTS],
    /// Preferred deviation at knot `j + 1` [deg].
    pub u_pref_deg: [f64; MAX_KNOTS],
    /// Tilt acceleration limit `A` [deg/s^2] and rate limit `V` [deg/s] (finite, > 0).
    pub acc_max_deg_s2: f64,
    /// See `acc_max_deg_s2`.
    pub rate_max_deg_s: f64,
    /// Objective weights.
    pub weights: Weights,
}

impl Problem {
    /// No knots (a placeholder before the first replan).
    pub const EMPTY: Problem = Problem {
        knots: 0,
        h_s: 0.1,
        e0_deg: 0.0,
        v0_deg_s: 0.0,
        dtheta_deg: [0.0; MAX_KNOTS],
        omega_rad_s: [0.0; MAX_KNOTS],
        caz_deg: [0.0; MAX_KNOTS],
        u_pref_deg: [0.0; MAX_KNOTS],
        acc_max_deg_s2: 1.0,
        rate_max_deg_s: 1.0,
        weights: Weights {
            rate: 0.0,
            peak: 0.0,
            acc: 0.0,
            deviation: 0.0,
            terminal: 0.0,
            tube_linear: 0.0,
            tube_quadratic: 1.0,
        },
    };
}

/// Solver settings.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Settings {
    /// Iteration cap.
    pub max_iterations: u32,
    /// Tolerance on the residuals (relative to 1 + the data's size) and on the duality gap.
    pub tolerance: f64,
}

impl Default for Settings {
    fn default() -> Self {
        Settings {
            max_iterations: 40,
            tolerance: 1e-9,
        }
    }
}

/// The primal solution of the last solve (per knot `j`, for knot `j + 1`).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Iterates {
    /// Rate change `ã_j` [deg/s] on interval `j`.
    pub a: [f64; MAX_KNOTS],
    /// Deviation `e_{j+1}` [deg].
    pub e: [f64; MAX_KNOTS],
    /// Rate `v_{j+1}` [deg/s].
    pub v: [f64; MAX_KNOTS],
}

impl Iterates {
    /// All zero.
    pub const ZERO: Iterates = Iterates {
        a: [0.0; MAX_KNOTS],
        e: [0.0; MAX_KNOTS],
        v: [0.0; MAX_KNOTS],
    };

    /// Rate change `ã_j` [deg/s] on interval `j`.
    pub fn rate_step_deg_s(&self, j: usize) -> f64 {
        self.a[j]
    }

    /// Deviation `e_{j+1}` [deg].
    pub fn deviation_deg(&self, j: usize) -> f64 {
        self.e[j]
    }

    /// Rate `v_{j+1}` [deg/s].
    pub fn rate_deg_s(&self, j: usize) -> f64 {
        self.v[j]
    }
}

/// Outcome of a solve.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Outcome {
    /// The residuals and the duality gap met the tolerance.
    pub converged: bool,
    /// Iterations run.
    pub iterations: u32,
    /// Final primal residual (equalities and inequalities, inf-norm).
    pub primal_residual: f64,
    /// Final dual residual (inf-norm).
    pub dual_residual: f64,
}

impl Outcome {
    /// Before any solve.
    pub const NONE: Outcome = Outcome {
        converged: false,
        iterations: 0,
        primal_residual: 0.0,
        dual_residual: 0.0,
    };
}

/// A point of the primal-dual iteration (or a step of it).
#[derive(Clone, Copy)]
struct Point {
    a: [f64; MAX_KNOTS],
    e: [f64; MAX_KNOTS],
    v: [f64; MAX_KNOTS],
    s: [f64; MAX_KNOTS],
    p: f64,
    /// Multipliers of the two dynamics rows per knot.
    ne: [f64; MAX_KNOTS],
    nv: [f64; MAX_KNOTS],
    /// Inequality slacks `w = g - G x >= 0` and multipliers `l >= 0`, NI rows per knot.
    w: [[f64; NI]; MAX_KNOTS],
    l: [[f64; NI]; MAX_KNOTS],
}

impl Point {
    const ZERO: Point = Point {
        a: [0.0; MAX_KNOTS],
        e: [0.0; MAX_KNOTS],
        v: [0.0; MAX_KNOTS],
        s: [0.0; MAX_KNOTS],
        p: 0.0,
        ne: [0.0; MAX_KNOTS],
        nv: [0.0; MAX_KNOTS],
        w: [[0.0; NI]; MAX_KNOTS],
        l: [[0.0; NI]; MAX_KNOTS],
    };
}

/// Scratch space of one solve (on the caller's stack; no heap).
pub struct Workspace {
    pt: Point,
    step: Point,
    aff: Point,
    /// Residuals: dual per variable, dynamics per row, inequality per row.
    rd: Point,
    fac: Factor,
}

/// The factorised Newton system at a point.
#[derive(Clone, Copy)]
struct Factor {
    /// Riccati factor per stage: gain `K_j` (2), `1 / g_j`, `S_j` (3 entries: ee, ev, vv).
    gain: [[f64; 2]; MAX_KNOTS],
    ginv: [f64; MAX_KNOTS],
    s_mat: [[f64; 3]; MAX_KNOTS],
    /// Reduced quadratic per stage: `H_aa`, `H_ee'` (slack eliminated), `H_vv`, and the slack's
    /// `H_ss`, `H_es`, the peak coupling `H_vp`; `H_pp`.
    h_aa: [f64; MAX_KNOTS],
    h_ee: [f64; MAX_KNOTS],
    h_vv: [f64; MAX_KNOTS],
    h_ss: [f64; MAX_KNOTS],
    h_es: [f64; MAX_KNOTS],
    h_vp: [f64; MAX_KNOTS],
    h_pp: f64,
    /// The p-column response of the Newton step (per unit `dp`).
    col_e: [f64; MAX_KNOTS],
    col_v: [f64; MAX_KNOTS],
    col_a: [f64; MAX_KNOTS],
    col_dot: f64,
}

impl Workspace {
    /// A zeroed workspace.
    pub const fn new() -> Self {
        Workspace {
            pt: Point::ZERO,
            step: Point::ZERO,
            aff: Point::ZERO,
            rd: Point::ZERO,
            fac: Factor::ZERO,
        }
    }
}

impl Factor {
    const ZERO: Factor = Factor {
        gain: [[0.0; 2]; MAX_KNOTS],
        ginv: [0.0; MAX_KNOTS],
        s_mat: [[0.0; 3]; MAX_KNOTS],
        h_aa: [0.0; MAX_KNOTS],
        h_ee: [0.0; MAX_KNOTS],
        h_vv: [0.0; MAX_KNOTS],
        h_ss: [0.0; MAX_KNOTS],
        h_es: [0.0; MAX_KNOTS],
        h_vp: [0.0; MAX_KNOTS],
        h_pp: 0.0,
        col_e: [0.0; MAX_KNOTS],
        col_v: [0.0; MAX_KNOTS],
        col_a: [0.0; MAX_KNOTS],
        col_dot: 0.0,
    };
}

impl Default for Workspace {
    fn default() -> Self {
        Self::new()
    }
}

/// The data of the problem in the solver's terms.
struct Data {
    m: usize,
    h: f64,
    /// Diagonal of P per variable.
    pa: f64,
    pe: [f64; MAX_KNOTS],
    pv: [f64; MAX_KNOTS],
    ps: f64,
    /// Linear terms.
    qe: [f64; MAX_KNOTS],
    qs: f64,
    qp: f64,
    /// Right-hand side of the inequalities `G x <= g` per row kind (see `gx`).
    amax: f64,
    vmax: f64,
}

impl Data {
    fn new(pb: &Problem, m: usize) -> Data {
        let h = pb.h_s;
        let w = pb.weights;
        let mut d = Data {
            m,
            h,
            pa: 2.0 * w.acc / h,
            pe: [0.0; MAX_KNOTS],
            pv: [0.0; MAX_KNOTS],
            ps: 2.0 * h * w.tube_quadratic,
            qe: [0.0; MAX_KNOTS],
            qs: h * w.tube_linear,
            qp: w.peak,
            amax: pb.acc_max_deg_s2 * h,
            vmax: pb.rate_max_deg_s,
        };
        for j in 0..m {
            let om = pb.omega_rad_s[j];
            d.pv[j] = 2.0 * h * w.rate * om * om;
            d.pe[j] = 2.0 * h * w.deviation;
            d.qe[j] = -2.0 * h * w.deviation * pb.u_pref_deg[j];
        }
        d.pe[m - 1] += 2.0 * w.terminal;
        d.qe[m - 1] += -2.0 * w.terminal * pb.u_pref_deg[m - 1];
        d
    }
}

/// The inequality rows of knot `j` at `x`: `(G x)_i` and `g_i`, in the order
/// `ã <= A h, -ã <= A h, v <= V, -v <= V, e - s <= c, -e - s <= c, -s <= 0, Om v - p <= 0,
/// -Om v - p <= 0`.
#[inline]
fn gx(pb: &Problem, d: &Data, x: &Point, j: usize) -> ([f64; NI], [f64; NI]) {
    let (a, e, v, s, p) = (x.a[j], x.e[j], x.v[j], x.s[j], x.p);
    let om = pb.omega_rad_s[j];
    let c = pb.caz_deg[j];
    (
        [a, -a, v, -v, e - s, -e - s, -s, om * v - p, -om * v - p],
        [d.amax, d.amax, d.vmax, d.vmax, c, c, 0.0, 0.0, 0.0],
    )
}

/// `G' y` for knot `j`'s rows `y`: contributions to (ã, e, v, s, p).
#[inline]
fn gty(om: f64, y: &[f64; NI]) -> [f64; 5] {
    [
        y[0] - y[1],
        y[4] - y[5],
        y[2] - y[3] + om * (y[7] - y[8]),
        -y[4] - y[5] - y[6],
        -y[7] - y[8],
    ]
}

/// Residuals at `x` into `r`: dual (in the variable slots), dynamics (in `ne`/`nv` slots: the
/// row value minus its right-hand side) and inequalities (`w` slots: `G x + w - g`). Returns
/// `(max primal residual, max dual residual, mean complementarity)`.
fn residuals(pb: &Problem, d: &Data, x: &Point, r: &mut Point) -> (f64, f64, f64) {
    let (m, h) = (d.m, d.h);
    let mut rp = 0.0f64;
    let mut rdual = 0.0f64;
    let mut gap = 0.0;
    r.p = d.qp;
    for j in 0..m {
        let (e_prev, v_prev) = if j > 0 {
            (x.e[j - 1], x.v[j - 1])
        } else {
            (pb.e0_deg, pb.v0_deg_s)
        };
        // Dynamics rows: E x - b.
        r.ne[j] = x.e[j] - e_prev - h * v_prev - 0.5 * h * x.a[j] - pb.dtheta_deg[j];
        r.nv[j] = x.v[j] - v_prev - x.a[j];
        rp = rp.max(r.ne[j].abs()).max(r.nv[j].abs());
        let (g_x, g) = gx(pb, d, x, j);
        for i in 0..NI {
            r.w[j][i] = g_x[i] + x.w[j][i] - g[i];
            rp = rp.max(r.w[j][i].abs());
            gap += x.w[j][i] * x.l[j][i];
        }
        // Dual: P x + q + E' nu + G' l.
        let (ne_next, nv_next) = if j + 1 < m {
            (x.ne[j + 1], x.nv[j + 1])
        } else {
            (0.0, 0.0)
        };
        let gl = gty(pb.omega_rad_s[j], &x.l[j]);
        r.a[j] = d.pa * x.a[j] - 0.5 * h * x.ne[j] - x.nv[j] + gl[0];
        r.e[j] = d.pe[j] * x.e[j] + d.qe[j] + x.ne[j] - ne_next + gl[1];
        r.v[j] = d.pv[j] * x.v[j] + x.nv[j] - h * ne_next - nv_next + gl[2];
        r.s[j] = d.ps * x.s[j] + d.qs + gl[3];
        r.p += gl[4];
        rdual = rdual
            .max(r.a[j].abs())
            .max(r.e[j].abs())
            .max(r.v[j].abs())
            .max(r.s[j].abs());
    }
    rdual = rdual.max(r.p.abs());
    // `f64::max` passes over NaN: a broken iterate must not read as a small residual.
    let mu = gap / (NI * m) as f64;
    if !(rp + rdual + mu).is_finite() {
        return (f64::NAN, f64::NAN, f64::NAN);
    }
    (rp, rdual, mu)
}

/// Riccati factorisation of the Newton system at `x` (D = l / w), and the p-column response.
fn factor(pb: &Problem, d: &Data, x: &Point, ws: &mut Factor) {
    let (m, h) = (d.m, d.h);
    ws.h_pp = 0.0;
    for j in 0..m {
        let om = pb.omega_rad_s[j];
        let dd: [f64; NI] = core::array::from_fn(|i| x.l[j][i] / x.w[j][i]);
        ws.h_aa[j] = d.pa + dd[0] + dd[1];
        ws.h_vv[j] = d.pv[j] + dd[2] + dd[3] + om * om * (dd[7] + dd[8]);
        ws.h_ss[j] = d.ps + dd[4] + dd[5] + dd[6];
        ws.h_es[j] = -dd[4] + dd[5];
        ws.h_ee[j] = d.pe[j] + dd[4] + dd[5] - ws.h_es[j] * ws.h_es[j] / ws.h_ss[j];
        ws.h_vp[j] = om * (dd[8] - dd[7]);
        ws.h_pp += dd[7] + dd[8];
    }
    // Backward Riccati: A = [[1, h], [0, 1]], B = [h/2, 1]. S holds the cost-to-go of the state
    // after stage j, including that state's own cost.
    let (mut see, mut sev, mut svv) = (ws.h_ee[m - 1], 0.0, ws.h_vv[m - 1]);
    for j in (0..m).rev() {
        ws.s_mat[j] = [see, sev, svv];
        // S B and B' S B.
        let sb_e = see * 0.5 * h + sev;
        let sb_v = sev * 0.5 * h + svv;
        let bsb = 0.5 * h * sb_e + sb_v;
        let g = ws.h_aa[j] + bsb;
        let ginv = 1.0 / g;
        // B' S A = [sb_e, h sb_e + sb_v] (S symmetric).
        let bsa = [sb_e, h * sb_e + sb_v];
        ws.gain[j] = [-bsa[0] * ginv, -bsa[1] * ginv];
        ws.ginv[j] = ginv;
        if j > 0 {
            // S_prev = Q_prev + A' S A - (A' S B)(B' S A) / g.
            let asa_ee = see;
            let asa_ev = h * see + sev;
            let asa_vv = h * h * see + 2.0 * h * sev + svv;
            see = ws.h_ee[j - 1] + asa_ee - bsa[0] * bsa[0] * ginv;
            sev = asa_ev - bsa[0] * bsa[1] * ginv;
            svv = ws.h_vv[j - 1] + asa_vv - bsa[1] * bsa[1] * ginv;
        }
    }
    // The p-column: the step's response to a unit dp (linear term H_vp on v, no dynamics
    // residual), and its inner product with H_vp.
    let mut col = [[0.0f64; 3]; MAX_KNOTS];
    let zero = [0.0f64; MAX_KNOTS];
    linear_pass(
        d,
        ws,
        &zero,
        &zero,
        &ws.h_vp.clone(),
        &zero,
        &zero,
        &mut col,
    );
    ws.col_dot = 0.0;
    for j in 0..m {
        ws.col_a[j] = col[j][0];
        ws.col_e[j] = col[j][1];
        ws.col_v[j] = col[j][2];
        ws.col_dot += ws.h_vp[j] * ws.col_v[j];
    }
}

/// One linear pass of the factorised Newton system: minimise `1/2 dx' H dx + f' dx` subject to
/// the dynamics with residual offsets `c` (`de_j - A-part - B da_j = ce_j`, likewise `cv`),
/// where `f = (fa, fe, fv)` per stage (the slack already eliminated into `fe`). Writes
/// `(da, de, dv)` per stage into `out`.
#[allow(clippy::too_many_arguments)]
fn linear_pass(
    d: &Data,
    ws: &Factor,
    fa: &[f64; MAX_KNOTS],
    fe: &[f64; MAX_KNOTS],
    fv: &[f64; MAX_KNOTS],
    ce: &[f64; MAX_KNOTS],
    cv: &[f64; MAX_KNOTS],
    out: &mut [[f64; 3]; MAX_KNOTS],
) {
    let (m, h) = (d.m, d.h);
    let mut kappa = [0.0f64; MAX_KNOTS];
    // Backward: s is the linear part of the cost-to-go after stage j.
    let (mut s_e, mut s_v) = (fe[m - 1], fv[m - 1]);
    for j in (0..m).rev() {
        let [see, sev, svv] = ws.s_mat[j];
        // S c + s, then kappa = -(f_a + B'(S c + s)) / g.
        let t_e = see * ce[j] + sev * cv[j] + s_e;
        let t_v = sev * ce[j] + svv * cv[j] + s_v;
        let k = -(fa[j] + 0.5 * h * t_e + t_v) * ws.ginv[j];
        kappa[j] = k;
        if j > 0 {
            // s_prev = f_prev + A'(S (B kappa + c) + s).
            let sb_e = see * 0.5 * h + sev;
            let sb_v = sev * 0.5 * h + svv;
            let u_e = sb_e * k + t_e;
            let u_v = sb_v * k + t_v;
            s_e = fe[j - 1] + u_e;
            s_v = fv[j - 1] + h * u_e + u_v;
        }
    }
    // Forward from the fixed initial state (zero step).
    let (mut xe, mut xv) = (0.0, 0.0);
    for j in 0..m {
        let u = ws.gain[j][0] * xe + ws.gain[j][1] * xv + kappa[j];
        let ne = xe + h * xv + 0.5 * h * u + ce[j];
        let nv = xv + u + cv[j];
        out[j] = [u, ne, nv];
        xe = ne;
        xv = nv;
    }
}

/// The Newton step for complementarity targets `rc` (per inequality row: `l dw + w dl = rc`),
/// at `x` with residuals `r`, into `st`.
fn newton(
    pb: &Problem,
    d: &Data,
    x: &Point,
    r: &Point,
    rc: &[[f64; NI]; MAX_KNOTS],
    ws: &Factor,
    st: &mut Point,
) {
    let (m, h) = (d.m, d.h);
    // t = W^-1 (rc + L r_i); the reduced right-hand side is -r_d - G' t.
    let mut t = [[0.0f64; NI]; MAX_KNOTS];
    let (mut fa, mut fe, mut fv, mut ce, mut cv) = (
        [0.0f64; MAX_KNOTS],
        [0.0f64; MAX_KNOTS],
        [0.0f64; MAX_KNOTS],
        [0.0f64; MAX_KNOTS],
        [0.0f64; MAX_KNOTS],
    );
    let mut f_s = [0.0f64; MAX_KNOTS];
    let mut f_p = r.p;
    for j in 0..m {
        for i in 0..NI {
            t[j][i] = (rc[j][i] + x.l[j][i] * r.w[j][i]) / x.w[j][i];
        }
        let gt = gty(pb.omega_rad_s[j], &t[j]);
        // The LQ minimises 1/2 dx' H dx + f' dx with f = r_d + G' t.
        fa[j] = r.a[j] + gt[0];
        let fe_raw = r.e[j] + gt[1];
        f_s[j] = r.s[j] + gt[3];
        fv[j] = r.v[j] + gt[2];
        f_p += gt[4];
        // Eliminate the slack: ds = -(f_s + H_es de) / H_ss.
        fe[j] = fe_raw - ws.h_es[j] * f_s[j] / ws.h_ss[j];
        ce[j] = -r.ne[j];
        cv[j] = -r.nv[j];
    }
    let mut base = [[0.0f64; 3]; MAX_KNOTS];
    linear_pass(d, ws, &fa, &fe, &fv, &ce, &cv, &mut base);
    // dp from d/d(dp): H_pp dp + f_p + sum H_vp dv(dp) = 0, dv = dv0 + col dp.
    let mut hv0 = 0.0;
    for j in 0..m {
        hv0 += ws.h_vp[j] * base[j][2];
    }
    let dp = -(f_p + hv0) / (ws.h_pp + ws.col_dot);
    st.p = dp;
    for j in 0..m {
        st.a[j] = base[j][0] + ws.col_a[j] * dp;
        st.e[j] = base[j][1] + ws.col_e[j] * dp;
        st.v[j] = base[j][2] + ws.col_v[j] * dp;
        st.s[j] = -(f_s[j] + ws.h_es[j] * st.e[j]) / ws.h_ss[j];
    }
    // Inequalities: dw = -r_i - G dx, dl = t + D G dx.
    for j in 0..m {
        // The first value of gx is G dx (G is linear; its second value, g, is not needed here).
        let (g_dx, _) = gx(pb, d, st, j);
        for i in 0..NI {
            st.w[j][i] = -r.w[j][i] - g_dx[i];
            st.l[j][i] = t[j][i] + x.l[j][i] / x.w[j][i] * g_dx[i];
        }
    }
    // Multipliers of the dynamics from stationarity in the states, backwards.
    let (mut ne_next, mut nv_next) = (0.0, 0.0);
    for j in (0..m).rev() {
        let dd: [f64; NI] = core::array::from_fn(|i| x.l[j][i] / x.w[j][i]);
        let om = pb.omega_rad_s[j];
        // H_ee de + H_es ds + f_e + dne_j - dne_{j+1} = 0 (full H, slack not eliminated).
        let h_ee_full = d.pe[j] + dd[4] + dd[5];
        let fe_raw = fe[j] + ws.h_es[j] * f_s[j] / ws.h_ss[j];
        st.ne[j] = -(h_ee_full * st.e[j] + ws.h_es[j] * st.s[j] + fe_raw) + ne_next;
        let h_vv_full = d.pv[j] + dd[2] + dd[3] + om * om * (dd[7] + dd[8]);
        st.nv[j] = -(h_vv_full * st.v[j] + ws.h_vp[j] * st.p + fv[j]) + h * ne_next + nv_next;
        ne_next = st.ne[j];
        nv_next = st.nv[j];
    }
}

/// Largest step in (0, 1] keeping `w + a dw` and `l + a dl` non-negative.
fn max_step(m: usize, x: &Point, st: &Point) -> f64 {
    let mut a = 1.0f64;
    for j in 0..m {
        for i in 0..NI {
            if st.w[j][i] < 0.0 {
                a = a.min(-x.w[j][i] / st.w[j][i]);
            }
            if st.l[j][i] < 0.0 {
                a = a.min(-x.l[j][i] / st.l[j][i]);
            }
        }
    }
    a
}

fn axpy(m: usize, x: &mut Point, a: f64, st: &Point) {
    x.p += a * st.p;
    for j in 0..m {
        x.a[j] += a * st.a[j];
        x.e[j] += a * st.e[j];
        x.v[j] += a * st.v[j];
        x.s[j] += a * st.s[j];
        x.ne[j] += a * st.ne[j];
        x.nv[j] += a * st.nv[j];
        for i in 0..NI {
            x.w[j][i] += a * st.w[j][i];
            x.l[j][i] += a * st.l[j][i];
        }
    }
}

/// Solve `pb`; the primal solution goes to `it` (also read as the initial guess of the rate
/// steps, rolled out through the dynamics).
pub fn solve(pb: &Problem, set: &Settings, it: &mut Iterates, ws: &mut Workspace) -> Outcome {
    let m = pb.knots.min(MAX_KNOTS);
    if m == 0 {
        return Outcome::NONE;
    }
    let d = Data::new(pb, m);
    let h = d.h;
    // Initial point: the guessed rate steps, clipped into the drive's limits and rolled out (so
    // the dynamics hold), slacks at least 1 from their bounds, unit multipliers.
    let x = &mut ws.pt;
    *x = Point::ZERO;
    let (mut e, mut v) = (pb.e0_deg, pb.v0_deg_s);
    let mut peak = 0.0f64;
    for j in 0..m {
        let a = if it.a[j].is_finite() {
            it.a[j].clamp(-d.amax, d.amax)
        } else {
            0.0
        };
        e += h * v + 0.5 * h * a + pb.dtheta_deg[j];
        v += a;
        x.a[j] = a;
        x.e[j] = e;
        x.v[j] = v;
        x.s[j] = (e.abs() - pb.caz_deg[j]).max(0.0) + 1.0;
        peak = peak.max((pb.omega_rad_s[j] * v).abs());
    }
    x.p = peak + 1.0;
    for j in 0..m {
        let (g_x, g) = gx(pb, &d, x, j);
        for i in 0..NI {
            x.w[j][i] = (g[i] - g_x[i]).max(1.0);
            x.l[j][i] = 1.0;
        }
    }

    let data_scale = 1.0 + d.qs.abs().max(d.qp.abs()) + d.amax.max(d.vmax);
    let mut out = Outcome::NONE;
    let mut rc = [[0.0f64; NI]; MAX_KNOTS];
    // The convergence test runs before each iteration and once after the last one.
    for iter in 0..=set.max_iterations {
        let (rp, rdual, mu) = residuals(pb, &d, &ws.pt, &mut ws.rd);
        out = Outcome {
            converged: false,
            iterations: iter,
            primal_residual: rp,
            dual_residual: rdual,
        };
        if rp <= set.tolerance * data_scale
            && rdual <= set.tolerance * data_scale
            && mu <= set.tolerance
        {
            out.converged = true;
            break;
        }
        // A non-finite iterate (residuals NaN) or the cap: stop, not converged.
        if iter == set.max_iterations || rp.is_nan() {
            break;
        }
        factor(pb, &d, &ws.pt, &mut ws.fac);
        // Predictor (affine scaling): rc = -w l.
        for j in 0..m {
            for i in 0..NI {
                rc[j][i] = -ws.pt.w[j][i] * ws.pt.l[j][i];
            }
        }
        newton(pb, &d, &ws.pt, &ws.rd, &rc, &ws.fac, &mut ws.aff);
        let aff = &ws.aff;
        let a_aff = max_step(m, &ws.pt, aff);
        let mut mu_aff = 0.0;
        for j in 0..m {
            for i in 0..NI {
                mu_aff +=
                    (ws.pt.w[j][i] + a_aff * aff.w[j][i]) * (ws.pt.l[j][i] + a_aff * aff.l[j][i]);
            }
        }
        mu_aff /= (NI * m) as f64;
        let ratio = mu_aff / mu;
        let sigma = (ratio * ratio * ratio).clamp(0.0, 1.0);
        // Corrector: rc = -w l - dw_aff dl_aff + sigma mu.
        for j in 0..m {
            for i in 0..NI {
                rc[j][i] = -ws.pt.w[j][i] * ws.pt.l[j][i] - aff.w[j][i] * aff.l[j][i] + sigma * mu;
            }
        }
        newton(pb, &d, &ws.pt, &ws.rd, &rc, &ws.fac, &mut ws.step);
        let alpha = (0.99 * max_step(m, &ws.pt, &ws.step)).min(1.0);
        axpy(m, &mut ws.pt, alpha, &ws.step);
    }
    for j in 0..m {
        it.a[j] = ws.pt.a[j];
        it.e[j] = ws.pt.e[j];
        it.v[j] = ws.pt.v[j];
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    fn still_problem() -> Problem {
        // 20 knots 0.1 s apart, at rest on a still target.
        Problem {
            knots: 20,
            omega_rad_s: [2.0; MAX_KNOTS],
            caz_deg: [5.0; MAX_KNOTS],
            acc_max_deg_s2: 90.0,
            rate_max_deg_s: 90.0,
            weights: Weights {
                rate: 1.0,
                peak: 50.0,
                acc: 0.01,
                deviation: 0.05,
                terminal: 0.5,
                tube_linear: 5e4,
                tube_quadratic: 1e4,
            },
            ..Problem::EMPTY
        }
    }

    #[test]
    fn at_rest_on_a_still_target_stays_at_rest() {
        let pb = still_problem();
        let mut it = Iterates::ZERO;
        let o = solve(&pb, &Settings::default(), &mut it, &mut Workspace::new());
        assert!(o.converged, "{o:?}");
        for j in 0..pb.knots {
            assert!(
                it.e[j].abs() < 1e-6 && it.v[j].abs() < 1e-6,
                "knot {j}: {} {}",
                it.e[j],
                it.v[j]
            );
        }
    }

    #[test]
    fn a_ramp_is_followed_within_the_tube_and_the_limits() {
        // The true angle rises 20 deg in 1 s from knot 5: the plan stays in the tube and within
        // the drive's limits, its dynamics hold, and it flattens the rate.
        let mut pb = still_problem();
        for j in 5..15 {
            pb.dtheta_deg[j] = -2.0;
        }
        let mut it = Iterates::ZERO;
        let o = solve(&pb, &Settings::default(), &mut it, &mut Workspace::new());
        assert!(o.converged, "{o:?}");
        let (mut e, mut v) = (pb.e0_deg, pb.v0_deg_s);
        for j in 0..pb.knots {
            let a = it.a[j];
            assert!(a.abs() <= 9.0 + 1e-6, "knot {j}: acc {}", a / 0.1);
            e += 0.1 * v + 0.05 * a + pb.dtheta_deg[j];
            v += a;
            assert!((e - it.e[j]).abs() < 1e-6, "dynamics at knot {j}");
            assert!(it.e[j].abs() <= 5.0 + 1e-4, "tube at knot {j}: {}", it.e[j]);
        }
        let peak = (0..pb.knots).map(|j| it.v[j].abs()).fold(0.0, f64::max);
        assert!(
            peak < 20.0 * 0.75,
            "the plan flattens the 20 deg/s ramp: peak {peak}"
        );
    }

    #[test]
    fn an_unreachable_tube_is_left_only_where_it_must_be() {
        // A 30 deg jump of the true angle in one knot: the tube cannot be kept; the solver still
        // converges, within the drive's limits.
        let mut pb = still_problem();
        pb.dtheta_deg[2] = -30.0;
        let mut it = Iterates::ZERO;
        let o = solve(&pb, &Settings::default(), &mut it, &mut Workspace::new());
        assert!(o.converged, "{o:?}");
        assert!((0..pb.knots).all(|j| it.a[j].abs() <= 9.0 + 1e-6 && it.v[j].abs() <= 90.0 + 1e-6));
        assert!(it.e[2] < -5.0, "the tube is left where it must be");
        assert!(it.e[pb.knots - 1].abs() <= 5.0 + 1e-3, "and regained");
    }

    #[test]
    fn the_iteration_cap_is_checked_after_the_last_iteration() {
        let mut pb = still_problem();
        for j in 5..15 {
            pb.dtheta_deg[j] = -2.0;
        }
        let solve_with = |max_iterations: u32| {
            let set = Settings {
                max_iterations,
                ..Settings::default()
            };
            let mut cold = Iterates::ZERO;
            solve(&pb, &set, &mut cold, &mut Workspace::new())
        };
        let full = solve_with(40);
        assert!(full.converged && full.iterations > 2, "{full:?}");
        // Exactly the iterations it needs: converged (the test runs once more after the last).
        let exact = solve_with(full.iterations);
        assert!(
            exact.converged && exact.iterations == full.iterations,
            "{exact:?}"
        );
        // One fewer: not converged, and says how many it ran.
        let short = solve_with(full.iterations - 1);
        assert!(
            !short.converged && short.iterations == full.iterations - 1,
            "{short:?}"
        );
        assert!(short.primal_residual.is_finite() && short.dual_residual.is_finite());
    }
}
