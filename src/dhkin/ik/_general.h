/* The general 6R solver's first reading, compiled: every row of a pose when the reading is
 * complete on its own, or a verdict that it is not (included by _native.c).
 *
 * dhkin.ik._resultant derives the method (the Raghavan–Roth elimination of the loop of
 * dhkin.ik._loop, Manocha and Canny's eigenvalue form) and dhkin.ik.general decides what a
 * complete reading is; this file computes the same rows by the same equations, with one
 * difference in how the roots in θ2 are found. The 12 × 12 matrix polynomial, written in θ2's
 * sinusoids, is M(θ) = S0 + cos θ·S1 + sin θ·S2, and its determinant is a trigonometric
 * polynomial of degree 8 (degree 24 in the half angle x, less the eight spurious roots x = ±i
 * of the (1 + x²) factors). Its determinant is sampled at 25 equally spaced angles (one LU each),
 * its harmonics read off exactly by a discrete Fourier transform (those of degree 9 to 12 must
 * vanish: a check of the sampling), and its 16 roots in z = e^{iθ} found together by the
 * Aberth–Ehrlich iteration; the real θ are the roots on the unit circle. Each is polished by
 * Newton steps on the determinant, and M's null vector there (inverse iteration on its LU) is
 * the monomial vector that gives θ3 and θ4. The rest follows the Python code step by step:
 * least squares for θ0 and θ1 (a Householder QR of Q instead of its pseudo-inverse), the loop
 * for θ5, Gauss–Newton steps on the chain's forward kinematics, the pose check, the duplicate
 * check, and a bound of the smallest singular value of each row's Jacobian.
 *
 * Candidates this code cannot vouch for end in "not certain" (the caller then solves the pose
 * in Python, every reading it needs): Q of lower rank or poorly conditioned, harmonics above
 * degree 8, a vanishing leading harmonic, an iteration that does not converge, a root near the
 * unit circle but off it (two close real roots that rounding may have made complex; found again
 * on det M itself, gn_refine, only if its inclusion disc there still reaches the circle), two
 * real roots close together (but a double root found on det M where M's null space is
 * two-dimensional is two solutions that share θ2, split as the numpy code splits them), an
 * eigenvector that is not a clean monomial vector, a candidate whose Gauss–Newton step is not a
 * plain solve, a candidate that does not reach the pose or repeats a row, a row at a singular
 * configuration (GN_SINGULAR_SV). Certain candidates that leave the reading incomplete by the
 * Python code's test (an odd number of rows: none is known, a certain reading's real roots
 * being those of a real trigonometric polynomial) are rows all the same, returned as such: the
 * caller merges them with the next reading's. No allocation, no global state: callable from
 * threads.
 */
#ifndef DHKIN_GENERAL_H
#define DHKIN_GENERAL_H

#include <math.h>
#include <stdbool.h>
#include <string.h>

#define GN_MAX 16         /* rows at most: the degree of the problem */
#define GN_SAMPLES 25     /* determinant samples: a trigonometric polynomial of degree ≤ 12 */
#define GN_DEGREE 8       /* its true degree */
#define GN_STEPS 4        /* Gauss–Newton steps of a candidate (_general_readings.py's _STEPS) */
#define GN_GIVE_UP 1e-3   /* a candidate this far from the pose is no solution (_GIVE_UP) */
#define GN_POSITION_TOL 1e-9 /* tolerances.POSITION_TOL */
#define GN_DUPLICATE_TOL 1e-9 /* tolerances.DUPLICATE_TOL */
#define GN_CONDITIONED 1e-5  /* _general_readings.py's _CONDITIONED */
/* a row's singular-value bound below this: the pose is at a singular configuration, where the
 * solutions may form a continuum and the numpy code decides which of its points are rows */
#define GN_SINGULAR_SV 1e-5
#define GN_Q_COND 1e-6    /* |R_ii| of Q's QR below this relative to the largest: not certain */
#define GN_HIGH_TOL 1e-9  /* harmonics 9..12 relative to the largest: a sampling check */
#define GN_LEAD_TOL 1e-13 /* the leading harmonic relative to the largest: below, not certain */
#define GN_REAL_TOL 2e-6  /* |Im θ| of a real root (|Im x|/(1 + |x|²) ≤ 1e-6, as _IMAG_TOL) */
#define GN_NEAR_REAL 2e-3 /* |Im θ| of a pair that may be two close real roots (_NEAR_REAL) */
#define GN_CLUSTER 1e-7   /* [rad] real roots this close: not certain (_CLUSTER_TOL) */
#define GN_GROUP 1e-2     /* [rad] roots whose real parts are this close are found together */
#define GN_MONOMIAL_TOL 1e-10 /* _resultant._MONOMIAL_TOL */

/* why a reading is not certain (gn_solve returns the negative) */
enum { GN_Q_RANK = 1, GN_HARMONICS, GN_ROOTS, GN_NEAR, GN_CLOSE, GN_VECTOR, GN_POLISH,
       GN_DUPLICATE, GN_SINGULAR, GN_NOT_RIGID };

/* the shifts of θ2, θ3, θ4 (_resultant.SHIFT) */
static const double GN_SHIFT[3] = {0.6180339887, 0.4142135624, 0.7320508076};
/* cos and sin of the sample angles 2πk/GN_SAMPLES (k = 0..24), to the last bit */
static const double GN_COS[GN_SAMPLES] = {1.0, 0.9685831611286311, 0.8763066800438636, 0.7289686274214116, 0.5358267949789965, 0.30901699437494745, 0.06279051952931353, -0.1873813145857246, -0.4257792915650727, -0.6374239897486897, -0.8090169943749473, -0.9297764858882513, -0.9921147013144778, -0.9921147013144779, -0.9297764858882515, -0.8090169943749478, -0.6374239897486895, -0.42577929156507216, -0.18738131458572463, 0.06279051952931283, 0.30901699437494723, 0.5358267949789968, 0.7289686274214112, 0.8763066800438631, 0.968583161128631};
static const double GN_SIN[GN_SAMPLES] = {0.0, 0.2486898871648548, 0.4817536741017153, 0.6845471059286886, 0.8443279255020151, 0.9510565162951535, 0.9980267284282716, 0.9822872507286887, 0.9048270524660195, 0.7705132427757893, 0.5877852522924732, 0.36812455268467814, 0.12533323356430454, -0.12533323356430429, -0.3681245526846779, -0.5877852522924727, -0.7705132427757894, -0.9048270524660198, -0.9822872507286887, -0.9980267284282716, -0.9510565162951536, -0.844327925502015, -0.684547105928689, -0.4817536741017161, -0.24868988716485535};

typedef struct {
    double re, im;
} gn_cplx;

static inline gn_cplx gn_c(double re, double im) {
    gn_cplx z = {re, im};
    return z;
}
static inline gn_cplx gn_add(gn_cplx a, gn_cplx b) { return gn_c(a.re + b.re, a.im + b.im); }
static inline gn_cplx gn_sub(gn_cplx a, gn_cplx b) { return gn_c(a.re - b.re, a.im - b.im); }
static inline gn_cplx gn_mul(gn_cplx a, gn_cplx b) {
    return gn_c(a.re * b.re - a.im * b.im, a.re * b.im + a.im * b.re);
}
static inline gn_cplx gn_div(gn_cplx a, gn_cplx b) { /* Smith's: no overflow of |b|² */
    if (fabs(b.re) >= fabs(b.im)) {
        if (b.re == 0.0)
            return gn_c(NAN, NAN);
        double r = b.im / b.re, d = b.re + b.im * r;
        return gn_c((a.re + a.im * r) / d, (a.im - a.re * r) / d);
    }
    double r = b.re / b.im, d = b.re * r + b.im;
    return gn_c((a.re * r + a.im) / d, (a.im * r - a.re) / d);
}
static inline double gn_abs(gn_cplx a) { return sqrt(a.re * a.re + a.im * a.im); }

/* ------------------------------------------------------------------ 4 × 4 rigid transforms */
static void gn_mul4(const double *A, const double *B, double *out) {
    double r[16];
    for (int i = 0; i < 4; i++)
        for (int j = 0; j < 4; j++)
            r[4 * i + j] = A[4 * i] * B[j] + A[4 * i + 1] * B[4 + j] + A[4 * i + 2] * B[8 + j] +
                           A[4 * i + 3] * B[12 + j];
    memcpy(out, r, sizeof r);
}

static void gn_inv4(const double *A, double *out) { /* exactly a rigid transform */
    double r[16] = {0};
    for (int i = 0; i < 3; i++) {
        for (int j = 0; j < 3; j++)
            r[4 * i + j] = A[4 * j + i];
        r[4 * i + 3] = -(A[i] * A[3] + A[4 + i] * A[7] + A[8 + i] * A[11]);
    }
    r[15] = 1.0;
    memcpy(out, r, sizeof r);
}

/* R·v + t (point) or R·v (direction) of a 4 × 4 transform */
static inline void gn_apply(const double *A, const double v[3], bool point, double out[3]) {
    double r[3];
    for (int i = 0; i < 3; i++)
        r[i] = A[4 * i] * v[0] + A[4 * i + 1] * v[1] + A[4 * i + 2] * v[2] +
               (point ? A[4 * i + 3] : 0.0);
    memcpy(out, r, sizeof r);
}

/* v turned about z by the angle of (c, s) */
static inline void gn_turn(double c, double s, const double v[3], double out[3]) {
    double x = c * v[0] - s * v[1], y = s * v[0] + c * v[1];
    out[0] = x, out[1] = y, out[2] = v[2];
}

/* ------------------------------------------------------------------ small dense algebra */
/* LU with partial pivoting of the n × n row-major A (in place); perm, and the determinant */
static inline double gn_lu(double *A, int n, int *perm) {
    double det = 1.0;
    for (int i = 0; i < n; i++)
        perm[i] = i;
    for (int k = 0; k < n; k++) {
        int p = k;
        double best = fabs(A[k * n + k]);
        for (int i = k + 1; i < n; i++)
            if (fabs(A[i * n + k]) > best)
                best = fabs(A[i * n + k]), p = i;
        if (p != k) {
            for (int j = 0; j < n; j++) {
                double t = A[k * n + j];
                A[k * n + j] = A[p * n + j], A[p * n + j] = t;
            }
            int t = perm[k];
            perm[k] = perm[p], perm[p] = t;
            det = -det;
        }
        double piv = A[k * n + k];
        det *= piv;
        if (piv == 0.0)
            continue;
        double inv = 1.0 / piv;
        for (int i = k + 1; i < n; i++) {
            if (A[i * n + k] == 0.0)
                continue; /* nothing to take off (M's second block of rows, in its first
                           * three columns): the same factors, a third fewer operations */
            double f = A[i * n + k] * inv;
            A[i * n + k] = f;
            for (int j = k + 1; j < n; j++)
                A[i * n + j] -= f * A[k * n + j];
        }
    }
    return det;
}

/* x = A⁻¹·b from gn_lu's factors; a zero pivot is taken as `tiny` (inverse iteration) */
static inline void gn_lu_solve(const double *LU, int n, const int *perm, const double *b, double *x,
                        double tiny) {
    double y[12];
    for (int i = 0; i < n; i++) {
        double s = b[perm[i]];
        for (int j = 0; j < i; j++)
            s -= LU[i * n + j] * y[j];
        y[i] = s;
    }
    for (int i = n - 1; i >= 0; i--) {
        double s = y[i];
        for (int j = i + 1; j < n; j++)
            s -= LU[i * n + j] * x[j];
        double piv = LU[i * n + i];
        x[i] = s / (piv != 0.0 ? piv : tiny);
    }
}

/* ------------------------------------------------------------------ the equations */
/* the 14 Raghavan–Roth quantities of a point p and a direction u */
static void gn_quantities(const double p[3], const double u[3], double f[14]) {
    double pp = p[0] * p[0] + p[1] * p[1] + p[2] * p[2];
    double pl = p[0] * u[0] + p[1] * u[1] + p[2] * u[2];
    f[0] = p[0], f[1] = p[1], f[2] = p[2], f[3] = u[0], f[4] = u[1], f[5] = u[2];
    f[6] = pp, f[7] = pl;
    f[8] = p[1] * u[2] - p[2] * u[1];
    f[9] = p[2] * u[0] - p[0] * u[2];
    f[10] = p[0] * u[1] - p[1] * u[0];
    for (int i = 0; i < 3; i++)
        f[11 + i] = pp * u[i] - 2.0 * pl * p[i];
}

/* the grid angles 0, 2π/3, 4π/3 and the map from samples there to (1, cos, sin) coefficients */
static const double GN_GC[3] = {1.0, -0.5, -0.5};
static const double GN_GS[3] = {0.0, 0.86602540378443864676, -0.86602540378443864676};
static const double GN_VINV[3][3] = {{1.0 / 3.0, 1.0 / 3.0, 1.0 / 3.0},
                                     {2.0 / 3.0, -1.0 / 3.0, -1.0 / 3.0},
                                     {0.0, 0.57735026918962576451, -0.57735026918962576451}};

typedef struct {
    double P[14][9][3]; /* row, product of θ3/θ4 sinusoids (θ3 major), sinusoid of θ2 */
    double Q[14][8];
    double H[8][14];    /* Q's Householder vectors (each applied as I − v·vᵀ, |v|² = 2) */
    double R[8][8];
    double S[6][9][3];  /* the null space's combinations, in the shifted angles and monomials */
} gn_eqs;

/* P and Q of the loop K (6 row-major 4 × 4 transforms), as _resultant.equations */
static void gn_equations(const double K[6][16], gn_eqs *E) {
    double F[3][3][3][14], G[3][3][14];
    double p4[3] = {K[4][3], K[4][7], K[4][11]}, u4[3] = {K[4][2], K[4][6], K[4][10]};
    for (int k = 0; k < 3; k++) {
        double p[3], u[3];
        gn_turn(GN_GC[k], GN_GS[k], p4, p), gn_turn(GN_GC[k], GN_GS[k], u4, u);
        gn_apply(K[3], p, true, p), gn_apply(K[3], u, false, u);
        for (int j = 0; j < 3; j++) {
            double p3[3], u3[3];
            gn_turn(GN_GC[j], GN_GS[j], p, p3), gn_turn(GN_GC[j], GN_GS[j], u, u3);
            gn_apply(K[2], p3, true, p3), gn_apply(K[2], u3, false, u3);
            for (int i = 0; i < 3; i++) {
                double p2[3], u2[3];
                gn_turn(GN_GC[i], GN_GS[i], p3, p2), gn_turn(GN_GC[i], GN_GS[i], u3, u2);
                gn_quantities(p2, u2, F[i][j][k]);
            }
        }
    }
    double K5i[16], K0i[16], K1i[16];
    gn_inv4(K[5], K5i), gn_inv4(K[0], K0i), gn_inv4(K[1], K1i);
    double p5[3] = {K5i[3], K5i[7], K5i[11]}, u5[3] = {K5i[2], K5i[6], K5i[10]};
    for (int i = 0; i < 3; i++) { /* θ0, turned by Rz(−g) */
        double p[3], u[3];
        gn_turn(GN_GC[i], -GN_GS[i], p5, p), gn_turn(GN_GC[i], -GN_GS[i], u5, u);
        gn_apply(K0i, p, true, p), gn_apply(K0i, u, false, u);
        for (int j = 0; j < 3; j++) { /* θ1 */
            double p1[3], u1[3];
            gn_turn(GN_GC[j], -GN_GS[j], p, p1), gn_turn(GN_GC[j], -GN_GS[j], u, u1);
            gn_apply(K1i, p1, true, p1), gn_apply(K1i, u1, false, u1);
            gn_quantities(p1, u1, G[j][i]);
        }
    }
    for (int f = 0; f < 14; f++) {
        double right[9];
        for (int a = 0; a < 3; a++)
            for (int b = 0; b < 3; b++) {
                double s = 0.0;
                for (int i = 0; i < 3; i++)
                    for (int j = 0; j < 3; j++)
                        s += GN_VINV[a][i] * GN_VINV[b][j] * G[j][i][f];
                right[3 * a + b] = s;
            }
        /* the samples' coefficients, one angle at a time (the map is a product of three) */
        double T1[3][3][3], T2[3][3][3];
        for (int a = 0; a < 3; a++)
            for (int j = 0; j < 3; j++)
                for (int k = 0; k < 3; k++)
                    T1[a][j][k] = GN_VINV[a][0] * F[0][j][k][f] + GN_VINV[a][1] * F[1][j][k][f] +
                                  GN_VINV[a][2] * F[2][j][k][f];
        for (int a = 0; a < 3; a++)
            for (int b = 0; b < 3; b++)
                for (int k = 0; k < 3; k++)
                    T2[a][b][k] = GN_VINV[b][0] * T1[a][0][k] + GN_VINV[b][1] * T1[a][1][k] +
                                  GN_VINV[b][2] * T1[a][2][k];
        double norm = 0.0;
        for (int b = 0; b < 3; b++)
            for (int c = 0; c < 3; c++)
                for (int a = 0; a < 3; a++) {
                    double s = GN_VINV[c][0] * T2[a][b][0] + GN_VINV[c][1] * T2[a][b][1] +
                               GN_VINV[c][2] * T2[a][b][2];
                    if (b == 0 && c == 0 && a == 0)
                        s -= right[0];
                    E->P[f][3 * b + c][a] = s;
                    norm += s * s;
                }
        for (int m = 0; m < 8; m++)
            E->Q[f][m] = right[m + 1], norm += right[m + 1] * right[m + 1];
        norm = norm == 0.0 ? 1.0 : sqrt(norm);
        for (int m = 0; m < 9; m++)
            for (int a = 0; a < 3; a++)
                E->P[f][m][a] /= norm;
        for (int m = 0; m < 8; m++)
            E->Q[f][m] /= norm;
    }
}

/* Hᵀ·v (reflectors 0..7 in turn) or H·v (7..0) of Q's QR, in place on v (14,) */
static void gn_reflect(const gn_eqs *E, double v[14], bool transpose) {
    for (int s = 0; s < 8; s++) {
        int r = transpose ? s : 7 - s;
        double d = 0.0;
        for (int i = r; i < 14; i++)
            d += E->H[r][i] * v[i];
        for (int i = r; i < 14; i++)
            v[i] -= d * E->H[r][i];
    }
}

/* Q's Householder QR; false when its R's diagonal says it is not of full, well-conditioned
 * rank */
static bool gn_qr(gn_eqs *E) {
    double A[14][8];
    memcpy(A, E->Q, sizeof A);
    memset(E->H, 0, sizeof E->H);
    double dmax = 0.0, dmin = INFINITY;
    for (int k = 0; k < 8; k++) {
        double norm = 0.0;
        for (int i = k; i < 14; i++)
            norm += A[i][k] * A[i][k];
        norm = sqrt(norm);
        double alpha = A[k][k] > 0 ? -norm : norm;
        double v[14] = {0}, vv = 0.0;
        for (int i = k; i < 14; i++)
            v[i] = A[i][k];
        v[k] -= alpha;
        for (int i = k; i < 14; i++)
            vv += v[i] * v[i];
        if (vv > 0.0) {
            double scale = sqrt(2.0 / vv);
            for (int i = k; i < 14; i++)
                E->H[k][i] = v[i] * scale;
            for (int j = k; j < 8; j++) {
                double d = 0.0;
                for (int i = k; i < 14; i++)
                    d += E->H[k][i] * A[i][j];
                for (int i = k; i < 14; i++)
                    A[i][j] -= d * E->H[k][i];
            }
        }
        dmax = fmax(dmax, fabs(A[k][k]));
        dmin = fmin(dmin, fabs(A[k][k]));
    }
    for (int i = 0; i < 8; i++)
        for (int j = 0; j < 8; j++)
            E->R[i][j] = j >= i ? A[i][j] : 0.0;
    return dmax > 0.0 && dmin > GN_Q_COND * dmax;
}

/* (1, cos θ, sin θ) = B·(1, cos θ', sin θ') for θ = θ' + phi */
static void gn_turn_basis(double phi, double B[3][3]) {
    double c = cos(phi), s = sin(phi);
    double b[3][3] = {{1.0, 0.0, 0.0}, {0.0, c, -s}, {0.0, s, c}};
    memcpy(B, b, sizeof b);
}

/* the six equations free of θ0, θ1 (Q's left null space applied to P), with θ3, θ4 in the
 * half-angle monomials of their shifted angles and θ2 in its shifted sinusoids */
static void gn_combine(gn_eqs *E) {
    static const double HALF[3][3] = {{1.0, 0.0, 1.0}, {1.0, 0.0, -1.0}, {0.0, 2.0, 0.0}};
    double B2[3][3], B3[3][3], B4[3][3], H3[3][3], H4[3][3];
    gn_turn_basis(GN_SHIFT[0], B2), gn_turn_basis(GN_SHIFT[1], B3), gn_turn_basis(GN_SHIFT[2], B4);
    for (int i = 0; i < 3; i++) /* each angle's sinusoids, shifted, in half-angle powers */
        for (int j = 0; j < 3; j++) {
            H3[i][j] = H4[i][j] = 0.0;
            for (int k = 0; k < 3; k++)
                H3[i][j] += B3[i][k] * HALF[k][j], H4[i][j] += B4[i][k] * HALF[k][j];
        }
    for (int n = 0; n < 6; n++) {
        double N[14] = {0};
        N[8 + n] = 1.0;
        gn_reflect(E, N, false); /* column 8 + n of H: orthogonal to Q's columns */
        double S[9][3];
        for (int m = 0; m < 9; m++)
            for (int c = 0; c < 3; c++) {
                double s = 0.0;
                for (int f = 0; f < 14; f++)
                    s += N[f] * E->P[f][m][c];
                S[m][c] = s;
            }
        for (int k = 0; k < 9; k++)
            for (int d = 0; d < 3; d++) {
                double s = 0.0;
                for (int m = 0; m < 9; m++) {
                    double split = H3[m / 3][k / 3] * H4[m % 3][k % 3];
                    if (split == 0.0)
                        continue;
                    for (int c = 0; c < 3; c++)
                        s += S[m][c] * split * B2[c][d];
                }
                E->S[n][k][d] = s;
            }
    }
}

/* M(θ') = S0 + cos θ'·S1 + sin θ'·S2, the 12 × 12 matrix (rows: the equations, then the same
 * times x3) */
static void gn_matrix_at(const gn_eqs *E, double c, double s, double M[144]) {
    memset(M, 0, 144 * sizeof(double));
    for (int n = 0; n < 6; n++)
        for (int k = 0; k < 9; k++) {
            double v = E->S[n][k][0] + c * E->S[n][k][1] + s * E->S[n][k][2];
            M[12 * n + k] = v;
            M[12 * (n + 6) + k + 3] = v;
        }
}

static void gn_matrix(const gn_eqs *E, double theta, double M[144]) {
    gn_matrix_at(E, cos(theta), sin(theta), M);
}

/* ------------------------------------------------------------------ roots in θ2 */
/* the determinant's harmonics: a[0..12] (cos), b[0..12] (sin), and *noise the largest of those
 * above degree 8 (zero but for rounding: the size of the harmonics' error); false when they do
 * not vanish or the leading one does */
static bool gn_harmonics(const gn_eqs *E, double a[13], double b[13], double *noise) {
    double det[GN_SAMPLES], M[144];
    int perm[12];
    for (int k = 0; k < GN_SAMPLES; k++) {
        gn_matrix_at(E, GN_COS[k], GN_SIN[k], M);
        det[k] = gn_lu(M, 12, perm);
    }
    const double *cs = GN_COS, *sn = GN_SIN;
    double big = 0.0, high = 0.0;
    for (int m = 0; m <= 12; m++) {
        double sa = 0.0, sb = 0.0;
        for (int k = 0; k < GN_SAMPLES; k++) {
            int t = (m * k) % GN_SAMPLES;
            sa += det[k] * cs[t], sb += det[k] * sn[t];
        }
        double w = (m == 0 ? 1.0 : 2.0) / GN_SAMPLES;
        a[m] = w * sa, b[m] = w * sb;
        double size = sqrt(a[m] * a[m] + b[m] * b[m]);
        if (m <= GN_DEGREE)
            big = fmax(big, size);
        else
            high = fmax(high, size);
    }
    *noise = high;
    return big > 0.0 && isfinite(big) && high <= GN_HIGH_TOL * big &&
           sqrt(a[GN_DEGREE] * a[GN_DEGREE] + b[GN_DEGREE] * b[GN_DEGREE]) > GN_LEAD_TOL * big;
}

/* the determinant and its derivative at θ (a real angle) */
static void gn_trig(const double a[13], const double b[13], double theta, double *f, double *df) {
    double value = a[0], slope = 0.0, ct = cos(theta), st = sin(theta), c = ct, s = st;
    for (int m = 1; m <= GN_DEGREE; m++) { /* c, s: cos mθ, sin mθ, by angle addition */
        value += a[m] * c + b[m] * s;
        slope += m * (b[m] * c - a[m] * s);
        double next = c * ct - s * st;
        s = s * ct + c * st, c = next;
    }
    *f = value, *df = slope;
}

/* one Aberth–Ehrlich correction of root i of the 16 z (P(z_i) = p, P'(z_i) = dp, `bound` the
 * value's scale, Σ|c_k|·|z_i|^k): false when it is not finite */
static inline bool gn_aberth_step(gn_cplx z[2 * GN_DEGREE], int moving[2 * GN_DEGREE], int i,
                                  gn_cplx p, gn_cplx dp, double bound) {
    enum { N = 2 * GN_DEGREE };
    /* its value is rounding: three more corrections (each may still gain digits where roots
     * crowd, the value being rounding over a wider disc there), then done */
    if (moving[i] < 0 && gn_abs(p) <= 8.0 * N * 2.220446049250313e-16 * bound)
        moving[i] = 3;
    gn_cplx ratio = gn_div(p, dp);
    double sr = 0.0, si = 0.0; /* Σ 1/(z_i − z_j) = Σ conj(d)/|d|² */
    for (int j = 0; j < N; j++)
        if (j != i) {
            double dr = z[i].re - z[j].re, di = z[i].im - z[j].im;
            double inv = 1.0 / (dr * dr + di * di);
            sr += dr * inv, si -= di * inv;
        }
    gn_cplx sum = gn_c(sr, si);
    gn_cplx w = gn_div(ratio, gn_sub(gn_c(1.0, 0.0), gn_mul(ratio, sum)));
    if (!(isfinite(w.re) && isfinite(w.im)))
        return false;
    z[i] = gn_sub(z[i], w);
    if (moving[i] > 0)
        moving[i]--;
    if (gn_abs(w) <= 4.0 * 2.220446049250313e-16 * gn_abs(z[i]))
        moving[i] = 0; /* converged to rounding */
    return true;
}

/* the 16 roots z of z^8·p(θ), z = e^{iθ}, by the Aberth–Ehrlich iteration started on the
 * circles of the coefficients' Newton polygon (the roots' moduli span decades when the
 * harmonics fall off fast), each with radius[i], how far (in θ) the root of the exact
 * harmonics may be from it; a root is done when its correction is rounding, or three sweeps
 * after its polynomial's value is. False when one is not done after 100 sweeps. */
static bool gn_roots(const double a[13], const double b[13], double noise,
                     gn_cplx z[2 * GN_DEGREE], double radius[2 * GN_DEGREE]) {
    enum { N = 2 * GN_DEGREE };
    gn_cplx c[N + 1]; /* coefficients of z^0..z^16 */
    double mag[N + 1];
    c[GN_DEGREE] = gn_c(a[0], 0.0);
    for (int m = 1; m <= GN_DEGREE; m++) {
        c[GN_DEGREE + m] = gn_c(0.5 * a[m], -0.5 * b[m]);
        c[GN_DEGREE - m] = gn_c(0.5 * a[m], 0.5 * b[m]);
    }
    for (int k = 0; k <= N; k++)
        mag[k] = gn_abs(c[k]);
    /* the upper convex hull of (k, log|c_k|) from k = 0 to N: each edge's slope gives the
     * modulus of as many roots as it is long */
    int hull[N + 1], h = 0;
    for (int k = 0; k <= N; k++) {
        if (mag[k] == 0.0)
            continue;
        double y = log(mag[k]);
        while (h >= 2) {
            int i = hull[h - 2], j = hull[h - 1];
            double yi = log(mag[i]), yj = log(mag[j]);
            if ((yj - yi) * (k - i) <= (y - yi) * (j - i))
                h--; /* j lies on or below the chord from i to k */
            else
                break;
        }
        hull[h++] = k;
    }
    if (h < 2 || hull[0] != 0 || hull[h - 1] != N)
        return false; /* a vanishing end coefficient: a root at 0 or ∞ */
    int filled = 0;
    for (int e = 0; e + 1 < h; e++) {
        int i = hull[e], j = hull[e + 1];
        double radius = exp((log(mag[i]) - log(mag[j])) / (j - i));
        for (int m = 0; m < j - i; m++) {
            double t = 2.0 * M_PI * m / (j - i) + 2.0 * M_PI * e / N + 0.4;
            z[filled++] = gn_c(radius * cos(t), radius * sin(t));
        }
    }
    int moving[N]; /* sweeps left once its value is rounding (< 0: still converging) */
    for (int i = 0; i < N; i++)
        moving[i] = -1;
    for (int iter = 0; iter < 100; iter++) {
        int active[N], na = 0;
        for (int i = 0; i < N; i++)
            if (moving[i] != 0)
                active[na++] = i;
        if (na == 0)
            break;
        /* two roots at a time: their values are independent of each other (each at its own
         * point), so they are evaluated side by side; the corrections then run one after the
         * other, as a sweep does (the second's sum sees the first's new point) */
        for (int u = 0; u < na; u += 2) {
            int i1 = active[u], i2 = u + 1 < na ? active[u + 1] : active[u];
            gn_cplx z1 = z[i1], z2 = z[i2];
            gn_cplx p1 = c[N], dp1 = gn_c(0.0, 0.0), p2 = c[N], dp2 = gn_c(0.0, 0.0);
            double b1 = mag[N], b2 = mag[N], r1 = gn_abs(z1), r2 = gn_abs(z2);
            for (int k = N - 1; k >= 0; k--) {
                dp1 = gn_add(gn_mul(dp1, z1), p1), p1 = gn_add(gn_mul(p1, z1), c[k]);
                dp2 = gn_add(gn_mul(dp2, z2), p2), p2 = gn_add(gn_mul(p2, z2), c[k]);
                b1 = b1 * r1 + mag[k], b2 = b2 * r2 + mag[k];
            }
            if (!gn_aberth_step(z, moving, i1, p1, dp1, b1))
                return false;
            if (i2 != i1 && !gn_aberth_step(z, moving, i2, p2, dp2, b2))
                return false;
        }
    }
    for (int i = 0; i < N; i++)
        if (moving[i] != 0)
            return false;
    /* each root's inclusion radius, in θ: a disc of N·|P/P'| about it holds a root of P
     * (degree N), P's value counted with what the coefficients' error (noise, each) adds */
    for (int i = 0; i < N; i++) {
        gn_cplx p = c[N], dp = gn_c(0.0, 0.0);
        double r = gn_abs(z[i]), powers = 1.0;
        for (int k = N - 1; k >= 0; k--) {
            dp = gn_add(gn_mul(dp, z[i]), p), p = gn_add(gn_mul(p, z[i]), c[k]);
            powers = powers * r + 1.0;
        }
        double slope = gn_abs(dp);
        radius[i] = slope > 0.0 ? N * (gn_abs(p) + noise * powers) / (slope * r) : INFINITY;
    }
    return true;
}

/* P'/P at z of P(z) = z^8·det M(θ), z = e^{iθ} (complex θ), from det M itself: a complex LU of
 * M and tr(M⁻¹·dM/dθ), so that P'/P = (8 − i·tr(M⁻¹·dM/dθ))/z; false where M is singular to
 * rounding (z is a root) */
static bool gn_log_slope(const gn_eqs *E, gn_cplx z, gn_cplx *out) {
    gn_cplx zi = gn_div(gn_c(1.0, 0.0), z);
    gn_cplx c = gn_c(0.5 * (z.re + zi.re), 0.5 * (z.im + zi.im));   /* cos θ */
    gn_cplx s = gn_c(0.5 * (z.im - zi.im), -0.5 * (z.re - zi.re));  /* sin θ = (z − 1/z)/2i */
    gn_cplx A[144], D[144];
    for (int i = 0; i < 144; i++)
        A[i] = D[i] = gn_c(0.0, 0.0);
    for (int n = 0; n < 6; n++)
        for (int k = 0; k < 9; k++) {
            const double *S = E->S[n][k];
            gn_cplx v = gn_c(S[0] + c.re * S[1] + s.re * S[2], c.im * S[1] + s.im * S[2]);
            gn_cplx d = gn_c(-s.re * S[1] + c.re * S[2], -s.im * S[1] + c.im * S[2]);
            A[12 * n + k] = A[12 * (n + 6) + k + 3] = v;
            D[12 * n + k] = D[12 * (n + 6) + k + 3] = d;
        }
    for (int k = 0; k < 12; k++) { /* LU of A with partial pivoting, the rows of D along */
        int p = k;
        double best = gn_abs(A[12 * k + k]);
        for (int i = k + 1; i < 12; i++)
            if (gn_abs(A[12 * i + k]) > best)
                best = gn_abs(A[12 * i + k]), p = i;
        if (!(best > 0.0) || !isfinite(best))
            return false;
        if (p != k)
            for (int j = 0; j < 12; j++) {
                gn_cplx t = A[12 * k + j];
                A[12 * k + j] = A[12 * p + j], A[12 * p + j] = t;
                t = D[12 * k + j], D[12 * k + j] = D[12 * p + j], D[12 * p + j] = t;
            }
        gn_cplx pivot = gn_div(gn_c(1.0, 0.0), A[12 * k + k]);
        A[12 * k + k] = pivot; /* its reciprocal, for the solves below */
        for (int i = k + 1; i < 12; i++) {
            if (A[12 * i + k].re == 0.0 && A[12 * i + k].im == 0.0)
                continue; /* nothing to take off (as in gn_lu) */
            gn_cplx f = gn_mul(A[12 * i + k], pivot);
            for (int j = k + 1; j < 12; j++)
                A[12 * i + j] = gn_sub(A[12 * i + j], gn_mul(f, A[12 * k + j]));
            for (int j = 0; j < 12; j++)
                D[12 * i + j] = gn_sub(D[12 * i + j], gn_mul(f, D[12 * k + j]));
        }
    }
    gn_cplx trace = gn_c(0.0, 0.0);
    for (int col = 0; col < 12; col++) { /* U·x = (L⁻¹·P·D)[:, col]; x[col] is on the diagonal */
        gn_cplx x[12];
        for (int i = 11; i >= col; i--) {
            gn_cplx v = D[12 * i + col];
            for (int j = i + 1; j < 12; j++)
                v = gn_sub(v, gn_mul(A[12 * i + j], x[j]));
            x[i] = gn_mul(v, A[12 * i + i]); /* the pivot's reciprocal */
        }
        trace = gn_add(trace, x[col]);
    }
    if (!(isfinite(trace.re) && isfinite(trace.im)))
        return false;
    *out = gn_div(gn_c(GN_DEGREE + trace.im, -trace.re), z); /* (8 − i·tr)/z */
    return true;
}

/* The roots z near the unit circle (all that may be real), found again by Aberth–Ehrlich steps
 * on det M itself (gn_log_slope), the roots far from it held, and their inclusion radii
 * N·|P/P'| from it: for the poses whose roots crowd on an arc, where the harmonics' error
 * moves them by far more than rounding (gn_real_roots cannot tell them apart from the
 * harmonics alone), to what det M by LU resolves, as the numpy code's QZ does. */
static void gn_refine(const gn_eqs *E, gn_cplx z[2 * GN_DEGREE], double radius[2 * GN_DEGREE]) {
    enum { N = 2 * GN_DEGREE, ITERATIONS = 16 };
    bool wanted[N], todo[N];
    double disc[N]; /* N·|P/P'| where P'/P was last taken, plus the step made from there */
    int left = 0;
    for (int i = 0; i < N; i++) {
        double t = fabs(log(gn_abs(z[i])));
        wanted[i] = todo[i] = t - radius[i] <= GN_NEAR_REAL && t < 0.5;
        left += todo[i];
        disc[i] = INFINITY;
    }
    for (int it = 0; it < ITERATIONS && left > 0; it++)
        for (int i = 0; i < N; i++) {
            if (!todo[i])
                continue;
            gn_cplx g;
            if (!gn_log_slope(E, z[i], &g)) { /* a root to rounding */
                todo[i] = false, left--;
                disc[i] = 0.0;
                continue;
            }
            gn_cplx sum = gn_c(0.0, 0.0);
            for (int j = 0; j < N; j++)
                if (j != i)
                    sum = gn_add(sum, gn_div(gn_c(1.0, 0.0), gn_sub(z[i], z[j])));
            gn_cplx w = gn_div(gn_c(1.0, 0.0), gn_sub(g, sum));
            /* a disc of N·|P/P'| about the point P'/P was taken at holds a root; about the
             * point stepped to, one wider by the step */
            disc[i] = N / gn_abs(g) + gn_abs(w);
            z[i] = gn_sub(z[i], w);
            if (gn_abs(w) <= 1e-13 * gn_abs(z[i]))
                todo[i] = false, left--;
        }
    for (int i = 0; i < N; i++) {
        if (!wanted[i])
            continue;
        gn_cplx g; /* a root still moving: its disc where it stopped */
        if (todo[i])
            disc[i] = gn_log_slope(E, z[i], &g) ? N / gn_abs(g) : 0.0;
        radius[i] = fmax(disc[i] / gn_abs(z[i]), 1e-13); /* in θ */
    }
}

/* ------------------------------------------------------------------ the chain */
/* the tip pose and the geometric Jacobian (rows: linear, angular; base frame) of the chain
 * C0..C6 at q, as _loop.Chain.jacobians */
static void gn_jacobian(const double C[7][16], const double q[6], double Tip[16],
                        double J[6][6]) {
    double T[16];
    memcpy(T, C[0], sizeof T);
    double origin[6][3], axis[6][3];
    for (int j = 0; j < 6; j++) {
        for (int i = 0; i < 3; i++)
            origin[j][i] = T[4 * i + 3], axis[j][i] = T[4 * i + 2];
        double c = cos(q[j]), s = sin(q[j]);
        for (int i = 0; i < 3; i++) {
            double x = T[4 * i], y = T[4 * i + 1];
            T[4 * i] = x * c + y * s, T[4 * i + 1] = -x * s + y * c;
        }
        gn_mul4(T, C[j + 1], T);
    }
    memcpy(Tip, T, sizeof T);
    for (int j = 0; j < 6; j++) {
        double r[3] = {T[3] - origin[j][0], T[7] - origin[j][1], T[11] - origin[j][2]};
        const double *z = axis[j];
        J[0][j] = z[1] * r[2] - z[2] * r[1];
        J[1][j] = z[2] * r[0] - z[0] * r[2];
        J[2][j] = z[0] * r[1] - z[1] * r[0];
        J[3][j] = z[0], J[4][j] = z[1], J[5][j] = z[2];
    }
}

/* the 6-vector from the pose T to the target, as _loop.pose_errors */
static void gn_pose_error(const double T[16], const double X[16], double e[6]) {
    for (int i = 0; i < 3; i++)
        e[i] = X[4 * i + 3] - T[4 * i + 3];
    /* rows a_i of T's rotation, b_i of the target's */
#define ROW_DOT(A, i, B, j) (A[4 * (i)] * B[4 * (j)] + A[4 * (i) + 1] * B[4 * (j) + 1] + \
                             A[4 * (i) + 2] * B[4 * (j) + 2])
    e[3] = 0.5 * (ROW_DOT(T, 1, X, 2) - ROW_DOT(T, 2, X, 1));
    e[4] = 0.5 * (ROW_DOT(T, 2, X, 0) - ROW_DOT(T, 0, X, 2));
    e[5] = 0.5 * (ROW_DOT(T, 0, X, 1) - ROW_DOT(T, 1, X, 0));
#undef ROW_DOT
}

/* the monomial vector's θ3, θ4 (shifted) as _resultant._monomial_angles, and whether it is
 * clean (_is_monomial) */
static bool gn_monomial(const double w[12], double *t3, double *t4) {
    double W[4][3];
    memcpy(W, w, sizeof W);
    int i3 = 0, j3 = 0, i4 = 0, j4 = 0;
    double best = -1.0;
    for (int i = 0; i < 3; i++)
        for (int j = 0; j < 3; j++) {
            double v = W[i][j] * W[i][j] + W[i + 1][j] * W[i + 1][j];
            if (v > best)
                best = v, i3 = i, j3 = j;
        }
    best = -1.0;
    for (int i = 0; i < 4; i++)
        for (int j = 0; j < 2; j++) {
            double v = W[i][j] * W[i][j] + W[i][j + 1] * W[i][j + 1];
            if (v > best)
                best = v, i4 = i, j4 = j;
        }
    double num3 = W[i3 + 1][j3], den3 = W[i3][j3], num4 = W[i4][j4 + 1], den4 = W[i4][j4];
    double r3 = fabs(num3) > fabs(den3) ? num3 : den3, r4 = fabs(num4) > fabs(den4) ? num4 : den4;
    double g3 = r3 < 0 ? -1.0 : 1.0, g4 = r4 < 0 ? -1.0 : 1.0;
    *t3 = 2.0 * atan2(num3 * g3, den3 * g3);
    *t4 = 2.0 * atan2(num4 * g4, den4 * g4);
    double s3 = sin(*t3 / 2), c3 = cos(*t3 / 2), s4 = sin(*t4 / 2), c4 = cos(*t4 / 2);
    double a[4] = {c3 * c3 * c3, s3 * c3 * c3, s3 * s3 * c3, s3 * s3 * s3};
    double b[3] = {c4 * c4, s4 * c4, s4 * s4};
    double vv = 0.0, ww = 0.0, vw = 0.0;
    for (int i = 0; i < 4; i++)
        for (int j = 0; j < 3; j++) {
            double v = a[i] * b[j];
            vv += v * v, ww += W[i][j] * W[i][j], vw += v * W[i][j];
        }
    return vv > 0.0 && ww > 0.0 && 1.0 - fabs(vw) / sqrt(vv * ww) <= GN_MONOMIAL_TOL;
}

/* The monomial vectors of two solutions that share θ2, from M's LU (`LU`, `perm`) and M itself
 * (`M0`, its largest entry `big`) there, as _resultant._split_cluster: M's null space, two
 * vectors N by inverse iteration, must be two-dimensional (both ‖M·n‖ ≤ 1e-9 of M); in it the
 * two monomial vectors are the eigenvectors of the 2 × 2 map X that multiplying by x3 is (N's
 * rows of x3^(i+1) = those of x3^i times X, in least squares). False where M's null space is
 * not two-dimensional or X's eigenvalues (the two x3) are not real and distinct. */
static bool gn_split(const double *LU, const int *perm, const double *M0, double big,
                     double vec[2][12]) {
    double V[2][12], W[12];
    for (int i = 0; i < 12; i++)
        V[0][i] = 1.0 + 0.1 * i, V[1][i] = (i % 2 ? -1.0 : 1.0) * (0.5 + 0.07 * i);
    for (int it = 0; it < 3; it++) /* inverse iteration of the pair, orthonormalised */
        for (int k = 0; k < 2; k++) {
            gn_lu_solve(LU, 12, perm, V[k], W, 1e-300 + 1e-16 * big);
            if (k == 1) {
                double d = 0.0;
                for (int i = 0; i < 12; i++)
                    d += W[i] * V[0][i];
                for (int i = 0; i < 12; i++)
                    W[i] -= d * V[0][i];
            }
            double norm = 0.0;
            for (int i = 0; i < 12; i++)
                norm += W[i] * W[i];
            norm = sqrt(norm);
            if (!(norm > 0.0 && isfinite(norm)))
                return false;
            for (int i = 0; i < 12; i++)
                V[k][i] = W[i] / norm;
        }
    double frob = 0.0;
    for (int i = 0; i < 144; i++)
        frob += M0[i] * M0[i];
    for (int k = 0; k < 2; k++) {
        double r = 0.0;
        for (int i = 0; i < 12; i++) {
            double s = 0.0;
            for (int j = 0; j < 12; j++)
                s += M0[12 * i + j] * V[k][j];
            r += s * s;
        }
        if (!(r <= 1e-18 * frob)) /* ‖M·n‖ ≤ 1e-9·‖M‖_F */
            return false;
    }
    double G[2][2] = {{0}}, H[2][2] = {{0}}; /* LᵀL and LᵀU, L and U N's rows 0..8 and 3..11 */
    for (int i = 0; i < 9; i++)
        for (int a = 0; a < 2; a++)
            for (int b = 0; b < 2; b++)
                G[a][b] += V[a][i] * V[b][i], H[a][b] += V[a][i] * V[b][i + 3];
    double det = G[0][0] * G[1][1] - G[0][1] * G[1][0];
    if (!(fabs(det) > 1e-12 * (G[0][0] * G[1][1])))
        return false;
    double X[2][2] = {{(G[1][1] * H[0][0] - G[0][1] * H[1][0]) / det,
                       (G[1][1] * H[0][1] - G[0][1] * H[1][1]) / det},
                      {(G[0][0] * H[1][0] - G[1][0] * H[0][0]) / det,
                       (G[0][0] * H[1][1] - G[1][0] * H[0][1]) / det}};
    double tr = X[0][0] + X[1][1], dt = X[0][0] * X[1][1] - X[0][1] * X[1][0];
    double disc = tr * tr - 4.0 * dt;
    if (!(disc > 0.0))
        return false;
    for (int m = 0; m < 2; m++) {
        double lambda = 0.5 * (tr + (m ? -1.0 : 1.0) * sqrt(disc)), e[2];
        double e0[2] = {X[0][1], lambda - X[0][0]}, e1[2] = {lambda - X[1][1], X[1][0]};
        if (hypot(e0[0], e0[1]) >= hypot(e1[0], e1[1]))
            e[0] = e0[0], e[1] = e0[1];
        else
            e[0] = e1[0], e[1] = e1[1];
        for (int i = 0; i < 12; i++) /* N·e: the coordinates e are of the rows x3^i */
            vec[m][i] = e[0] * V[0][i] + e[1] * V[1][i];
    }
    return true;
}

/* θ0..θ5 of the loop from θ2, θ3, θ4 (unshifted), as _resultant.back_substitute */
static void gn_back_substitute(const gn_eqs *E, const double K[6][16], const double t[3],
                               double theta[6]) {
    double b[3][3];
    for (int i = 0; i < 3; i++)
        b[i][0] = 1.0, b[i][1] = cos(t[i]), b[i][2] = sin(t[i]);
    double rhs[14];
    for (int f = 0; f < 14; f++) {
        double s = 0.0;
        for (int k = 0; k < 9; k++) {
            double m = b[1][k / 3] * b[2][k % 3];
            s += m * (E->P[f][k][0] * b[0][0] + E->P[f][k][1] * b[0][1] +
                      E->P[f][k][2] * b[0][2]);
        }
        rhs[f] = s;
    }
    gn_reflect(E, rhs, true); /* Hᵀ·rhs: R·ν = its first 8 entries */
    double nu[8];
    for (int i = 7; i >= 0; i--) {
        double s = rhs[i];
        for (int j = i + 1; j < 8; j++)
            s -= E->R[i][j] * nu[j];
        nu[i] = s / E->R[i][i];
    }
    theta[0] = atan2(nu[5], nu[2]);
    theta[1] = atan2(nu[1], nu[0]);
    theta[2] = t[0], theta[3] = t[1], theta[4] = t[2];
    double T[16] = {1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1};
    for (int place = 0; place < 5; place++) {
        double c = cos(theta[place]), s = sin(theta[place]);
        for (int i = 0; i < 3; i++) {
            double x = T[4 * i], y = T[4 * i + 1];
            T[4 * i] = x * c + y * s, T[4 * i + 1] = -x * s + y * c;
        }
        gn_mul4(T, K[place], T);
    }
    double R[3][3]; /* K5's rotation times T's */
    for (int i = 0; i < 3; i++)
        for (int j = 0; j < 3; j++)
            R[i][j] = K[5][4 * i] * T[j] + K[5][4 * i + 1] * T[4 + j] + K[5][4 * i + 2] * T[8 + j];
    theta[5] = atan2(R[0][1] - R[1][0], R[0][0] + R[1][1]);
}

/* one candidate polished (polish_many's steps for one row), J its Jacobian at the last q;
 * false when it is dropped, its step is not a plain solve, or it does not reach the target */
static bool gn_polish(const double C[7][16], double scale, const double X[16], double q[6],
                      double J[6][6]) {
    double done = 1e-14 * fmax(1.0, scale), Tip[16];
    for (int k = 0; k <= GN_STEPS; k++) {
        gn_jacobian(C, q, Tip, J);
        if (k == GN_STEPS)
            break;
        double e[6], err = 0.0;
        gn_pose_error(Tip, X, e);
        for (int i = 0; i < 6; i++)
            err = fmax(err, fabs(e[i]));
        if (k == 0 && !(err <= GN_GIVE_UP))
            return false;
        if (!(err > done))
            break;
        double A[36], step[6];
        int perm[6];
        memcpy(A, J, sizeof A);
        double det = gn_lu(A, 6, perm);
        if (!(det != 0.0 && isfinite(det)))
            return false;
        gn_lu_solve(A, 6, perm, e, step, 1.0);
        for (int i = 0; i < 6; i++)
            if (!(fabs(step[i]) < 1.0))
                return false;
        for (int i = 0; i < 6; i++)
            q[i] += step[i];
    }
    for (int i = 0; i < 16; i++)
        if (!(fabs(Tip[i] - X[i]) <= GN_POSITION_TOL))
            return false;
    return true;
}

/* a lower bound of the smallest singular value σ of the Jacobian J (overwritten; its linear
 * rows divided by scale): 1/‖J⁻¹‖_F, within a factor √6 of σ (‖J⁻¹‖₂ = 1/σ ≤ ‖J⁻¹‖_F ≤ √6/σ); 0 when J is
 * singular to rounding */
static double gn_sv_bound(double J[6][6], double scale) {
    int perm[6];
    double inv_scale = 1.0 / scale, inv[6];
    for (int j = 0; j < 6; j++)
        for (int i = 0; i < 3; i++)
            J[i][j] *= inv_scale;
    double det = gn_lu(&J[0][0], 6, perm);
    if (!(det != 0.0 && isfinite(det)))
        return 0.0;
    for (int i = 0; i < 6; i++)
        inv[i] = 1.0 / J[i][i];
    /* ‖J⁻¹‖_F = ‖U⁻¹·L⁻¹‖_F (the permutation moves columns only): column k of L⁻¹ is zero
     * above k and 1 at k */
    double frob = 0.0;
    for (int k = 0; k < 6; k++) {
        double y[6] = {0}, x[6];
        y[k] = 1.0;
        for (int i = k + 1; i < 6; i++) {
            double v = 0.0;
            for (int j = k; j < i; j++)
                v -= J[i][j] * y[j];
            y[i] = v;
        }
        for (int i = 5; i >= 0; i--) {
            double v = y[i];
            for (int j = i + 1; j < 6; j++)
                v -= J[i][j] * x[j];
            x[i] = v * inv[i];
            frob += x[i] * x[i];
        }
    }
    return isfinite(frob) && frob > 0.0 ? 1.0 / sqrt(frob) : 0.0;
}

/* det M(θ) by one LU (accurate near a root of M itself, unlike the harmonics, whose error is
 * relative to the determinant's largest value over all θ) */
static double gn_det(const gn_eqs *E, double theta) {
    double M[144];
    int perm[12];
    gn_matrix(E, theta, M);
    return gn_lu(M, 12, perm);
}

/* the root of det M in [lo, hi] (its values flo, fhi there of opposite signs), by regula falsi
 * with the Illinois halving, to 1e-13 (relative; the Gauss–Newton steps on the chain do the
 * rest) */
static double gn_bracketed(const gn_eqs *E, double lo, double hi, double flo, double fhi) {
    int side = 0;
    for (int it = 0; it < 100 && hi - lo > 1e-13 * (1.0 + fabs(lo)); it++) {
        double x = (lo * fhi - hi * flo) / (fhi - flo);
        if (!(x > lo && x < hi))
            x = 0.5 * (lo + hi);
        double fx = gn_det(E, x);
        if (fx == 0.0)
            return x;
        if ((fx < 0) == (flo < 0)) {
            lo = x, flo = fx;
            if (side == -1)
                fhi *= 0.5;
            side = -1;
        } else {
            hi = x, fhi = fx;
            if (side == 1)
                flo *= 0.5;
            side = 1;
        }
    }
    return 0.5 * (lo + hi);
}

/* a point of (lo, hi) where s·det M < 0, det M's sign at both ends being s: looked for at the
 * minimum of s·det M by Brent's method (golden sections and parabolic steps, to 1e-13
 * relative), which two close roots between the ends make negative; NAN if it is not */
static double gn_dip(const gn_eqs *E, double lo, double hi, double s) {
    const double golden = 0.38196601125010515; /* (3 - √5) / 2 */
    double a = lo, b = hi, x = a + golden * (b - a), w = x, v = x;
    double fx = s * gn_det(E, x), fw = fx, fv = fx, d = 0.0, e = 0.0;
    if (fx < 0.0)
        return x;
    for (int it = 0; it < 80; it++) {
        double m = 0.5 * (a + b), tol = 1e-13 * (1.0 + fabs(x)), tol2 = 2.0 * tol;
        if (fabs(x - m) <= tol2 - 0.5 * (b - a))
            break;
        bool parabolic = false;
        if (fabs(e) > tol) { /* the parabola through x, w, v */
            double r = (x - w) * (fx - fv), q = (x - v) * (fx - fw), p = (x - v) * q - (x - w) * r;
            q = 2.0 * (q - r);
            if (q > 0.0)
                p = -p;
            else
                q = -q;
            if (fabs(p) < fabs(0.5 * q * e) && p > q * (a - x) && p < q * (b - x)) {
                e = d, d = p / q;
                if (x + d - a < tol2 || b - (x + d) < tol2)
                    d = m >= x ? tol : -tol;
                parabolic = true;
            }
        }
        if (!parabolic)
            e = x >= m ? a - x : b - x, d = golden * e;
        double u = fabs(d) >= tol ? x + d : x + (d > 0.0 ? tol : -tol);
        double fu = s * gn_det(E, u);
        if (fu < 0.0)
            return u;
        if (fu <= fx) {
            if (u >= x)
                a = x;
            else
                b = x;
            v = w, fv = fw, w = x, fw = fx, x = u, fx = fu;
        } else {
            if (u < x)
                a = u;
            else
                b = u;
            if (fu <= fw || w == x)
                v = w, fv = fw, w = u, fw = fu;
            else if (fu <= fv || v == x || v == w)
                v = u, fv = fu;
        }
    }
    return NAN;
}

/* The real roots θ' of det M from the 16 roots z of its harmonics, or minus the reason they
 * are not certain. A root alone (no other within GN_GROUP of its real part) and real to
 * GN_REAL_TOL is polished by Newton steps on the harmonics (not when `refined`: gn_refine found
 * it on det M). Roots that crowd, or that lie near
 * the real axis but off it, are found again from the determinant itself: the harmonics' error
 * is relative to the determinant's largest value over all θ, and where several roots crowd on
 * an arc it moves them by far more than rounding (a close pair of real roots comes out as a
 * complex pair, a real root off the axis), while det M by LU is accurate to rounding near a
 * root of M. The sign of det M is read at four points around each such root (half steps of
 * its distance from the axis or its inclusion radius) and midway to the next, and every sign
 * change is a real root, refined. When they are fewer than the roots, each interval of one sign
 * that holds a root's real part is searched for a dip of det M through zero (two close real
 * roots no point separates: the harmonics' pair of complex roots), at its extremum (gn_dip).
 * The roots are certain when there are as many sign changes as roots in each crowd (a complex pair near the axis, as the numpy code's _NEAR_REAL test
 * says, has none: not certain). */
static int gn_real_roots(const gn_eqs *E, const double a[13], const double b[13],
                         const gn_cplx z[2 * GN_DEGREE], const double radius[2 * GN_DEGREE],
                         bool refined, double real[2 * GN_DEGREE], int mult[2 * GN_DEGREE]) {
    enum { N = 2 * GN_DEGREE, STEPS = 2 };
    double re[N], im[N], rad[N];
    int m = 0;
    for (int i = 0; i < N; i++) {
        double t = fabs(log(gn_abs(z[i]))); /* |Im θ| of z = e^{iθ} */
        /* it may be real, or a root near the axis; found on det M (refined), a root whose disc
         * keeps off the axis is not real: rounding cannot have moved a real one there */
        if (t - radius[i] <= (refined ? GN_REAL_TOL : GN_NEAR_REAL)) {
            if (!(radius[i] <= GN_GROUP))
                return -GN_NEAR; /* too uncertain to look for */
            re[m] = atan2(z[i].im, z[i].re), im[m] = t, rad[m] = radius[i];
            m++;
        }
    }
    for (int i = 1; i < m; i++) /* by real part */
        for (int k = i; k > 0 && re[k - 1] > re[k]; k--) {
            double t = re[k];
            re[k] = re[k - 1], re[k - 1] = t;
            t = im[k], im[k] = im[k - 1], im[k - 1] = t;
            t = rad[k], rad[k] = rad[k - 1], rad[k - 1] = t;
        }
    /* roots on both sides of ±π are neighbours: bring the last ones round to the front */
    for (int guard = 0; m > 1 && guard < m && re[0] + TWO_PI - re[m - 1] <= GN_GROUP; guard++) {
        double r = re[m - 1] - TWO_PI, t = im[m - 1], d = rad[m - 1];
        memmove(re + 1, re, (size_t)(m - 1) * sizeof(double));
        memmove(im + 1, im, (size_t)(m - 1) * sizeof(double));
        memmove(rad + 1, rad, (size_t)(m - 1) * sizeof(double));
        re[0] = r, im[0] = t, rad[0] = d;
    }
    int n = 0;
    for (int i = 0; i < m;) {
        int j = i + 1;
        while (j < m && re[j] - re[j - 1] <= GN_GROUP)
            j++;
        if (j - i == 1 && im[i] + rad[i] <= GN_REAL_TOL) {
            double t = re[i];
            for (int s = 0; s < 2 && !refined; s++) { /* refined: found on det M already */
                double f, df;
                gn_trig(a, b, t, &f, &df);
                if (df != 0.0 && fabs(f / df) < 1e-6)
                    t -= f / df;
            }
            mult[n] = 1, real[n++] = t;
            i = j;
            continue;
        }
        if (refined && j - i == 2 && fabs(re[i + 1] - re[i]) <= GN_CLUSTER &&
            im[i] + rad[i] <= GN_REAL_TOL && im[i + 1] + rad[i + 1] <= GN_REAL_TOL) {
            /* a double root found on det M: two solutions that share θ2 (M's null space is
             * two-dimensional there, gn_split), or two that coincide (it is not: not certain) */
            mult[n] = 2, real[n++] = 0.5 * (re[i] + re[i + 1]);
            i = j;
            continue;
        }
        double x[N * (2 * STEPS + 1)];
        int nx = 0;
        for (int k = i; k < j; k++) {
            /* half steps either side of the root (never on it: the determinant is rounding
             * there, of either sign), and the midpoint to the next root, between the two */
            double h = fmax(fmax(2.0 * im[k], rad[k]), 1e-9);
            for (int s = 0; s < STEPS; s++) {
                x[nx++] = re[k] - (s + 0.5) * h;
                x[nx++] = re[k] + (s + 0.5) * h;
            }
            if (k + 1 < j)
                x[nx++] = 0.5 * (re[k] + re[k + 1]);
        }
        for (int p = 1; p < nx; p++) /* ascending */
            for (int k = p; k > 0 && x[k - 1] > x[k]; k--) {
                double t = x[k];
                x[k] = x[k - 1], x[k - 1] = t;
            }
        if ((i > 0 && x[0] <= re[i - 1]) || (j < m && x[nx - 1] >= re[j]))
            return -GN_CLOSE; /* the points would reach the next roots */
        double f[N * (2 * STEPS + 1)];
        for (int p = 0; p < nx; p++)
            f[p] = p > 0 && !(x[p] > x[p - 1]) ? f[p - 1] : gn_det(E, x[p]);
        int found = 0;
        for (int p = 1; p < nx; p++) { /* the sign changes between the points */
            if (!(x[p] > x[p - 1]))
                continue;
            double lo = x[p - 1], hi = x[p], flo = f[p - 1], fhi = f[p];
            if (flo == 0.0 || (flo < 0) != (fhi < 0)) {
                if (found == j - i)
                    return -GN_CLOSE; /* more sign changes than roots */
                mult[n + found] = 1;
                real[n + found++] = flo == 0.0 ? lo : gn_bracketed(E, lo, hi, flo, fhi);
            }
        }
        for (int p = 1; p < nx && found < j - i; p++) {
            /* fewer than the roots: each interval of one sign that holds a root's real part,
             * searched for a dip through zero (two close roots between two points) */
            double lo = x[p - 1], hi = x[p], flo = f[p - 1], fhi = f[p];
            if (!(hi > lo) || flo == 0.0 || (flo < 0) != (fhi < 0))
                continue;
            bool holds = false;
            for (int k = i; k < j; k++)
                holds = holds || (re[k] > lo && re[k] < hi);
            double mid = holds ? gn_dip(E, lo, hi, flo < 0 ? -1.0 : 1.0) : NAN;
            if (isnan(mid))
                continue;
            if (found + 2 > j - i)
                return -GN_CLOSE;
            double fmid = gn_det(E, mid);
            mult[n + found] = mult[n + found + 1] = 1;
            real[n + found++] = gn_bracketed(E, lo, mid, flo, fmid);
            real[n + found++] = gn_bracketed(E, mid, hi, fmid, fhi);
        }
        if (found != j - i)
            return -GN_NEAR; /* a complex pair near the axis, or roots too close to tell */
        n += found;
        i = j;
    }
    for (int i = 0; i < n; i++)
        for (int k = i + 1; k < n; k++)
            if (fabs(wrap(real[i] - real[k])) <= GN_CLUSTER)
                return -GN_CLOSE;
    return n;
}

/* The rows of the target X (row-major 4 × 4) by the reading (joints, backwards) of the chain
 * C0..C6 (lengths in m; `scale` its length): their number (0..16) with rows[n][6] (angles in
 * (−π, π], sorted) and sv[n] (a lower bound of the smallest singular value of each row's scaled
 * Jacobian, gn_sv_bound), when every candidate of the reading is certain and a row; *complete
 * says whether the reading is also complete on its own (an even number of rows, each bound
 * above GN_CONDITIONED: away from singular configurations), as _general_readings.py's _collect
 * decides.
 * Minus the reason (GN_Q_RANK ...) when its candidates are not certain. */
static int gn_solve(const double C[7][16], double scale, const int joints[6], bool backwards,
                    const double X[16], double rows[GN_MAX][6], double sv[GN_MAX],
                    bool *complete) {
    *complete = false;
    /* the loop K1..K6 (_loop.Chain.loop), lengths in units of scale, then this reading's */
    double K[6][16], Kf[6][16], Xi[16];
    for (int j = 0; j < 5; j++)
        memcpy(K[j], C[j + 1], sizeof K[j]);
    gn_inv4(X, Xi);
    gn_mul4(C[6], Xi, K[5]);
    gn_mul4(K[5], C[0], K[5]);
    for (int j = 0; j < 6; j++)
        for (int i = 0; i < 3; i++)
            K[j][4 * i + 3] /= scale;
    for (int i = 0; i < 6; i++) {
        if (backwards)
            gn_inv4(K[(joints[i] + 5) % 6], Kf[i]);
        else
            memcpy(Kf[i], K[joints[i]], sizeof Kf[i]);
    }
    gn_eqs E;
    gn_equations(Kf, &E);
    if (!gn_qr(&E))
        return -GN_Q_RANK;
    gn_combine(&E);
    double a[13], b[13], noise, radius[2 * GN_DEGREE];
    gn_cplx z[2 * GN_DEGREE];
    if (!gn_harmonics(&E, a, b, &noise))
        return -GN_HARMONICS;
    /* the harmonics' error: ten times what those that should vanish measure, halved as the
     * coefficients of z^m are */
    if (!gn_roots(a, b, 5.0 * noise, z, radius))
        return -GN_ROOTS;
    double real[2 * GN_DEGREE];
    int mult[2 * GN_DEGREE];
    int n_real = gn_real_roots(&E, a, b, z, radius, false, real, mult);
    if (n_real == -GN_NEAR || n_real == -GN_CLOSE) {
        /* the harmonics cannot tell (roots too uncertain, or a sign count that does not add
         * up): det M itself, then */
        gn_refine(&E, z, radius);
        n_real = gn_real_roots(&E, a, b, z, radius, true, real, mult);
    }
    if (n_real < 0)
        return n_real;
    int n = 0;
    for (int r = 0; r < n_real; r++) {
        double M[144], M0[144], w[12], vec[2][12];
        int perm[12];
        gn_matrix(&E, real[r], M);
        if (mult[r] == 2)
            memcpy(M0, M, sizeof M0); /* gn_split checks M's null space on M itself */
        double big = 0.0;
        for (int i = 0; i < 144; i++)
            big = fmax(big, fabs(M[i]));
        gn_lu(M, 12, perm);
        if (mult[r] == 2) {
            if (!gn_split(M, perm, M0, big, vec))
                return -GN_CLOSE; /* two solutions that coincide, or no clean split */
        } else {
            double *v = vec[0];
            for (int i = 0; i < 12; i++)
                v[i] = 1.0 + 0.1 * i;
            for (int it = 0; it < 2; it++) { /* inverse iteration */
                gn_lu_solve(M, 12, perm, v, w, 1e-300 + 1e-16 * big);
                double norm = 0.0;
                for (int i = 0; i < 12; i++)
                    norm += w[i] * w[i];
                norm = sqrt(norm);
                if (!(norm > 0.0 && isfinite(norm)))
                    return -GN_VECTOR;
                for (int i = 0; i < 12; i++)
                    v[i] = w[i] / norm;
            }
        }
        for (int m = 0; m < mult[r]; m++) {
            double t3, t4;
            if (!gn_monomial(vec[m], &t3, &t4))
                return -GN_VECTOR;
            double t[3] = {real[r] + GN_SHIFT[0], t3 + GN_SHIFT[1], t4 + GN_SHIFT[2]};
            double theta[6], q[6];
            gn_back_substitute(&E, Kf, t, theta);
            for (int i = 0; i < 6; i++)
                q[joints[i]] = backwards ? -theta[i] : theta[i];
            double J[6][6];
            if (!gn_polish(C, scale, X, q, J))
                return -GN_POLISH;
            for (int i = 0; i < 6; i++)
                q[i] = wrap(q[i]);
            for (int k = 0; k < n; k++) {
                double d = 0.0;
                for (int i = 0; i < 6; i++)
                    d = fmax(d, fabs(wrap(rows[k][i] - q[i])));
                if (d <= GN_DUPLICATE_TOL)
                    return -GN_DUPLICATE;
            }
            memcpy(rows[n], q, sizeof rows[n]);
            sv[n] = gn_sv_bound(J, scale);
            n++;
        }
    }
    bool conditioned = true;
    for (int i = 0; i < n; i++) {
        if (!(sv[i] >= GN_SINGULAR_SV))
            return -GN_SINGULAR; /* at a singular pose: the numpy code's, nudges and all */
        conditioned = conditioned && sv[i] > GN_CONDITIONED;
    }
    *complete = conditioned && n % 2 == 0;
    for (int i = 1; i < n; i++) { /* sorted as tuples */
        for (int k = i; k > 0; k--) {
            int c = 0;
            for (int j = 0; j < 6 && c == 0; j++)
                c = rows[k - 1][j] < rows[k][j] ? -1 : rows[k - 1][j] > rows[k][j] ? 1 : 0;
            if (c <= 0)
                break;
            double tq[6], ts = sv[k];
            memcpy(tq, rows[k], sizeof tq);
            memcpy(rows[k], rows[k - 1], sizeof tq);
            memcpy(rows[k - 1], tq, sizeof tq);
            sv[k] = sv[k - 1], sv[k - 1] = ts;
        }
    }
    return n;
}

#endif
