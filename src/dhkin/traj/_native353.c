/* Compiled kernels of dhkin's 3-5-3 trajectory: its coefficients and its time optimum.
 *
 * coefficients_353  the closed form of the cubic-quintic-cubic through 4 points at given durations
 *                   (dhkin.traj.polynomial.hybrid_353 documents the formulas);
 * quintic_peaks     the exact |velocity|, |acceleration|, |jerk| maxima of one quintic segment;
 * shortest_total(s) the smallest uniform time-scaling factor at which durations meet the rate
 *                   limits, i.e. for unit-sum duration ratios the shortest total time [s];
 * nelder_mead       the search over the ratios (r1, r3) that dhkin.traj.timing.time_optimal_353
 *                   polishes its best grid cells with.
 *
 * Exact peaks per joint: the cubic end segments in closed form; on the quintic the jerk (a
 * quadratic) and the acceleration (extremes at the jerk's roots) in closed form, the velocity at
 * the roots of the cubic acceleration, bracketed on a grid of GRID cells and refined by a
 * safeguarded Newton iteration to rounding.
 *
 * Plain IEEE 754 double arithmetic, in the order the formulas are written: no -ffast-math, and
 * no fused multiply-add (GCC contracts nothing in ISO C mode, -std=c11; clang is told below).
 * A power hⁿ of a duration is multiplied out by binary exponentiation (h³ = h·h², h⁴ = h²·h²,
 * h⁵ = h·h⁴).
 *
 * Entry points take C-contiguous, aligned, native float64 arrays of the documented shapes and
 * raise TypeError for anything else: the callers convert and check values (nothing here raises
 * for a value; NaN in gives NaN out). The loops run with the GIL released.
 */
#define PY_SSIZE_T_CLEAN
#include <Python.h>
#define NPY_NO_DEPRECATED_API NPY_2_0_API_VERSION
#include <numpy/arrayobject.h>

#include <math.h>
#include <stdbool.h>

#include "../_cargs.h"

#if defined(__clang__)
#pragma STDC FP_CONTRACT OFF
#endif

#define GRID 32                          /* brackets for the roots of the quintic's acceleration */
#define POLYNOMIAL_RELATIVE_EPS 1e-15    /* dhkin.tolerances.POLYNOMIAL_RELATIVE_EPS */
#define SEGMENT_RATIO_MIN 1e-9           /* dhkin.tolerances.SEGMENT_RATIO_MIN */
#define INFEASIBLE 1e300                 /* the objective outside the open simplex of ratios */
#define NEWTON_STEPS 60
#define MAX_ITER 1000000                 /* the most Nelder–Mead iterations one call may ask for */

/* ------------------------------------------------------------------ arithmetic */
static inline double maxd(double acc, double v) {
    /* Python's max(acc, v): v only if it is larger (a NaN v is dropped, a NaN acc kept) */
    return v > acc ? v : acc;
}

static inline double mind(double acc, double v) {
    /* Python's min(acc, v) */
    return v < acc ? v : acc;
}

static inline double pow2(double h) { return h * h; }
static inline double pow3(double h) { return h * (h * h); }
static inline double pow4(double h) {
    double h2 = h * h;
    return h2 * h2;
}
static inline double pow5(double h) {
    double h2 = h * h;
    return h * (h2 * h2);
}

/* ------------------------------------------------------------------ one quintic */
static void quintic(double x0, double x1, double v0, double v1, double a0, double a1, double h,
                    double c[6]) {
    /* local coefficients (ascending powers) from the end states over [0, h] */
    double d = x1 - x0;
    c[0] = x0;
    c[1] = v0;
    c[2] = 0.5 * a0;
    c[3] = (20.0 * d - (8.0 * v1 + 12.0 * v0) * h - (3.0 * a0 - a1) * h * h) / (2.0 * pow3(h));
    c[4] = (-30.0 * d + (14.0 * v1 + 16.0 * v0) * h + (3.0 * a0 - 2.0 * a1) * h * h) /
           (2.0 * pow4(h));
    c[5] = (12.0 * d - 6.0 * (v1 + v0) * h - (a0 - a1) * h * h) / (2.0 * pow5(h));
}

static inline double vel(const double *c, double t) {
    return c[1] + t * (2.0 * c[2] + t * (3.0 * c[3] + t * (4.0 * c[4] + t * 5.0 * c[5])));
}

static inline double acc(const double *c, double t) {
    return 2.0 * c[2] + t * (6.0 * c[3] + t * (12.0 * c[4] + t * 20.0 * c[5]));
}

static inline double jerk(const double *c, double t) {
    return 6.0 * c[3] + t * (24.0 * c[4] + t * 60.0 * c[5]);
}

static double velocity_root(const double *c, double h, double lo, double hi, double flo) {
    /* the root of the acceleration in [lo, hi] (flo = acc(lo), of the other sign than acc(hi)):
     * Newton, falling back to bisection whenever a step leaves the bracket */
    double x = 0.5 * (lo + hi);
    for (int i = 0; i < NEWTON_STEPS; i++) {
        double fx = acc(c, x);
        if (fx == 0.0)
            break;
        if (fx * flo < 0.0) {
            hi = x;
        } else {
            lo = x;
            flo = fx;
        }
        double dj = jerk(c, x);
        double xn = dj != 0.0 ? x - fx / dj : 0.5 * (lo + hi);
        if (!(lo < xn && xn < hi))
            xn = 0.5 * (lo + hi);
        if (fabs(xn - x) <= POLYNOMIAL_RELATIVE_EPS * h) {
            x = xn;
            break;
        }
        x = xn;
    }
    return x;
}

static void quintic_peaks(const double *c, double h, double peaks[3]) {
    /* (|v|max, |a|max, |j|max) of one quintic segment on [0, h] */
    double vmax = maxd(fabs(vel(c, 0.0)), fabs(vel(c, h)));
    double amax = maxd(fabs(acc(c, 0.0)), fabs(acc(c, h)));
    double jmax = maxd(fabs(jerk(c, 0.0)), fabs(jerk(c, h)));
    /* the jerk is 6c3 + 24c4 t + 60c5 t²: its vertex, and its roots (extremes of the
     * acceleration), by the numerically stable quadratic formula */
    double qa = 60.0 * c[5], qb = 24.0 * c[4], qc = 6.0 * c[3];
    if (qa != 0.0) {
        double tv = -qb / (2.0 * qa);
        if (0.0 < tv && tv < h)
            jmax = maxd(jmax, fabs(jerk(c, tv)));
        double disc = qb * qb - 4.0 * qa * qc;
        if (disc >= 0.0) {
            double sq = sqrt(disc);
            double q = -0.5 * (qb + copysign(sq, qb));
            double roots[2] = {q / qa, q != 0.0 ? qc / q : -1.0};
            for (int i = 0; i < 2; i++)
                if (0.0 < roots[i] && roots[i] < h)
                    amax = maxd(amax, fabs(acc(c, roots[i])));
        }
    } else if (qb != 0.0) {
        double r = -qc / qb;
        if (0.0 < r && r < h)
            amax = maxd(amax, fabs(acc(c, r)));
    }
    /* the velocity's extremes: the roots of the acceleration, bracketed on the grid */
    double prev_t = 0.0, prev_a = acc(c, 0.0);
    for (int k = 1; k <= GRID; k++) {
        double t = h * (double)k / (double)GRID;
        double a = acc(c, t);
        if (prev_a == 0.0)
            vmax = maxd(vmax, fabs(vel(c, prev_t)));
        else if (prev_a * a < 0.0)
            vmax = maxd(vmax, fabs(vel(c, velocity_root(c, h, prev_t, t, prev_a))));
        prev_t = t;
        prev_a = a;
    }
    peaks[0] = vmax;
    peaks[1] = amax;
    peaks[2] = jmax;
}

/* ------------------------------------------------------------------ the 3-5-3 */
typedef struct {
    const double *w; /* (4, n) positions [rad], row-major */
    const double *vlim, *alim, *jlim; /* (n,) limits; a non-positive entry: not limited */
    npy_intp n;
} problem_t;

static void middle_quintic(const problem_t *p, npy_intp j, double t1, double t2, double t3,
                           double *d1, double *d3, double c[6]) {
    /* the quintic of joint j joining the end state of the first cubic to the start of the last */
    const double *w = p->w;
    npy_intp n = p->n;
    *d1 = w[n + j] - w[j];
    *d3 = w[3 * n + j] - w[2 * n + j];
    quintic(w[n + j], w[2 * n + j], 3.0 * *d1 / t1, 3.0 * *d3 / t3, 6.0 * *d1 / pow2(t1),
            -6.0 * *d3 / pow2(t3), t2, c);
}

static double shortest_total(const problem_t *p, const double T[3]) {
    /* λ: the smallest factor such that the durations λ·T meet the limits (0: unlimited) */
    double t1 = T[0], t2 = T[1], t3 = T[2];
    double c[6], pk[3], d1, d3;
    double lam = 0.0;
    for (npy_intp j = 0; j < p->n; j++) {
        middle_quintic(p, j, t1, t2, t3, &d1, &d3, c);
        quintic_peaks(c, t2, pk);
        double v = maxd(maxd(fabs(3.0 * d1 / t1), fabs(3.0 * d3 / t3)), pk[0]);
        double a = maxd(maxd(fabs(6.0 * d1 / pow2(t1)), fabs(6.0 * d3 / pow2(t3))), pk[1]);
        double jk = maxd(maxd(fabs(6.0 * d1 / pow3(t1)), fabs(6.0 * d3 / pow3(t3))), pk[2]);
        if (p->vlim[j] > 0.0)
            lam = maxd(lam, v / p->vlim[j]);
        if (p->alim[j] > 0.0)
            lam = maxd(lam, sqrt(a / p->alim[j]));
        if (p->jlim[j] > 0.0)
            lam = maxd(lam, pow(jk / p->jlim[j], 1.0 / 3.0));
    }
    return lam;
}

static double total_at(const problem_t *p, double x0, double x1) {
    /* the objective at ratios (x0, 1 − x0 − x1, x1); INFEASIBLE outside the open simplex */
    double r[3] = {x0, 1.0 - x0 - x1, x1};
    if (r[0] <= SEGMENT_RATIO_MIN || r[1] <= SEGMENT_RATIO_MIN || r[2] <= SEGMENT_RATIO_MIN)
        return INFEASIBLE;
    return shortest_total(p, r);
}

static inline bool sorts_before(double a, double b) {
    /* a < b with NaN last, as numpy sorts */
    return a < b || (isnan(b) && !isnan(a));
}

static void sort_simplex(double P[3][2], double F[3]) {
    /* the vertices by objective, stable (insertion sort) */
    int order[3] = {0, 1, 2};
    for (int i = 1; i < 3; i++) {
        int k = order[i];
        int j = i;
        while (j > 0 && sorts_before(F[k], F[order[j - 1]])) {
            order[j] = order[j - 1];
            j--;
        }
        order[j] = k;
    }
    double Q[3][2], G[3];
    for (int i = 0; i < 3; i++) {
        Q[i][0] = P[order[i]][0];
        Q[i][1] = P[order[i]][1];
        G[i] = F[order[i]];
    }
    for (int i = 0; i < 3; i++) {
        P[i][0] = Q[i][0];
        P[i][1] = Q[i][1];
        F[i] = G[i];
    }
}

static void nelder_mead(const problem_t *p, const double start[2], double size, double xtol,
                        long max_iter, double result[3]) {
    /* Nelder–Mead on the ratios (r1, r3) of shortest_total: result = (r1, r3, total) */
    double P[3][2] = {{start[0], start[1]}, {start[0] + size, start[1]},
                      {start[0], start[1] + size}};
    double F[3];
    for (int i = 0; i < 3; i++)
        F[i] = total_at(p, P[i][0], P[i][1]);
    for (long it = 0; it < max_iter; it++) {
        sort_simplex(P, F);
        double spread = maxd(maxd(maxd(fabs(P[1][0] - P[0][0]), fabs(P[1][1] - P[0][1])),
                                  fabs(P[2][0] - P[0][0])),
                             fabs(P[2][1] - P[0][1]));
        if (spread < xtol || F[2] - F[0] <= POLYNOMIAL_RELATIVE_EPS * F[0])
            break;
        double c0 = 0.5 * (P[0][0] + P[1][0]), c1 = 0.5 * (P[0][1] + P[1][1]);
        double r0 = 2.0 * c0 - P[2][0], r1 = 2.0 * c1 - P[2][1];
        double fr = total_at(p, r0, r1);
        if (fr < F[0]) {
            double e0 = 3.0 * c0 - 2.0 * P[2][0], e1 = 3.0 * c1 - 2.0 * P[2][1];
            double fe = total_at(p, e0, e1);
            if (fe < fr) {
                P[2][0] = e0;
                P[2][1] = e1;
                F[2] = fe;
            } else {
                P[2][0] = r0;
                P[2][1] = r1;
                F[2] = fr;
            }
        } else if (fr < F[1]) {
            P[2][0] = r0;
            P[2][1] = r1;
            F[2] = fr;
        } else {
            double k0, k1;
            if (fr < F[2]) { /* outside contraction */
                k0 = c0 + 0.5 * (r0 - c0);
                k1 = c1 + 0.5 * (r1 - c1);
            } else { /* inside contraction */
                k0 = c0 + 0.5 * (P[2][0] - c0);
                k1 = c1 + 0.5 * (P[2][1] - c1);
            }
            double fk = total_at(p, k0, k1);
            if (fk < mind(fr, F[2])) {
                P[2][0] = k0;
                P[2][1] = k1;
                F[2] = fk;
            } else { /* shrink towards the best */
                for (int i = 1; i < 3; i++) {
                    P[i][0] = P[0][0] + 0.5 * (P[i][0] - P[0][0]);
                    P[i][1] = P[0][1] + 0.5 * (P[i][1] - P[0][1]);
                    F[i] = total_at(p, P[i][0], P[i][1]);
                }
            }
        }
    }
    /* the best vertex; the first NaN if there is one (as numpy's argmin) */
    int k = 0;
    if (!isnan(F[0]))
        for (int i = 0; i < 3; i++) {
            if (isnan(F[i])) {
                k = i;
                break;
            }
            if (F[i] < F[k])
                k = i;
        }
    result[0] = P[k][0];
    result[1] = P[k][1];
    result[2] = F[k];
}

static double coefficients_353(const double *w, npy_intp n, const double T[3], double *out) {
    /* the local coefficients (3, 6, n) of the three segments; returns how far [rad] the
     * quintic's end misses the third point, the largest over the joints (NaN: infinity) */
    double t1 = T[0], t2 = T[1], t3 = T[2];
    double c[6];
    double miss = 0.0;
    for (npy_intp j = 0; j < n; j++) {
        double d1 = w[n + j] - w[j], d3 = w[3 * n + j] - w[2 * n + j];
        for (int s = 0; s < 3; s++)
            for (int i = 0; i < 6; i++)
                out[(s * 6 + i) * n + j] = 0.0;
        out[j] = w[j];
        out[3 * n + j] = d1 / pow3(t1);
        quintic(w[n + j], w[2 * n + j], 3.0 * d1 / t1, 3.0 * d3 / t3, 6.0 * d1 / pow2(t1),
                -6.0 * d3 / pow2(t3), t2, c);
        for (int i = 0; i < 6; i++)
            out[(6 + i) * n + j] = c[i];
        double end = c[5];
        for (int i = 4; i >= 0; i--)
            end = end * t2 + c[i];
        miss = maxd(miss, fabs(end - w[2 * n + j]));
        if (end != end) /* NaN: the max above would drop it */
            miss = INFINITY;
        double k = d3 / pow3(t3);
        out[(12 + 0) * n + j] = w[3 * n + j] - k * pow3(t3);
        out[(12 + 1) * n + j] = 3.0 * k * pow2(t3);
        out[(12 + 2) * n + j] = -3.0 * k * t3;
        out[(12 + 3) * n + j] = k;
    }
    return miss;
}

/* ------------------------------------------------------------------ arguments */
static bool nargs_is(Py_ssize_t nargs, Py_ssize_t expected, const char *fname) {
    if (nargs != expected) {
        PyErr_Format(PyExc_TypeError, "%s takes %zd arguments", fname, expected);
        return false;
    }
    return true;
}

/* the waypoints (4, n ≥ 1) and the three limits (n,) at args[0] and args[first_limit..+2] */
static bool problem_arg(PyObject *const *args, int first_limit, problem_t *p) {
    static const npy_intp wshape[2] = {4, -1};
    PyArrayObject *w = dhkin_array_arg(args[0], NULL, "w", NPY_FLOAT64, 2, wshape, false);
    if (w == NULL)
        return false;
    npy_intp n = PyArray_DIM(w, 1);
    if (n < 1) {
        PyErr_SetString(PyExc_TypeError, "w must have at least one joint (column)");
        return false;
    }
    const npy_intp lshape[1] = {n};
    static const char *names[3] = {"vlim", "alim", "jlim"};
    const double *lim[3];
    for (int i = 0; i < 3; i++) {
        PyArrayObject *a =
            dhkin_array_arg(args[first_limit + i], NULL, names[i], NPY_FLOAT64, 1, lshape, false);
        if (a == NULL)
            return false;
        lim[i] = (const double *)PyArray_DATA(a);
    }
    p->w = (const double *)PyArray_DATA(w);
    p->vlim = lim[0];
    p->alim = lim[1];
    p->jlim = lim[2];
    p->n = n;
    return true;
}

/* ------------------------------------------------------------------ entry points */
static PyObject *py_shortest_total(PyObject *self, PyObject *const *args, Py_ssize_t nargs) {
    static const npy_intp tshape[1] = {3};
    problem_t p;
    if (!nargs_is(nargs, 5, "shortest_total") || !problem_arg(args, 2, &p))
        return NULL;
    PyArrayObject *T = dhkin_array_arg(args[1], NULL, "T", NPY_FLOAT64, 1, tshape, false);
    if (T == NULL)
        return NULL;
    const double *t = (const double *)PyArray_DATA(T);
    return PyFloat_FromDouble(shortest_total(&p, t));
}

static PyObject *py_shortest_totals(PyObject *self, PyObject *const *args, Py_ssize_t nargs) {
    static const npy_intp rshape[2] = {-1, 3};
    problem_t p;
    if (!nargs_is(nargs, 5, "shortest_totals") || !problem_arg(args, 2, &p))
        return NULL;
    PyArrayObject *R = dhkin_array_arg(args[1], NULL, "R", NPY_FLOAT64, 2, rshape, false);
    if (R == NULL)
        return NULL;
    npy_intp K = PyArray_DIM(R, 0);
    PyObject *out = PyArray_SimpleNew(1, &K, NPY_FLOAT64);
    if (out == NULL)
        return NULL;
    const double *r = (const double *)PyArray_DATA(R);
    double *o = (double *)PyArray_DATA((PyArrayObject *)out);
    Py_BEGIN_ALLOW_THREADS
    for (npy_intp k = 0; k < K; k++) {
        const double *row = r + 3 * k;
        double s = row[0] + row[1] + row[2];
        double T[3] = {row[0] / s, row[1] / s, row[2] / s};
        o[k] = shortest_total(&p, T);
    }
    Py_END_ALLOW_THREADS
    return out;
}

static PyObject *py_nelder_mead(PyObject *self, PyObject *const *args, Py_ssize_t nargs) {
    static const npy_intp sshape[1] = {2};
    problem_t p;
    if (!nargs_is(nargs, 8, "nelder_mead") || !problem_arg(args, 3, &p))
        return NULL;
    PyArrayObject *S = dhkin_array_arg(args[1], NULL, "start", NPY_FLOAT64, 1, sshape, false);
    double size, xtol;
    if (S == NULL || !dhkin_double_arg(args[2], "nelder_mead", "size", &size) ||
        !dhkin_double_arg(args[6], "nelder_mead", "xtol", &xtol))
        return NULL;
    long max_iter = PyLong_AsLong(args[7]);
    if (max_iter == -1 && PyErr_Occurred())
        return NULL;
    if (max_iter < 0 || max_iter > MAX_ITER) {
        PyErr_Format(PyExc_ValueError, "nelder_mead: max_iter must be within [0, %d], got %ld",
                     MAX_ITER, max_iter);
        return NULL;
    }
    const double *s = (const double *)PyArray_DATA(S);
    double start[2] = {s[0], s[1]}, result[3];
    Py_BEGIN_ALLOW_THREADS
    nelder_mead(&p, start, size, xtol, max_iter, result);
    Py_END_ALLOW_THREADS
    return Py_BuildValue("(ddd)", result[0], result[1], result[2]);
}

static PyObject *py_coefficients_353(PyObject *self, PyObject *const *args, Py_ssize_t nargs) {
    static const npy_intp wshape[2] = {4, -1}, tshape[1] = {3};
    if (!nargs_is(nargs, 3, "coefficients_353"))
        return NULL;
    PyArrayObject *w = dhkin_array_arg(args[0], NULL, "w", NPY_FLOAT64, 2, wshape, false);
    PyArrayObject *T =
        w ? dhkin_array_arg(args[1], NULL, "T", NPY_FLOAT64, 1, tshape, false) : NULL;
    if (T == NULL)
        return NULL;
    npy_intp n = PyArray_DIM(w, 1);
    const npy_intp oshape[3] = {3, 6, n};
    PyArrayObject *out = dhkin_array_arg(args[2], NULL, "out", NPY_FLOAT64, 3, oshape, true);
    if (out == NULL)
        return NULL;
    double miss = coefficients_353((const double *)PyArray_DATA(w), n,
                                   (const double *)PyArray_DATA(T), (double *)PyArray_DATA(out));
    return PyFloat_FromDouble(miss);
}

static PyObject *py_quintic_peaks(PyObject *self, PyObject *const *args, Py_ssize_t nargs) {
    static const npy_intp cshape[1] = {6};
    if (!nargs_is(nargs, 2, "quintic_peaks"))
        return NULL;
    PyArrayObject *C = dhkin_array_arg(args[0], NULL, "c", NPY_FLOAT64, 1, cshape, false);
    double h;
    if (C == NULL || !dhkin_double_arg(args[1], "quintic_peaks", "h", &h))
        return NULL;
    double pk[3];
    quintic_peaks((const double *)PyArray_DATA(C), h, pk);
    return Py_BuildValue("(ddd)", pk[0], pk[1], pk[2]);
}

/* ------------------------------------------------------------------ the module */
static PyMethodDef methods[] = {
    {"shortest_total", (PyCFunction)(void (*)(void))py_shortest_total, METH_FASTCALL,
     "shortest_total(w, T, vlim, alim, jlim) -> the smallest factor λ such that durations λ·T\n"
     "[s] meet the limits (0: nothing limited). w (4, n) [rad], T (3,), limits (n,) with a\n"
     "non-positive entry meaning that order is not limited for that joint."},
    {"shortest_totals", (PyCFunction)(void (*)(void))py_shortest_totals, METH_FASTCALL,
     "shortest_totals(w, R, vlim, alim, jlim) -> (K,) shortest_total of each row of R (K, 3)\n"
     "divided by its sum: the shortest total time [s] at those duration ratios."},
    {"nelder_mead", (PyCFunction)(void (*)(void))py_nelder_mead, METH_FASTCALL,
     "nelder_mead(w, start (2,), size, vlim, alim, jlim, xtol, max_iter) -> (r1, r3, total):\n"
     "Nelder-Mead over the ratios (r1, r3) of the shortest total time, from the simplex\n"
     "start, start + (size, 0), start + (0, size); max_iter within [0, 1000000] (else\n"
     "ValueError)."},
    {"coefficients_353", (PyCFunction)(void (*)(void))py_coefficients_353, METH_FASTCALL,
     "coefficients_353(w (4, n), T (3,), out (3, 6, n)) -> miss: fills out with the local\n"
     "coefficients of the 3-5-3 (ascending powers); miss [rad] is how far the quintic's end\n"
     "misses the third point (rounding; inf for NaN)."},
    {"quintic_peaks", (PyCFunction)(void (*)(void))py_quintic_peaks, METH_FASTCALL,
     "quintic_peaks(c (6,), h) -> (|v|max, |a|max, |j|max) of the quintic c over [0, h]."},
    {NULL, NULL, 0, NULL},
};

static struct PyModuleDef native_module = {
    PyModuleDef_HEAD_INIT, "_native353",
    "Compiled kernels of dhkin's 3-5-3 trajectory and its time optimum; see the C source.", -1,
    methods, NULL, NULL, NULL, NULL};

/* the constants the kernels were compiled with, for the tests to compare with dhkin.tolerances */
static int add_float(PyObject *m, const char *name, double value) {
    PyObject *v = PyFloat_FromDouble(value);
    if (v == NULL)
        return -1;
    int status = PyModule_AddObjectRef(m, name, v);
    Py_DECREF(v);
    return status;
}

PyMODINIT_FUNC PyInit__native353(void) {
    import_array();
    PyObject *m = PyModule_Create(&native_module);
    if (m == NULL)
        return NULL;
    if (PyModule_AddIntConstant(m, "GRID", GRID) < 0 ||
        add_float(m, "POLYNOMIAL_RELATIVE_EPS", POLYNOMIAL_RELATIVE_EPS) < 0 ||
        add_float(m, "SEGMENT_RATIO_MIN", SEGMENT_RATIO_MIN) < 0) {
        Py_DECREF(m);
        return NULL;
    }
    return m;
}
