/* The shortest jerk-limited motion of one joint between two states: its duration alone
 * (shortest), for the compiled modules of the fastest plan (_nativejerk.c, _nativechoice.c;
 * included, each gets its own static copy).
 *
 * The fastest plan's search (dhkin.traj._fastest_search) judges candidate via states by every
 * joint's own shortest duration; this is that number, the one ruckig reports as a degree of
 * freedom's independent minimum duration, for the states the search uses: both inside the set
 * from which the joint can both arrive and leave within its limits, |a| ≤ A and
 * |v| + a²/(2J) ≤ V (no braking phase needed), and not the same moving state at both ends. Any
 * other row gives NaN (the caller plans it with ruckig).
 *
 * The time-optimal motion between two such states is bang-bang in jerk with at most two jerk
 * switches between the constraint arcs |a| = A and |v| = V. With s = ±1 the direction of the
 * first jerk (s = −1 is the mirror image: every position, velocity and acceleration negated),
 * every candidate is one of
 *
 *   cruise    +sJ to a peak (or the plateau +sA), −sJ to a = 0 at v = sV; cruise at sV; −sJ to a
 *             trough (or −sA), +sJ to the end: each half in closed form, the cruise from the
 *             position left over (it must not be negative);
 *   no cruise +sJ to a peak x, −sJ to a trough y, +sJ to the end, with a plateau at x = sA or
 *             y = −sA or both (the plateau durations from the velocity equation):
 *             no plateau: the position condition, x eliminated with x² − y² = K (the velocity
 *               equation), is a quartic in y;
 *             a plateau at +sA: a quartic in y; at −sA: a quartic in x; both: a quadratic in
 *               the second plateau's duration.
 *
 * Each real root inside its interval gives a profile; it is kept if its phases are not
 * negative, it ends at the target state (within END_RTOL of what the motion can change in its
 * duration), and its acceleration and velocity stay within the limits at every phase boundary
 * and velocity extremum. The duration is the shortest kept profile's. tests/test_nativejerk.py
 * compares rows with ruckig's own minimum duration (random states, the search's own, states on
 * and near the boundary, tiny and huge scales) and checks that a rescaled problem takes the
 * rescaled time.
 *
 * Plain IEEE 754 double arithmetic, no fused multiply-add. Requires nothing but math.h.
 */
#ifndef DHKIN_JERK_H
#define DHKIN_JERK_H

#include <math.h>
#include <stdbool.h>
#include <stdint.h>

#if defined(__clang__)
#pragma STDC FP_CONTRACT OFF
#endif

#define END_RTOL 1e-9      /* a profile's end state within this fraction of the motion's scale */
#define ROUNDING 1e-14     /* and of the states' own size (their rounding) */
#define TIME_TOL 1e-12     /* [s] a phase this much negative is taken as empty */
#define LIMIT_RTOL 1e-9    /* the limits are met within this fraction */
#define NEWTON_STEPS 100
#define MAX_DEGREE 4
#define NO_ROOT_RTOL 1e-12 /* clearly_no_root: this far from zero, relative to the terms */

/* ------------------------------------------------------------------ polynomials */
static inline double horner(const double *c, int deg, double x) {
    double y = c[deg];
    for (int k = deg - 1; k >= 0; k--)
        y = y * x + c[k];
    return y;
}

static inline double magnitude(const double *c, int deg, double x) {
    /* the size of the terms at x: the scale of the rounding in horner */
    double y = fabs(c[deg]), ax = fabs(x);
    for (int k = deg - 1; k >= 0; k--)
        y = y * ax + fabs(c[k]);
    return y;
}

/* the root of c in [a, b], where c(a) = fa and c(b) have opposite signs: Newton's steps, a
 * bisection wherever a step leaves the bracket */
static double refine(const double *c, const double *d, int deg, double a, double b, double fa,
                     double fb, double tol) {
    double x = a - fa * (b - a) / (fb - fa); /* the secant's zero, inside the bracket */
    if (!(x > a && x < b))
        x = 0.5 * (a + b);
    for (int it = 0; it < NEWTON_STEPS; it++) {
        double f = horner(c, deg, x);
        if (f == 0.0)
            return x;
        if ((f < 0) == (fa < 0)) {
            a = x;
            fa = f;
        } else {
            b = x;
        }
        double df = horner(d, deg - 1, x);
        double next = df != 0.0 ? x - f / df : 0.5 * (a + b);
        if (!(next > a && next < b))
            next = 0.5 * (a + b);
        double step = fabs(next - x);
        x = next;
        if (step <= tol || b - a <= tol)
            break; /* a step below the tolerance: converged (quadratically, near a root) */
    }
    return x;
}

/* the real roots of c[0] + c[1] x + … + c[deg] x^deg in [lo, hi], ascending, and the points
 * where it touches zero without changing sign (within rounding): their count */
static int roots_in_tol(const double *c_in, int deg, double lo, double hi, double *out,
                       double rtol) {
    double c[MAX_DEGREE + 1];
    for (int k = 0; k <= deg; k++)
        c[k] = c_in[k];
    while (deg > 0 && c[deg] == 0.0)
        deg--;
    if (deg <= 0 || !(lo <= hi))
        return 0;
    if (deg == 1) {
        double r = -c[0] / c[1];
        if (r >= lo && r <= hi) {
            out[0] = r;
            return 1;
        }
        return 0;
    }
    if (deg == 2) { /* the roots without cancellation, and the vertex where it touches zero */
        double disc = c[1] * c[1] - 4 * c[2] * c[0];
        double r[2];
        int k = 0;
        if (disc > 0) {
            double h = -0.5 * (c[1] + copysign(sqrt(disc), c[1]));
            r[0] = h / c[2];
            r[1] = h != 0.0 ? c[0] / h : r[0];
            if (r[0] > r[1]) {
                double tmp = r[0];
                r[0] = r[1];
                r[1] = tmp;
            }
            k = 2;
        } else if (disc >= -1e-13 * (c[1] * c[1] + fabs(4 * c[2] * c[0]))) {
            r[0] = -c[1] / (2 * c[2]);
            k = 1;
        }
        int n = 0;
        for (int i = 0; i < k; i++)
            if (r[i] >= lo && r[i] <= hi && (n == 0 || r[i] > out[n - 1]))
                out[n++] = r[i];
        return n;
    }
    double d[MAX_DEGREE];
    for (int k = 1; k <= deg; k++)
        d[k - 1] = k * c[k];
    double pts[MAX_DEGREE + 2];
    int np = 0;
    pts[np++] = lo;
    np += roots_in_tol(d, deg - 1, lo, hi, pts + np, 1e-9); /* brackets: roughly */
    pts[np++] = hi;
    int n = 0;
    for (int i = 0; i < np; i++) {
        double x = pts[i], f = horner(c, deg, x);
        if (fabs(f) <= 1e-13 * magnitude(c, deg, x)) { /* a root at an end or a touch */
            if (n == 0 || x > out[n - 1])
                out[n++] = x;
            continue;
        }
        if (i + 1 < np) {
            double b = pts[i + 1], fb = horner(c, deg, b);
            if (fabs(fb) > 1e-13 * magnitude(c, deg, b) && (f < 0) != (fb < 0)) {
                double r = refine(c, d, deg, x, b, f, fb, rtol * (fabs(x) + fabs(b)) + 1e-300);
                if (n == 0 || r > out[n - 1])
                    out[n++] = r;
            }
        }
    }
    return n;
}

/* whether c (degree deg, 3 or 4) clearly keeps one sign on [lo, hi]: every coefficient of
 * r(s) = (1 + s)^deg c(lo + (hi − lo) / (1 + s)), s ≥ 0, has the same sign, by more than
 * rounding (Descartes' rule of signs on the interval: no root there). As c(x) = Σ r_k s^k /
 * (1 + s)^deg and Σ binom(deg, k) s^k = (1 + s)^deg, |c| ≥ min_k |r_k| / binom(deg, k) on the
 * interval; asked to exceed NO_ROOT_RTOL times the size of c's terms there, it leaves
 * roots_in_tol nothing to find, not even a touch (most of the plateau families' intervals hold no
 * root: this settles them without isolating the derivative's roots) */
static bool clearly_no_root(const double *c, int deg, double lo, double hi) {
    static const double binomial[2][5] = {{1, 3, 3, 1, 0}, {1, 4, 6, 4, 1}};
    double q[MAX_DEGREE + 1], r[MAX_DEGREE + 1], w = hi - lo;
    if (!(w >= 0) || !isfinite(w) || !isfinite(lo))
        return false;
    for (int k = 0; k <= deg; k++)
        q[k] = c[k];
    for (int i = 0; i < deg; i++) /* q(x) = c(x + lo) */
        for (int k = deg - 1; k >= i; k--)
            q[k] += lo * q[k + 1];
    double scale = 1.0, size = 0.0, power = 1.0, x = fabs(lo) + w;
    for (int k = 0; k <= deg; k++) { /* q(w t), reversed; and the terms' size */
        r[deg - k] = q[k] * scale;
        scale *= w;
        size += fabs(c[k]) * power;
        power *= 2 * x;
    }
    for (int i = 0; i < deg; i++) /* r(s) = t^deg q(w t) at t = 1 / (1 + s) */
        for (int k = deg - 1; k >= i; k--)
            r[k] += r[k + 1];
    double sign = r[0] > 0 ? 1.0 : -1.0;
    for (int k = 0; k <= deg; k++)
        if (!(sign * r[k] > NO_ROOT_RTOL * size * binomial[deg - 3][k]))
            return false;
    return true;
}

/* roots_in_tol to rounding */
static inline int roots_in(const double *c, int deg, double lo, double hi, double *out) {
    if (deg >= 3 && c[deg] != 0.0 && clearly_no_root(c, deg, lo, hi))
        return 0;
    return roots_in_tol(c, deg, lo, hi, out, 1e-15);
}

/* ------------------------------------------------------------------ profiles */
typedef struct {
    double p0, v0, a0, p1, v1, a1, V, A, J;
} problem_t;

static inline void integrate(double *p, double *v, double *a, double j, double t) {
    *p += t * (*v + t * (*a / 2 + t * j / 6));
    *v += t * (*a + t * j / 2);
    *a += j * t;
}

/* the duration of the phases (jerk js[i] for ts[i]) if they form a valid profile of q shorter
 * than `best`, else INFINITY */
static double profile(const problem_t *q, const double *js, const double *ts, int n,
                      double best) {
    double total = 0.0;
    for (int i = 0; i < n; i++) {
        if (!(ts[i] >= -TIME_TOL))
            return INFINITY; /* negative, or NaN */
        total += ts[i] > 0 ? ts[i] : 0.0;
    }
    if (!(total < best))
        return INFINITY; /* no shorter: its validity does not matter */
    double vlim = q->V * (1 + LIMIT_RTOL), alim = q->A * (1 + LIMIT_RTOL);
    double p = q->p0, v = q->v0, a = q->a0;
    for (int i = 0; i < n; i++) {
        double t = ts[i], j = js[i];
        if (t <= 0.0)
            continue;
        if (j != 0.0) { /* the velocity's extremum inside the phase */
            double tau = -a / j;
            if (tau > 0 && tau < t && fabs(v + tau * (a + tau * j / 2)) > vlim)
                return INFINITY;
        }
        integrate(&p, &v, &a, j, t);
        if (fabs(a) > alim || fabs(v) > vlim)
            return INFINITY;
    }
    /* the end state within END_RTOL of what the motion can change in its duration (a
     * tolerance of its own scale: a miss that is small only in absolute terms is a miss) */
    double ptol = END_RTOL * (q->V * total + fabs(q->p1 - q->p0)) +
                  ROUNDING * (fabs(q->p0) + fabs(q->p1));
    double vtol = END_RTOL * (q->A * total + fabs(q->v1 - q->v0)) + ROUNDING * q->V;
    double atol = END_RTOL * (q->J * total + fabs(q->a1 - q->a0)) + ROUNDING * q->A;
    if (!(fabs(p - q->p1) <= ptol && fabs(v - q->v1) <= vtol && fabs(a - q->a1) <= atol))
        return INFINITY;
    return total;
}

/* +J, (plateau), −J from (v0, a0) to (vt, 0), vt reachable without overshoot: t[0..2]. A state
 * the entry check accepts beyond the boundary |v| + a²/(2J) = vt (by up to vt · LIMIT_RTOL)
 * overshoots vt by as much: its peak is a0 (or 0) */
static bool half(double v0, double a0, double vt, double A, double J, double *t) {
    double dv = vt - v0, s = (2 * J * dv + a0 * a0) / 2, slack = J * vt * LIMIT_RTOL;
    if (!(s >= -slack))
        return false;
    double peak = sqrt(fmax(s, 0.0));
    if (peak < a0) {
        if (!(a0 * a0 - peak * peak <= 2 * slack))
            return false;
        peak = a0;
    }
    if (peak <= A) {
        t[0] = fmax((peak - a0) / J, 0.0);
        t[1] = 0.0;
        t[2] = peak / J;
    } else {
        t[0] = (A - a0) / J;
        t[1] = (dv - (2 * A * A - a0 * a0) / (2 * J)) / A;
        t[2] = A / J;
    }
    return true;
}

static double cruise(const problem_t *q, double best) {
    double J = q->J, first[3], second[3];
    if (!half(q->v0, q->a0, q->V, q->A, J, first) || !half(q->v1, -q->a1, q->V, q->A, J, second))
        return best;
    double js[7] = {J, 0, -J, 0, -J, 0, J};
    double ts[7] = {first[0], first[1], first[2], 0, second[2], second[1], second[0]};
    if (!(ts[0] + ts[1] + ts[2] + ts[4] + ts[5] + ts[6] < best))
        return best; /* the halves alone are no shorter */
    double p = q->p0, v = q->v0, a = q->a0; /* where the first half ends */
    for (int i = 0; i < 3; i++)
        integrate(&p, &v, &a, js[i], ts[i]);
    double r = 0.0, w = q->V, b = 0.0; /* what the second half covers */
    for (int i = 4; i < 7; i++)
        integrate(&r, &w, &b, js[i], ts[i]);
    ts[3] = (q->p1 - p - r) / q->V;
    return fmin(best, profile(q, js, ts, 7, best));
}

/* [lo, hi] without the open interval (−r, r) (r ≤ 0: nothing removed): up to two intervals */
static int outside(double lo, double hi, double r, double *ends) {
    if (!(lo <= hi))
        return 0;
    if (!(r > 0)) {
        ends[0] = lo;
        ends[1] = hi;
        return 1;
    }
    int n = 0;
    if (lo <= -r) {
        ends[2 * n] = lo;
        ends[2 * n + 1] = fmin(hi, -r);
        n++;
    }
    if (hi >= r) {
        ends[2 * n] = fmax(lo, r);
        ends[2 * n + 1] = hi;
        n++;
    }
    return n;
}

/* no plateau: +J to x, −J to y, +J to a1, with x² − y² = K (the velocity equation); the end
 * position a quartic in y once x is eliminated. T = (2 (x − y) + a1 − a0) / J decreases with y
 * where x = +√(y² + K) and increases where x = −√(y² + K): each interval's least T is at one
 * end, and an interval that cannot beat `best` is not searched. */
static double peak_trough(const problem_t *q, double best) {
    double p0 = q->p0, v0 = q->v0, a0 = q->a0, a1 = q->a1, A = q->A, J = q->J;
    double dv = q->v1 - v0, dp = p0 - q->p1;
    double K = (2 * J * dv + a0 * a0 - a1 * a1) / 2;
    if (A * A - K < 0)
        return best; /* |x| ≤ A needs y² ≤ A² − K */
    double reach = sqrt(A * A - K), ends[4];
    int parts = outside(fmax(-A, -reach), fmin(fmin(a1, A), reach), K < 0 ? sqrt(-K) : 0, ends);
    double least[2];
    bool any = false;
    for (int part = 0; part < parts; part++) {
        double lo = ends[2 * part], hi = ends[2 * part + 1];
        double up = (2 * (sqrt(fmax(hi * hi + K, 0)) - hi) + a1 - a0) / J;
        double down = K <= 0 ? (2 * (-sqrt(fmax(lo * lo + K, 0)) - lo) + a1 - a0) / J : INFINITY;
        least[part] = fmin(up, down);
        any |= least[part] < best;
    }
    if (!any)
        return best;
    double c0 = (6 * J * J * dp - 6 * J * a0 * v0 + 6 * J * a1 * v0 + 6 * K * a1 +
                 2 * a0 * a0 * a0 - 3 * a0 * a0 * a1 + a1 * a1 * a1) / 6;
    double c1 = a0 * a0 - 2 * J * v0 - 2 * K, d0 = 2 * J * v0 + K - a0 * a0;
    /* P0(y) = c0 + c1 y − y³, P1(y) = d0 + y²: the position condition P0 + x P1 = 0, and
     * R = P0² − (y² + K) P1² (its y⁶ and y⁵ terms cancel) */
    double R[5] = {c0 * c0 - K * d0 * d0, 2 * c0 * c1, c1 * c1 - d0 * d0 - 2 * K * d0, -2 * c0,
                   -(2 * c1 + 2 * d0 + K)};
    double js[3] = {J, -J, J}, roots[MAX_DEGREE + 2];
    for (int part = 0; part < parts; part++) {
        double lo = ends[2 * part], hi = ends[2 * part + 1];
        if (!(least[part] < best))
            continue;
        int n = roots_in(R, 4, lo, hi, roots);
        for (int i = 0; i < n; i++) {
            double y = roots[i], r = sqrt(fmax(y * y + K, 0));
            for (int sign = 1; sign >= -1; sign -= 2) {
                double x = sign * r;
                double ts[3] = {(x - a0) / J, (x - y) / J, (a1 - y) / J};
                best = fmin(best, profile(q, js, ts, 3, best));
            }
        }
    }
    return best;
}

/* the constant coefficient of the plateau families' quartics (times 2 A J²): `side` +1 for the
 * plateau at +A (the quartic in y), −1 for the one at −A (in x); they differ in the sign of the
 * terms that do not carry A (added one at a time, in the order of the expanded polynomial) */
static double plateau_constant(const problem_t *q, double side) {
    double v0 = q->v0, a0 = q->a0, a1 = q->a1, A = q->A, J = q->J;
    double dv = q->v1 - v0, dp = q->p0 - q->p1;
    double c = 12 * A * A * J * dv + 24 * A * A * J * v0 - 6 * A * A * a0 * a0 -
               6 * A * A * a1 * a1 + 24 * A * J * J * dp - 24 * A * J * a0 * v0 +
               24 * A * J * a1 * dv + 24 * A * J * a1 * v0 + 8 * A * a0 * a0 * a0 -
               8 * A * a1 * a1 * a1;
    c += side * (12 * J * J * dv * dv);
    c += side * (24 * J * J * dv * v0);
    c += side * (12 * J * a0 * a0 * v0);
    c -= side * (12 * J * a1 * a1 * dv);
    c -= side * (12 * J * a1 * a1 * v0);
    c -= side * (3 * a0 * a0 * a0 * a0);
    c += side * (3 * a1 * a1 * a1 * a1);
    return c / 12;
}

/* the phases of the plateau families at the root y (at +A) or x (at −A) of their quartic;
 * Z is Y or X, the least square of the root with a plateau */
typedef void (*phases_at)(const problem_t *q, double root, double Z, double *ts);

static void top_phases(const problem_t *q, double y, double Y, double *ts) {
    double A = q->A, J = q->J;
    ts[0] = (A - q->a0) / J;
    ts[1] = (y * y - Y) / (J * A);
    ts[2] = (A - y) / J;
    ts[3] = (q->a1 - y) / J;
}

static void bottom_phases(const problem_t *q, double x, double X, double *ts) {
    double A = q->A, J = q->J;
    ts[0] = (x - q->a0) / J;
    ts[1] = (x + A) / J;
    ts[2] = (x * x - X) / (J * A);
    ts[3] = (q->a1 + A) / J;
}

/* a plateau family's profiles at the roots of its quartic C in each of its intervals that can
 * beat `best` (`least`: the interval's least duration); the phases' jerks are J times `sign` */
static double plateau_roots(const problem_t *q, const double *C, const double *ends,
                            const double *least, int parts, const double *sign,
                            phases_at phases, double Z, double best) {
    double js[4] = {sign[0] * q->J, sign[1] * q->J, sign[2] * q->J, sign[3] * q->J};
    double roots[MAX_DEGREE + 2], ts[4];
    for (int part = 0; part < parts; part++) {
        if (!(least[part] < best))
            continue;
        int n = roots_in(C, 4, ends[2 * part], ends[2 * part + 1], roots);
        for (int i = 0; i < n; i++) {
            phases(q, roots[i], Z, ts);
            best = fmin(best, profile(q, js, ts, 4, best));
        }
    }
    return best;
}

/* a plateau at +A: +J to A, A for t2(y) ≥ 0, −J to y, +J to a1; a quartic in y. T(y) is a
 * convex quadratic with its vertex at y = A: on each interval its least value is at the upper
 * end. */
static double top(const problem_t *q, double best) {
    double v0 = q->v0, a0 = q->a0, v1 = q->v1, a1 = q->a1, A = q->A, J = q->J, dv = v1 - v0;
    double Y = (2 * A * A - a0 * a0 + a1 * a1 - 2 * J * dv) / 2; /* t2 ≥ 0: y² ≥ Y */
    if (Y > A * A)
        return best;
    double ends[4];
    int parts = outside(-A, fmin(a1, A), Y > 0 ? sqrt(Y) : 0, ends);
    double least[2];
    bool any = false;
    for (int part = 0; part < parts; part++) {
        double hi = ends[2 * part + 1];
        least[part] = (A - a0) / J + (hi * hi - Y) / (J * A) + (A - hi) / J + (a1 - hi) / J;
        any |= least[part] < best;
    }
    if (!any)
        return best;
    double C[5] = {plateau_constant(q, 1.0), -2 * A * (2 * J * v1 - a1 * a1),
                   A * A + 2 * J * v1 - a1 * a1, -2 * A, 1.0};
    static const double sign[4] = {1, 0, -1, 1};
    return plateau_roots(q, C, ends, least, parts, sign, top_phases, Y, best);
}

/* a plateau at −A: +J to x, −J to −A, −A for t6(x) ≥ 0, +J to a1; a quartic in x. T(x) is a
 * convex quadratic with its vertex at x = −A: least at each interval's lower end. */
static double bottom(const problem_t *q, double best) {
    double v0 = q->v0, a0 = q->a0, a1 = q->a1, A = q->A, J = q->J, dv = q->v1 - v0;
    double X = (2 * J * dv + a0 * a0 - a1 * a1 + 2 * A * A) / 2; /* t6 ≥ 0: x² ≥ X */
    if (X > A * A)
        return best;
    double ends[4];
    int parts = outside(fmax(a0, -A), A, X > 0 ? sqrt(X) : 0, ends);
    double least[2];
    bool any = false;
    for (int part = 0; part < parts; part++) {
        double lo = ends[2 * part];
        least[part] = (lo - a0) / J + (lo + A) / J + (lo * lo - X) / (J * A) + (a1 + A) / J;
        any |= least[part] < best;
    }
    if (!any)
        return best;
    double C[5] = {plateau_constant(q, -1.0), 2 * A * (2 * J * v0 - a0 * a0),
                   A * A + 2 * J * v0 - a0 * a0, 2 * A, 1.0};
    static const double sign[4] = {1, -1, 0, 1};
    return plateau_roots(q, C, ends, least, parts, sign, bottom_phases, X, best);
}

/* both plateaus: +J to A, A for t6 + delta, −J to −A, −A for t6, +J to a1. The end position is
 * the quadratic f(0) + c1 t6 + A t6² (the −J phase from A to −A changes no velocity), with
 * c1 = 2 v_a + 2 A delta + 2 A² / J, v_a the velocity where the +A plateau starts: its roots in
 * closed form, each polished by a Newton step on the integrated end position. */
static double both_end(const problem_t *q, const double *js, double *ts, double t6) {
    double p = q->p0, v = q->v0, a = q->a0;
    ts[3] = t6;
    ts[1] = t6 + ts[5];
    for (int i = 0; i < 5; i++)
        integrate(&p, &v, &a, js[i], ts[i]);
    return p - q->p1;
}

static double both(const problem_t *q, double best) {
    double a0 = q->a0, a1 = q->a1, A = q->A, J = q->J;
    double delta = (q->v1 - q->v0 - (a1 * a1 - a0 * a0) / (2 * J)) / A;
    double js[5] = {J, 0, -J, 0, J};
    double ts[6] = {(A - a0) / J, delta, 2 * A / J, 0.0, (a1 + A) / J, delta}; /* ts[5]: delta */
    if (!(ts[0] + ts[2] + ts[4] + fabs(delta) < best))
        return best; /* its least duration, both plateaus as short as they can be */
    double va = q->v0 + (A * A - a0 * a0) / (2 * J);
    double c0 = both_end(q, js, ts, 0.0), c1 = 2 * va + 2 * A * delta + 2 * A * A / J, c2 = A;
    double disc = c1 * c1 - 4 * c2 * c0;
    if (!(disc >= 0))
        return best;
    double h = -0.5 * (c1 + copysign(sqrt(disc), c1));
    double roots[2] = {h / c2, h != 0.0 ? c0 / h : h / c2};
    double lo = fmax(0.0, -delta);
    for (int i = 0; i < 2; i++) {
        double t6 = roots[i];
        if (!(t6 >= lo - 1e-9 * (1 + lo)))
            continue;
        for (int it = 0; it < 2; it++) { /* Newton on the integrated position */
            double d = c1 + 2 * c2 * t6;
            if (d == 0.0)
                break;
            t6 -= both_end(q, js, ts, t6) / d;
        }
        t6 = fmax(t6, lo);
        both_end(q, js, ts, t6);
        best = fmin(best, profile(q, js, ts, 5, best));
    }
    return best;
}

/* the shortest duration [s]; NaN outside the covered states or limits */
static double shortest(double p0, double v0, double a0, double p1, double v1, double a1, double V,
                       double A, double J) {
    if (!(V > 0 && A > 0 && J > 0 && isfinite(V) && isfinite(A) && isfinite(J)))
        return NAN;
    double vtol = V * LIMIT_RTOL, atol = A * LIMIT_RTOL;
    if (!(fabs(a0) <= A + atol && fabs(a1) <= A + atol &&
          fabs(v0) + a0 * a0 / (2 * J) <= V + vtol && fabs(v1) + a1 * a1 / (2 * J) <= V + vtol &&
          isfinite(p0) && isfinite(p1)))
        return NAN;
    /* the same state at both ends: no time at rest (the joint stays); moving, ruckig's number
     * is the shortest motion away and back (the other joints of a segment take time), whose
     * position condition is degenerate here (every coefficient of the quartic vanishes): NaN */
    if (p0 == p1 && v0 == v1 && a0 == a1)
        return v0 == 0.0 && a0 == 0.0 ? 0.0 : NAN;
    /* the direction of the move first (its profiles are the likely shortest, and bound the
     * other direction's) */
    double s0 = p1 >= p0 ? 1.0 : -1.0;
    problem_t q[2] = {{s0 * p0, s0 * v0, s0 * a0, s0 * p1, s0 * v1, s0 * a1, V, A, J},
                      {-s0 * p0, -s0 * v0, -s0 * a0, -s0 * p1, -s0 * v1, -s0 * a1, V, A, J}};
    double best = INFINITY;
    for (int s = 0; s < 2; s++) /* the closed forms first: their duration bounds the rest */
        best = both(&q[s], cruise(&q[s], best));
    for (int s = 0; s < 2; s++)
        best = peak_trough(&q[s], bottom(&q[s], top(&q[s], best)));
    return isfinite(best) ? best : NAN;
}

#endif
