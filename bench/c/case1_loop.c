/*
 * case1_loop.c -- hand-written C comparator for the ESO-based SMC / PIDSMC
 * closed loop (Abbasi & Lee 2023), case 1 (r = 1, d = 0).
 *
 * Build:  gcc -O3 -o case1_loop case1_loop.c -lm      (or: make -C bench/c)
 * Run:    ./case1_loop [dt [T [which]]]   defaults dt = 1e-5, T = 1000, which = both
 *         which: smc, pidsmc or both (both: SMC then PIDSMC, one after the other;
 *         run `smc` and `pidsmc` as two processes to use two cores)
 *
 * Plant:      x1' = x2,  x2' = b*u + f(x1,x2) + d,  b = 1, f = 5 x2 cos(x1), d = 0
 * Controller: ESO (l1 = 3 a eps_o, l2 = 3 a^2 eps_o, l3 = a^3 eps_o) + sliding law,
 *             integrated together with the plant; state [x1,x2,xh1,xh2,xh3,z].
 * Integrator: classical fixed-step RK4, t_n = (double)n*dt (not accumulated),
 *             h2 = dt/2, h6 = dt/6,
 *             k1 = f(t,x), k2 = f(t+h2, x+h2*k1), k3 = f(t+h2, x+h2*k2),
 *             k4 = f(t+dt, x+dt*k3), x += h6*(k1 + 2*k2 + 2*k3 + k4)
 *             (sum evaluated left to right).
 * Output:     sample every round(0.001/dt) steps, sample 0 = initial state;
 *             metrics streamed in radians as in src/analysis/metrics.rs: e = x1 - r,
 *             mean = deg(sum|e| / n), rms = deg(sqrt(sum e^2 / n)), max = deg(max|e|),
 *             deg(v) = v * (180/pi) (Rust f64::to_degrees).
 * Prints one JSON line per controller (SMC first, then PIDSMC) on stdout and
 * the wall time on stderr.
 *
 * Floating-point expressions follow crates/esosmc-core (eso.rs, smc.rs,
 * surface.rs, lib.rs::sat) operation by operation.
 */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#define NX 6

typedef struct {
    double l1, l2, l3, eps_o, k, eps_c, c1, c2, b0;
    double inv_eps_o, inv_eps_c, inv_b0; /* reciprocals, computed once */
    int pid; /* 1: PID surface with integral state z; 0: PD surface */
} Ctrl;

/* lib.rs::sat_scaled: multiply by the stored 1/eps, two comparisons, NaN propagates */
static inline double sat(double v, double inv_eps)
{
    double q = v * inv_eps;
    if (q > 1.0) return 1.0;
    if (q < -1.0) return -1.0;
    return q;
}

/* case 1 reference */
static const double R = 1.0, DR = 0.0, DDR = 0.0;

static inline void rhs(const Ctrl *c, double t, const double *x, double *dx)
{
    (void)t; /* d(t) = 0 in case 1 */
    double x1 = x[0], x2 = x[1], xh1 = x[2], xh2 = x[3], xh3 = x[4];
    double z = c->pid ? x[5] : 0.0;
    double sigma = sat(x1 - xh1, c->inv_eps_o);
    double e_hat = xh1 - R;
    double e_rate = xh2 + c->l1 * sigma - DR;
    double s_hat = c->pid ? (e_rate + c->c1 * e_hat + c->c2 * z)
                          : (e_rate + c->c1 * e_hat);
    double u_bar = -c->k * sat(s_hat, c->inv_eps_c) - (c->l2 + c->c1 * c->l1) * sigma
                   + DDR - c->c1 * (xh2 - DR) - c->c2 * e_hat;
    double u = (u_bar - xh3) * c->inv_b0;
    const double b = 1.0, d = 0.0;
    double f = 5.0 * x2 * cos(x1);
    dx[0] = x2;
    dx[1] = b * u + f + d;
    dx[2] = xh2 + c->l1 * sigma;
    dx[3] = xh3 + c->l2 * sigma + c->b0 * u;
    dx[4] = c->l3 * sigma;
    dx[5] = c->pid ? e_hat : 0.0;
}

static void run(const char *name, const Ctrl *c, double dt, double T)
{
    double x[NX] = {0}, k1[NX], k2[NX], k3[NX], k4[NX], tmp[NX];
    const double h2 = dt / 2.0, h6 = dt / 6.0;
    const double to_deg = 180.0 / M_PI;
    long spp = lround(0.001 / dt);
    long nsamp = lround(T / 0.001); /* N; samples k = 0..N */
    double sum = 0.0, sumsq = 0.0, mx = 0.0;

    double e = x[0] - R, ae = fabs(e);
    sum += ae; sumsq += e * e; if (ae > mx) mx = ae;

    long n = 0;
    for (long ks = 1; ks <= nsamp; ++ks) {
        for (long j = 0; j < spp; ++j, ++n) {
            double t = (double)n * dt;
            int i;
            rhs(c, t, x, k1);
            for (i = 0; i < NX; ++i) tmp[i] = x[i] + h2 * k1[i];
            rhs(c, t + h2, tmp, k2);
            for (i = 0; i < NX; ++i) tmp[i] = x[i] + h2 * k2[i];
            rhs(c, t + h2, tmp, k3);
            for (i = 0; i < NX; ++i) tmp[i] = x[i] + dt * k3[i];
            rhs(c, t + dt, tmp, k4);
            for (i = 0; i < NX; ++i)
                x[i] += h6 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]);
        }
        e = x[0] - R; ae = fabs(e);
        sum += ae; sumsq += e * e; if (ae > mx) mx = ae;
    }
    double ns = (double)(nsamp + 1);
    printf("{\"controller\":\"%s\",\"mean_abs_error_deg\":%.17g,"
           "\"max_abs_error_deg\":%.17g,\"rms_error_deg\":%.17g,\"samples\":%ld}\n",
           name, (sum / ns) * to_deg, mx * to_deg, sqrt(sumsq / ns) * to_deg, nsamp + 1);
    fflush(stdout);
}

static double now(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return ts.tv_sec + 1e-9 * ts.tv_nsec;
}

int main(int argc, char **argv)
{
    double dt = argc > 1 ? atof(argv[1]) : 1e-5;
    double T = argc > 2 ? atof(argv[2]) : 1000.0;
    const double a = 15.0, eps_o = 1.0;
    Ctrl base;
    base.l1 = 3.0 * a * eps_o;
    base.l2 = 3.0 * a * a * eps_o;
    base.l3 = a * a * a * eps_o;
    base.eps_o = eps_o;
    base.k = 50.0;
    base.eps_c = 1.0;
    base.c1 = 5.0;
    base.b0 = 1.0;
    base.inv_eps_o = 1.0 / base.eps_o;
    base.inv_eps_c = 1.0 / base.eps_c;
    base.inv_b0 = 1.0 / base.b0;

    Ctrl smc = base;  smc.c2 = 0.0; smc.pid = 0;
    Ctrl pid = base;  pid.c2 = 2.5; pid.pid = 1;

    const char *which = argc > 3 ? argv[3] : "both";
    int do_smc = strcmp(which, "both") == 0 || strcmp(which, "smc") == 0;
    int do_pid = strcmp(which, "both") == 0 || strcmp(which, "pidsmc") == 0;
    if (!do_smc && !do_pid) {
        fprintf(stderr, "which must be smc, pidsmc or both, found %s\n", which);
        return 2;
    }

    double t0 = now();
    if (do_smc) run("eso-smc", &smc, dt, T);
    double t1 = now();
    if (do_pid) run("eso-pidsmc", &pid, dt, T);
    double t2 = now();
    fprintf(stderr, "wall_s eso-smc %.3f eso-pidsmc %.3f total %.3f (dt=%g T=%g)\n",
            t1 - t0, t2 - t1, t2 - t0, dt, T);
    return 0;
}
