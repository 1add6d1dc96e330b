/* The fastest plan's exact choices over tables of joints' own durations.
 *
 * The search (dhkin.traj._fastest_search, dhkin.traj._fastest_pairs) moves one via, or two
 * neighbouring vias, to grid states chosen per joint. A segment lasts at least the longest of
 * its joints' own shortest durations, and each joint's own duration depends on that joint's two
 * boundary states alone, so with every joint's durations tabulated over the grid the choice
 * that minimises the sum of the segments' longest durations is exact. These are those choices:
 *
 * via_choices   one via, two segments: p_in, p_out (C, m) [s] the m joints' own durations in
 *               the segments before and after the via for each of C candidate states (row 0 the
 *               current one). For every threshold θ (each value of p_in in [least, current),
 *               least the largest over joints of their shortest), the second segment's least
 *               duration τ(θ) = max_j min{p_out[c, j] : p_in[c, j] ≤ θ}; the `tries` thresholds
 *               of the smallest θ + τ(θ) (ties: the smaller θ), shortest first, while
 *               θ + τ < current − gain. Each gives (θ, τ) and per joint the candidate that fits
 *               under both most tightly (the least of the larger relative slack), the current
 *               state where it fits.
 * pair_choices  two vias, three segments: first (n, C1), middle (n, C1, C2), last (n, C2) [s].
 *               For every pair of thresholds (θ0, θ2), values of first and last at which every
 *               joint has a state, θ1 = max_j min{middle[j, a, b] : first[j, a] ≤ θ0,
 *               last[j, b] ≤ θ2}; the `count` pairs of the smallest (θ0 + θ2) + θ1 (ties in
 *               index order), shortest first while finite, each giving per joint the (a, b) that
 *               fits under the three durations most tightly; a choice listed once.
 *
 * Both are exact over their tables: the first choice is the least sum over every choice of one
 * candidate per joint (tests/test_nativechoice.py checks it against every choice of small
 * tables). Slack and ties follow numpy's rules (the first least index; NaN, from a threshold of
 * 0 s, counts as least), so the choices are the ones the search's tables always gave; a NaN
 * duration in a table (the search's hold none: ruckig plans the rows the kernel leaves) never
 * fits. Around them, the steps that plan their own tables with the one-joint kernel (_jerk.h):
 *
 * via_step       a one-via step: the columns of the joints near the slowest planned first, a
 *                kept joint's when a choice does not fit it; the choices to try, in order (a
 *                NaN row is handed back for the caller to plan);
 * single_move    the next move of one joint (its velocity or acceleration by ± h of its limit)
 *                that the joints' own durations leave a gain for;
 * first_bounds   per candidate state of a via, a lower bound of its two segments' durations;
 * chain_choices  a chain round over every via: the budget descent, the chains within the
 *                budgets, then one joint at a time its best chain by dynamic programming (the
 *                totals summed in numpy's pairwise order, so they compare as numpy's did).
 *
 * Plain IEEE 754 double arithmetic, no fused multiply-add; the GIL is released while choosing.
 */
#define PY_SSIZE_T_CLEAN
#include <Python.h>
#define NPY_NO_DEPRECATED_API NPY_2_0_API_VERSION
#include <numpy/arrayobject.h>

#include <float.h>
#include <math.h>
#include <stdbool.h>
#include <stdint.h>
#include <stdlib.h>

#include "../_cargs.h"
#include "_jerk.h"

#if defined(__clang__)
#pragma STDC FP_CONTRACT OFF
#endif

#define MAX_TRIES 64 /* the most choices asked for at once */

/* numpy's maximum: NaN if either is */
static inline double nmax(double x, double y) {
    if (x != x || y != y)
        return NAN;
    return x > y ? x : y;
}

/* whether s is a new least after `best` in numpy's argmin (NaN is least, the first kept) */
static inline bool less_than(double s, double best) {
    if (best != best)
        return false;
    return s != s || s < best;
}

static int compare_doubles(const void *x, const void *y) {
    double a = *(const double *)x, b = *(const double *)y;
    return (a > b) - (a < b);
}

/* sorts v (no NaN) and removes repeats: the count left */
static npy_intp unique(double *v, npy_intp count) {
    if (count == 0)
        return 0;
    qsort(v, (size_t)count, sizeof *v, compare_doubles);
    npy_intp out = 1;
    for (npy_intp i = 1; i < count; i++)
        if (v[i] != v[out - 1])
            v[out++] = v[i];
    return out;
}

typedef struct {
    double value;
    npy_intp index;
} keyed_t;

/* ascending by value (NaN last), ties by index: numpy's stable order */
static int compare_keyed(const void *x, const void *y) {
    const keyed_t *a = x, *b = y;
    bool na = a->value != a->value, nb = b->value != b->value;
    if (na != nb)
        return na ? 1 : -1;
    if (!na && a->value != b->value)
        return a->value < b->value ? -1 : 1;
    return (a->index > b->index) - (a->index < b->index);
}

/* k into the `count` smallest kept so far (ascending, NaN largest, ties by index) */
static void keep(keyed_t *kept, npy_intp *have, npy_intp count, keyed_t k) {
    if (*have == count && compare_keyed(&k, &kept[*have - 1]) >= 0)
        return;
    npy_intp at = *have < count ? (*have)++ : count - 1;
    while (at > 0 && compare_keyed(&k, &kept[at - 1]) < 0) {
        kept[at] = kept[at - 1];
        at--;
    }
    kept[at] = k;
}

/* the `count` smallest of v (NaN largest), ties by index, into order: how many */
static npy_intp smallest(const double *v, npy_intp size, npy_intp count, npy_intp *order) {
    keyed_t kept[MAX_TRIES];
    npy_intp have = 0;
    for (npy_intp i = 0; i < size; i++)
        keep(kept, &have, count, (keyed_t){v[i], i});
    for (npy_intp i = 0; i < have; i++)
        order[i] = kept[i].index;
    return have;
}

/* ------------------------------------------------------------------ one via */
typedef struct {
    npy_intp C, m;
    const double *in, *out; /* (C, m) */
} via_t;

/* the thresholds and their second segments' least durations: how many */
static npy_intp via_totals(const via_t *t, double current, double *theta, double *tau,
                           keyed_t *sorted, npy_intp *at, double *run) {
    npy_intp C = t->C, m = t->m;
    double least = -INFINITY;
    for (npy_intp j = 0; j < m; j++) {
        double low = INFINITY;
        for (npy_intp c = 0; c < C; c++)
            low = fmin(low, t->in[c * m + j]);
        least = fmax(least, low);
    }
    npy_intp count = 0;
    for (npy_intp k = 0; k < C * m; k++)
        if (t->in[k] >= least && t->in[k] < current)
            theta[count++] = t->in[k];
    count = unique(theta, count);
    for (npy_intp j = 0; j < m; j++) { /* each joint's candidates by their first duration */
        for (npy_intp c = 0; c < C; c++)
            sorted[j * C + c] = (keyed_t){t->in[c * m + j], c};
        qsort(sorted + j * C, (size_t)C, sizeof *sorted, compare_keyed);
        at[j] = 0;
        run[j] = INFINITY;
    }
    for (npy_intp i = 0; i < count; i++) { /* every joint's least second under θ, θ rising */
        double most = -INFINITY;
        for (npy_intp j = 0; j < m; j++) {
            const keyed_t *s = sorted + j * C;
            while (at[j] < C && s[at[j]].value <= theta[i]) {
                run[j] = fmin(run[j], t->out[s[at[j]].index * m + j]);
                at[j]++;
            }
            most = fmax(most, run[j]);
        }
        tau[i] = most;
    }
    return count;
}

/* per joint the candidate fitting under (th, to) most tightly, the current one where it fits */
static void via_fit(const via_t *t, double th, double to, int64_t *choice) {
    for (npy_intp j = 0; j < t->m; j++) {
        double best = INFINITY;
        int64_t which = 0;
        for (npy_intp c = 0; c < t->C; c++) {
            double pi = t->in[c * t->m + j], po = t->out[c * t->m + j], s = INFINITY;
            if (pi <= th && po <= to)
                s = c == 0 ? -1.0 : nmax((th - pi) / th, (to - po) / to);
            if (c == 0 || less_than(s, best)) {
                best = s;
                which = (int64_t)c;
            }
        }
        choice[j] = which;
    }
}

/* the buffers of via_choose for up to `cells` entries of a table and `n` joints */
typedef struct {
    double *theta, *tau, *total, *run;
    keyed_t *sorted;
    npy_intp *at;
} via_work_t;

static bool via_work_alloc(via_work_t *w, npy_intp cells, npy_intp n) {
    w->theta = malloc(sizeof(double) * (size_t)(3 * cells + n));
    w->sorted = malloc(sizeof(keyed_t) * (size_t)cells);
    w->at = malloc(sizeof(npy_intp) * (size_t)n);
    if (w->theta == NULL || w->sorted == NULL || w->at == NULL)
        return false;
    w->tau = w->theta + cells;
    w->total = w->tau + cells;
    w->run = w->total + cells;
    return true;
}

static void via_work_free(via_work_t *w) {
    free(w->theta);
    free(w->sorted);
    free(w->at);
}

/* the shortest `tries` choices at one via (see via_choices): how many were written, each as
 * its durations (θ, τ) and per joint its candidate */
static npy_intp via_choose(const via_t *t, double current, double gain, npy_intp tries,
                           int64_t *choice, double *durations, via_work_t *w) {
    npy_intp count = via_totals(t, current, w->theta, w->tau, w->sorted, w->at, w->run);
    for (npy_intp i = 0; i < count; i++)
        w->total[i] = w->theta[i] + w->tau[i];
    npy_intp order[MAX_TRIES], kept = 0;
    npy_intp have = smallest(w->total, count, tries, order);
    for (npy_intp i = 0; i < have; i++) {
        double th = w->theta[order[i]], to = w->tau[order[i]];
        if (!(th + to < current - gain))
            break;
        durations[2 * kept] = th;
        durations[2 * kept + 1] = to;
        via_fit(t, th, to, choice + kept * t->m);
        kept++;
    }
    return kept;
}

/* one via step: the joints' tables planned as the choice needs them, and the choices to try */
typedef struct {
    npy_intp C, n;
    const double *q, *ends, *V, *A, *limits; /* (3, n), (4, n), (C − 1, n) twice, (3, n) */
    double *t[2];                            /* t_in, t_out (C, n); row 0 the current state's */
    uint8_t *known;                          /* (2, n): the columns planned */
} step_t;

/* plans the unknown columns of the planned joints: the rows planned; *missing: any NaN */
static npy_intp step_plan(step_t *s, const bool *planned, bool *missing) {
    npy_intp C = s->C, n = s->n, rows = 0;
    const double *q = s->q, *e = s->ends, *lim = s->limits;
    for (int side = 0; side < 2; side++)
        for (npy_intp j = 0; j < n; j++) {
            if (!planned[j] || s->known[side * n + j])
                continue;
            s->known[side * n + j] = 1;
            for (npy_intp r = 1; r < C; r++) {
                double v = s->V[(r - 1) * n + j], a = s->A[(r - 1) * n + j], d;
                if (side == 0)
                    d = shortest(q[j], e[j], e[n + j], q[n + j], v, a, lim[j], lim[n + j],
                                 lim[2 * n + j]);
                else
                    d = shortest(q[n + j], v, a, q[2 * n + j], e[2 * n + j], e[3 * n + j], lim[j],
                                 lim[n + j], lim[2 * n + j]);
                s->t[side][r * n + j] = d;
                *missing |= d != d;
            }
            rows += C - 1;
        }
    return rows;
}

/* the choices a via step tries, in order (module header of dhkin.traj._fastest_search, step 2):
 * the joints near the slowest of a segment (`relevant` of its own duration) planned at first,
 * the others kept; a choice that a kept joint does not fit is made again with that joint
 * planned too. Returns how many were written to picks (−1: a planned row is NaN, the rows
 * planned so far marked known), and adds the rows planned to *rows */
static npy_intp step_choices(step_t *s, double current, double gain, double relevant,
                             npy_intp tries, int64_t *picks, npy_intp capacity, npy_intp *rows,
                             bool *planned, double *in, double *out, int64_t *choice,
                             double *durations, via_work_t *work) {
    npy_intp C = s->C, n = s->n, emitted = 0;
    const double *d_in = s->t[0], *d_out = s->t[1];
    double most_in = -INFINITY, most_out = -INFINITY;
    for (npy_intp j = 0; j < n; j++) {
        most_in = nmax(most_in, d_in[j]); /* numpy's max, as first_bounds */
        most_out = nmax(most_out, d_out[j]);
    }
    for (npy_intp j = 0; j < n; j++)
        planned[j] = d_in[j] >= relevant * most_in || d_out[j] >= relevant * most_out;
    for (;;) {
        bool missing = false;
        *rows += step_plan(s, planned, &missing);
        if (missing)
            return -1;
        npy_intp m = 0;
        for (npy_intp j = 0; j < n; j++)
            m += planned[j];
        for (npy_intp j = 0, k = 0; j < n; j++) /* the planned joints' columns, side by side */
            if (planned[j]) {
                for (npy_intp r = 0; r < C; r++) {
                    in[r * m + k] = s->t[0][r * n + j];
                    out[r * m + k] = s->t[1][r * n + j];
                }
                k++;
            }
        via_t t = {C, m, in, out};
        npy_intp count = via_choose(&t, current, gain, tries, choice, durations, work);
        bool again = false;
        for (npy_intp c = 0; c < count && !again; c++) {
            double th = durations[2 * c], to = durations[2 * c + 1];
            for (npy_intp j = 0; j < n; j++)
                if (!planned[j] && (d_in[j] > th || d_out[j] > to)) {
                    planned[j] = true; /* a kept joint that does not fit */
                    again = true;
                }
            if (again || emitted == capacity)
                break;
            for (npy_intp j = 0, k = 0; j < n; j++)
                picks[emitted * n + j] = planned[j] ? choice[c * m + k++] : 0;
            emitted++;
        }
        if (!again)
            return emitted;
    }
}

/* ------------------------------------------------------------------ one joint's moves */
/* Python's max and min of two floats: the first unless the second is larger (smaller) */
static inline double pymax(double x, double y) { return y > x ? y : x; }
static inline double pymin(double x, double y) { return y < x ? y : x; }

typedef struct {
    npy_intp n;
    const double *q, *ends, *x, *limits; /* (3, n), (4, n), (2, n) box coordinates, (4, n) */
    const double *d_in, *d_out;          /* (n,) every joint's own durations now */
    double total, gain, safety, h;
} single_t;

/* the longest of the other joints' durations d (0 for none) */
static double others(const double *d, npy_intp n, npy_intp j) {
    double most = 0.0;
    bool any = false;
    for (npy_intp i = 0; i < n; i++)
        if (i != j) {
            most = any ? pymax(most, d[i]) : d[i];
            any = true;
        }
    return most;
}

/* the first move from (joint, move) = *at on that may shorten the via's two segments: true
 * with its box coordinates, *at left on it; rows: the kernel rows planned. A move whose
 * joint the kernel does not cover (NaN) is given as one that may (planned whole, it is judged
 * by ruckig's durations themselves) */
static bool single_next(const single_t *s, npy_intp *at, double *r_out, double *u_out,
                        npy_intp *rows) {
    npy_intp n = s->n;
    const double *vmax = s->limits, *amax = vmax + n, *jmax = amax + n, *cap_a = jmax + n;
    const double *q = s->q, *e = s->ends;
    for (npy_intp j = at[0]; j < n; j++, at[1] = 0) {
        double rest_in = others(s->d_in, n, j), rest_out = others(s->d_out, n, j);
        if (!(rest_in + rest_out < s->total - s->gain))
            continue; /* the other joints alone set both segments */
        double r0 = s->x[j], u0 = s->x[n + j];
        double a0 = u0 * cap_a[j];
        double v0 = r0 * (vmax[j] - a0 * a0 / (2.0 * jmax[j])) * s->safety;
        for (npy_intp move = at[1]; move < 4; move++) {
            double sign = move % 2 == 0 ? 1.0 : -1.0, v = v0, a = a0;
            if (move < 2)
                v += sign * s->h * vmax[j];
            else
                a = pymin(pymax(a + sign * s->h * amax[j], -cap_a[j]), cap_a[j]);
            double cap = (vmax[j] - a * a / (2.0 * jmax[j])) * s->safety;
            double r = pymin(pymax(v / cap, -1.0), 1.0), u = a / cap_a[j];
            if (r == r0 && u == u0)
                continue;
            double a2 = u * cap_a[j]; /* the state of those box coordinates */
            double v2 = r * (vmax[j] - a2 * a2 / (2.0 * jmax[j])) * s->safety;
            double d = shortest(q[j], e[j], e[n + j], q[n + j], v2, a2, vmax[j], amax[j], jmax[j]);
            (*rows)++;
            bool may = d != d;
            if (!may) {
                double first = pymax(rest_in, d);
                if (n == 1)
                    first = d;
                if (first + rest_out < s->total - s->gain) {
                    double d2 = shortest(q[n + j], v2, a2, q[2 * n + j], e[2 * n + j],
                                         e[3 * n + j], vmax[j], amax[j], jmax[j]);
                    (*rows)++;
                    may = d2 != d2 || first + pymax(rest_out, d2) < s->total - s->gain;
                }
            }
            if (may) {
                at[0] = j;
                at[1] = move;
                *r_out = r;
                *u_out = u;
                return true;
            }
        }
    }
    return false;
}

/* ------------------------------------------------------------------ two vias */
typedef struct {
    npy_intp n, C1, C2;
    const double *first, *middle, *last; /* (n, C1), (n, C1, C2), (n, C2) */
} pair_t;

/* the thresholds of one end segment: values of `d` (n, C) at which every joint has a state */
static npy_intp thresholds(const double *d, npy_intp n, npy_intp C, double *out) {
    double least = -INFINITY;
    for (npy_intp j = 0; j < n; j++) {
        double low = INFINITY;
        for (npy_intp c = 0; c < C; c++)
            low = fmin(low, d[j * C + c]);
        least = fmax(least, low);
    }
    npy_intp count = 0;
    for (npy_intp k = 0; k < n * C; k++)
        if (isfinite(d[k]) && d[k] >= least)
            out[count++] = d[k];
    return unique(out, count);
}

/* per joint and threshold, how many of its states' durations are at most it (`d` (n, C), the
 * thresholds ascending), and the order of the states by duration */
static void counts_below(const double *d, npy_intp n, npy_intp C, const double *th,
                         npy_intp count, keyed_t *sorted, npy_intp *below) {
    for (npy_intp j = 0; j < n; j++) {
        keyed_t *s = sorted + j * C;
        for (npy_intp c = 0; c < C; c++)
            s[c] = (keyed_t){d[j * C + c], c};
        qsort(s, (size_t)C, sizeof *s, compare_keyed);
        npy_intp at = 0;
        for (npy_intp i = 0; i < count; i++) {
            while (at < C && s[at].value <= th[i])
                at++;
            below[j * count + i] = at;
        }
    }
}

/* θ1 at the thresholds (i0, i2): the largest over joints of the least middle duration below
 * both (running: each joint's running minima, rows and cols: the states below each threshold) */
static double pair_theta1(const pair_t *t, const double *running, const npy_intp *rows,
                          const npy_intp *cols, npy_intp T0, npy_intp T2, npy_intp i0,
                          npy_intp i2) {
    double most = -INFINITY;
    for (npy_intp j = 0; j < t->n; j++) {
        npy_intp r = rows[j * T0 + i0] - 1, c = cols[j * T2 + i2] - 1;
        double v = running[(j * t->C1 + r) * t->C2 + c];
        most = v > most || v != v ? v : most; /* numpy's max: NaN wins */
    }
    return most;
}

/* per joint (a, b) fitting under (t0, t1, t2) most tightly */
static void pair_fit(const pair_t *t, double t0, double t1, double t2, int64_t *a, int64_t *b) {
    double d0 = fmax(t0, DBL_MIN), d1 = fmax(t1, DBL_MIN), d2 = fmax(t2, DBL_MIN);
    npy_intp C1 = t->C1, C2 = t->C2;
    for (npy_intp j = 0; j < t->n; j++) {
        /* numpy's argmin over every cell, an infinite score where a cell does not fit: such a
         * cell never wins after the first, so only the cells that fit are scored */
        double best = INFINITY;
        npy_intp which = 0;
        const double *last = t->last + j * C2;
        for (npy_intp r = 0; r < C1; r++) {
            double f = t->first[j * C1 + r];
            if (!(f <= t0))
                continue;
            const double *mid = t->middle + (j * C1 + r) * C2;
            for (npy_intp c = 0; c < C2; c++) {
                if (!(last[c] <= t2 && mid[c] <= t1))
                    continue;
                double s = nmax(nmax((t0 - f) / d0, (t2 - last[c]) / d2), (t1 - mid[c]) / d1);
                if (less_than(s, best)) {
                    best = s;
                    which = r * C2 + c;
                }
            }
        }
        a[j] = (int64_t)(which / C2);
        b[j] = (int64_t)(which % C2);
    }
}

/* ------------------------------------------------------------------ the whole chain */
/* numpy's argmax and argmin order: is s a new largest (least) after best (NaN wins, the first
 * kept) */
static inline bool more_than(double s, double best) {
    if (best != best)
        return false;
    return s != s || s > best;
}

/* numpy's maximum and minimum of two: NaN if either is */
static inline double nmin(double x, double y) {
    if (x != x || y != y)
        return NAN;
    return x < y ? x : y;
}

/* the sum of v in numpy's order (its pairwise summation: in turn below 8 values, 8 partial
 * sums up to 128, halves beyond), so totals compare as numpy's did */
static double pairwise_sum(const double *v, npy_intp n) {
    if (n < 8) {
        double sum = 0.0;
        for (npy_intp i = 0; i < n; i++)
            sum += v[i];
        return sum;
    }
    if (n <= 128) {
        double r[8];
        for (int k = 0; k < 8; k++)
            r[k] = v[k];
        npy_intp i = 8;
        for (; i < n - n % 8; i += 8)
            for (int k = 0; k < 8; k++)
                r[k] += v[i + k];
        double sum = ((r[0] + r[1]) + (r[2] + r[3])) + ((r[4] + r[5]) + (r[6] + r[7]));
        for (; i < n; i++)
            sum += v[i];
        return sum;
    }
    npy_intp half = n / 2;
    half -= half % 8;
    return pairwise_sum(v, half) + pairwise_sum(v + half, n - half);
}

typedef struct {
    npy_intp k, n;        /* vias (segments k − 1), joints */
    const npy_intp *size; /* candidates at each via */
    const double **tab;   /* per segment i, (size[i], size[i + 1], n): every joint's own
                           * duration between every pair of candidates */
    bool **back, **reach; /* per via (size[i], n): the end reachable from / reached at it */
    double *into, *onward, *theta, *run, *T, *value; /* work */
    keyed_t *sorted;
    npy_intp *at, *path, *from;
    double *cost_to, *cost_next;
} chain_t;

static inline double chain_cell(const chain_t *c, npy_intp i, npy_intp a, npy_intp b,
                                npy_intp j) {
    return c->tab[i][(a * c->size[i + 1] + b) * c->n + j];
}

/* reach[i + 1]: the candidates each joint reaches from reach[i] within `budget` */
static void chain_step(chain_t *c, npy_intp i, double budget) {
    npy_intp A = c->size[i], B = c->size[i + 1], n = c->n;
    for (npy_intp b = 0; b < B; b++)
        for (npy_intp j = 0; j < n; j++) {
            bool any = false;
            for (npy_intp a = 0; a < A && !any; a++)
                any = c->reach[i][a * n + j] && chain_cell(c, i, a, b, j) <= budget;
            c->reach[i + 1][b * n + j] = any;
        }
}

static void chain_backwards(chain_t *c, const double *T) {
    npy_intp n = c->n, last = c->k - 1;
    for (npy_intp x = 0; x < c->size[last] * n; x++)
        c->back[last][x] = true;
    for (npy_intp i = last - 1; i >= 0; i--) {
        npy_intp A = c->size[i], B = c->size[i + 1];
        for (npy_intp a = 0; a < A; a++)
            for (npy_intp j = 0; j < n; j++) {
                bool any = false;
                for (npy_intp b = 0; b < B && !any; b++)
                    any = chain_cell(c, i, a, b, j) <= T[i] && c->back[i + 1][b * n + j];
                c->back[i][a * n + j] = any;
            }
    }
}

/* budgets T lowered one at a time, or two neighbouring ones traded, while every joint keeps a
 * chain of candidates within them (dhkin.traj._fastest_chain, budget_descent) */
static void chain_descent(chain_t *c, double *T, double gain, npy_intp passes) {
    npy_intp n = c->n, segments = c->k - 1;
    for (npy_intp pass = 0; pass < passes; pass++) {
        bool improved = false;
        chain_backwards(c, T);
        for (npy_intp x = 0; x < c->size[0] * n; x++)
            c->reach[0][x] = true;
        for (npy_intp i = 0; i < segments; i++) {
            npy_intp A = c->size[i], B = c->size[i + 1];
            double least = -INFINITY;
            for (npy_intp j = 0; j < n; j++) {
                double low = INFINITY;
                for (npy_intp a = 0; a < A; a++) {
                    if (!c->reach[i][a * n + j])
                        continue;
                    for (npy_intp b = 0; b < B; b++)
                        if (c->back[i + 1][b * n + j])
                            low = nmin(low, chain_cell(c, i, a, b, j));
                }
                least = nmax(least, low);
            }
            if (least < T[i] - gain) {
                T[i] = least;
                improved = true;
            }
            if (i + 1 < segments) {
                npy_intp C2 = c->size[i + 2], count = 0;
                for (npy_intp b = 0; b < B; b++)
                    for (npy_intp j = 0; j < n; j++) {
                        double in = INFINITY, on = INFINITY;
                        for (npy_intp a = 0; a < A; a++)
                            if (c->reach[i][a * n + j])
                                in = nmin(in, chain_cell(c, i, a, b, j));
                        for (npy_intp e = 0; e < C2; e++)
                            if (c->back[i + 2][e * n + j])
                                on = nmin(on, chain_cell(c, i + 1, b, e, j));
                        c->into[b * n + j] = in;
                        c->onward[b * n + j] = on;
                        if (isfinite(in) && in <= T[i] + gain)
                            c->theta[count++] = in;
                    }
                count = unique(c->theta, count);
                if (count > 0) { /* per threshold θ, the least second budget every joint needs */
                    for (npy_intp j = 0; j < n; j++) {
                        keyed_t *s = c->sorted + j * B;
                        for (npy_intp b = 0; b < B; b++)
                            s[b] = (keyed_t){c->into[b * n + j], b};
                        qsort(s, (size_t)B, sizeof *s, compare_keyed);
                        c->at[j] = 0;
                        c->run[j] = INFINITY;
                    }
                    double best_sum = INFINITY, best_theta = 0.0, best_second = 0.0;
                    bool first = true;
                    for (npy_intp t = 0; t < count; t++) {
                        double second = -INFINITY;
                        for (npy_intp j = 0; j < n; j++) {
                            const keyed_t *s = c->sorted + j * B;
                            while (c->at[j] < B && s[c->at[j]].value <= c->theta[t]) {
                                c->run[j] = nmin(c->run[j], c->onward[s[c->at[j]].index * n + j]);
                                c->at[j]++;
                            }
                            second = nmax(second, c->run[j]);
                        }
                        double sum = c->theta[t] + second;
                        if (first || less_than(sum, best_sum)) {
                            best_sum = sum;
                            best_theta = c->theta[t];
                            best_second = second;
                            first = false;
                        }
                    }
                    if (best_theta + best_second < T[i] + T[i + 1] - gain) {
                        T[i] = best_theta;
                        T[i + 1] = best_second;
                        improved = true;
                    }
                }
            }
            chain_step(c, i, T[i]);
        }
        if (!improved)
            break;
    }
}

/* per joint a chain of candidates within the budgets T, using them most tightly */
static void chain_within(chain_t *c, const double *T, int64_t *chosen) {
    npy_intp n = c->n, segments = c->k - 1;
    for (npy_intp x = 0; x < c->size[0] * n; x++)
        c->reach[0][x] = true;
    for (npy_intp i = 0; i < segments; i++)
        chain_step(c, i, T[i]);
    for (npy_intp j = 0; j < n; j++) {
        npy_intp b = 0;
        chosen[segments * n + j] = 0;
        for (npy_intp i = segments - 1; i >= 0; i--) {
            npy_intp which = 0;
            double best = 0.0;
            bool any = false;
            for (npy_intp a = 0; a < c->size[i]; a++) {
                double d = chain_cell(c, i, a, b, j);
                if (!(c->reach[i][a * n + j] && d <= T[i]))
                    continue;
                if (!any || more_than(d, best)) {
                    best = d;
                    which = a;
                    any = true;
                }
            }
            b = which;
            chosen[i * n + j] = (int64_t)b;
        }
    }
}

/* the sum over segments of the slowest joint's duration of the chosen candidates */
static double chain_value(chain_t *c, const int64_t *chosen) {
    npy_intp n = c->n, segments = c->k - 1;
    for (npy_intp i = 0; i < segments; i++) {
        double most = -INFINITY;
        for (npy_intp j = 0; j < n; j++)
            most = nmax(most, chain_cell(c, i, chosen[i * n + j], chosen[(i + 1) * n + j], j));
        c->value[i] = most;
    }
    return pairwise_sum(c->value, segments);
}

/* one joint at a time, its best chain given the others (dynamic programming); chosen updated
 * in place: true if the total got shorter */
static bool chain_joints(chain_t *c, int64_t *chosen, double gain, double tie, npy_intp passes) {
    npy_intp n = c->n, segments = c->k - 1;
    double current = chain_value(c, chosen), start = current;
    for (npy_intp pass = 0; pass < passes; pass++) {
        bool changed = false;
        for (npy_intp j = 0; j < n; j++) {
            for (npy_intp i = 0; i < segments; i++) { /* the other joints' longest */
                double most = -INFINITY;
                for (npy_intp o = 0; o < n; o++)
                    if (o != j)
                        most = nmax(most, chain_cell(c, i, chosen[i * n + o],
                                                     chosen[(i + 1) * n + o], o));
                c->T[i] = n > 1 ? most : 0.0;
            }
            for (npy_intp a = 0; a < c->size[0]; a++)
                c->cost_to[a] = 0.0;
            npy_intp offset = 0;
            for (npy_intp i = 0; i < segments; i++) {
                npy_intp A = c->size[i], B = c->size[i + 1];
                double others = c->T[i];
                for (npy_intp b = 0; b < B; b++) {
                    double best = 0.0;
                    npy_intp which = 0;
                    for (npy_intp a = 0; a < A; a++) {
                        double own = chain_cell(c, i, a, b, j), cost = nmax(others, own);
                        if (isfinite(others))
                            cost = cost + tie * nmax(others - own, 0.0);
                        double total = c->cost_to[a] + cost;
                        if (a == 0 || less_than(total, best)) {
                            best = total;
                            which = a;
                        }
                    }
                    c->cost_next[b] = best;
                    c->from[offset + b] = which;
                }
                for (npy_intp b = 0; b < B; b++)
                    c->cost_to[b] = c->cost_next[b];
                offset += B;
            }
            npy_intp p = 0; /* the last via's one candidate, then back along the segments */
            for (npy_intp i = 0; i <= segments; i++)
                c->path[i] = chosen[i * n + j];
            for (npy_intp i = segments - 1; i >= 0; i--) {
                offset -= c->size[i + 1];
                p = c->from[offset + p];
                chosen[i * n + j] = (int64_t)p;
            }
            chosen[segments * n + j] = 0;
            double value = chain_value(c, chosen);
            if (value < current - gain) {
                current = value;
                changed = true;
            } else {
                for (npy_intp i = 0; i <= segments; i++)
                    chosen[i * n + j] = c->path[i];
            }
        }
        if (!changed)
            break;
    }
    return current < start - gain;
}

/* ------------------------------------------------------------------ entry points */
static PyArrayObject *arg(PyObject *obj, const char *fname, const char *name, int type, int ndim,
                          const npy_intp *shape, bool writable) {
    return dhkin_array_arg(obj, fname, name, type, ndim, shape, writable);
}

static PyObject *py_via_choices(PyObject *self, PyObject *const *args, Py_ssize_t nargs) {
    static const char *f = "via_choices";
    if (nargs != 6) {
        PyErr_Format(PyExc_TypeError,
                     "%s takes p_in, p_out, current, gain, choices and durations, got %zd "
                     "arguments",
                     f, nargs);
        return NULL;
    }
    PyArrayObject *in = arg(args[0], f, "p_in", NPY_FLOAT64, 2, NULL, false);
    if (in == NULL)
        return NULL;
    npy_intp C = PyArray_DIM(in, 0), m = PyArray_DIM(in, 1), shape[2] = {C, m};
    PyArrayObject *out = arg(args[1], f, "p_out", NPY_FLOAT64, 2, shape, false);
    double current, gain;
    if (out == NULL || !dhkin_double_arg(args[2], f, "current", &current) ||
        !dhkin_double_arg(args[3], f, "gain", &gain))
        return NULL;
    npy_intp cshape[2] = {-1, m};
    PyArrayObject *choices = arg(args[4], f, "choices", NPY_INT64, 2, cshape, true);
    if (choices == NULL)
        return NULL;
    npy_intp tries = PyArray_DIM(choices, 0), dshape[2] = {tries, 2};
    PyArrayObject *durations = arg(args[5], f, "durations", NPY_FLOAT64, 2, dshape, true);
    if (durations == NULL)
        return NULL;
    if (tries < 1 || tries > MAX_TRIES || C < 1 || m < 1) {
        PyErr_Format(PyExc_ValueError,
                     "%s: needs 1 to %d choices, a candidate and a joint (got %zd, %zd, %zd)", f,
                     MAX_TRIES, (Py_ssize_t)tries, (Py_ssize_t)C, (Py_ssize_t)m);
        return NULL;
    }
    via_t t = {C, m, PyArray_DATA(in), PyArray_DATA(out)};
    via_work_t work;
    if (!via_work_alloc(&work, C * m, m)) {
        via_work_free(&work);
        return PyErr_NoMemory();
    }
    npy_intp kept;
    Py_BEGIN_ALLOW_THREADS
    kept = via_choose(&t, current, gain, tries, PyArray_DATA(choices), PyArray_DATA(durations),
                      &work);
    Py_END_ALLOW_THREADS
    via_work_free(&work);
    return PyLong_FromSsize_t(kept);
}

/* the via of via_step and first_bounds from args[0..4]: q (3, n), ends (4, n), V and A (c, n),
 * limits (3, n), into *s (its tables C = c + 1 rows: the current state's first; left unset);
 * false with the error set */
static bool via_arguments(PyObject *const *args, const char *f, step_t *s) {
    static const char *names[5] = {"q", "ends", "V", "A", "limits"};
    PyArrayObject *q = arg(args[0], f, names[0], NPY_FLOAT64, 2, NULL, false);
    if (q == NULL)
        return false;
    npy_intp n = PyArray_DIM(q, 1), four[2] = {4, n}, three[2] = {3, n}, cands[2] = {-1, n};
    if (PyArray_DIM(q, 0) != 3 || n < 1) {
        PyErr_Format(PyExc_TypeError, "%s: q has the wrong shape", f);
        return false;
    }
    PyArrayObject *ends = arg(args[1], f, names[1], NPY_FLOAT64, 2, four, false);
    PyArrayObject *V = ends == NULL ? NULL : arg(args[2], f, names[2], NPY_FLOAT64, 2, cands, false);
    if (V == NULL)
        return false;
    npy_intp vshape[2] = {PyArray_DIM(V, 0), n};
    PyArrayObject *A = arg(args[3], f, names[3], NPY_FLOAT64, 2, vshape, false);
    PyArrayObject *limits =
        A == NULL ? NULL : arg(args[4], f, names[4], NPY_FLOAT64, 2, three, false);
    if (limits == NULL)
        return false;
    *s = (step_t){PyArray_DIM(V, 0) + 1, n, PyArray_DATA(q), PyArray_DATA(ends), PyArray_DATA(V),
                  PyArray_DATA(A), PyArray_DATA(limits), {NULL, NULL}, NULL};
    return true;
}

static PyObject *py_via_step(PyObject *self, PyObject *const *args, Py_ssize_t nargs) {
    static const char *f = "via_step";
    static const char *names[13] = {"q",       "ends", "V",        "A",     "limits",
                                    "current", "gain", "relevant", "tries", "t_in",
                                    "t_out",   "known", "picks"};
    if (nargs != 13) {
        PyErr_Format(PyExc_TypeError, "%s takes 13 arguments, got %zd", f, nargs);
        return NULL;
    }
    step_t st;
    double current, gain, relevant;
    if (!via_arguments(args, f, &st) || !dhkin_double_arg(args[5], f, "current", &current) ||
        !dhkin_double_arg(args[6], f, "gain", &gain) ||
        !dhkin_double_arg(args[7], f, "relevant", &relevant))
        return NULL;
    long tries = PyLong_AsLong(args[8]);
    if (tries == -1 && PyErr_Occurred())
        return NULL;
    npy_intp C = st.C, n = st.n, table[2] = {C, n}, two[2] = {2, n}, cands[2] = {-1, n};
    PyArrayObject *t_in = arg(args[9], f, names[9], NPY_FLOAT64, 2, table, true);
    PyArrayObject *t_out =
        t_in == NULL ? NULL : arg(args[10], f, names[10], NPY_FLOAT64, 2, table, true);
    PyArrayObject *known =
        t_out == NULL ? NULL : arg(args[11], f, names[11], NPY_UINT8, 2, two, true);
    PyArrayObject *picks =
        known == NULL ? NULL : arg(args[12], f, names[12], NPY_INT64, 2, cands, true);
    if (picks == NULL)
        return NULL;
    if (tries < 1 || tries > MAX_TRIES) {
        PyErr_Format(PyExc_ValueError, "%s: needs 1 to %d tries (got %ld)", f, MAX_TRIES, tries);
        return NULL;
    }
    st.t[0] = PyArray_DATA(t_in);
    st.t[1] = PyArray_DATA(t_out);
    st.known = PyArray_DATA(known);
    via_work_t work;
    size_t cells = (size_t)(C * n);
    bool *planned = malloc(sizeof(bool) * (size_t)n);
    double *in = malloc(sizeof(double) * 2 * cells + sizeof(double) * 2 * (size_t)tries);
    int64_t *choice = malloc(sizeof(int64_t) * (size_t)(tries * n));
    if (!via_work_alloc(&work, C * n, n) || planned == NULL || in == NULL || choice == NULL) {
        via_work_free(&work);
        free(planned);
        free(in);
        free(choice);
        return PyErr_NoMemory();
    }
    npy_intp count, rows = 0;
    Py_BEGIN_ALLOW_THREADS
    count = step_choices(&st, current, gain, relevant, (npy_intp)tries, PyArray_DATA(picks),
                         PyArray_DIM(picks, 0), &rows, planned, in, in + cells, choice,
                         in + 2 * cells, &work);
    Py_END_ALLOW_THREADS
    via_work_free(&work);
    free(planned);
    free(in);
    free(choice);
    return Py_BuildValue("nn", (Py_ssize_t)count, (Py_ssize_t)rows);
}

static PyObject *py_single_move(PyObject *self, PyObject *const *args, Py_ssize_t nargs) {
    static const char *f = "single_move";
    static const char *names[6] = {"q", "ends", "x", "limits", "d_in", "d_out"};
    if (nargs != 12) {
        PyErr_Format(PyExc_TypeError, "%s takes 12 arguments, got %zd", f, nargs);
        return NULL;
    }
    PyArrayObject *a[6];
    npy_intp n = -1;
    for (int i = 0; i < 6; i++) {
        static const npy_intp rows[6] = {3, 4, 2, 4, -1, -1};
        npy_intp shape[2] = {rows[i], n}, flat[1] = {n};
        a[i] = arg(args[i], f, names[i], NPY_FLOAT64, i < 4 ? 2 : 1, i < 4 ? shape : flat, false);
        if (a[i] == NULL)
            return NULL;
        if (i == 0) {
            n = PyArray_DIM(a[0], 1);
            if (PyArray_DIM(a[0], 0) != 3) {
                PyErr_Format(PyExc_TypeError, "%s: q has the wrong shape", f);
                return NULL;
            }
        }
    }
    single_t s = {n, PyArray_DATA(a[0]), PyArray_DATA(a[1]), PyArray_DATA(a[2]),
                  PyArray_DATA(a[3]), PyArray_DATA(a[4]), PyArray_DATA(a[5]), 0, 0, 0, 0};
    if (!dhkin_double_arg(args[6], f, "total", &s.total) ||
        !dhkin_double_arg(args[7], f, "gain", &s.gain) ||
        !dhkin_double_arg(args[8], f, "safety", &s.safety) ||
        !dhkin_double_arg(args[9], f, "h", &s.h))
        return NULL;
    Py_ssize_t joint = PyLong_AsSsize_t(args[10]), move;
    if (joint == -1 && PyErr_Occurred())
        return NULL;
    move = PyLong_AsSsize_t(args[11]);
    if (move == -1 && PyErr_Occurred())
        return NULL;
    if (joint < 0 || move < 0 || move > 4) {
        PyErr_Format(PyExc_ValueError, "%s: starts at joint %zd, move %zd; expected a joint of 0 "
                     "or more and a move from 0 to 4", f, joint, move);
        return NULL;
    }
    npy_intp at[2] = {joint, move}, rows = 0;
    double r = 0.0, u = 0.0;
    bool found;
    Py_BEGIN_ALLOW_THREADS
    found = single_next(&s, at, &r, &u, &rows);
    Py_END_ALLOW_THREADS
    if (!found)
        return Py_BuildValue("nnddn", (Py_ssize_t)-1, (Py_ssize_t)0, 0.0, 0.0, (Py_ssize_t)rows);
    return Py_BuildValue("nnddn", (Py_ssize_t)at[0], (Py_ssize_t)at[1], r, u, (Py_ssize_t)rows);
}

static PyObject *py_chain_choices(PyObject *self, PyObject *const *args, Py_ssize_t nargs) {
    static const char *f = "chain_choices";
    if (nargs != 6) {
        PyErr_Format(PyExc_TypeError,
                     "%s takes tables, gain, tie, descent_passes, joint_passes and chosen, got %zd "
                     "arguments",
                     f, nargs);
        return NULL;
    }
    if (!PyTuple_Check(args[0]) || PyTuple_GET_SIZE(args[0]) < 1) {
        PyErr_Format(PyExc_TypeError, "%s: tables must be a tuple of at least one array", f);
        return NULL;
    }
    npy_intp segments = PyTuple_GET_SIZE(args[0]), k = segments + 1, n = -1;
    double gain, tie;
    if (!dhkin_double_arg(args[1], f, "gain", &gain) || !dhkin_double_arg(args[2], f, "tie", &tie))
        return NULL;
    long passes[2];
    for (int i = 0; i < 2; i++) {
        passes[i] = PyLong_AsLong(args[3 + i]);
        if (passes[i] == -1 && PyErr_Occurred())
            return NULL;
        if (passes[i] < 0) {
            PyErr_Format(PyExc_ValueError, "%s: %s must be 0 or more, got %ld", f,
                         i == 0 ? "descent_passes" : "joint_passes", passes[i]);
            return NULL;
        }
    }
    npy_intp *size = malloc(sizeof(npy_intp) * (size_t)k);
    const double **tab = malloc(sizeof(double *) * (size_t)segments);
    if (size == NULL || tab == NULL) {
        free(size);
        free(tab);
        return PyErr_NoMemory();
    }
    for (npy_intp i = 0; i < segments; i++) {
        npy_intp shape[3] = {i == 0 ? -1 : size[i], -1, n};
        PyArrayObject *t = arg(PyTuple_GET_ITEM(args[0], i), f, "each of tables", NPY_FLOAT64, 3,
                               shape, false);
        if (t == NULL || (i == 0 && PyArray_DIM(t, 2) < 1) || PyArray_DIM(t, 0) < 1 ||
            PyArray_DIM(t, 1) < 1) {
            if (t != NULL)
                PyErr_Format(PyExc_ValueError,
                             "%s: table %zd has no candidate or no joint (shape %zd, %zd, %zd)", f,
                             (Py_ssize_t)i, (Py_ssize_t)PyArray_DIM(t, 0),
                             (Py_ssize_t)PyArray_DIM(t, 1), (Py_ssize_t)PyArray_DIM(t, 2));
            free(size);
            free(tab);
            return NULL;
        }
        if (i == 0) {
            size[0] = PyArray_DIM(t, 0);
            n = PyArray_DIM(t, 2);
        }
        size[i + 1] = PyArray_DIM(t, 1);
        tab[i] = PyArray_DATA(t);
    }
    npy_intp cshape[2] = {k, n};
    PyArrayObject *chosen = arg(args[5], f, "chosen", NPY_INT64, 2, cshape, true);
    if (chosen == NULL) {
        free(size);
        free(tab);
        return NULL;
    }
    int64_t *pick = PyArray_DATA(chosen);
    for (npy_intp i = 0; i < k; i++)
        for (npy_intp j = 0; j < n; j++)
            if (pick[i * n + j] < 0 || pick[i * n + j] >= size[i]) {
                PyErr_Format(PyExc_ValueError,
                             "%s: chosen[%zd, %zd] is %lld, not a candidate of that via (0 to "
                             "%zd)",
                             f, (Py_ssize_t)i, (Py_ssize_t)j, (long long)pick[i * n + j],
                             (Py_ssize_t)(size[i] - 1));
                free(size);
                free(tab);
                return NULL;
            }
    npy_intp cells = 0, largest = 0;
    for (npy_intp i = 0; i < k; i++) {
        cells += size[i];
        largest = size[i] > largest ? size[i] : largest;
    }
    chain_t c = {.k = k, .n = n, .size = size, .tab = tab};
    bool *flags = malloc(sizeof(bool) * (size_t)(2 * cells * n));
    c.back = malloc(sizeof(bool *) * (size_t)(2 * k));
    /* into, onward, theta (per candidate and joint), run (per joint), T (the other joints'
     * longest), value, budgets, T0 (per via), cost_to, cost_next (per candidate) */
    double *work = malloc(sizeof(double) * (size_t)(3 * largest * n + n + 4 * k + 2 * largest));
    c.sorted = malloc(sizeof(keyed_t) * (size_t)(largest * n));
    npy_intp *ints = malloc(sizeof(npy_intp) * (size_t)(n + k + cells));
    bool ok = flags != NULL && c.back != NULL && work != NULL && c.sorted != NULL && ints != NULL;
    int result = 0;
    if (ok) {
        c.reach = c.back + k;
        for (npy_intp i = 0, at = 0; i < k; i++) {
            c.back[i] = flags + at * n;
            c.reach[i] = flags + (cells + at) * n;
            at += size[i];
        }
        c.into = work;
        c.onward = c.into + largest * n;
        c.theta = c.onward + largest * n;
        c.run = c.theta + largest * n;
        c.T = c.run + n;
        c.value = c.T + k;
        double *budgets = c.value + k, *T0 = budgets + k;
        c.cost_to = T0 + k;
        c.cost_next = c.cost_to + largest;
        c.at = ints;
        c.path = c.at + n;
        c.from = c.path + k;
        Py_BEGIN_ALLOW_THREADS
        for (npy_intp i = 0; i < segments; i++) { /* the current chain: every via's first */
            double most = -INFINITY;
            for (npy_intp j = 0; j < n; j++)
                most = nmax(most, tab[i][j]);
            T0[i] = budgets[i] = most;
        }
        chain_descent(&c, budgets, gain, passes[0]);
        bool lowered = pairwise_sum(budgets, segments) < pairwise_sum(T0, segments) - gain;
        if (lowered)
            chain_within(&c, budgets, pick);
        bool improved = chain_joints(&c, pick, gain, tie, passes[1]);
        result = (lowered ? 1 : 0) | (improved ? 2 : 0);
        Py_END_ALLOW_THREADS
    }
    free(flags);
    free(c.back);
    free(work);
    free(c.sorted);
    free(ints);
    free(size);
    free(tab);
    if (!ok)
        return PyErr_NoMemory();
    return PyLong_FromLong(result);
}

/* first_bounds(q, ends, V, A, limits, d_in, d_out, relevant, bounds) -> rows: per candidate
 * state of one via, a lower bound of its two segments' durations */
static PyObject *py_first_bounds(PyObject *self, PyObject *const *args, Py_ssize_t nargs) {
    static const char *f = "first_bounds";
    if (nargs != 9) {
        PyErr_Format(PyExc_TypeError, "%s takes 9 arguments, got %zd", f, nargs);
        return NULL;
    }
    step_t st;
    if (!via_arguments(args, f, &st))
        return NULL;
    npy_intp n = st.n, c = st.C - 1, flat[1] = {n}, bshape[1] = {c};
    PyArrayObject *d_in = arg(args[5], f, "d_in", NPY_FLOAT64, 1, flat, false);
    PyArrayObject *d_out = d_in == NULL ? NULL : arg(args[6], f, "d_out", NPY_FLOAT64, 1, flat, false);
    double relevant;
    if (d_out == NULL || !dhkin_double_arg(args[7], f, "relevant", &relevant))
        return NULL;
    PyArrayObject *bounds = arg(args[8], f, "bounds", NPY_FLOAT64, 1, bshape, true);
    if (bounds == NULL)
        return NULL;
    size_t cells = (size_t)((c + 1) * n);
    double *t = malloc(sizeof(double) * 2 * cells);
    uint8_t *known = calloc((size_t)(2 * n), 1);
    bool *planned = malloc(sizeof(bool) * (size_t)n);
    if (t == NULL || known == NULL || planned == NULL) {
        free(t);
        free(known);
        free(planned);
        return PyErr_NoMemory();
    }
    st.t[0] = t;
    st.t[1] = t + cells;
    st.known = known;
    const double *din = PyArray_DATA(d_in), *dout = PyArray_DATA(d_out);
    double *out = PyArray_DATA(bounds);
    npy_intp rows;
    Py_BEGIN_ALLOW_THREADS
    double most_in = -INFINITY, most_out = -INFINITY;
    for (npy_intp j = 0; j < n; j++) {
        most_in = nmax(most_in, din[j]);
        most_out = nmax(most_out, dout[j]);
    }
    for (npy_intp j = 0; j < n; j++)
        planned[j] = din[j] >= relevant * most_in || dout[j] >= relevant * most_out;
    bool missing = false;
    rows = step_plan(&st, planned, &missing);
    for (npy_intp r = 1; r <= c; r++) {
        double first = -INFINITY, second = -INFINITY;
        for (npy_intp j = 0; j < n; j++)
            if (planned[j]) {
                first = nmax(first, st.t[0][r * n + j]);
                second = nmax(second, st.t[1][r * n + j]);
            }
        double bound = first + second;
        out[r - 1] = bound != bound ? -INFINITY : bound; /* not judged: to be planned whole */
    }
    Py_END_ALLOW_THREADS
    free(t);
    free(known);
    free(planned);
    return PyLong_FromSsize_t((Py_ssize_t)rows);
}

static PyObject *py_pair_choices(PyObject *self, PyObject *const *args, Py_ssize_t nargs) {
    static const char *f = "pair_choices";
    if (nargs != 6) {
        PyErr_Format(PyExc_TypeError,
                     "%s takes first, middle, last, a, b and totals, got %zd arguments", f,
                     nargs);
        return NULL;
    }
    PyArrayObject *first = arg(args[0], f, "first", NPY_FLOAT64, 2, NULL, false);
    if (first == NULL)
        return NULL;
    npy_intp n = PyArray_DIM(first, 0), C1 = PyArray_DIM(first, 1);
    npy_intp mshape[3] = {n, C1, -1};
    PyArrayObject *middle = arg(args[1], f, "middle", NPY_FLOAT64, 3, mshape, false);
    if (middle == NULL)
        return NULL;
    npy_intp C2 = PyArray_DIM(middle, 2), lshape[2] = {n, C2};
    PyArrayObject *last = arg(args[2], f, "last", NPY_FLOAT64, 2, lshape, false);
    npy_intp ashape[2] = {-1, n};
    PyArrayObject *a = last == NULL ? NULL : arg(args[3], f, "a", NPY_INT64, 2, ashape, true);
    if (a == NULL)
        return NULL;
    npy_intp count = PyArray_DIM(a, 0), bshape[2] = {count, n}, tshape[1] = {count};
    PyArrayObject *b = arg(args[4], f, "b", NPY_INT64, 2, bshape, true);
    PyArrayObject *totals = b == NULL ? NULL : arg(args[5], f, "totals", NPY_FLOAT64, 1, tshape, true);
    if (totals == NULL)
        return NULL;
    if (count < 1 || count > MAX_TRIES || n < 1 || C1 < 1 || C2 < 1) {
        PyErr_Format(PyExc_ValueError,
                     "%s: needs 1 to %d choices, a joint and a state at each via (got %zd, %zd, "
                     "%zd, %zd)",
                     f, MAX_TRIES, (Py_ssize_t)count, (Py_ssize_t)n, (Py_ssize_t)C1,
                     (Py_ssize_t)C2);
        return NULL;
    }
    pair_t t = {n, C1, C2, PyArray_DATA(first), PyArray_DATA(middle), PyArray_DATA(last)};
    size_t c1 = (size_t)(n * C1), c2 = (size_t)(n * C2);
    double *th0 = malloc(sizeof(double) * (c1 + 2 * c2 + (size_t)(n * C1 * C2)));
    keyed_t *s1 = malloc(sizeof(keyed_t) * (c1 + c2));
    npy_intp *rows = malloc(sizeof(npy_intp) * n * (c1 + c2));
    if (th0 == NULL || s1 == NULL || rows == NULL) {
        free(th0);
        free(s1);
        free(rows);
        return PyErr_NoMemory();
    }
    double *th2 = th0 + c1, *col_least = th2 + c2, *running = col_least + c2;
    keyed_t *s2 = s1 + c1;
    int64_t *pa = PyArray_DATA(a), *pb = PyArray_DATA(b);
    double *ptot = PyArray_DATA(totals);
    npy_intp kept_count = 0;
    Py_BEGIN_ALLOW_THREADS
    npy_intp T0 = thresholds(t.first, n, C1, th0), T2 = thresholds(t.last, n, C2, th2);
    if (T0 > 0 && T2 > 0) {
        npy_intp *cols = rows + n * T0;
        counts_below(t.first, n, C1, th0, T0, s1, rows);
        counts_below(t.last, n, C2, th2, T2, s2, cols);
        for (npy_intp j = 0; j < n; j++) { /* the least middle over the rows and columns below */
            double *R = running + j * C1 * C2;
            for (npy_intp r = 0; r < C1; r++)
                for (npy_intp c = 0; c < C2; c++) {
                    double v = t.middle[(j * C1 + s1[j * C1 + r].index) * C2 +
                                        s2[j * C2 + c].index];
                    if (r > 0)
                        v = fmin(v, R[(r - 1) * C2 + c]);
                    if (c > 0)
                        v = fmin(v, R[r * C2 + c - 1]);
                    R[r * C2 + c] = v;
                }
        }
        /* θ1 falls as either threshold rises: its least is at the largest two, and a sum
         * can be no smaller than θ0 + θ2 + that (θ2 rising: the rest of a row is no shorter) */
        double least = pair_theta1(&t, running, rows, cols, T0, T2, T0 - 1, T2 - 1);
        for (npy_intp i2 = 0; i2 < T2; i2++)
            col_least[i2] = pair_theta1(&t, running, rows, cols, T0, T2, T0 - 1, i2);
        keyed_t kept[MAX_TRIES];
        npy_intp have = 0;
        for (npy_intp i0 = 0; i0 < T0; i0++) {
            if (have == count && th0[i0] + th2[0] + least > kept[count - 1].value)
                break; /* this row and the rows after it (θ0 rising) */
            /* along the row θ1 falls to its least at the last column: a sum in it is no
             * smaller than θ0 + θ2 + that, a tighter bound than the whole table's least */
            double row_least = pair_theta1(&t, running, rows, cols, T0, T2, i0, T2 - 1);
            for (npy_intp i2 = 0; i2 < T2; i2++) {
                if (have == count) {
                    double worst = kept[count - 1].value, base = th0[i0] + th2[i2];
                    if (base + row_least > worst)
                        break;
                    if (base + col_least[i2] > worst)
                        continue; /* down the column θ1 falls to col_least at the last row */
                }
                double sum = th0[i0] + th2[i2] + pair_theta1(&t, running, rows, cols, T0, T2, i0, i2);
                keep(kept, &have, count, (keyed_t){sum, i0 * T2 + i2});
            }
        }
        for (npy_intp i = 0; i < have; i++) {
            npy_intp flat = kept[i].index, i0 = flat / T2, i2 = flat % T2;
            if (!isfinite(kept[i].value))
                break;
            int64_t *ra = pa + kept_count * n, *rb = pb + kept_count * n;
            double th1 = pair_theta1(&t, running, rows, cols, T0, T2, i0, i2);
            pair_fit(&t, th0[i0], th1, th2[i2], ra, rb);
            bool seen = false;
            for (npy_intp e = 0; e < kept_count && !seen; e++) {
                seen = true;
                for (npy_intp j = 0; j < n && seen; j++)
                    seen = pa[e * n + j] == ra[j] && pb[e * n + j] == rb[j];
            }
            if (!seen)
                ptot[kept_count++] = kept[i].value;
        }
    }
    Py_END_ALLOW_THREADS
    free(th0);
    free(s1);
    free(rows);
    return PyLong_FromSsize_t(kept_count);
}

static PyMethodDef methods[] = {
    {"first_bounds", (PyCFunction)(void (*)(void))py_first_bounds, METH_FASTCALL,
     "first_bounds(q, ends, V, A, limits, d_in, d_out, relevant, bounds) -> rows: for each\n"
     "candidate state (V, A) (C, n) of one via, bounds[c] [s] the sum of the two segments'\n"
     "longest own durations of the joints near the slowest (relevant of its duration d_in or\n"
     "d_out (n,)), a lower bound of the segments' durations; -inf where the kernel cannot judge\n"
     "(see via_step for q, ends, limits). rows: the kernel rows planned."},
    {"chain_choices", (PyCFunction)(void (*)(void))py_chain_choices, METH_FASTCALL,
     "chain_choices(tables, gain, tie, descent_passes, joint_passes, chosen) -> int: a chain\n"
     "round's choice of one candidate per joint at every via (see the C source): tables a tuple\n"
     "of the k - 1 segments' (C_i, C_i+1, n) float64 tables of every joint's own duration\n"
     "between every pair of candidates (candidate 0 the current state, one candidate at each\n"
     "end); chosen (k, n) int64, the chains to start from (zeros: the current ones), updated in\n"
     "place. Returns 1 if the budget descent lowered the segments' budgets, plus 2 if the\n"
     "per-joint chains shortened the total."},
    {"single_move", (PyCFunction)(void (*)(void))py_single_move, METH_FASTCALL,
     "single_move(q, ends, x, limits, d_in, d_out, total, gain, safety, h, joint, move)\n"
     "-> (joint, move, r, u, rows): the next move of one joint at a via, from (joint, move) on,\n"
     "that may shorten its two segments below total [s] (see the C source): q (3, n) the\n"
     "positions at the via and its neighbours, ends (4, n) the neighbours' velocities and\n"
     "accelerations, x (2, n) the via's box coordinates, limits (4, n) vmax, amax, jmax and\n"
     "the acceleration cap, d_in, d_out (n,) every joint's own durations now; moves 0 to 3:\n"
     "the velocity by +h vmax, -h vmax, the acceleration by +h amax, -h amax (a start at move\n"
     "4: from the next joint on). joint -1: none; rows: the kernel rows planned."},
    {"via_step", (PyCFunction)(void (*)(void))py_via_step, METH_FASTCALL,
     "via_step(q, ends, V, A, limits, current, gain, relevant, tries, t_in, t_out, known, picks)\n"
     "-> (count, rows): the choices one via step tries, in order (see the C source): q (3, n)\n"
     "the positions at the via and its neighbours, ends (4, n) the neighbours' velocities and\n"
     "accelerations, V, A (C - 1, n) the candidate states, limits (3, n) vmax, amax, jmax;\n"
     "t_in, t_out (C, n) the joints' own durations (row 0 the current state's; a column known\n"
     "(known (2, n) uint8) is used as it is, one it needs is planned and marked known); writes\n"
     "per choice the candidate of every joint (picks (K, n) int64, 0 = kept). count -1: a\n"
     "planned duration is NaN (the caller plans it and calls again); rows: the rows planned."},
    {"via_choices", (PyCFunction)(void (*)(void))py_via_choices, METH_FASTCALL,
     "via_choices(p_in, p_out, current, gain, choices, durations) -> int: the shortest choices\n"
     "of one candidate per joint at one via (see the C source): p_in, p_out (C, m) float64\n"
     "[s]; writes per choice the candidates (choices (tries, m) int64) and the two segments'\n"
     "durations (durations (tries, 2) float64); returns how many it wrote."},
    {"pair_choices", (PyCFunction)(void (*)(void))py_pair_choices, METH_FASTCALL,
     "pair_choices(first, middle, last, a, b, totals) -> int: the shortest choices of one state\n"
     "per joint at each of two vias (see the C source): first (n, C1), middle (n, C1, C2),\n"
     "last (n, C2) float64 [s]; writes per choice the states (a, b (count, n) int64) and the\n"
     "sum it allows (totals (count,) float64); returns how many it wrote."},
    {NULL, NULL, 0, NULL},
};

static struct PyModuleDef native_module = {
    PyModuleDef_HEAD_INIT, "_nativechoice",
    "The fastest plan's exact choices over tables of joints' own durations; see the C source.",
    -1, methods, NULL, NULL, NULL, NULL};

PyMODINIT_FUNC PyInit__nativechoice(void) {
    import_array();
    return PyModule_Create(&native_module);
}
