/* The shortest jerk-limited motion of one joint between two states: its duration alone.
 *
 * shortest_durations  for each row, the least time [s] in which one joint moves from
 *                     (p0, v0, a0) to (p1, v1, a1) [rad, rad/s, rad/s²] with |v| ≤ V, |a| ≤ A,
 *                     |j| ≤ J; NaN where a state is outside the set the kernel covers;
 * shortest_duration   the same for one row, from Python floats;
 * via_durations       the same around one via for each of its candidate states.
 *
 * The kernel (shortest) and how it finds the time-optimal profile are in _jerk.h;
 * tests/test_nativejerk.py compares rows with ruckig's own minimum duration. A batch runs with
 * the GIL released, in chunks of CHUNK rows over the threads of src/dhkin/_threads.h (one per
 * core, or DHKIN_NUM_THREADS): every row is computed alone, so a batch gives the same numbers on
 * any number of threads.
 */
#define PY_SSIZE_T_CLEAN
#include <Python.h>
#define NPY_NO_DEPRECATED_API NPY_2_0_API_VERSION
#include <numpy/arrayobject.h>

#include <math.h>
#include <stdbool.h>
#include <stdint.h>

#include "../_cargs.h"
#include "../_threads.h"
#include "_jerk.h"

/* ------------------------------------------------------------------ batches */
#define CHUNK 1024 /* rows per chunk of a batch: a batch of fewer runs on the calling thread */

typedef struct {
    const double *in[9];
    double *out;
    npy_intp m;
    dhkin_counter next; /* the first row of the next chunk */
} shortest_job_t;

static void *shortest_worker(void *arg) {
    shortest_job_t *job = arg;
    const double *const *in = job->in;
    for (;;) {
        npy_intp from = (npy_intp)dhkin_counter_add(&job->next, CHUNK);
        if (from >= job->m)
            return NULL;
        npy_intp to = from + CHUNK < job->m ? from + CHUNK : job->m;
        for (npy_intp k = from; k < to; k++)
            job->out[k] = shortest(in[0][k], in[1][k], in[2][k], in[3][k], in[4][k], in[5][k],
                                   in[6][k], in[7][k], in[8][k]);
    }
}

/* ------------------------------------------------------------------ entry point */
static PyObject *py_shortest_durations(PyObject *self, PyObject *const *args, Py_ssize_t nargs) {
    static const char *names[10] = {"p0", "v0", "a0", "p1", "v1", "a1", "V", "A", "J", "out"};
    if (nargs != 10) {
        PyErr_Format(PyExc_TypeError, "shortest_durations takes 10 arrays, got %zd", nargs);
        return NULL;
    }
    const double *in[9];
    npy_intp m = -1;
    for (int i = 0; i < 10; i++) {
        npy_intp shape[1] = {m};
        PyArrayObject *a =
            dhkin_array_arg(args[i], "shortest_durations", names[i], NPY_FLOAT64, 1,
                            i == 0 ? NULL : shape, i == 9);
        if (a == NULL)
            return NULL;
        if (i == 0)
            m = PyArray_DIM(a, 0);
        if (i < 9)
            in[i] = (const double *)PyArray_DATA(a);
    }
    shortest_job_t job;
    for (int i = 0; i < 9; i++)
        job.in[i] = in[i];
    job.out = (double *)PyArray_DATA((PyArrayObject *)args[9]);
    job.m = m;
    dhkin_counter_init(&job.next, 0);
    long threads = dhkin_thread_count(0, (long)((m + CHUNK - 1) / CHUNK));
    Py_BEGIN_ALLOW_THREADS
    dhkin_run_threads(shortest_worker, &job, 0, threads); /* one job, shared by every thread */
    Py_END_ALLOW_THREADS
    Py_RETURN_NONE;
}

/* via_durations(qa, qm, qb, va, aa, vb, ab, V, A, vmax, amax, jmax, joints_in, joints_out,
 * t_in, t_out): the own durations of joints around one via for each of C − 1 candidate states */
static PyObject *py_via_durations(PyObject *self, PyObject *const *args, Py_ssize_t nargs) {
    static const char *f = "via_durations";
    static const char *names[16] = {"qa", "qm", "qb", "va", "aa", "vb", "ab", "V",
                                    "A", "vmax", "amax", "jmax", "joints_in", "joints_out",
                                    "t_in", "t_out"};
    if (nargs != 16) {
        PyErr_Format(PyExc_TypeError, "%s takes 16 arrays, got %zd", f, nargs);
        return NULL;
    }
    PyArrayObject *a[16];
    npy_intp n = -1, c = -1;
    for (int i = 0; i < 16; i++) {
        bool state = i < 7 || (i >= 9 && i < 12), cands = i == 7 || i == 8, table = i >= 14;
        npy_intp one[1] = {n}, two[2] = {cands ? c : c + 1, n};
        int type = i == 12 || i == 13 ? NPY_INT64 : NPY_FLOAT64;
        a[i] = dhkin_array_arg(args[i], f, names[i], type, state || type == NPY_INT64 ? 1 : 2,
                               state ? one : type == NPY_INT64 ? NULL : two, table);
        if (a[i] == NULL)
            return NULL;
        if (i == 0)
            n = PyArray_DIM(a[i], 0);
        if (i == 7)
            c = PyArray_DIM(a[i], 0);
    }
    const double *x[12];
    for (int i = 0; i < 12; i++)
        x[i] = PyArray_DATA(a[i]);
    const int64_t *joints[2] = {PyArray_DATA(a[12]), PyArray_DATA(a[13])};
    npy_intp counts[2] = {PyArray_DIM(a[12], 0), PyArray_DIM(a[13], 0)};
    for (int side = 0; side < 2; side++)
        for (npy_intp k = 0; k < counts[side]; k++)
            if (joints[side][k] < 0 || joints[side][k] >= n) {
                PyErr_Format(PyExc_ValueError, "%s: %s holds joint %lld, not in [0, %zd)", f,
                             names[12 + side], (long long)joints[side][k], (Py_ssize_t)n);
                return NULL;
            }
    double *t[2] = {PyArray_DATA(a[14]), PyArray_DATA(a[15])};
    const double *qa = x[0], *qm = x[1], *qb = x[2], *va = x[3], *aa = x[4], *vb = x[5];
    const double *ab = x[6], *V = x[7], *A = x[8], *vmax = x[9], *amax = x[10], *jmax = x[11];
    Py_ssize_t missing = 0;
    Py_BEGIN_ALLOW_THREADS
    for (int side = 0; side < 2; side++)
        for (npy_intp k = 0; k < counts[side]; k++) {
            npy_intp j = (npy_intp)joints[side][k];
            for (npy_intp r = 0; r < c; r++) {
                double v = V[r * n + j], acc = A[r * n + j], d;
                if (side == 0)
                    d = shortest(qa[j], va[j], aa[j], qm[j], v, acc, vmax[j], amax[j], jmax[j]);
                else
                    d = shortest(qm[j], v, acc, qb[j], vb[j], ab[j], vmax[j], amax[j], jmax[j]);
                t[side][(r + 1) * n + j] = d;
                missing += d != d;
            }
        }
    Py_END_ALLOW_THREADS
    return PyLong_FromSsize_t(missing);
}

static PyObject *py_shortest_duration(PyObject *self, PyObject *const *args, Py_ssize_t nargs) {
    if (nargs != 9) {
        PyErr_Format(PyExc_TypeError, "shortest_duration takes 9 numbers, got %zd", nargs);
        return NULL;
    }
    double x[9];
    for (int i = 0; i < 9; i++)
        if (!dhkin_double_arg(args[i], &x[i]))
            return NULL;
    return PyFloat_FromDouble(shortest(x[0], x[1], x[2], x[3], x[4], x[5], x[6], x[7], x[8]));
}

static PyMethodDef methods[] = {
    {"via_durations", (PyCFunction)(void (*)(void))py_via_durations, METH_FASTCALL,
     "via_durations(qa, qm, qb, va, aa, vb, ab, V, A, vmax, amax, jmax, joints_in, joints_out,\n"
     "t_in, t_out) -> int: around one via at qm between qa and qb (n,), with the states (va, aa)\n"
     "before and (vb, ab) after it, for each candidate state (V, A) (C - 1, n) at the via:\n"
     "t_in[1 + c, j] the own shortest duration of joint j (each of joints_in, int64) from its\n"
     "state before to the candidate, t_out[1 + c, j] (each of joints_out) from the candidate to\n"
     "its state after, within vmax, amax, jmax (n,); t_in, t_out (C, n) writable, their other\n"
     "entries left as they are. Returns how many of the written entries are NaN."},
    {"shortest_duration", (PyCFunction)(void (*)(void))py_shortest_duration, METH_FASTCALL,
     "shortest_duration(p0, v0, a0, p1, v1, a1, V, A, J) -> float: shortest_durations for one\n"
     "row (NaN where it gives NaN)."},
    {"shortest_durations", (PyCFunction)(void (*)(void))py_shortest_durations, METH_FASTCALL,
     "shortest_durations(p0, v0, a0, p1, v1, a1, V, A, J, out) -> None: out[k] [s] the least\n"
     "time of a jerk-limited motion of one joint from row k's first state to its second within\n"
     "its limits (all (m,) float64; out writable); NaN where a state is not inside\n"
     "|a| <= A, |v| + a^2/(2J) <= V, or no profile was found."},
    {NULL, NULL, 0, NULL},
};

static struct PyModuleDef native_module = {
    PyModuleDef_HEAD_INIT, "_nativejerk",
    "The shortest jerk-limited motion of one joint between two states; see the C source.", -1,
    methods, NULL, NULL, NULL, NULL};

PyMODINIT_FUNC PyInit__nativejerk(void) {
    import_array();
    return PyModule_Create(&native_module);
}
