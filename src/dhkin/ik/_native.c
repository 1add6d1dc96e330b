/* Compiled kernels of dhkin's closed-form IK, for both solver families.
 *
 * spherical: 6R arms with J2 ∥ J3 and a spherical wrist (dhkin.ik.analytic derives them);
 * parallel:  6R arms with J2 ∥ J3 ∥ J4 and J5, J6 meeting (dhkin.ik.parallel derives them);
 * general:   any other 6R arm, one reading of its loop per call (_general.h; dhkin.ik.general
 *            decides when its rows are complete and solves the rest): general_rows, a batch
 *            over the cores (general_batch) and the batch's slots (general_assign).
 *
 * Each family's solve_pose computes the eight canonical branches of one pose
 * (b = 4·shoulder + 2·elbow + wrist); the code shared by both turns branches into every
 * in-limit joint vector (the 2π variants: all_rows, solve_all) or, over a batch of poses, into
 * one in-limit vector per branch with masks (solve_batch, threads across cores, the GIL
 * released). The constants of a solver travel in a Solver object (_solver.h: named fields in a
 * C struct, checked once when it is built), the first argument of every entry point; this module
 * exports the type and the flag and status codes as attributes.
 *
 * Entry points take C-contiguous, aligned float64 arrays (and bool / uint8 / int64 outputs of the
 * batch) and raise TypeError for anything else: the callers convert. Nothing here raises for a
 * bad pose: a status code says what is wrong, the caller raises dhkin's typed error. A Solver's
 * constants are within their ranges by construction (no limit, tolerance, row cap or grid step
 * that could make a loop unbounded or a count overflow), and no branch leaves a solver with a
 * joint that is not finite: a pose the arm cannot reach is out of reach however large its
 * numbers.
 */
#define PY_SSIZE_T_CLEAN
#include <Python.h>
#define NPY_NO_DEPRECATED_API NPY_2_0_API_VERSION
#include <numpy/arrayobject.h>

#include <math.h>
#include <stdbool.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

#include "../_cargs.h"
#include "../_dhlink.h"
#include "../_threads.h"

#ifndef M_PI
#define M_PI 3.14159265358979323846
#endif
#define TWO_PI (2.0 * M_PI)

#include "_solver.h"

/* ------------------------------------------------------------------ codes */
enum { WRIST_SINGULAR = 1, ELBOW_SINGULAR = 2, SHOULDER_SINGULAR = 4, REACH_CLAMPED = 8,
       APPROXIMATE = 16 };
enum { OK = 0, NOT_FINITE = 1, NOT_RIGID = 2, TOO_MANY = 3 };

typedef double branches_t[8][6];

/* ------------------------------------------------------------------ shared helpers */
static inline double wrap(double x) {
    /* x wrapped into (−π, π]: as it is when already there, one turn added or taken off when
     * that lands there (the usual case), else by the general formula */
    if (x > -M_PI && x <= M_PI)
        return x;
    double y = x > 0.0 ? x - TWO_PI : x + TWO_PI; /* one turn off: the usual case */
    if (y > -M_PI && y <= M_PI)
        return y;
    y = x - TWO_PI * floor((x + M_PI) / TWO_PI);
    if (y <= -M_PI)
        y += TWO_PI;
    else if (y > M_PI)
        y -= TWO_PI;
    return y;
}

static int check_transform(const double *T, double tol) {
    /* OK, NOT_FINITE or NOT_RIGID (rotation not orthonormal with det +1, or bad last row) */
    for (int i = 0; i < 16; i++)
        if (!isfinite(T[i]))
            return NOT_FINITE;
    /* every comparison written so that a NaN (inf − inf of huge entries) fails it */
    if (!(fabs(T[12]) <= tol && fabs(T[13]) <= tol && fabs(T[14]) <= tol &&
          fabs(T[15] - 1.0) <= tol))
        return NOT_RIGID;
    for (int i = 0; i < 3; i++)
        for (int j = 0; j < 3; j++) {
            double dot = T[i] * T[j] + T[4 + i] * T[4 + j] + T[8 + i] * T[8 + j];
            if (!(fabs(dot - (i == j ? 1.0 : 0.0)) <= tol))
                return NOT_RIGID;
        }
    double det = T[0] * (T[5] * T[10] - T[6] * T[9]) - T[1] * (T[4] * T[10] - T[6] * T[8]) +
                 T[2] * (T[4] * T[9] - T[5] * T[8]);
    if (!(fabs(det - 1.0) <= tol))
        return NOT_RIGID;
    return OK;
}

static void drop_non_finite(branches_t Q, bool *valid) {
    /* a branch with a joint that is not finite does not exist (a guard: the solvers bound the
     * wrist point before any square can overflow) */
    for (int b = 0; b < 8; b++)
        for (int j = 0; j < 6 && valid[b]; j++)
            if (!isfinite(Q[b][j]))
                valid[b] = false;
}

static inline bool has_variant(double q, double lower, double upper, double tol) {
    /* some q + 2πk lies within [lower − tol, upper + tol] */
    double k = ceil((lower - tol - q) / TWO_PI);
    return q + k * TWO_PI <= upper + tol;
}

static inline double nearest_variant(double q, double lower, double upper, double tol) {
    /* the q + 2πk within [lower − tol, upper + tol] with the smallest |k|, clipped into
     * [lower, upper]; NaN when there is none */
    double v;
    if (q < lower - tol)
        v = q + ceil((lower - tol - q) / TWO_PI) * TWO_PI;
    else if (q > upper + tol)
        v = q + floor((upper + tol - q) / TWO_PI) * TWO_PI;
    else
        v = q;
    if (v < lower - tol || v > upper + tol)
        return NAN;
    return v < lower ? lower : (v > upper ? upper : v); /* clipped (v is not NaN here) */
}

static inline double variant(double q, double k, double lower, double upper) {
    /* q + 2πk clipped into [lower, upper] */
    double v = q + k * TWO_PI;
    return v < lower ? lower : (v > upper ? upper : v);
}

static double variant_count(double q, double lower, double upper, double tol, double *k0,
                            double *out, bool *listed) {
    /* how many values q + 2πk, k = k0, k0 + 1, …, lie within [lower − tol, upper + tol]
     * (k0 = ceil((lower − tol − q) / 2π), the first), as a double. A few (at most 66) are
     * counted by the comparisons that decide each value, and listed into out (clipped into
     * the range; *listed) when out is not NULL; many (a range of 10¹⁰ rad has 1.6·10⁹) by the
     * division, corrected by the same comparisons (at most two steps each way), exact below
     * 2³² and INFINITY beyond (or for NaN), where no exact count is needed */
    double k = ceil((lower - tol - q) / TWO_PI);
    *k0 = k;
    double last = (upper + tol - q) / TWO_PI - k; /* the count less one, before rounding */
    *listed = last < 64.0 && out != NULL;
    if (last < 64.0) {
        int n = 0;
        for (; n < 66; n++) {
            double v = q + (k + n) * TWO_PI;
            if (v > upper + tol)
                break;
            if (out != NULL)
                out[n] = v < lower ? lower : (v > upper ? upper : v);
        }
        return n;
    }
    double n = floor(last) + 1.0;
    if (!(n < 4294967296.0))
        return INFINITY;
    for (int i = 0; i < 2 && n > 0.0 && q + (k + n - 1.0) * TWO_PI > upper + tol; i++)
        n -= 1.0;
    for (int i = 0; i < 2 && q + (k + n) * TWO_PI <= upper + tol; i++)
        n += 1.0;
    return n;
}

static inline bool shoulder_root(double rho, double c, double free_tol, double reach_tol,
                                 double sing_tol, bool *free, double *r0, int *flags) {
    /* r0 = sqrt(ρ² − c²) [m] of ρ·cos(q1 − φ) = c (both families' J1 equation). free: ρ and c
     * within free_tol of 0, every q1 solves it (r0 = 0); c up to reach_tol beyond ρ is clamped
     * (REACH_CLAMPED), further is out of reach (false); r0 < sing_tol flags SHOULDER_SINGULAR. */
    *free = rho <= free_tol && fabs(c) <= free_tol;
    *flags = 0;
    double disc = rho * rho - c * c;
    if (*free) {
        disc = 0.0;
    } else if (disc < 0.0) {
        if (fabs(c) - rho > reach_tol)
            return false;
        disc = 0.0;
        *flags |= REACH_CLAMPED;
    }
    *r0 = sqrt(disc);
    if (*r0 < sing_tol)
        *flags |= SHOULDER_SINGULAR;
    return true;
}

static void clear_branches(branches_t Q, bool *valid, uint8_t *flags) {
    for (int b = 0; b < 8; b++) {
        valid[b] = false;
        flags[b] = 0;
        for (int j = 0; j < 6; j++)
            Q[b][j] = 0.0;
    }
}

/* ------------------------------------------------------------------ spherical wrist */
/* M = R03ᵀ·R' entries (m00, m10, m20, m02, m12, m22) from cos/sin of θ1 and θ2 + θ3;
 * R03 = Rz(θ1)Rx(α1)·Rz(θ2+θ3)Rx(α3), α1 = s1·π/2, α3 = s3·π/2. */
static inline void sw_orientation(double c1, double sn1, double c23, double s23, double s1,
                                  double s3, const double r[6], double m[6]) {
    double r00 = r[0], r10 = r[1], r20 = r[2], r02 = r[3], r12 = r[4], r22 = r[5];
    double R00 = c1 * c23, R01 = s1 * sn1 * s3, R02 = c1 * s3 * s23;
    double R10 = sn1 * c23, R11 = -s1 * c1 * s3, R12 = sn1 * s3 * s23;
    double R20 = s1 * s23, R21 = 0.0, R22 = -s1 * s3 * c23;
    m[0] = R00 * r00 + R10 * r10 + R20 * r20;
    m[1] = R01 * r00 + R11 * r10 + R21 * r20;
    m[2] = R02 * r00 + R12 * r10 + R22 * r20;
    m[3] = R00 * r02 + R10 * r12 + R20 * r22;
    m[4] = R01 * r02 + R11 * r12 + R21 * r22;
    m[5] = R02 * r02 + R12 * r12 + R22 * r22;
}

/* (θ4, θ5, θ6) of the wrist branch sig = ±1 (sign of sin θ5); returns whether singular */
static bool sw_wrist(const double m[6], double sig, double th4_free, double s4, double s5,
                     double wrist_tol, double out[3]) {
    double m00 = m[0], m10 = m[1], m20 = m[2], m02 = m[3], m12 = m[4], m22 = m[5];
    double c5 = -s4 * s5 * m22;
    double sq = sqrt(m02 * m02 + m12 * m12);
    bool singular = sq < wrist_tol;
    double th4, th5;
    if (singular) {
        th4 = th4_free;
        th5 = atan2(0.0, c5);
    } else {
        th4 = atan2(sig * s5 * m12, sig * s5 * m02);
        th5 = atan2(sig * sq, c5);
    }
    double cc4 = cos(th4), ss4 = sin(th4), cc5 = cos(th5), ss5 = sin(th5);
    double p00 = cc4 * cc5 * m00 + ss4 * cc5 * m10 + s4 * ss5 * m20;
    double p10 = s4 * s5 * (ss4 * m00 - cc4 * m10);
    out[0] = th4;
    out[1] = th5;
    out[2] = atan2(p10, p00);
    return singular;
}

/* Both wrist branches at once: (θ4, θ5, θ6) of sin θ5 ≥ 0 into n, of sin θ5 ≤ 0 into f;
 * returns singular (the two coincide there). Off the singularity the flip is
 * (θ4 + π, −θ5, θ6 + π) and the cosines and sines of θ4 and θ5 are the normalised atan2
 * arguments, so no trigonometric call is needed for them. */
static bool sw_wrist_pair(const double m[6], double th4_free, double s4, double s5,
                          double wrist_tol, double n[3], double f[3]) {
    double m00 = m[0], m10 = m[1], m20 = m[2], m02 = m[3], m12 = m[4], m22 = m[5];
    double c5 = -s4 * s5 * m22;
    double sq = sqrt(m02 * m02 + m12 * m12);
    if (sq < wrist_tol || sq == 0.0) {
        bool singular = sw_wrist(m, 1.0, th4_free, s4, s5, wrist_tol, n);
        sw_wrist(m, -1.0, th4_free, s4, s5, wrist_tol, f);
        return singular;
    }
    double x4 = s5 * m02, y4 = s5 * m12;
    double th4 = atan2(y4, x4), th5 = atan2(sq, c5);
    double h5 = sqrt(sq * sq + c5 * c5);
    double cc4 = x4 / sq, ss4 = y4 / sq, cc5 = c5 / h5, ss5 = sq / h5;
    double p00 = cc4 * cc5 * m00 + ss4 * cc5 * m10 + s4 * ss5 * m20;
    double p10 = s4 * s5 * (ss4 * m00 - cc4 * m10);
    double th6 = atan2(p10, p00);
    n[0] = th4, n[1] = th5, n[2] = th6;
    f[0] = th4 + M_PI, f[1] = -th5, f[2] = th6 + M_PI;
    return false;
}

/* joint values q = sign·θ' − offset, wrapped into (−π, π] */
static inline void sw_store(const dhkin_solver *S, const double th[6], double *out) {
    const spherical_t *g = &S->sw;
    for (int j = 0; j < 6; j++)
        out[j] = wrap(g->sign[j] * th[j] - g->theta_offset[j]);
}

static inline bool sw_in_limits(const double *q, const dhkin_solver *S) {
    for (int j = 0; j < 6; j++)
        if (!has_variant(q[j], S->lower[j], S->upper[j], S->limit_tol))
            return false;
    return true;
}

/* The eight canonical branches of T (already in the frame of the equivalent standard table).
 * seed1 / seed4 [rad] give q1 (wrist centre on the J1 axis, no lateral offset) and q4 (θ5 = 0)
 * where they are free; with q1 free, a branch outside the limits at the seed's q1 takes the
 * in-limit q1 nearest to the seed's on a grid over the J1 range (step g->q1_step). */
static void sw_solve_pose(const double *T, const dhkin_solver *S, double seed1, double seed4,
                          branches_t Q, bool *valid, uint8_t *flags) {
    const spherical_t *g = &S->sw;
    double a1 = g->a1, a2 = g->a2, d1 = g->d1, off = g->off, d6 = g->d6;
    double s1 = g->s1, s3 = g->s3, s4 = g->s4, s5 = g->s5;
    double sa6 = g->sin_alpha6, ca6 = g->cos_alpha6, L3 = g->l3, phi = g->phi;
    double reach_tol = S->reach_tol, wrist_tol = S->wrist_tol, sing_tol = S->sing_tol;
    double th4_free = g->sign[3] * (seed4 + g->theta_offset[3]);
    clear_branches(Q, valid, flags);

    /* R' = R·Rx(−α6): its third column is the J6 axis; the wrist centre is d6 behind the flange */
    double r[6] = {T[0], T[4], T[8], sa6 * T[1] + ca6 * T[2], sa6 * T[5] + ca6 * T[6],
                   sa6 * T[9] + ca6 * T[10]};
    double wx = T[3] - d6 * r[3], wy = T[7] - d6 * r[4], wz = T[11] - d6 * r[5];
    /* farther from the base than any wrist centre (or not finite): out of reach, decided before
     * a square of a huge coordinate can overflow */
    double reach = S->reach;
    if (!(fabs(wx) <= reach && fabs(wy) <= reach && fabs(wz) <= reach))
        return;

    /* shoulder: WC_xy = Rz(θ1)·(r, −s1·off) */
    double rho = sqrt(wx * wx + wy * wy), r0;
    bool free_q1;
    int base_flag;
    if (!shoulder_root(rho, off, S->free_tol, reach_tol, sing_tol, &free_q1, &r0, &base_flag))
        return;
    double atan_w = atan2(wy, wx);
    double cphi = g->a3 / L3, sphi = -s3 * g->d4 / L3; /* φ = atan2(−s3·d4, a3) */

    for (int i_s = 0; i_s < 2; i_s++) {
        double rr = i_s == 0 ? r0 : -r0;
        double th1 = free_q1 ? g->sign[0] * (seed1 + g->theta_offset[0])
                             : atan_w - atan2(-s1 * off, rr);
        /* cos θ1, sin θ1 of atan2(wy, wx) − atan2(−s1·off, r) from the atan2 arguments */
        double n1 = rho * sqrt(rr * rr + off * off), c1, sn1;
        if (free_q1 || !(n1 > 0.0)) {
            c1 = cos(th1);
            sn1 = sin(th1);
        } else {
            c1 = (wx * rr - wy * s1 * off) / n1;
            sn1 = (wy * rr + wx * s1 * off) / n1;
        }
        /* the arm plane: J2 at the origin, WC at (x1, y1) */
        double x1 = rr - a1, y1 = s1 * (wz - d1);
        double D = sqrt(x1 * x1 + y1 * y1);
        double c = (D * D - a2 * a2 - L3 * L3) / (2.0 * a2 * L3);
        int s_flag = base_flag;
        /* beyond the stretched arm or inside the folded one: cos β = ±1 with the sign of a2
         * (stretched) or against it (folded) */
        double sa2 = a2 > 0.0 ? 1.0 : -1.0;
        double stretched = fabs(a2) + L3, folded = fabs(fabs(a2) - L3);
        if (stretched < D) {
            if (D - stretched > reach_tol)
                continue;
            c = sa2;
            s_flag |= REACH_CLAMPED;
        } else if (folded > D) {
            if (folded - D > reach_tol)
                continue;
            c = -sa2;
            s_flag |= REACH_CLAMPED;
        } else if (c > 1.0 || c < -1.0) { /* rounding at the boundary */
            c = c > 1.0 ? 1.0 : -1.0;
            s_flag |= REACH_CLAMPED;
        }
        double acos_c = acos(c), atan_xy = atan2(y1, x1);
        /* sin and cos of β = acos(c), without the trigonometric calls (c is within [−1, 1]
         * here); the elbow-down branch negates the sine exactly */
        double sin_acos = sqrt((1.0 - c) * (1.0 + c)), cb = c;
        /* atan2 is odd in its first argument (exactly): one call serves both elbows */
        double atan_v = atan2(L3 * sin_acos, a2 + L3 * cb);
        for (int i_e = 0; i_e < 2; i_e++) {
            double beta = i_e == 0 ? acos_c : -acos_c;
            double sb = i_e == 0 ? sin_acos : -sin_acos;
            double th3 = beta - phi;
            double vx = a2 + L3 * cb, vy = L3 * sb;
            double th2 = atan_xy - (i_e == 0 ? atan_v : -atan_v);
            /* cos, sin of θ2 + θ3 from the atan2 arguments */
            double hv = sqrt(vx * vx + vy * vy), c23, s23;
            if (D > 0.0 && hv > 0.0) {
                double c2 = (x1 * vx + y1 * vy) / (D * hv), s2 = (y1 * vx - x1 * vy) / (D * hv);
                double c3 = cb * cphi + sb * sphi, s3b = sb * cphi - cb * sphi;
                c23 = c2 * c3 - s2 * s3b;
                s23 = s2 * c3 + c2 * s3b;
            } else {
                c23 = cos(th2 + th3);
                s23 = sin(th2 + th3);
            }
            int e_flag = s_flag;
            if (sing_tol >= D || fabs(a2) * L3 * fabs(sb) / D < sing_tol)
                e_flag |= ELBOW_SINGULAR;
            double m[6], nw[3], fw[3];
            sw_orientation(c1, sn1, c23, s23, s1, s3, r, m);
            bool pair_singular = sw_wrist_pair(m, th4_free, s4, s5, wrist_tol, nw, fw);
            for (int i_w = 0; i_w < 2; i_w++) {
                int b = 4 * i_s + 2 * i_e + i_w;
                double sig = i_w == 0 ? 1.0 : -1.0;
                int w_flag = e_flag;
                const double *w = i_w == 0 ? nw : fw;
                double th[6] = {th1, th2, th3, w[0], w[1], w[2]};
                bool singular = pair_singular;
                if (free_q1) {
                    double row[6];
                    sw_store(S, th, row);
                    if (!sw_in_limits(row, S)) {
                        /* the seed's q1 fails: the in-limit grid value nearest to it, over
                         * one turn of the range (the 2π variants give the rest); at most
                         * MAX_GRID + 1 values (the Solver bounds the step) */
                        double lo = S->lower[0], hi = fmin(S->upper[0], lo + TWO_PI);
                        double n_grid = ceil((hi - lo) / g->q1_step) + 1.0;
                        double span = fmax(n_grid - 1.0, 1.0), best_d = INFINITY;
                        for (double i_g = 0.0; i_g < n_grid; i_g += 1.0) {
                            double q1 = lo + (hi - lo) * i_g / span;
                            if (fabs(q1 - seed1) >= best_d)
                                continue;
                            double u1 = g->sign[0] * (q1 + g->theta_offset[0]), mu[6], uw[3];
                            sw_orientation(cos(u1), sin(u1), c23, s23, s1, s3, r, mu);
                            bool u_sing = sw_wrist(mu, sig, th4_free, s4, s5, wrist_tol, uw);
                            double tu[6] = {u1, th2, th3, uw[0], uw[1], uw[2]};
                            sw_store(S, tu, row);
                            if (sw_in_limits(row, S)) {
                                best_d = fabs(q1 - seed1);
                                memcpy(th, tu, sizeof th);
                                singular = u_sing;
                            }
                        }
                    }
                }
                if (singular)
                    w_flag |= WRIST_SINGULAR;
                sw_store(S, th, Q[b]);
                valid[b] = true;
                flags[b] = (uint8_t)w_flag;
            }
        }
    }
}

/* Flange pose (R row-major, p) of the true equivalent table at θ' th (_dhlink.h's product,
 * standard convention); z[k], o[k] are the axis and a point of joint k (k = 0..5), the inputs of
 * the geometric Jacobian. */
static void sw_true_fk(const double th[6], const dhkin_solver *S, double R[9], double p[3],
                       double z[6][3], double o[6][3]) {
    const spherical_t *g = &S->sw;
    dhkin_identity(R, p, 1);
    for (int k = 0; k < 6; k++) {
        dhkin_link_t L = {cos(g->true_alpha[k]), sin(g->true_alpha[k]), g->true_a[k],
                          g->true_d[k], 0.0};
        double ct = cos(th[k]), st = sin(th[k]);
        dhkin_link(&L, 0, 1, &ct, &st, R, p, z[k], o[k]);
    }
}

static double sw_residual(const double *T, const double R[9], const double p[3]) {
    /* largest entry of |T[:3, :4] − (R, p)| [m and unitless] */
    double res = 0.0;
    for (int i = 0; i < 3; i++) {
        res = fmax(res, fabs(T[4 * i + 3] - p[i]));
        for (int j = 0; j < 3; j++)
            res = fmax(res, fabs(T[4 * i + j] - R[3 * i + j]));
    }
    return res;
}

/* Newton steps on the true table from θ' th towards T; returns the residual. Position error
 * p_T − p, orientation error ½·Σₖ rₖ × r_Tₖ, geometric Jacobian of the true table, each step by
 * Gaussian elimination with partial pivoting on the normal equations (damping 1e-14). Stops when
 * the residual no longer halves three times running; keeps the best iterate. */
static double sw_polish(const double *T, const dhkin_solver *S, double th[6]) {
    double R[9], p[3], z[6][3], o[6][3], A[6][6], J[6][6], e[6], rhs[6], best[6];
    sw_true_fk(th, S, R, p, z, o);
    double res = sw_residual(T, R, p), best_res = res;
    memcpy(best, th, sizeof best);
    int stalls = 0;
#define TT(i, j) T[4 * (i) + (j)]
#define RR(i, j) R[3 * (i) + (j)]
    for (int it = 0; it < 30; it++) {
        if (res < 1e-15)
            break;
        for (int i = 0; i < 3; i++)
            e[i] = TT(i, 3) - p[i];
        e[3] = 0.5 * (RR(1, 0) * TT(2, 0) - RR(2, 0) * TT(1, 0) + RR(1, 1) * TT(2, 1) -
                      RR(2, 1) * TT(1, 1) + RR(1, 2) * TT(2, 2) - RR(2, 2) * TT(1, 2));
        e[4] = 0.5 * (RR(2, 0) * TT(0, 0) - RR(0, 0) * TT(2, 0) + RR(2, 1) * TT(0, 1) -
                      RR(0, 1) * TT(2, 1) + RR(2, 2) * TT(0, 2) - RR(0, 2) * TT(2, 2));
        e[5] = 0.5 * (RR(0, 0) * TT(1, 0) - RR(1, 0) * TT(0, 0) + RR(0, 1) * TT(1, 1) -
                      RR(1, 1) * TT(0, 1) + RR(0, 2) * TT(1, 2) - RR(1, 2) * TT(0, 2));
        for (int k = 0; k < 6; k++) { /* J = [z × (p − o); z] */
            double col[6];
            dhkin_jacobian_column(z[k], o[k], p, 1, col);
            for (int r = 0; r < 6; r++)
                J[r][k] = col[r];
        }
        for (int rw = 0; rw < 6; rw++) { /* (JᵀJ + μI)·Δ = Jᵀe */
            for (int c = 0; c < 6; c++) {
                double acc = rw == c ? 1e-14 : 0.0;
                for (int m = 0; m < 6; m++)
                    acc += J[m][rw] * J[m][c];
                A[rw][c] = acc;
            }
            double acc = 0.0;
            for (int m = 0; m < 6; m++)
                acc += J[m][rw] * e[m];
            rhs[rw] = acc;
        }
        for (int c = 0; c < 6; c++) { /* elimination with partial pivoting */
            int piv = c;
            for (int rw = c + 1; rw < 6; rw++)
                if (fabs(A[rw][c]) > fabs(A[piv][c]))
                    piv = rw;
            if (piv != c) {
                for (int m = 0; m < 6; m++) {
                    double t = A[c][m];
                    A[c][m] = A[piv][m];
                    A[piv][m] = t;
                }
                double t = rhs[c];
                rhs[c] = rhs[piv];
                rhs[piv] = t;
            }
            for (int rw = c + 1; rw < 6; rw++) {
                double f = A[rw][c] / A[c][c];
                for (int m = c; m < 6; m++)
                    A[rw][m] -= f * A[c][m];
                rhs[rw] -= f * rhs[c];
            }
        }
        for (int c = 5; c >= 0; c--) {
            double acc = rhs[c];
            for (int m = c + 1; m < 6; m++)
                acc -= A[c][m] * rhs[m];
            rhs[c] = acc / A[c][c];
        }
        for (int j = 0; j < 6; j++)
            th[j] += rhs[j];
        sw_true_fk(th, S, R, p, z, o);
        double now = sw_residual(T, R, p);
        if (now < best_res) {
            best_res = now;
            memcpy(best, th, sizeof best);
        }
        stalls = !(now < 0.5 * res) ? stalls + 1 : 0;
        if (stalls == 3)
            break;
        res = now;
    }
#undef TT
#undef RR
    memcpy(th, best, sizeof best);
    return best_res;
}

/* the spherical family's solver: base transform (modified tables), closed form, polish */
static void sw_solve(const double *T, const dhkin_solver *S, double seed1, double seed4, branches_t Q,
                     bool *valid, uint8_t *flags) {
    const spherical_t *g = &S->sw;
    double Tb[16];
    if (g->has_base) { /* Tb = B⁻¹·T */
        for (int i = 0; i < 3; i++)
            for (int j = 0; j < 4; j++) {
                double acc = 0.0;
                for (int k = 0; k < 3; k++)
                    acc += g->base_inv[i][k] * T[4 * k + j];
                if (j == 3)
                    acc += g->base_inv[i][3];
                Tb[4 * i + j] = acc;
            }
        Tb[12] = Tb[13] = Tb[14] = 0.0;
        Tb[15] = 1.0;
        T = Tb;
    }
    sw_solve_pose(T, S, seed1, seed4, Q, valid, flags);
    if (!g->polish)
        return;
    for (int b = 0; b < 8; b++) {
        if (!valid[b])
            continue;
        double th[6];
        for (int j = 0; j < 6; j++)
            th[j] = g->sign[j] * (Q[b][j] + g->theta_offset[j]);
        if (sw_polish(T, S, th) > g->polish_tol)
            flags[b] |= APPROXIMATE;
        sw_store(S, th, Q[b]);
    }
}

/* ------------------------------------------------------------------ three parallel axes */
static inline double pa_dot(const double v[3], double x0, double x1, double x2) {
    return v[0] * x0 + v[1] * x1 + v[2] * x2;
}

static inline void pa_rot(const double axis[3], double c, double s, double R[3][3]) {
    /* R = rot(axis, q) (Rodrigues) from c = cos q, s = sin q */
    double x = axis[0], y = axis[1], z = axis[2], v = 1.0 - c;
    R[0][0] = c + x * x * v, R[0][1] = x * y * v - z * s, R[0][2] = x * z * v + y * s;
    R[1][0] = y * x * v + z * s, R[1][1] = c + y * y * v, R[1][2] = y * z * v - x * s;
    R[2][0] = z * x * v - y * s, R[2][1] = z * y * v + x * s, R[2][2] = c + z * z * v;
}

/* One wrist branch of a pose once q1 and q5 are known: what the position subproblem needs for
 * any q6. */
typedef struct {
    double q1, q5;
    double R5[3][3]; /* R5(q5) */
    double H[3][3];  /* R1ᵀ·R_G */
    double wp[3];    /* w' = R1ᵀ·v + p1: where J2..J4 must carry the wrist point */
    int flags;       /* the shoulder's and the wrist's flags */
} pa_wrist_t;

static inline bool pa_in_limits(const double *q, const dhkin_solver *S) {
    for (int j = 0; j < 6; j++)
        if (!has_variant(q[j], S->lower[j], S->upper[j], S->limit_tol))
            return false;
    return true;
}

/* Both elbow rows of the wrist branch wr with J6 at q6 (c6 = cos q6, s6 = sin q6): row[i_e]
 * (wrapped into (−π, π]), ok[i_e] (the planar arm reaches), fl[i_e]; *th234_out is the angle
 * θ234 of J2 + J3 + J4 that q6 leaves. */
static inline void pa_arm(const dhkin_solver *S, const pa_wrist_t *wr, double q6, double c6,
                          double s6, double row[2][6], bool ok[2], int fl[2],
                          double *th234_out) {
    const parallel_t *g = &S->pa;
    double reach_tol = S->reach_tol, sing_tol = S->sing_tol;
    double L2 = g->l2, L3 = g->l3, phiu = g->phiu, hd = g->hd;
    double sig2 = g->sig[0], sig3 = g->sig[1], sig4 = g->sig[2];
    ok[0] = ok[1] = false;
    /* R234 = R1ᵀ·G·R6ᵀ·R5ᵀ, a rotation about h by θ234: y = R234·e_x = H·f with
     * e = R5ᵀ·e_x, f = R6ᵀ·e (Rodrigues, by −q6 about h6) */
    double e0 = wr->R5[0][0] * g->ex[0] + wr->R5[1][0] * g->ex[1] + wr->R5[2][0] * g->ex[2];
    double e1 = wr->R5[0][1] * g->ex[0] + wr->R5[1][1] * g->ex[1] + wr->R5[2][1] * g->ex[2];
    double e2 = wr->R5[0][2] * g->ex[0] + wr->R5[1][2] * g->ex[1] + wr->R5[2][2] * g->ex[2];
    double a0 = g->h6[0], a1 = g->h6[1], a2 = g->h6[2];
    double he = (1.0 - c6) * (a0 * e0 + a1 * e1 + a2 * e2);
    double f0 = c6 * e0 - s6 * (a1 * e2 - a2 * e1) + he * a0;
    double f1 = c6 * e1 - s6 * (a2 * e0 - a0 * e2) + he * a1;
    double f2 = c6 * e2 - s6 * (a0 * e1 - a1 * e0) + he * a2;
    const double(*H)[3] = (const double(*)[3])wr->H;
    double y0 = H[0][0] * f0 + H[0][1] * f1 + H[0][2] * f2;
    double y1 = H[1][0] * f0 + H[1][1] * f1 + H[1][2] * f2;
    double y2 = H[2][0] * f0 + H[2][1] * f1 + H[2][2] * f2;
    double ys = pa_dot(g->ey, y0, y1, y2), yc = pa_dot(g->ex, y0, y1, y2);
    double th234 = atan2(ys, yc), c = yc, s = ys;
    *th234_out = th234;
    /* where J2, J3 must carry the J4 axis point p4: t = w' − R234·(w − p4) */
    const double *wp = wr->wp;
    double t0 = wp[0] - (c * g->dw[0] + s * g->hdw[0] + (1.0 - c) * hd * g->h[0]) - g->p2[0];
    double t1 = wp[1] - (c * g->dw[1] + s * g->hdw[1] + (1.0 - c) * hd * g->h[1]) -
                g->p2[1];
    double t2 = wp[2] - (c * g->dw[2] + s * g->hdw[2] + (1.0 - c) * hd * g->h[2]) -
                g->p2[2];
    double tx = pa_dot(g->ex, t0, t1, t2), ty = pa_dot(g->ey, t0, t1, t2);
    double D = sqrt(tx * tx + ty * ty);
    double cb = (D * D - L2 * L2 - L3 * L3) / (2.0 * L2 * L3);
    int e_base = wr->flags;
    double stretched = L2 + L3, folded = fabs(L2 - L3);
    if (stretched < D) {
        if (D - stretched > reach_tol)
            return;
        cb = 1.0;
        e_base |= REACH_CLAMPED;
    } else if (folded > D) {
        if (folded - D > reach_tol)
            return;
        cb = -1.0;
        e_base |= REACH_CLAMPED;
    } else if (cb > 1.0 || cb < -1.0) { /* rounding at the boundary */
        cb = cb > 1.0 ? 1.0 : -1.0;
        e_base |= REACH_CLAMPED;
    }
    double sab = sqrt((1.0 - cb) * (1.0 + cb)); /* sin(acos(cb)) */
    double acb = atan2(sab, cb), atan_t = atan2(ty, tx);
    double atan_u = atan2(L3 * sab, L2 + L3 * cb); /* odd in sab: both elbows */
    for (int i_e = 0; i_e < 2; i_e++) {
        double beta = i_e == 0 ? acb : -acb, sb = i_e == 0 ? sab : -sab;
        double th3 = beta + phiu - g->phiv;
        double th2 = atan_t - phiu - (i_e == 0 ? atan_u : -atan_u);
        double th4 = th234 - th2 - th3;
        int e_flag = e_base;
        if (sing_tol >= D || L2 * L3 * fabs(sb) / D < sing_tol)
            e_flag |= ELBOW_SINGULAR;
        row[i_e][0] = wrap(wr->q1);
        row[i_e][1] = wrap(sig2 * th2);
        row[i_e][2] = wrap(sig3 * th3);
        row[i_e][3] = wrap(sig4 * th4);
        row[i_e][4] = wrap(wr->q5);
        row[i_e][5] = wrap(q6);
        ok[i_e] = true;
        fl[i_e] = e_flag;
    }
}

/* At the wrist singularity (J6 along ±h: eps = ±1) the q6 nearest to seed6 at which the planar
 * arm of wr reaches, given θ234 at seed6. J6 then turns about h with J2..J4, so
 * θ234(q6) = θ234(seed6) − eps·(q6 − seed6), and J2, J3 must carry the J4 axis point to
 * t = c − Rot(θ234)·d in the plane normal to h (c = w' − p2, d = w − p4, in that plane):
 * |t|² = |c|² + |d|² − 2|c||d|·cos φ with φ = θ234 + arg d − arg c, within [folded, stretched]
 * exactly for |φ| in [B, A]. The nearest q6 puts |φ| at the nearer end (the arm stretched or
 * folded there). False when no φ reaches, or when |c||d| = 0 (no q6 changes |t|). */
static bool pa_nearest_q6(const dhkin_solver *S, const pa_wrist_t *wr, double seed6, double th234,
                          double eps, double *q6) {
    const parallel_t *g = &S->pa;
    double g0 = wr->wp[0] - g->p2[0], g1 = wr->wp[1] - g->p2[1], g2 = wr->wp[2] - g->p2[2];
    double cx = pa_dot(g->ex, g0, g1, g2), cy = pa_dot(g->ey, g0, g1, g2);
    double dx = pa_dot(g->ex, g->dw[0], g->dw[1], g->dw[2]);
    double dy = pa_dot(g->ey, g->dw[0], g->dw[1], g->dw[2]);
    double rc = sqrt(cx * cx + cy * cy), rd = sqrt(dx * dx + dy * dy);
    double stretched = g->l2 + g->l3, folded = fabs(g->l2 - g->l3);
    double reach_tol = S->reach_tol;
    if (!(rc * rd > 0.0) || fabs(rc - rd) - stretched > reach_tol ||
        folded - (rc + rd) > reach_tol)
        return false;
    double base = rc * rc + rd * rd, den = 2.0 * rc * rd;
    double lo = (base - stretched * stretched) / den, hi = (base - folded * folded) / den;
    double A = acos(lo > 1.0 ? 1.0 : (lo < -1.0 ? -1.0 : lo));
    double B = acos(hi > 1.0 ? 1.0 : (hi < -1.0 ? -1.0 : hi));
    double phi = wrap(th234 + atan2(dy, dx) - atan2(cy, cx)), mag = fabs(phi);
    double target = mag > A ? A : (mag < B ? B : mag);
    *q6 = seed6 + eps * (phi - (phi < 0.0 ? -target : target));
    return true;
}

static inline void pa_store(const double row[6], int flag, double *q, bool *valid,
                            uint8_t *flags) {
    memcpy(q, row, 6 * sizeof(double));
    *valid = true;
    *flags = (uint8_t)flag;
}

/* The wrist singularity of the wrist branch wr (branches b0 + 0 and b0 + 2, the two elbows):
 * only q2 + q3 + q4 + eps·q6 is fixed, and the position of the J4 axis depends on q6. Each
 * elbow takes the seed's q6 when its row reaches the pose within the limits; otherwise the q6
 * nearest to the seed's at which it does: the nearest that reaches at all (pa_nearest_q6),
 * else the nearest on a grid of step g->q6_step over one turn whose row is within the limits.
 * A branch that reaches only outside the limits keeps the seed's row, else the nearest one. */
static void pa_free_q6(const dhkin_solver *S, const pa_wrist_t *wr, double seed6, double eps, int b0,
                       branches_t Q, bool *valid, uint8_t *flags) {
    const parallel_t *g = &S->pa;
    double row[2][6], th234, unused;
    bool ok[2], done[2];
    int fl[2];
    pa_arm(S, wr, seed6, cos(seed6), sin(seed6), row, ok, fl, &th234);
    for (int i_e = 0; i_e < 2; i_e++) {
        if (ok[i_e])
            pa_store(row[i_e], fl[i_e], Q[b0 + 2 * i_e], &valid[b0 + 2 * i_e], &flags[b0 + 2 * i_e]);
        done[i_e] = ok[i_e] && pa_in_limits(row[i_e], S);
    }
    if (done[0] && done[1])
        return;
    double q6;
    if (pa_nearest_q6(S, wr, seed6, th234, eps, &q6)) {
        pa_arm(S, wr, q6, cos(q6), sin(q6), row, ok, fl, &unused);
        for (int i_e = 0; i_e < 2; i_e++) {
            int b = b0 + 2 * i_e;
            if (done[i_e] || !ok[i_e])
                continue;
            done[i_e] = pa_in_limits(row[i_e], S);
            if (done[i_e] || !valid[b])
                pa_store(row[i_e], fl[i_e], Q[b], &valid[b], &flags[b]);
        }
    }
    /* at most MAX_GRID / 2 steps each way (the Solver bounds the step) */
    double step = g->q6_step;
    int n = (int)ceil(M_PI / step);
    for (int k = 1; k <= n && !(done[0] && done[1]); k++)
        for (int side = 0; side < 2; side++) {
            q6 = seed6 + (side == 0 ? k : -k) * step;
            pa_arm(S, wr, q6, cos(q6), sin(q6), row, ok, fl, &unused);
            for (int i_e = 0; i_e < 2; i_e++) {
                int b = b0 + 2 * i_e;
                if (!done[i_e] && ok[i_e] && pa_in_limits(row[i_e], S)) {
                    pa_store(row[i_e], fl[i_e], Q[b], &valid[b], &flags[b]);
                    done[i_e] = true;
                }
            }
        }
}

/* The eight canonical branches of the tip pose T. Shoulder 0 is q1 = φ1 + acos(·), wrist 0 is
 * q5 = φ5 + acos(·), elbow 0 is β = +acos(·) of the planar J2–J3–J4 linkage. seed1 / seed6
 * [rad] give q1 (wrist point on the J1 axis, no lateral offset) and q6 (J6 parallel to J2)
 * where they are free (q6 as pa_free_q6 says). */
static void pa_solve(const double *T, const dhkin_solver *S, double seed1, double seed6, branches_t Q,
                     bool *valid, uint8_t *flags) {
    const parallel_t *g = &S->pa;
    clear_branches(Q, valid, flags);
    double reach_tol = S->reach_tol, wrist_tol = S->wrist_tol, sing_tol = S->sing_tol;
    /* G = T·M⁻¹ = exp(ξ1 q1)···exp(ξ6 q6): the motion of the chain from q = 0 */
    double G[3][4];
    for (int i = 0; i < 3; i++) {
        const double *t = T + 4 * i;
        for (int j = 0; j < 3; j++)
            G[i][j] = t[0] * g->m_inv[0][j] + t[1] * g->m_inv[1][j] + t[2] * g->m_inv[2][j];
        G[i][3] = t[0] * g->m_inv[0][3] + t[1] * g->m_inv[1][3] + t[2] * g->m_inv[2][3] + t[3];
    }
    /* the wrist point moves only with J1..J4: v = G·w − p1; zt = R_G·h6, the J6 axis now */
    double v[3], zt[3];
    for (int i = 0; i < 3; i++) {
        v[i] = G[i][0] * g->w[0] + G[i][1] * g->w[1] + G[i][2] * g->w[2] + G[i][3] -
               g->p1[i];
        zt[i] = G[i][0] * g->h6[0] + G[i][1] * g->h6[1] + G[i][2] * g->h6[2];
    }
    /* farther from p1 than the wrist point can be (or not finite): out of reach, decided
     * before a square of a huge coordinate can overflow */
    double reach = S->reach;
    if (!(fabs(v[0]) <= reach && fabs(v[1]) <= reach && fabs(v[2]) <= reach))
        return;
    /* shoulder: h·R1ᵀ·v = h·(w − p1), i.e. A cos q1 + B sin q1 = Γ */
    double h1v = pa_dot(g->h1, v[0], v[1], v[2]), c1h = g->c1h;
    double A = pa_dot(g->h, v[0], v[1], v[2]) - c1h * h1v;
    double B = pa_dot(g->k, v[0], v[1], v[2]);
    double Gam = g->gamma - c1h * h1v;
    double rho = sqrt(A * A + B * B), r0;
    bool free_q1;
    int base_flag;
    if (!shoulder_root(rho, Gam, S->free_tol, reach_tol, sing_tol, &free_q1, &r0, &base_flag))
        return;
    double phi1 = atan2(B, A), half1 = atan2(r0, Gam);
    /* cosines and sines of φ1 and of the half-angle from the atan2 arguments */
    double n_phi = rho, n_half = sqrt(r0 * r0 + Gam * Gam);
    double cphi1 = n_phi > 0.0 ? A / n_phi : 1.0, sphi1 = n_phi > 0.0 ? B / n_phi : 0.0;
    double chalf1 = n_half > 0.0 ? Gam / n_half : 1.0, shalf1 = n_half > 0.0 ? r0 / n_half : 0.0;
    double cphi5 = g->a5 / g->rho5, sphi5 = g->b5 / g->rho5;
    for (int i_s = 0; i_s < 2; i_s++) {
        pa_wrist_t wr;
        double c1, s1;
        if (free_q1) {
            wr.q1 = seed1;
            c1 = cos(seed1);
            s1 = sin(seed1);
        } else {
            double sg = i_s == 0 ? 1.0 : -1.0;
            wr.q1 = phi1 + sg * half1;
            c1 = cphi1 * chalf1 - sphi1 * sg * shalf1;
            s1 = sphi1 * chalf1 + cphi1 * sg * shalf1;
        }
        double R1[3][3];
        pa_rot(g->h1, c1, s1, R1);
        for (int i = 0; i < 3; i++)
            for (int j = 0; j < 3; j++)
                wr.H[i][j] = R1[0][i] * G[0][j] + R1[1][i] * G[1][j] + R1[2][i] * G[2][j];
        /* R1·h and u = Gᵀ·R1·h (= R6ᵀ·R5ᵀ·h) */
        double r1h0 = R1[0][0] * g->h[0] + R1[0][1] * g->h[1] + R1[0][2] * g->h[2];
        double r1h1 = R1[1][0] * g->h[0] + R1[1][1] * g->h[1] + R1[1][2] * g->h[2];
        double r1h2 = R1[2][0] * g->h[0] + R1[2][1] * g->h[1] + R1[2][2] * g->h[2];
        double kappa = r1h0 * zt[0] + r1h1 * zt[1] + r1h2 * zt[2];
        double u0 = G[0][0] * r1h0 + G[1][0] * r1h1 + G[2][0] * r1h2;
        double u1 = G[0][1] * r1h0 + G[1][1] * r1h1 + G[2][1] * r1h2;
        double u2 = G[0][2] * r1h0 + G[1][2] * r1h1 + G[2][2] * r1h2;
        /* w' = R1ᵀ·v + p1: where J2..J4 must carry w */
        for (int i = 0; i < 3; i++)
            wr.wp[i] = R1[0][i] * v[0] + R1[1][i] * v[1] + R1[2][i] * v[2] + g->p1[i];
        /* wrist: h·R5(q5)·h6 = κ, i.e. ρ5 cos(q5 − φ5) = κ − C5 */
        double x5 = (kappa - g->c5) / g->rho5, s5h;
        if (g->unit5) {
            /* h ⟂ h5 and h6 ⟂ h5: κ is the cosine between the unit vectors R1·h and R_G·h6,
             * whose sine is the norm of their cross product, exact near θ5 = 0 */
            double cr0 = r1h1 * zt[2] - r1h2 * zt[1];
            double cr1 = r1h2 * zt[0] - r1h0 * zt[2];
            double cr2 = r1h0 * zt[1] - r1h1 * zt[0];
            s5h = sqrt(cr0 * cr0 + cr1 * cr1 + cr2 * cr2);
        } else {
            if (fabs(x5) > 1.0) {
                if (fabs(x5) - 1.0 > reach_tol)
                    continue;
                x5 = x5 > 0.0 ? 1.0 : -1.0;
            }
            s5h = sqrt(fmax(0.0, 1.0 - x5 * x5));
        }
        double half5 = atan2(s5h, x5), chalf5 = x5, shalf5 = s5h;
        for (int i_w = 0; i_w < 2; i_w++) {
            double sg = i_w == 0 ? 1.0 : -1.0;
            wr.q5 = g->phi5 + sg * half5;
            pa_rot(g->h5, cphi5 * chalf5 - sphi5 * sg * shalf5,
                   sphi5 * chalf5 + cphi5 * sg * shalf5, wr.R5);
            /* x = R5ᵀ·h = R6·u: J6 turns u onto x about h6 */
            double (*R5)[3] = wr.R5;
            double x0 = R5[0][0] * g->h[0] + R5[1][0] * g->h[1] + R5[2][0] * g->h[2];
            double x1 = R5[0][1] * g->h[0] + R5[1][1] * g->h[1] + R5[2][1] * g->h[2];
            double x2 = R5[0][2] * g->h[0] + R5[1][2] * g->h[1] + R5[2][2] * g->h[2];
            double hx = pa_dot(g->h6, x0, x1, x2), hu = pa_dot(g->h6, u0, u1, u2);
            double xp0 = x0 - hx * g->h6[0], xp1 = x1 - hx * g->h6[1],
                   xp2 = x2 - hx * g->h6[2];
            double up0 = u0 - hu * g->h6[0], up1 = u1 - hu * g->h6[1],
                   up2 = u2 - hu * g->h6[2];
            double sq = sqrt(xp0 * xp0 + xp1 * xp1 + xp2 * xp2);
            wr.flags = base_flag;
            if (sq < wrist_tol || s5h < wrist_tol)
                wr.flags |= WRIST_SINGULAR;
            double c6 = 0.0, s6 = 0.0;
            if (sq >= wrist_tol) {
                double cx0 = up1 * xp2 - up2 * xp1;
                double cx1 = up2 * xp0 - up0 * xp2;
                double cx2 = up0 * xp1 - up1 * xp0;
                s6 = pa_dot(g->h6, cx0, cx1, cx2);
                c6 = xp0 * up0 + xp1 * up1 + xp2 * up2;
            }
            int b0 = 4 * i_s + i_w;
            double n6 = sqrt(c6 * c6 + s6 * s6);
            if (!(n6 > 0.0)) { /* J6 parallel to J2..J4: q6 is free */
                wr.flags |= WRIST_SINGULAR;
                pa_free_q6(S, &wr, seed6, hx < 0.0 ? -1.0 : 1.0, b0, Q, valid, flags);
                continue;
            }
            double row[2][6], th234;
            bool ok[2];
            int fl[2];
            pa_arm(S, &wr, atan2(s6, c6), c6 / n6, s6 / n6, row, ok, fl, &th234);
            for (int i_e = 0; i_e < 2; i_e++)
                if (ok[i_e])
                    pa_store(row[i_e], fl[i_e], Q[b0 + 2 * i_e], &valid[b0 + 2 * i_e],
                             &flags[b0 + 2 * i_e]);
        }
        if (free_q1)
            break; /* both shoulder roots are the same one */
    }
}

/* ------------------------------------------------------------------ every solution */
/* The rows of the canonical branches: every in-limit 2π variant of each branch not equal
 * (modulo 2π per joint, within the duplicate tolerance) to an earlier one, in branch order,
 * then ascending variants (last joint fastest). Without exact_only, info (k, 2) holds each
 * row's branch and flags. Returns TOO_MANY (no rows) beyond the row cap, −1 with a Python error
 * when an array cannot be made, else OK. */
static int expand(const dhkin_solver *S, branches_t Q, const bool *valid,
                  const uint8_t *flags, bool exact_only, PyObject **rows_out,
                  PyObject **info_out, int *n_branches_out) {
    double lim_tol = S->limit_tol, dup_tol = S->dup_tol;
    double first[8][6]; /* the k of each joint's first in-limit variant q + 2πk */
    double counts[8][6];
    bool same_as_earlier[8] = {false}, used[8] = {false};
    int n_branches = 0;
    double total = 0.0;
    /* the joints' values, each listed once (the rows repeat them): while counting when they
     * fit on the stack (the usual few per joint), else after the count is known to be within
     * the cap (then at most the cap plus five per branch, a branch's counts multiplying to at
     * most the cap) */
    double stack_vals[8 * 6 * 16];
    double *vals = stack_vals;
    int offset[8][6], n_vals = 0;
    bool listed = true;
    for (int b = 0; b < 8; b++) {
        if (!valid[b])
            continue;
        n_branches++;
        for (int e = 0; e < b; e++) {
            if (valid[e] && !same_as_earlier[e]) {
                bool same = true;
                for (int j = 0; j < 6; j++)
                    if (fabs(wrap(Q[b][j] - Q[e][j])) > dup_tol) {
                        same = false;
                        break;
                    }
                if (same) {
                    same_as_earlier[b] = true;
                    break;
                }
            }
        }
        if (same_as_earlier[b] || (exact_only && (flags[b] & APPROXIMATE)))
            continue;
        double size = 1.0;
        for (int j = 0; j < 6; j++) {
            bool room = listed && n_vals + 66 <= 8 * 6 * 16, here;
            counts[b][j] = variant_count(Q[b][j], S->lower[j], S->upper[j], lim_tol,
                                         &first[b][j], room ? stack_vals + n_vals : NULL, &here);
            offset[b][j] = n_vals;
            if (here)
                n_vals += (int)counts[b][j];
            else
                listed = false;
            size *= counts[b][j];
        }
        used[b] = size > 0.0;
        if (used[b])
            total += size;
    }
    *n_branches_out = n_branches;
    /* counted before anything is allocated, and compared as doubles: a count never reaches an
     * integer conversion unless the total is within the cap (< 2³¹, the Solver checks it), so each
     * used branch's counts are too (each at least 1) */
    if (!(total <= (double)S->max_rows))
        return TOO_MANY;
    int n[8][6];
    for (int b = 0; b < 8; b++)
        for (int j = 0; j < 6 && used[b]; j++)
            n[b][j] = (int)counts[b][j];
    if (!listed) {
        n_vals = 0;
        for (int b = 0; b < 8; b++)
            for (int j = 0; j < 6 && used[b]; j++) {
                offset[b][j] = n_vals;
                n_vals += n[b][j];
            }
        vals = malloc(sizeof(double) * (size_t)(n_vals > 0 ? n_vals : 1));
        if (vals == NULL) {
            PyErr_NoMemory();
            return -1;
        }
        for (int b = 0; b < 8; b++)
            for (int j = 0; j < 6 && used[b]; j++)
                for (int i = 0; i < n[b][j]; i++)
                    vals[offset[b][j] + i] = variant(Q[b][j], first[b][j] + i,
                                                     S->lower[j], S->upper[j]);
    }
    npy_intp k_total = (npy_intp)total;
    npy_intp dims[2] = {k_total, 6}, idims[2] = {exact_only ? 0 : k_total, 2};
    PyObject *rows = PyArray_SimpleNew(2, dims, NPY_FLOAT64);
    PyObject *info = exact_only ? NULL : PyArray_SimpleNew(2, idims, NPY_INT64);
    if (rows == NULL || (!exact_only && info == NULL)) {
        Py_XDECREF(rows);
        Py_XDECREF(info);
        if (vals != stack_vals)
            free(vals);
        return -1;
    }
    double *out = (double *)PyArray_DATA((PyArrayObject *)rows);
    int64_t *inf = exact_only ? NULL : (int64_t *)PyArray_DATA((PyArrayObject *)info);
    npy_intp k = 0;
    for (int b = 0; b < 8 && k < k_total; b++) {
        if (!used[b])
            continue;
        int idx[6] = {0};
        for (;;) { /* every combination of the joints' variants, last joint fastest */
            for (int j = 0; j < 6; j++)
                out[6 * k + j] = vals[offset[b][j] + idx[j]];
            if (inf != NULL) {
                inf[2 * k] = b;
                inf[2 * k + 1] = flags[b];
            }
            k++;
            int j = 5;
            for (; j >= 0; j--) {
                if (++idx[j] < n[b][j])
                    break;
                idx[j] = 0;
            }
            if (j < 0)
                break;
        }
    }
    if (vals != stack_vals)
        free(vals);
    *rows_out = rows;
    *info_out = info;
    return OK;
}

/* ------------------------------------------------------------------ the general 6R solver */
#include "_general.h"

/* ------------------------------------------------------------------ argument checks */
static const double *pose_arg(PyObject *obj) {
    static const npy_intp shape[2] = {4, 4};
    PyArrayObject *a = dhkin_array_arg(obj, NULL, "T", NPY_FLOAT64, 2, shape, false);
    if (a == NULL)
        return NULL;
    return (const double *)PyArray_DATA(a);
}

/* a family's solver: the eight canonical branches of T (checked rigid) */
static inline void solve_branches(const dhkin_solver *S, const double *T, double seed_a,
                                  double seed_b, branches_t Q, bool *valid, uint8_t *flags) {
    if (S->kind == SPHERICAL)
        sw_solve(T, S, seed_a, seed_b, Q, valid, flags);
    else
        pa_solve(T, S, seed_a, seed_b, Q, valid, flags);
    drop_non_finite(Q, valid);
}

/* the common part of all_rows and solve_all: (solver, T, seed_a, seed_b) */
static int solve_one(PyObject *const *args, Py_ssize_t nargs, const char *fname, bool exact_only,
                     PyObject **rows, PyObject **info, int *n_branches) {
    if (nargs != 4) {
        PyErr_Format(PyExc_TypeError, "%s takes 4 arguments (solver, T, seed_a, seed_b)", fname);
        return -1;
    }
    const dhkin_solver *S = solver_arg(args[0], fname);
    if (S == NULL)
        return -1;
    const double *T = pose_arg(args[1]);
    double seed_a, seed_b;
    if (T == NULL || !dhkin_double_arg(args[2], fname, "seed_a", &seed_a) ||
        !dhkin_double_arg(args[3], fname, "seed_b", &seed_b))
        return -1;
    *n_branches = 0;
    int status = check_transform(T, S->ortho_tol);
    if (status != OK)
        return status;
    double Q[8][6];
    bool valid[8];
    uint8_t flags[8];
    solve_branches(S, T, seed_a, seed_b, Q, valid, flags);
    return expand(S, Q, valid, flags, exact_only, rows, info, n_branches);
}

static PyObject *py_all_rows(PyObject *self, PyObject *const *args, Py_ssize_t nargs) {
    PyObject *rows = NULL, *info = NULL;
    int n_branches;
    int status = solve_one(args, nargs, "all_rows", true, &rows, &info, &n_branches);
    if (status < 0)
        return NULL;
    if (status != OK)
        return PyLong_FromLong(status);
    return rows;
}

static PyObject *py_solve_all(PyObject *self, PyObject *const *args, Py_ssize_t nargs) {
    PyObject *rows = NULL, *info = NULL;
    int n_branches;
    int status = solve_one(args, nargs, "solve_all", false, &rows, &info, &n_branches);
    if (status < 0)
        return NULL;
    if (status != OK) {
        npy_intp d0[2] = {0, 6}, d1[2] = {0, 2};
        rows = PyArray_SimpleNew(2, d0, NPY_FLOAT64);
        info = PyArray_SimpleNew(2, d1, NPY_INT64);
        if (rows == NULL || info == NULL) {
            Py_XDECREF(rows);
            Py_XDECREF(info);
            return NULL;
        }
    }
    return Py_BuildValue("(iiNN)", status, n_branches, rows, info);
}

/* ------------------------------------------------------------------ batches */
typedef struct {
    const dhkin_solver *S;
    const double *Ts;
    double seed_a, seed_b;
    double *Q;
    npy_bool *valid, *in_limits;
    uint8_t *flags;
    int64_t *status;
    npy_intp n;
    dhkin_counter next; /* the next chunk of poses to take */
} batch_t;

#define CHUNK 256 /* poses a thread takes at a time */

static void batch_row(batch_t *job, npy_intp i) {
    const dhkin_solver *S = job->S;
    double(*Q)[6] = (double(*)[6])(job->Q + 48 * i);
    npy_bool *valid = job->valid + 8 * i, *in_limits = job->in_limits + 8 * i;
    uint8_t *flags = job->flags + 8 * i;
    const double *T = job->Ts + 16 * i;
    int status = check_transform(T, S->ortho_tol);
    job->status[i] = status;
    if (status != OK) { /* not a rigid transform: no branch, every joint NaN */
        for (int b = 0; b < 8; b++) {
            valid[b] = in_limits[b] = 0;
            flags[b] = 0;
            for (int j = 0; j < 6; j++)
                Q[b][j] = NAN;
        }
        return;
    }
    bool ok[8];
    solve_branches(S, T, job->seed_a, job->seed_b, Q, ok, flags);
    /* each valid branch: the in-limit 2π variant of each joint nearest to (−π, π] (in_limits),
     * or the branch left in (−π, π] when some joint has none; an invalid branch is NaN */
    double lim_tol = S->limit_tol;
    for (int b = 0; b < 8; b++) {
        valid[b] = ok[b];
        bool inside = ok[b];
        if (inside) {
            for (int j = 0; j < 6; j++) {
                double v = nearest_variant(Q[b][j], S->lower[j], S->upper[j],
                                           lim_tol);
                if (isnan(v)) {
                    inside = false;
                    for (int m = 0; m < j; m++)
                        Q[b][m] = wrap(Q[b][m]);
                    break;
                }
                Q[b][j] = v;
            }
        } else {
            for (int j = 0; j < 6; j++)
                Q[b][j] = NAN;
        }
        in_limits[b] = inside;
    }
}

static void *batch_worker(void *arg) {
    batch_t *job = arg;
    for (;;) {
        npy_intp start = (npy_intp)dhkin_counter_add(&job->next, CHUNK);
        if (start >= job->n)
            break;
        npy_intp stop = start + CHUNK < job->n ? start + CHUNK : job->n;
        for (npy_intp i = start; i < stop; i++)
            batch_row(job, i);
    }
    return NULL;
}


/* solve_batch(solver, Ts (N,4,4), seed_a, seed_b, Q (N,8,6), valid (N,8) bool,
 *             flags (N,8) uint8, in_limits (N,8) bool, status (N,) int64, threads)
 * threads: 0 = one per available core or DHKIN_NUM_THREADS (fewer for small batches), else
 * that many. Returns the index of the first pose whose status is not OK, or -1. */
static PyObject *py_solve_batch(PyObject *self, PyObject *const *args, Py_ssize_t nargs) {
    if (nargs != 10) {
        PyErr_SetString(PyExc_TypeError, "solve_batch takes 10 arguments");
        return NULL;
    }
    const dhkin_solver *S = solver_arg(args[0], "solve_batch");
    if (S == NULL)
        return NULL;
    static const npy_intp s44[3] = {-1, 4, 4}, s86[3] = {-1, 8, 6}, s8[2] = {-1, 8};
    PyArrayObject *Ts = dhkin_array_arg(args[1], NULL, "Ts", NPY_FLOAT64, 3, s44, false);
    double seed_a, seed_b;
    if (Ts == NULL || !dhkin_double_arg(args[2], "solve_batch", "seed_a", &seed_a) ||
        !dhkin_double_arg(args[3], "solve_batch", "seed_b", &seed_b))
        return NULL;
    PyArrayObject *Q = dhkin_array_arg(args[4], NULL, "Q", NPY_FLOAT64, 3, s86, true);
    PyArrayObject *valid =
        Q ? dhkin_array_arg(args[5], NULL, "valid", NPY_BOOL, 2, s8, true) : NULL;
    PyArrayObject *flags =
        valid ? dhkin_array_arg(args[6], NULL, "flags", NPY_UINT8, 2, s8, true) : NULL;
    PyArrayObject *inl =
        flags ? dhkin_array_arg(args[7], NULL, "in_limits", NPY_BOOL, 2, s8, true) : NULL;
    PyArrayObject *st =
        inl ? dhkin_array_arg(args[8], NULL, "status", NPY_INT64, 1, NULL, true) : NULL;
    if (st == NULL)
        return NULL;
    long threads = PyLong_AsLong(args[9]);
    if (threads == -1 && PyErr_Occurred())
        return NULL;
    npy_intp n = PyArray_DIM(Ts, 0);
    if (PyArray_DIM(Q, 0) != n || PyArray_DIM(valid, 0) != n || PyArray_DIM(flags, 0) != n ||
        PyArray_DIM(inl, 0) != n || PyArray_DIM(st, 0) != n) {
        PyErr_SetString(PyExc_TypeError, "solve_batch: outputs of another length than Ts");
        return NULL;
    }
    batch_t job = {S, PyArray_DATA(Ts), seed_a, seed_b, PyArray_DATA(Q),
                   PyArray_DATA(valid), PyArray_DATA(inl), PyArray_DATA(flags),
                   PyArray_DATA(st), n, 0};
    dhkin_counter_init(&job.next, 0);
    threads = dhkin_thread_count(threads, (long)((n + CHUNK - 1) / CHUNK));
    /* the Solver is held by the caller's arguments (and immutable) while the threads run */
    Py_BEGIN_ALLOW_THREADS
    dhkin_run_threads(batch_worker, &job, 0, threads); /* one job, shared by every thread */
    Py_END_ALLOW_THREADS
    const int64_t *status = PyArray_DATA(st);
    for (npy_intp i = 0; i < n; i++)
        if (status[i] != OK)
            return PyLong_FromSsize_t(i);
    return PyLong_FromLong(-1);
}

/* ------------------------------------------------------------------ the module */
/* the chain arguments of the general kernels: C (7, 4, 4) at args[0], scale at args[1], joints
 * (a permutation of 0..5) at args[2], backwards at args[3]; false with the exception set */
static bool general_chain_args(PyObject *const *args, const char *fname,
                               const double (**C)[16], double *scale, int joints[6],
                               bool *backwards) {
    static const npy_intp c_shape[3] = {7, 4, 4}, j_shape[1] = {6};
    PyArrayObject *c = dhkin_array_arg(args[0], fname, "C", NPY_FLOAT64, 3, c_shape, false);
    PyArrayObject *j = c == NULL ? NULL : dhkin_array_arg(args[2], fname, "joints", NPY_INT64,
                                                          1, j_shape, false);
    if (j == NULL || !dhkin_double_arg(args[1], fname, "scale", scale))
        return false;
    int b = PyObject_IsTrue(args[3]);
    if (b < 0)
        return false;
    const int64_t *jv = (const int64_t *)PyArray_DATA(j);
    bool seen[6] = {false};
    for (int i = 0; i < 6; i++) {
        if (jv[i] < 0 || jv[i] > 5 || seen[jv[i]]) {
            PyErr_Format(PyExc_ValueError, "%s: joints must be a permutation of 0..5", fname);
            return false;
        }
        seen[jv[i]] = true;
        joints[i] = (int)jv[i];
    }
    if (!(isfinite(*scale) && *scale > 0.0)) {
        PyErr_Format(PyExc_ValueError, "%s: scale must be finite and > 0", fname);
        return false;
    }
    *C = (const double(*)[16])PyArray_DATA(c);
    *backwards = b != 0;
    return true;
}

/* general_rows(C (7, 4, 4), scale, joints (6,) int64, backwards, ortho_tol, lower (6,),
 * upper (6,), limit_tol, sing_tol, T (4, 4)) -> (rows (n, 6), sv (n,), placed, complete): the
 * rows and their singular value bounds (gn_solve), whether the reading is complete on its own,
 * and `placed` the rows within the limits when it is, every joint of every row has exactly one
 * 2π variant within [lower − limit_tol, upper + limit_tol] (clipped onto the limits) and every
 * bound is at least sing_tol (no row singular), else None.
 * Or an int: why the reading is not certain (GN_Q_RANK ...), or GN_NOT_RIGID when T is not a
 * finite rigid transform to ortho_tol (the caller's check says how). */
static PyObject *py_general_rows(PyObject *self, PyObject *const *args, Py_ssize_t nargs) {
    static const char *fname = "general_rows";
    static const npy_intp j_shape[1] = {6}, t_shape[2] = {4, 4};
    if (nargs != 10) {
        PyErr_Format(PyExc_TypeError,
                     "%s takes 10 arguments (C, scale, joints, backwards, ortho_tol, lower, "
                     "upper, limit_tol, sing_tol, T)", fname);
        return NULL;
    }
    const double(*C)[16];
    double scale, ortho_tol, limit_tol, sing_tol;
    int joints[6];
    bool backwards;
    if (!general_chain_args(args, fname, &C, &scale, joints, &backwards))
        return NULL;
    PyArrayObject *lo = dhkin_array_arg(args[5], fname, "lower", NPY_FLOAT64, 1, j_shape, false);
    PyArrayObject *hi = lo == NULL ? NULL : dhkin_array_arg(args[6], fname, "upper",
                                                            NPY_FLOAT64, 1, j_shape, false);
    PyArrayObject *t = hi == NULL ? NULL : dhkin_array_arg(args[9], fname, "T", NPY_FLOAT64, 2,
                                                           t_shape, false);
    if (t == NULL)
        return NULL;
    if (!dhkin_double_arg(args[4], fname, "ortho_tol", &ortho_tol) ||
        !dhkin_double_arg(args[7], fname, "limit_tol", &limit_tol) ||
        !dhkin_double_arg(args[8], fname, "sing_tol", &sing_tol))
        return NULL;
    const double *T = (const double *)PyArray_DATA(t);
    const double *lower = (const double *)PyArray_DATA(lo);
    const double *upper = (const double *)PyArray_DATA(hi);
    if (check_transform(T, ortho_tol) != OK)
        return PyLong_FromLong(GN_NOT_RIGID);
    double rows[GN_MAX][6], sv[GN_MAX], placed[GN_MAX][6];
    int n;
    bool complete, single;
    Py_BEGIN_ALLOW_THREADS
    n = gn_solve(C, scale, joints, backwards, T, rows, sv, &complete);
    single = complete;
    for (int r = 0; r < n && single; r++) {
        single = sv[r] >= sing_tol;
        for (int i = 0; i < 6 && single; i++) {
            /* as general.py's _all_variants, operation for operation */
            double first = ceil((lower[i] - limit_tol - rows[r][i]) / TWO_PI);
            double last = floor((upper[i] + limit_tol - rows[r][i]) / TWO_PI);
            single = first == last;
            double v = rows[r][i] + TWO_PI * first;
            placed[r][i] = v < lower[i] ? lower[i] : v > upper[i] ? upper[i] : v;
        }
    }
    Py_END_ALLOW_THREADS
    if (n < 0)
        return PyLong_FromLong(-n);
    npy_intp rshape[2] = {n, 6}, sshape[1] = {n};
    PyObject *r = PyArray_SimpleNew(2, rshape, NPY_FLOAT64);
    PyObject *s = PyArray_SimpleNew(1, sshape, NPY_FLOAT64);
    PyObject *p = single ? PyArray_SimpleNew(2, rshape, NPY_FLOAT64) : (Py_INCREF(Py_None), Py_None);
    if (r == NULL || s == NULL || p == NULL) {
        Py_XDECREF(r);
        Py_XDECREF(s);
        Py_XDECREF(p);
        return NULL;
    }
    memcpy(PyArray_DATA((PyArrayObject *)r), rows, (size_t)n * 6 * sizeof(double));
    memcpy(PyArray_DATA((PyArrayObject *)s), sv, (size_t)n * sizeof(double));
    if (single)
        memcpy(PyArray_DATA((PyArrayObject *)p), placed, (size_t)n * 6 * sizeof(double));
    return Py_BuildValue("(NNNO)", r, s, p, complete ? Py_True : Py_False);
}

/* general_batch(C, scale, joints, backwards, Ts (N, 4, 4), rows (N, 16, 6), sv (N, 16),
 * count (N,) int64, threads): gn_solve of each pose over the threads (the GIL released);
 * count[i] the number of rows n when the reading is complete on its own, −1 − n when its
 * candidates are certain but it is not complete (its n rows are written all the same), else
 * −100 − the reason (the caller solves those poses itself). The poses are not checked: the
 * caller has. */
typedef struct {
    const double (*C)[16];
    double scale;
    int joints[6];
    bool backwards;
    const double *Ts;
    double *rows, *sv;
    int64_t *count;
    npy_intp n;
    dhkin_counter next;
} general_job_t;

#define GENERAL_CHUNK 8 /* poses a thread takes at a time (each takes tens of microseconds) */

static void *general_worker(void *arg) {
    general_job_t *job = arg;
    for (;;) {
        npy_intp start = (npy_intp)dhkin_counter_add(&job->next, GENERAL_CHUNK);
        if (start >= job->n)
            break;
        npy_intp stop = start + GENERAL_CHUNK < job->n ? start + GENERAL_CHUNK : job->n;
        for (npy_intp i = start; i < stop; i++) {
            double rows[GN_MAX][6], sv[GN_MAX];
            bool complete;
            int n = gn_solve(job->C, job->scale, job->joints, job->backwards, job->Ts + 16 * i,
                             rows, sv, &complete);
            if (n >= 0) {
                memcpy(job->rows + (size_t)i * GN_MAX * 6, rows, (size_t)n * 6 * sizeof(double));
                memcpy(job->sv + (size_t)i * GN_MAX, sv, (size_t)n * sizeof(double));
            }
            job->count[i] = n < 0 ? n - 100 : complete ? n : -1 - n;
        }
    }
    return NULL;
}

static PyObject *py_general_batch(PyObject *self, PyObject *const *args, Py_ssize_t nargs) {
    static const char *fname = "general_batch";
    static const npy_intp t_shape[3] = {-1, 4, 4}, r_shape[3] = {-1, GN_MAX, 6},
                          s_shape[2] = {-1, GN_MAX};
    if (nargs != 9) {
        PyErr_Format(PyExc_TypeError,
                     "%s takes 9 arguments (C, scale, joints, backwards, Ts, rows, sv, count, "
                     "threads)", fname);
        return NULL;
    }
    general_job_t job;
    if (!general_chain_args(args, fname, &job.C, &job.scale, job.joints, &job.backwards))
        return NULL;
    PyArrayObject *t = dhkin_array_arg(args[4], fname, "Ts", NPY_FLOAT64, 3, t_shape, false);
    PyArrayObject *r = t == NULL ? NULL : dhkin_array_arg(args[5], fname, "rows", NPY_FLOAT64,
                                                          3, r_shape, true);
    PyArrayObject *v = r == NULL ? NULL : dhkin_array_arg(args[6], fname, "sv", NPY_FLOAT64, 2,
                                                          s_shape, true);
    PyArrayObject *k = v == NULL ? NULL : dhkin_array_arg(args[7], fname, "count", NPY_INT64, 1,
                                                          NULL, true);
    if (k == NULL)
        return NULL;
    long threads = PyLong_AsLong(args[8]);
    if (threads == -1 && PyErr_Occurred())
        return NULL;
    npy_intp n = PyArray_DIM(t, 0);
    if (PyArray_DIM(r, 0) != n || PyArray_DIM(v, 0) != n || PyArray_DIM(k, 0) != n) {
        PyErr_Format(PyExc_TypeError, "%s: outputs of another length than Ts", fname);
        return NULL;
    }
    job.Ts = PyArray_DATA(t);
    job.rows = PyArray_DATA(r);
    job.sv = PyArray_DATA(v);
    job.count = PyArray_DATA(k);
    job.n = n;
    dhkin_counter_init(&job.next, 0);
    threads = dhkin_thread_count(threads, (long)((n + GENERAL_CHUNK - 1) / GENERAL_CHUNK));
    Py_BEGIN_ALLOW_THREADS
    dhkin_run_threads(general_worker, &job, 0, threads);
    Py_END_ALLOW_THREADS
    Py_RETURN_NONE;
}

/* general_assign(rows (N, 16, 6), count (N,), row_flags (N, 16), previous (16, 6), lower (6,),
 * upper (6,), limit_tol, Q (N, 16, 6), valid (N, 16), in_limits (N, 16), flags (N, 16)): the
 * slots of a batch, pose after pose (each row takes the slot of the nearest row of the pose
 * before, nearest pairs first, NaN rows of `previous` empty; the free
 * slots in order for the rest), and each row's in-limit 2π variant nearest to (−π, π] (clipped
 * onto the limits; the row itself where a joint has none, in_limits False). The outputs are
 * filled where valid (the caller has set the rest). */
static PyObject *py_general_assign(PyObject *self, PyObject *const *args, Py_ssize_t nargs) {
    static const char *fname = "general_assign";
    static const npy_intp r_shape[3] = {-1, GN_MAX, 6}, f_shape[2] = {-1, GN_MAX},
                          p_shape[2] = {GN_MAX, 6}, l_shape[1] = {6};
    if (nargs != 11) {
        PyErr_Format(PyExc_TypeError, "%s takes 11 arguments", fname);
        return NULL;
    }
    PyArrayObject *a[11] = {NULL};
    a[0] = dhkin_array_arg(args[0], fname, "rows", NPY_FLOAT64, 3, r_shape, false);
    a[1] = a[0] ? dhkin_array_arg(args[1], fname, "count", NPY_INT64, 1, NULL, false) : NULL;
    a[2] = a[1] ? dhkin_array_arg(args[2], fname, "row_flags", NPY_UINT8, 2, f_shape, false)
                : NULL;
    a[3] = a[2] ? dhkin_array_arg(args[3], fname, "previous", NPY_FLOAT64, 2, p_shape, false)
                : NULL;
    a[4] = a[3] ? dhkin_array_arg(args[4], fname, "lower", NPY_FLOAT64, 1, l_shape, false) : NULL;
    a[5] = a[4] ? dhkin_array_arg(args[5], fname, "upper", NPY_FLOAT64, 1, l_shape, false) : NULL;
    double limit_tol;
    if (a[5] == NULL || !dhkin_double_arg(args[6], fname, "limit_tol", &limit_tol))
        return NULL;
    a[7] = dhkin_array_arg(args[7], fname, "Q", NPY_FLOAT64, 3, r_shape, true);
    a[8] = a[7] ? dhkin_array_arg(args[8], fname, "valid", NPY_BOOL, 2, f_shape, true) : NULL;
    a[9] = a[8] ? dhkin_array_arg(args[9], fname, "in_limits", NPY_BOOL, 2, f_shape, true) : NULL;
    a[10] = a[9] ? dhkin_array_arg(args[10], fname, "flags", NPY_UINT8, 2, f_shape, true) : NULL;
    if (a[10] == NULL)
        return NULL;
    npy_intp n = PyArray_DIM(a[0], 0);
    for (int k = 1; k < 11; k++)
        if (k != 3 && k != 4 && k != 5 && k != 6 && PyArray_DIM(a[k], 0) != n) {
            PyErr_Format(PyExc_TypeError, "%s: arrays of another length than rows", fname);
            return NULL;
        }
    const double *rows = PyArray_DATA(a[0]), *lower = PyArray_DATA(a[4]),
                 *upper = PyArray_DATA(a[5]);
    const int64_t *count = PyArray_DATA(a[1]);
    const uint8_t *row_flags = PyArray_DATA(a[2]);
    for (npy_intp i = 0; i < n; i++)
        if (count[i] < 0 || count[i] > GN_MAX) {
            PyErr_Format(PyExc_ValueError, "%s: count[%zd] is not within 0..%d", fname, i, GN_MAX);
            return NULL;
        }
    double previous[GN_MAX][6];
    memcpy(previous, PyArray_DATA(a[3]), sizeof previous);
    double *Q = PyArray_DATA(a[7]);
    npy_bool *valid = PyArray_DATA(a[8]), *in_limits = PyArray_DATA(a[9]);
    uint8_t *flags = PyArray_DATA(a[10]);
    for (npy_intp i = 0; i < n; i++) {
        int m = (int)count[i];
        const double(*r)[6] = (const double(*)[6])(rows + (size_t)i * GN_MAX * 6);
        double d[GN_MAX * GN_MAX];
        for (int a_ = 0; a_ < m; a_++)
            for (int b_ = 0; b_ < GN_MAX; b_++) {
                double dist = INFINITY; /* an empty slot of `previous`: no pair */
                if (!isnan(previous[b_][0])) {
                    dist = 0.0;
                    for (int j = 0; j < 6; j++)
                        dist = fmax(dist, fabs(wrap(r[a_][j] - previous[b_][j])));
                }
                d[a_ * GN_MAX + b_] = dist;
            }
        /* the nearest pairs first, ties by index: each round takes the least (distance,
         * index) of the pairs whose row and slot are both free (what a scan of all pairs
         * sorted so takes, in m rounds of at most 16 × 16 comparisons instead of a sort) */
        int slot[GN_MAX];
        bool taken[GN_MAX] = {false};
        for (int a_ = 0; a_ < m; a_++)
            slot[a_] = -1;
        for (int round = 0; round < m; round++) {
            int best = -1;
            double least = INFINITY;
            for (int a_ = 0; a_ < m; a_++) {
                if (slot[a_] >= 0)
                    continue;
                for (int b_ = 0; b_ < GN_MAX; b_++)
                    if (!taken[b_] && d[a_ * GN_MAX + b_] < least)
                        least = d[a_ * GN_MAX + b_], best = a_ * GN_MAX + b_;
            }
            if (best < 0)
                break; /* no pair left */
            slot[best / GN_MAX] = best % GN_MAX, taken[best % GN_MAX] = true;
        }
        int free_ = 0;
        for (int a_ = 0; a_ < m; a_++)
            if (slot[a_] < 0) {
                while (taken[free_])
                    free_++;
                slot[a_] = free_, taken[free_] = true;
            }
        for (int b_ = 0; b_ < GN_MAX; b_++)
            previous[b_][0] = NAN;
        for (int a_ = 0; a_ < m; a_++) {
            int b_ = slot[a_];
            size_t at = (size_t)i * GN_MAX + (size_t)b_;
            memcpy(previous[b_], r[a_], sizeof previous[b_]);
            valid[at] = 1;
            flags[at] = row_flags[(size_t)i * GN_MAX + (size_t)a_];
            bool inside = true;
            double placed[6];
            for (int j = 0; j < 6; j++) { /* as general.py's batch did, operation for operation */
                double first = ceil((lower[j] - limit_tol - r[a_][j]) / TWO_PI);
                double last = floor((upper[j] + limit_tol - r[a_][j]) / TWO_PI);
                inside = inside && first <= last;
                double k = fmin(fmax(first, 0.0), last);
                double v = r[a_][j] + TWO_PI * k;
                placed[j] = v < lower[j] ? lower[j] : v > upper[j] ? upper[j] : v;
            }
            in_limits[at] = inside;
            memcpy(Q + at * 6, inside ? placed : r[a_], sizeof placed);
        }
    }
    Py_RETURN_NONE;
}

static PyObject *py_wrap(PyObject *self, PyObject *arg) {
    double x;
    if (!dhkin_double_arg(arg, "wrap", "x", &x))
        return NULL;
    return PyFloat_FromDouble(wrap(x));
}

static PyObject *py_cores(PyObject *self, PyObject *unused) {
    return PyLong_FromLong(dhkin_available_cores());
}

static PyMethodDef methods[] = {
    {"all_rows", (PyCFunction)(void (*)(void))py_all_rows, METH_FASTCALL,
     "all_rows(solver, T, seed_a, seed_b) -> (k, 6) rows not flagged APPROXIMATE, or the\n"
     "status (int) when T is not a finite rigid transform or the rows exceed the cap."},
    {"solve_all", (PyCFunction)(void (*)(void))py_solve_all, METH_FASTCALL,
     "solve_all(solver, T, seed_a, seed_b) -> (status, n_branches, rows (k, 6),\n"
     "info (k, 2): branch and flags of each row)."},
    {"solve_batch", (PyCFunction)(void (*)(void))py_solve_batch, METH_FASTCALL,
     "solve_batch(solver, Ts, seed_a, seed_b, Q, valid, flags, in_limits, status, threads)\n"
     "-> the index of the first pose whose status is not OK (not a rigid transform), or -1;\n"
     "fills the outputs. threads 0 = one per available core."},
    {"general_rows", (PyCFunction)(void (*)(void))py_general_rows, METH_FASTCALL,
     "general_rows(C, scale, joints, backwards, ortho_tol, lower, upper, limit_tol, sing_tol,\n"
     "T) -> (rows (n, 6), sv (n,), placed (n, 6) or None, complete): the rows of T by the\n"
     "general 6R solver's reading (joints, backwards) of the chain C0..C6, a lower bound of\n"
     "the smallest singular value of each row's Jacobian, the rows placed within the limits\n"
     "(when complete, each has one 2pi variant there and none is singular) and whether the\n"
     "reading is complete on its own; or, an int, why its candidates are not certain, or\n"
     "GN_NOT_RIGID (GN_* in _general.h)."},
    {"general_batch", (PyCFunction)(void (*)(void))py_general_batch, METH_FASTCALL,
     "general_batch(C, scale, joints, backwards, Ts, rows, sv, count, threads) -> None: the\n"
     "general 6R kernel on each pose of Ts over the threads (0 = one per available core);\n"
     "count[i] the rows n of a complete reading, -1 - n when certain but not complete (the\n"
     "rows written all the same), -100 - the reason when not certain."},
    {"general_assign", (PyCFunction)(void (*)(void))py_general_assign, METH_FASTCALL,
     "general_assign(rows, count, row_flags, previous, lower, upper, limit_tol, Q, valid,\n"
     "in_limits, flags) -> None: a general 6R batch's slots, pose after pose, and each row's\n"
     "in-limit 2pi variant nearest to (-pi, pi]."},
    {"wrap", py_wrap, METH_O, "wrap(x) -> x wrapped into (-pi, pi]."},
    {"available_cores", py_cores, METH_NOARGS,
     "The threads a batch runs on by default: DHKIN_NUM_THREADS, else the cores this process\n"
     "may run on."},
    {NULL, NULL, 0, NULL},
};

static struct PyModuleDef native_module = {
    PyModuleDef_HEAD_INIT, "_native",
    "Compiled kernels of dhkin's closed-form IK (both families); see the C source.", -1,
    methods, NULL, NULL, NULL, NULL};

typedef struct {
    const char *name;
    long value;
} constant_t;

static const constant_t CONSTANTS[] = {
    {"WRIST_SINGULAR", WRIST_SINGULAR}, {"ELBOW_SINGULAR", ELBOW_SINGULAR},
    {"SHOULDER_SINGULAR", SHOULDER_SINGULAR}, {"REACH_CLAMPED", REACH_CLAMPED},
    {"APPROXIMATE", APPROXIMATE}, {"OK", OK}, {"NOT_FINITE", NOT_FINITE},
    {"NOT_RIGID", NOT_RIGID}, {"TOO_MANY", TOO_MANY}, {"CHUNK", CHUNK},
    {"GN_NOT_RIGID", GN_NOT_RIGID}, {"GN_MAX", GN_MAX},
    {"MAX_GRID", MAX_GRID},
};

PyMODINIT_FUNC PyInit__native(void) {
    import_array();
    PyObject *m = PyModule_Create(&native_module);
    if (m == NULL)
        return NULL;
    for (size_t i = 0; i < sizeof CONSTANTS / sizeof CONSTANTS[0]; i++)
        if (PyModule_AddIntConstant(m, CONSTANTS[i].name, CONSTANTS[i].value) < 0) {
            Py_DECREF(m);
            return NULL;
        }
    if (PyType_Ready(&SolverType) < 0) {
        Py_DECREF(m);
        return NULL;
    }
    Py_INCREF(&SolverType);
    if (PyModule_AddObject(m, "Solver", (PyObject *)&SolverType) < 0) {
        Py_DECREF(&SolverType);
        Py_DECREF(m);
        return NULL;
    }
    return m;
}
