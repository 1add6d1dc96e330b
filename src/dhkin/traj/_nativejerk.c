/* The shortest jerk-limited motion of one joint between two states: its duration alone.
 *
 * shortest_durations  for each row, the least time [s] in which one joint moves from
 *                     (p0, v0, a0) to (p1, v1, a1) [rad, rad/s, rad/s²] with |v| ≤ V, |a| ≤ A,
 *                     |j| ≤ J; NaN where a state is outside the set the kernel covers;
 * shortest_duration   the same for one row, from Python floats.
 *
 * The kernel (shortest) and how it finds the time-optimal profile are in _jerk.h;
 * tests/test_nativejerk.py compares rows with ruckig's own minimum duration. A batch runs with
 * the GIL released over the threads of src/dhkin/_threads.h (one per core, or DHKIN_NUM_THREADS),
 * in chunks of at least MIN_CHUNK rows, CHUNKS_PER_THREAD of them per thread: every row is
 * computed alone, so a batch gives the same numbers on any number of threads.
 */
#define PY_SSIZE_T_CLEAN
#include <Python.h>
#define NPY_NO_DEPRECATED_API NPY_2_0_API_VERSION
#include <numpy/arrayobject.h>

#include <math.h>
#include <stdbool.h>

#include "../_cargs.h"
#include "../_threads.h"
#include "_jerk.h"

/* ------------------------------------------------------------------ batches */
#define MIN_CHUNK 256 /* the fewest rows of a chunk: a batch of fewer than two runs on the calling
                      * thread (a thread's start costs about 40 us, 100 rows' work) */
#define CHUNKS_PER_THREAD 4 /* the search's typical batch, 2 898 rows (6 joints by two grids of 21
                             * states), cut in 1 024-row chunks kept one of two threads idle for a
                             * third of it: 267 ns a row against 192 in four chunks a thread (the
                             * 582 such batches of 20 plans through 6 waypoints, one run each) */

typedef struct {
    const double *in[9];
    double *out;
    npy_intp m;
    npy_intp chunk; /* rows a thread takes at a time */
    dhkin_counter next; /* the first row of the next chunk */
} shortest_job_t;

static void *shortest_worker(void *arg) {
    shortest_job_t *job = arg;
    const double *const *in = job->in;
    for (;;) {
        npy_intp from = (npy_intp)dhkin_counter_add(&job->next, job->chunk);
        if (from >= job->m)
            return NULL;
        npy_intp to = from + job->chunk < job->m ? from + job->chunk : job->m;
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
    long threads = dhkin_thread_count(0, (long)(m / MIN_CHUNK));
    npy_intp per = (m + CHUNKS_PER_THREAD * threads - 1) / (CHUNKS_PER_THREAD * threads);
    job.chunk = per > MIN_CHUNK ? per : MIN_CHUNK;
    Py_BEGIN_ALLOW_THREADS
    dhkin_run_threads(shortest_worker, &job, 0, threads); /* one job, shared by every thread */
    Py_END_ALLOW_THREADS
    Py_RETURN_NONE;
}

static PyObject *py_shortest_duration(PyObject *self, PyObject *const *args, Py_ssize_t nargs) {
    if (nargs != 9) {
        PyErr_Format(PyExc_TypeError, "shortest_duration takes 9 numbers, got %zd", nargs);
        return NULL;
    }
    static const char *names[9] = {"p0", "v0", "a0", "p1", "v1", "a1", "V", "A", "J"};
    double x[9];
    for (int i = 0; i < 9; i++)
        if (!dhkin_double_arg(args[i], "shortest_duration", names[i], &x[i]))
            return NULL;
    return PyFloat_FromDouble(shortest(x[0], x[1], x[2], x[3], x[4], x[5], x[6], x[7], x[8]));
}

static PyMethodDef methods[] = {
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
