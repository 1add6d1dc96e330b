/* The shortest jerk-limited motion of one joint between two states: its duration alone.
 *
 * shortest_durations  for each row, the least time [s] in which one joint moves from
 *                     (p0, v0, a0) to (p1, v1, a1) [rad, rad/s, rad/s²] with |v| ≤ V, |a| ≤ A,
 *                     |j| ≤ J; NaN where a state is outside the set the kernel covers;
 * shortest_duration   the same for one row, from Python floats;
 * pair_durations      the tables of a pair step over two vias' grids of states
 *                     (src/dhkin/traj/_fastest_pairs.py): every needed joint's durations in the
 *                     three segments the two vias bound, written in place.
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

#include "../_cargs.h"
#include "../_threads.h"
#include "_jerk.h"

/* ------------------------------------------------------------------ batches */
/* Rows per chunk of a batch; a batch of one chunk runs on the calling thread. The search's
 * typical batch, 2 898 rows (6 joints by two grids of 21 states), in 1 024-row chunks kept one of
 * two threads idle for a third of it; chunks of 256 balance the threads on any batch (the rows of
 * a thread's chunks differ in cost): on 2 898 random feasible rows 298 to 338 ns a row against
 * 379 to 414 in 1 024-row chunks and 356 to 388 in four chunks a thread, on the pair steps' rows
 * of 5 plans through 6 waypoints 172 to 226 ns against 176 to 248 in four chunks a thread (two
 * runs, the least of five each); a thread's start costs about 40 us, 100 rows' work. */
#define CHUNK 256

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

/* ------------------------------------------------------------------ a pair step's tables */
/* The segments around vias m and m + 1: part 0 from the fixed state at via m − 1 to each grid
 * state at m, part 1 from each grid state at m to each at m + 1, part 2 from each grid state at
 * m + 1 to the fixed state at m + 2. A task is one needed joint of one part: `count` rows, the
 * first of them row `offset` of the batch. */
typedef struct {
    int part;
    npy_intp joint, count, offset;
} pair_task_t;

typedef struct {
    const double *q, *ends, *V1, *A1, *V2, *A2, *lim; /* (4, n), (4, n), (c1 | c2, n), (3, n) */
    double *out[3];                                   /* (n, c1), (n, c1, c2), (n, c2) */
    npy_intp n, c1, c2;
    const pair_task_t *tasks; /* in row order, ended by a sentinel at row m */
    npy_intp m;
    dhkin_counter next;
} pair_job_t;

static void pair_row(const pair_job_t *job, const pair_task_t *task, npy_intp c) {
    const npy_intp n = job->n, j = task->joint;
    const double *q = job->q, *e = job->ends;
    const double V = job->lim[j], A = job->lim[n + j], J = job->lim[2 * n + j];
    if (task->part == 0) {
        job->out[0][j * job->c1 + c] = shortest(q[j], e[j], e[n + j], q[n + j], job->V1[c * n + j],
                                                job->A1[c * n + j], V, A, J);
    } else if (task->part == 1) {
        npy_intp a = c / job->c2, b = c % job->c2;
        job->out[1][j * job->c1 * job->c2 + c] =
            shortest(q[n + j], job->V1[a * n + j], job->A1[a * n + j], q[2 * n + j],
                     job->V2[b * n + j], job->A2[b * n + j], V, A, J);
    } else {
        job->out[2][j * job->c2 + c] = shortest(q[2 * n + j], job->V2[c * n + j],
                                                job->A2[c * n + j], q[3 * n + j], e[2 * n + j],
                                                e[3 * n + j], V, A, J);
    }
}

static void *pair_worker(void *arg) {
    pair_job_t *job = arg;
    npy_intp t = 0; /* the task of row k: a thread takes its chunks in row order */
    for (;;) {
        npy_intp from = (npy_intp)dhkin_counter_add(&job->next, CHUNK);
        if (from >= job->m)
            return NULL;
        npy_intp to = from + CHUNK < job->m ? from + CHUNK : job->m;
        for (npy_intp k = from; k < to; k++) {
            while (job->tasks[t].offset + job->tasks[t].count <= k)
                t++;
            pair_row(job, &job->tasks[t], k - job->tasks[t].offset);
        }
    }
}

static PyObject *py_pair_durations(PyObject *self, PyObject *const *args, Py_ssize_t nargs) {
    static const char *names[11] = {"q",    "ends",   "V1",    "A1",  "V2",  "A2",
                                    "need", "limits", "first", "middle", "last"};
    const char *fname = "pair_durations";
    if (nargs != 11) {
        PyErr_Format(PyExc_TypeError, "pair_durations takes 11 arrays, got %zd", nargs);
        return NULL;
    }
    PyArrayObject *a[11];
    npy_intp n = -1, c1 = -1, c2 = -1; /* each taken from the first argument that sets it */
    const int types[11] = {NPY_FLOAT64, NPY_FLOAT64, NPY_FLOAT64, NPY_FLOAT64,
                           NPY_FLOAT64, NPY_FLOAT64, NPY_UINT8,   NPY_FLOAT64,
                           NPY_FLOAT64, NPY_FLOAT64, NPY_FLOAT64};
    for (int i = 0; i < 11; i++) { /* in order: the first bad argument is the one named */
        const npy_intp shapes[11][3] = {{4, n},  {4, n},  {c1, n}, {c1, n},     {c2, n}, {c2, n},
                                        {3, n},  {3, n},  {n, c1}, {n, c1, c2}, {n, c2}};
        a[i] = dhkin_array_arg(args[i], fname, names[i], types[i], i == 9 ? 3 : 2, shapes[i],
                               i >= 8);
        if (a[i] == NULL)
            return NULL;
        if (i == 0)
            n = PyArray_DIM(a[0], 1);
        else if (i == 2)
            c1 = PyArray_DIM(a[2], 0);
        else if (i == 4)
            c2 = PyArray_DIM(a[4], 0);
    }
    const unsigned char *need = (const unsigned char *)PyArray_DATA(a[6]);
    pair_task_t *tasks = PyMem_Malloc(sizeof(pair_task_t) * (size_t)(3 * n + 1));
    if (tasks == NULL)
        return PyErr_NoMemory();
    const npy_intp sizes[3] = {c1, c1 * c2, c2};
    npy_intp ntasks = 0, m = 0;
    for (int part = 0; part < 3; part++)
        for (npy_intp j = 0; j < n; j++)
            if (need[part * n + j] && sizes[part] > 0) {
                tasks[ntasks++] = (pair_task_t){part, j, sizes[part], m};
                m += sizes[part];
            }
    tasks[ntasks] = (pair_task_t){0, 0, 0, m}; /* a sentinel: no worker reads past the rows */
    pair_job_t job = {
        .q = PyArray_DATA(a[0]),
        .ends = PyArray_DATA(a[1]),
        .V1 = PyArray_DATA(a[2]),
        .A1 = PyArray_DATA(a[3]),
        .V2 = PyArray_DATA(a[4]),
        .A2 = PyArray_DATA(a[5]),
        .lim = PyArray_DATA(a[7]),
        .out = {PyArray_DATA(a[8]), PyArray_DATA(a[9]), PyArray_DATA(a[10])},
        .n = n,
        .c1 = c1,
        .c2 = c2,
        .tasks = tasks,
        .m = m,
    };
    dhkin_counter_init(&job.next, 0);
    long threads = dhkin_thread_count(0, (long)((m + CHUNK - 1) / CHUNK));
    if (m > 0) {
        Py_BEGIN_ALLOW_THREADS
        dhkin_run_threads(pair_worker, &job, 0, threads);
        Py_END_ALLOW_THREADS
    }
    PyMem_Free(tasks);
    return PyLong_FromSsize_t((Py_ssize_t)m);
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
    {"pair_durations", (PyCFunction)(void (*)(void))py_pair_durations, METH_FASTCALL,
     "pair_durations(q, ends, V1, A1, V2, A2, need, limits, first, middle, last) -> int: the\n"
     "rows of a pair step's tables planned by the kernel of shortest_durations, in place, for the\n"
     "joints `need` (3, n) uint8 marks per part: first[j, c] from (q[0], ends[0], ends[1]) to\n"
     "(q[1], V1[c], A1[c]), middle[j, a, b] from (q[1], V1[a], A1[a]) to (q[2], V2[b], A2[b]),\n"
     "last[j, b] from (q[2], V2[b], A2[b]) to (q[3], ends[2], ends[3]), each joint j's column;\n"
     "q, ends (4, n), V1, A1 (c1, n), V2, A2 (c2, n), limits (3, n) the velocity, acceleration\n"
     "and jerk limits; first (n, c1), middle (n, c1, c2), last (n, c2) writable float64. NaN\n"
     "where the kernel does not cover a row, the other rows untouched; returns the rows planned."},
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
