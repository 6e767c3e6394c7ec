//! Adaptive Dormand–Prince 8(5,3) integration (DOP853) with error control and
//! seventh-order dense output: for tight tolerances, where an eighth-order
//! method needs far fewer evaluations than a fifth-order one.
//!
//! Written here for the reasons of [`crate::solve`]. The method (Hairer,
//! Nørsett & Wanner, *Solving ODEs I*, §II.10, code DOP853; coefficients as
//! published with it):
//!
//! * twelve stages, the last evaluated at the new point and reused as the first
//!   of the next step (FSAL: twelve evaluations per accepted step);
//! * the eighth-order solution is propagated; two embedded solutions, of
//!   orders 5 and 3, give the error estimate
//!   `err = E5 / sqrt(N (E5 + 0.01 E3))` with `E5 = Σ (e5_i / sc_i)²`,
//!   `E3 = Σ (e3_i / sc_i)²` and `sc_i = atol + rtol · max(|x_i|, |x_new,i|)`,
//!   a step accepted when `err ≤ 1`;
//! * the next step is `h / fac`, `fac = clamp(err^⅛ / 0.9, 1/6, 3)` (after
//!   a rejection `h / min(3, err^⅛ / 0.9)`), never growing right after a
//!   rejection;
//! * the dense output, a polynomial of degree 7 in `θ`, needs three more
//!   evaluations per step: they are taken only for a step that has an output
//!   sample inside it ([`Dop853::dense_batch`] asks for them through
//!   [`Dop853::prepare_dense`]).
//!
//! Jumps in time are the caller's, as for [`crate::solve::dopri5::Dopri5`].

// The coefficients are written with the digits they were published with; the
// compiler rounds each to the nearest f64.
#![allow(clippy::excessive_precision)]

use crate::solve::{
    check_finite, explicit_stage, weighted, Adaptive, Rhs, StepError, Stepper, Tolerances,
};

const C2: f64 = 0.526001519587677318785587544488e-01;
const C3: f64 = 0.789002279381515978178381316732e-01;
const C4: f64 = 0.118350341907227396726757197510;
const C5: f64 = 0.281649658092772603273242802490;
const C6: f64 = 0.333333333333333333333333333333;
const C7: f64 = 0.25;
const C8: f64 = 0.307692307692307692307692307692;
const C9: f64 = 0.651282051282051282051282051282;
const C10: f64 = 0.6;
const C11: f64 = 0.857142857142857142857142857142;
const C14: f64 = 0.1;
const C15: f64 = 0.2;
const C16: f64 = 0.777777777777777777777777777778;
const BHH1: f64 = 0.244094488188976377952755905512;
const BHH2: f64 = 0.733846688281611857341361741547;
const BHH3: f64 = 0.220588235294117647058823529412e-01;
/// Stage 2, over `k1`.
const A2: [f64; 1] = [5.26001519587677318785587544488e-02];
/// Stage 3, over `k1, k2`.
const A3: [f64; 2] = [
    1.97250569845378994544595329183e-02,
    5.91751709536136983633785987549e-02,
];
/// Stage 4, over `k1, k3`.
const A4: [f64; 2] = [
    2.95875854768068491816892993775e-02,
    8.87627564304205475450678981324e-02,
];
/// Stage 5, over `k1, k3, k4`.
const A5: [f64; 3] = [
    2.41365134159266685502369798665e-01,
    -8.84549479328286085344864962717e-01,
    9.24834003261792003115737966543e-01,
];
/// Stage 6, over `k1, k4, k5`.
const A6: [f64; 3] = [
    3.7037037037037037037037037037e-02,
    1.70828608729473871279604482173e-01,
    1.25467687566822425016691814123e-01,
];
/// Stage 7, over `k1, k4 .. k6`.
const A7: [f64; 4] = [
    3.7109375e-02,
    1.70252211019544039314978060272e-01,
    6.02165389804559606850219397283e-02,
    -1.7578125e-02,
];
/// Stage 8, over `k1, k4 .. k7`.
const A8: [f64; 5] = [
    3.70920001185047927108779319836e-02,
    1.70383925712239993810214054705e-01,
    1.07262030446373284651809199168e-01,
    -1.53194377486244017527936158236e-02,
    8.27378916381402288758473766002e-03,
];
/// Stage 9, over `k1, k4 .. k8`.
const A9: [f64; 6] = [
    6.24110958716075717114429577812e-01,
    -3.36089262944694129406857109825,
    -8.68219346841726006818189891453e-01,
    2.75920996994467083049415600797e+01,
    2.01540675504778934086186788979e+01,
    -4.34898841810699588477366255144e+01,
];
/// Stage 10, over `k1, k4 .. k9`.
const A10: [f64; 7] = [
    4.77662536438264365890433908527e-01,
    -2.48811461997166764192642586468,
    -5.90290826836842996371446475743e-01,
    2.12300514481811942347288949897e+01,
    1.52792336328824235832596922938e+01,
    -3.32882109689848629194453265587e+01,
    -2.03312017085086261358222928593e-02,
];
/// Stage 11, over `k1, k4 .. k10`.
const A11: [f64; 8] = [
    -9.3714243008598732571704021658e-01,
    5.18637242884406370830023853209,
    1.09143734899672957818500254654,
    -8.14978701074692612513997267357,
    -1.85200656599969598641566180701e+01,
    2.27394870993505042818970056734e+01,
    2.49360555267965238987089396762,
    -3.0467644718982195003823669022,
];
/// Stage 12, over `k1, k4 .. k11`.
const A12: [f64; 9] = [
    2.27331014751653820792359768449,
    -1.05344954667372501984066689879e+01,
    -2.00087205822486249909675718444,
    -1.79589318631187989172765950534e+01,
    2.79488845294199600508499808837e+01,
    -2.85899827713502369474065508674,
    -8.87285693353062954433549289258,
    1.23605671757943030647266201528e+01,
    6.43392746015763530355970484046e-01,
];
/// Stage 14, over `k1, k7 .. k13`.
const A14: [f64; 8] = [
    5.61675022830479523392909219681e-02,
    2.53500210216624811088794765333e-01,
    -2.46239037470802489917441475441e-01,
    -1.24191423263816360469010140626e-01,
    1.5329179827876569731206322685e-01,
    8.20105229563468988491666602057e-03,
    7.56789766054569976138603589584e-03,
    -8.298e-03,
];
/// Stage 15, over `k1, k6 .. k8, k11 .. k14`.
const A15: [f64; 8] = [
    3.18346481635021405060768473261e-02,
    2.83009096723667755288322961402e-02,
    5.35419883074385676223797384372e-02,
    -5.49237485713909884646569340306e-02,
    -1.08347328697249322858509316994e-04,
    3.82571090835658412954920192323e-04,
    -3.40465008687404560802977114492e-04,
    1.41312443674632500278074618366e-01,
];
/// Stage 16, over `k1, k6 .. k9, k13 .. k15`.
const A16: [f64; 8] = [
    -4.28896301583791923408573538692e-01,
    -4.69762141536116384314449447206,
    7.68342119606259904184240953878,
    4.06898981839711007970213554331,
    3.56727187455281109270669543021e-01,
    -1.39902416515901462129418009734e-03,
    2.9475147891527723389556272149,
    -9.15095847217987001081870187138,
];
/// The eighth-order solution, over `k1, k6 .. k12`.
const B: [f64; 8] = [
    5.42937341165687622380535766363e-02,
    4.45031289275240888144113950566,
    1.89151789931450038304281599044,
    -5.8012039600105847814672114227,
    3.1116436695781989440891606237e-01,
    -1.52160949662516078556178806805e-01,
    2.01365400804030348374776537501e-01,
    4.47106157277725905176885569043e-02,
];
/// The fifth-order error estimate, over `k1, k6 .. k12`.
const ER: [f64; 8] = [
    0.1312004499419488073250102996e-01,
    -0.1225156446376204440720569753e+01,
    -0.4957589496572501915214079952,
    0.1664377182454986536961530415e+01,
    -0.3503288487499736816886487290,
    0.3341791187130174790297318841,
    0.8192320648511571246570742613e-01,
    -0.2235530786388629525884427845e-01,
];

// Dense output: rows 4 to 7 of the interpolant, over stages 1, 6..12 and the
// FSAL stage (13), then the three extra stages 14..16.
const D4: [f64; 12] = [
    -0.84289382761090128651353491142e+01,
    0.56671495351937776962531783590,
    -0.30689499459498916912797304727e+01,
    0.23846676565120698287728149680e+01,
    0.21170345824450282767155149946e+01,
    -0.87139158377797299206789907490,
    0.22404374302607882758541771650e+01,
    0.63157877876946881815570249290,
    -0.88990336451333310820698117400e-01,
    0.18148505520854727256656404962e+02,
    -0.91946323924783554000451984436e+01,
    -0.44360363875948939664310572000e+01,
];
const D5: [f64; 12] = [
    0.10427508642579134603413151009e+02,
    0.24228349177525818288430175319e+03,
    0.16520045171727028198505394887e+03,
    -0.37454675472269020279518312152e+03,
    -0.22113666853125306036270938578e+02,
    0.77334326684722638389603898808e+01,
    -0.30674084731089398182061213626e+02,
    -0.93321305264302278729567221706e+01,
    0.15697238121770843886131091075e+02,
    -0.31139403219565177677282850411e+02,
    -0.93529243588444783865713862664e+01,
    0.35816841486394083752465898540e+02,
];
const D6: [f64; 12] = [
    0.19985053242002433820987653617e+02,
    -0.38703730874935176555105901742e+03,
    -0.18917813819516756882830838328e+03,
    0.52780815920542364900561016686e+03,
    -0.11573902539959630126141871134e+02,
    0.68812326946963000169666922661e+01,
    -0.10006050966910838403183860980e+01,
    0.77771377980534432092869265740,
    -0.27782057523535084065932004339e+01,
    -0.60196695231264120758267380846e+02,
    0.84320405506677161018159903784e+02,
    0.11992291136182789328035130030e+02,
];
const D7: [f64; 12] = [
    -0.25693933462703749003312586129e+02,
    -0.15418974869023643374053993627e+03,
    -0.23152937917604549567536039109e+03,
    0.35763911791061412378285349910e+03,
    0.93405324183624310003907691704e+02,
    -0.37458323136451633156875139351e+02,
    0.10409964950896230045147246184e+03,
    0.29840293426660503123344363579e+02,
    -0.43533456590011143754432175058e+02,
    0.96324553959188282948394950600e+02,
    -0.39177261675615439165231486172e+02,
    -0.14972683625798562581422125276e+03,
];

// Step-size control (DOP853 defaults).
const SAFETY: f64 = 0.9;
/// `h_new ≤ 6 h`.
const FAC_MIN: f64 = 1.0 / 6.0;
/// `h_new ≥ h / 3`.
const FAC_MAX: f64 = 3.0;

/// A DOP853 integration of `x' = f(t, x)` in progress, on a fixed-size state.
/// Uses only its own fields (no heap).
#[derive(Clone, Debug)]
pub struct Dop853<const N: usize> {
    stepper: Stepper<N>,
    /// `f(t, x)`, the first stage of the next step (FSAL).
    f0: [f64; N],
    /// The last accepted step: its length, start state, and the stages the
    /// dense output is built from (1, 6..13).
    h_prev: f64,
    x_prev: [f64; N],
    stages: [[f64; N]; 9],
    /// The dense-output coefficients of the last step, once prepared.
    rcont: [[f64; N]; 8],
    dense_ready: bool,
}

impl<const N: usize> Dop853<N> {
    /// Starts at `(t0, x0)` with a first trial step `h0 > 0`. Evaluates `f`
    /// once.
    pub fn new<F: Rhs<N>>(f: &mut F, t0: f64, x0: [f64; N], tol: Tolerances, h0: f64) -> Self {
        Self::start(f, Stepper::new(t0, x0, tol, h0), false)
    }

    /// The stages 2 to 12 of a trial step of length `h` from `(t, x)` with
    /// the first stage `k1`, the twelfth at `t_new` (`[k1, k2, .., k12]`).
    #[inline(always)]
    fn stages<F: Rhs<N>>(
        f: &mut F,
        t: f64,
        x: &[f64; N],
        h: f64,
        t_new: f64,
        k1: [f64; N],
    ) -> [[f64; N]; 12] {
        let k2 = explicit_stage(f, t + C2 * h, x, h, &A2, [&k1]);
        let k3 = explicit_stage(f, t + C3 * h, x, h, &A3, [&k1, &k2]);
        let k4 = explicit_stage(f, t + C4 * h, x, h, &A4, [&k1, &k3]);
        let k5 = explicit_stage(f, t + C5 * h, x, h, &A5, [&k1, &k3, &k4]);
        let k6 = explicit_stage(f, t + C6 * h, x, h, &A6, [&k1, &k4, &k5]);
        let k7 = explicit_stage(f, t + C7 * h, x, h, &A7, [&k1, &k4, &k5, &k6]);
        let k8 = explicit_stage(f, t + C8 * h, x, h, &A8, [&k1, &k4, &k5, &k6, &k7]);
        let k9 = explicit_stage(f, t + C9 * h, x, h, &A9, [&k1, &k4, &k5, &k6, &k7, &k8]);
        let k10 = explicit_stage(
            f,
            t + C10 * h,
            x,
            h,
            &A10,
            [&k1, &k4, &k5, &k6, &k7, &k8, &k9],
        );
        let k11 = explicit_stage(
            f,
            t + C11 * h,
            x,
            h,
            &A11,
            [&k1, &k4, &k5, &k6, &k7, &k8, &k9, &k10],
        );
        let k12 = explicit_stage(
            f,
            t_new,
            x,
            h,
            &A12,
            [&k1, &k4, &k5, &k6, &k7, &k8, &k9, &k10, &k11],
        );
        [k1, k2, k3, k4, k5, k6, k7, k8, k9, k10, k11, k12]
    }

    /// The error estimate of a trial step of length `h` from `x` to `x_new`
    /// (stages `k`, `b` the eighth-order increment per unit step):
    /// `err = E5 / sqrt(N (E5 + 0.01 E3))` times `|h|`.
    #[inline(always)]
    fn error(
        &self,
        h: f64,
        x: &[f64; N],
        x_new: &[f64; N],
        b: &[f64; N],
        k: &[[f64; N]; 12],
    ) -> f64 {
        let ks = [&k[0], &k[5], &k[6], &k[7], &k[8], &k[9], &k[10], &k[11]];
        let (mut e5, mut e3) = (0.0, 0.0);
        for i in 0..N {
            let sc = self.stepper.tol.scale(x[i], x_new[i]);
            let d3 = (b[i] - BHH1 * k[0][i] - BHH2 * k[8][i] - BHH3 * k[11][i]) / sc;
            let d5 = weighted(&ER, &ks, i) / sc;
            e3 += d3 * d3;
            e5 += d5 * d5;
        }
        let deno = e5 + 0.01 * e3;
        // Both sums zero: an exact step. NaN sums stay NaN.
        if deno == 0.0 {
            0.0
        } else {
            h.abs() * e5 / (N as f64 * deno).sqrt()
        }
    }
}

impl<const N: usize> Adaptive<N> for Dop853<N> {
    const NAME: &'static str = "dop853";

    /// `r0 .. r7` of [`Self::interpolate`].
    type Dense = [f64; 8];

    /// Evaluates `f` once, the first stage.
    fn start<F: Rhs<N>>(f: &mut F, mut stepper: Stepper<N>, _time_dependent: bool) -> Self {
        let mut f0 = [0.0; N];
        stepper.evaluate_here(f, &mut f0);
        Dop853 {
            x_prev: stepper.x,
            stepper,
            f0,
            h_prev: 0.0,
            stages: [[0.0; N]; 9],
            rcont: [[0.0; N]; 8],
            dense_ready: false,
        }
    }

    #[inline(always)]
    fn stepper(&self) -> &Stepper<N> {
        &self.stepper
    }

    /// Re-evaluates the first stage at the current point (after a step that
    /// ended on a jump in time).
    fn restart<F: Rhs<N>>(&mut self, f: &mut F) {
        self.stepper.evaluate_here(f, &mut self.f0);
    }

    /// Takes one accepted step, as [`crate::solve::dopri5::Dopri5`] does.
    fn step<F: Rhs<N>>(&mut self, f: &mut F, t_stop: f64) -> Result<(), StepError<N>> {
        let (t, x) = (self.stepper.t, self.stepper.x);
        let mut rejected = false;
        loop {
            let step = self.stepper.trial(t_stop)?;
            let (h, t_new) = (step.h, step.t_new);
            let k = Self::stages(f, t, &x, h, t_new, self.f0);
            self.stepper.stats.evaluations += 11;

            let ks = [&k[0], &k[5], &k[6], &k[7], &k[8], &k[9], &k[10], &k[11]];
            let b: [f64; N] = std::array::from_fn(|i| weighted(&B, &ks, i));
            let x_new: [f64; N] = std::array::from_fn(|i| x[i] + h * b[i]);
            let err = self.error(h, &x, &x_new, &b, &k);
            check_finite(err, t_new, &x_new)?;
            // err^(1/8) by three square roots.
            let fac11 = err.sqrt().sqrt().sqrt();
            if err <= 1.0 {
                let mut k13 = [0.0; N];
                f.eval(t_new, &x_new, &mut k13);
                self.stepper.stats.evaluations += 1;
                self.h_prev = h;
                self.x_prev = x;
                let [k1, _, _, _, _, k6, k7, k8, k9, k10, k11, k12] = k;
                self.stages = [k1, k6, k7, k8, k9, k10, k11, k12, k13];
                self.dense_ready = false;
                self.f0 = k13;
                let h_next = h / (fac11 / SAFETY).clamp(FAC_MIN, FAC_MAX);
                self.stepper.accept(step, x_new, h_next, rejected);
                return Ok(());
            }
            self.stepper.reject(h / (fac11 / SAFETY).min(FAC_MAX));
            rejected = true;
        }
    }

    /// Builds the dense output of the last accepted step (three evaluations),
    /// once per step; call it with the right-hand side of that step.
    fn prepare_dense<F: Rhs<N>>(&mut self, f: &mut F) {
        if self.dense_ready {
            return;
        }
        let (t, h, x) = (self.stepper.t_prev, self.h_prev, self.x_prev);
        let [k1, k6, k7, k8, k9, k10, k11, k12, k13] = self.stages;
        let mut d = [[0.0; N]; 4];
        for i in 0..N {
            let ks = [
                k1[i], k6[i], k7[i], k8[i], k9[i], k10[i], k11[i], k12[i], k13[i],
            ];
            for (row, coef) in d.iter_mut().zip([&D4, &D5, &D6, &D7]) {
                row[i] = (0..9).map(|j| coef[j] * ks[j]).sum();
            }
        }
        let k14 = explicit_stage(
            f,
            t + C14 * h,
            &x,
            h,
            &A14,
            [&k1, &k7, &k8, &k9, &k10, &k11, &k12, &k13],
        );
        let k15 = explicit_stage(
            f,
            t + C15 * h,
            &x,
            h,
            &A15,
            [&k1, &k6, &k7, &k8, &k11, &k12, &k13, &k14],
        );
        let k16 = explicit_stage(
            f,
            t + C16 * h,
            &x,
            h,
            &A16,
            [&k1, &k6, &k7, &k8, &k9, &k13, &k14, &k15],
        );
        self.stepper.stats.evaluations += 3;
        for i in 0..N {
            let dx = self.stepper.x[i] - x[i];
            let b = h * k1[i] - dx;
            self.rcont[0][i] = x[i];
            self.rcont[1][i] = dx;
            self.rcont[2][i] = b;
            self.rcont[3][i] = dx - h * k13[i] - b;
            for (r, (row, coef)) in d.iter().zip([&D4, &D5, &D6, &D7]).enumerate() {
                self.rcont[4 + r][i] =
                    h * (row[i] + coef[9] * k14[i] + coef[10] * k15[i] + coef[11] * k16[i]);
            }
        }
        self.dense_ready = true;
    }

    #[inline(always)]
    fn dense_coefficients(&self, i: usize) -> [f64; 8] {
        self.rcont.map(|r| r[i])
    }

    /// The degree-7 dense-output polynomial at `θ`:
    ///
    /// ```text
    /// x(t_prev + θ h) = r0 + θ (r1 + θ' (r2 + θ (r3 + θ' (r4 + θ (r5 + θ' (r6 + θ r7))))))
    /// ```
    /// with `θ' = 1 - θ`.
    #[inline(always)]
    fn interpolate(r: &[f64; 8], theta: f64) -> f64 {
        let theta1 = 1.0 - theta;
        let tail = r[4] + theta * (r[5] + theta1 * (r[6] + theta * r[7]));
        r[0] + theta * (r[1] + theta1 * (r[2] + theta * (r[3] + theta1 * tail)))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::solve::test_problems::{exact, oscillator};

    /// `x' = cos t · x` (time-dependent), `x = exp(sin t)`.
    fn growth(t: f64, x: &[f64; 1], dx: &mut [f64; 1]) {
        dx[0] = t.cos() * x[0];
    }

    /// Fixed steps of `h` (no step can fail such a tolerance) to `t_end`: the
    /// final first component and the largest dense-output error at nine points
    /// inside every step.
    fn fixed<F: Rhs<N>, const N: usize>(
        f: &mut F,
        x0: [f64; N],
        h: f64,
        t_end: f64,
        exact: impl Fn(f64) -> f64,
    ) -> (f64, f64) {
        let tol = Tolerances {
            rtol: 1e10,
            atol: 1e10,
        };
        let mut s = Dop853::new(f, 0.0, x0, tol, h);
        let n = (t_end / h).round() as usize;
        let mut dense_err = 0.0_f64;
        for k in 1..=n {
            let t0 = s.t();
            s.step(f, k as f64 * h).unwrap();
            s.prepare_dense(f);
            for j in 1..10 {
                let t = t0 + (s.t() - t0) * j as f64 / 10.0;
                dense_err = dense_err.max((s.dense_component(t, 0) - exact(t)).abs());
            }
        }
        assert_eq!(s.stats().accepted, n as u64);
        (s.x()[0], dense_err)
    }

    #[test]
    fn eighth_order_with_seventh_order_dense_output() {
        // Global error for h and h/2: ratio 2^8 for an eighth-order method, at
        // steps long enough to stay clear of round-off.
        let e = |h: f64| {
            let (x, d) = fixed(&mut oscillator, [1.0, 0.0], h, 2.0, exact);
            ((x - exact(2.0)).abs(), d)
        };
        let ((e1, d1), (e2, d2)) = (e(0.2), e(0.1));
        let order = (e1 / e2).log2();
        assert!(
            (7.5..8.8).contains(&order),
            "order {order} ({e1:e}, {e2:e})"
        );
        let dense_order = (d1 / d2).log2();
        assert!(
            dense_order > 6.5,
            "dense output order {dense_order} ({d1:e}, {d2:e})"
        );

        let e = |h: f64| {
            let exact = |t: f64| t.sin().exp();
            let (x, _) = fixed(&mut growth, [1.0], h, 3.0, exact);
            (x - exact(3.0)).abs()
        };
        let order = (e(0.3) / e(0.15)).log2();
        assert!((7.5..8.8).contains(&order), "time-dependent: order {order}");
    }

    #[test]
    fn error_follows_the_tolerance_with_fewer_evaluations_than_dopri5() {
        let mut prev = f64::INFINITY;
        for rtol in [1e-6, 1e-8, 1e-10, 1e-12] {
            let tol = Tolerances {
                rtol,
                atol: rtol * 1e-3,
            };
            let mut s = Dop853::new(&mut oscillator, 0.0, [1.0, 0.0], tol, 1e-3);
            while s.t() < 5.0 {
                s.step(&mut oscillator, 5.0).unwrap();
            }
            assert_eq!(s.t(), 5.0);
            let err = (s.x()[0] - exact(5.0)).abs();
            assert!(err < 50.0 * rtol, "rtol {rtol}: error {err}");
            assert!(err < prev);
            prev = err;
            let st = s.stats();
            assert_eq!(st.evaluations, 1 + 12 * st.accepted + 11 * st.rejected);
            let mut d =
                crate::solve::dopri5::Dopri5::new(&mut oscillator, 0.0, [1.0, 0.0], tol, 1e-3);
            while d.t() < 5.0 {
                d.step(&mut oscillator, 5.0).unwrap();
            }
            if rtol <= 1e-8 {
                assert!(st.evaluations < d.stats().evaluations, "rtol {rtol}");
            }
        }
    }
}
