/* The D-H link product, compiled: one joint vector of a robot's TCP (Chain) and batches of a D-H
 * table's chain (fk, positions, jacobian, links), for dhkin.Robot, dhkin.DHTable and the workspace
 * sampler (through dhkin._dhkernel.DHChain).
 *
 * Link parameters P travel as dhkin._dhproduct.parameters lays them out: (n, 5), per link cos α,
 * sin α, a [m], d [m], offset [rad]; they are read once into named links (dhkin_link_t). The link
 * product and the Jacobian are those of _dhlink.h (shared with the IK polisher), which is
 * dhkin._dhproduct.link operation for operation. The batches compute the cosines and sines of a
 * block of angles with a branch-free series (libm's beyond 4e6 rad) and run the link product over
 * LANES joint vectors side by side, loops the compiler turns into SIMD code; a batch row agrees
 * with a single call and with the Python product to rounding (dhkin.tolerances.BATCH_ATOL).
 *
 * Chain(P, modified, T_world_base=None, T_flange_tcp=None) holds a table's chain and the robot's
 * mount and tool when they are not the identity. Chain.fk(q) returns T_world_tcp, a new
 * C-contiguous (4, 4) float64 array; Chain.jacobian(q) the (6, n) geometric Jacobian of the TCP in
 * world axes (linear rows first). Both take only a 1-D float64 ndarray of n finite values (any
 * stride) and return None for anything else -- another type, dtype, shape, NaN or inf, or an
 * angle q + offset that overflows -- so that the caller runs its full argument check (and its
 * messages) on exactly those inputs. No error is raised for a joint vector. The mount is the
 * frame the product starts from (T_world_base · T_01 ⋯), the tool is multiplied on the right.
 *
 * The batch functions take C-contiguous, aligned, native float64 arrays (the output writable) and
 * raise TypeError for anything else: dhkin._dhkernel converts. They return the first joint vector
 * whose angles are not all finite (or -1), so that the caller raises its typed error; they run
 * over threads with the GIL released (see "batches" below).
 */
#define PY_SSIZE_T_CLEAN
#include <Python.h>
#include <math.h>
#include <numpy/arrayobject.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

#include "_cargs.h"
#include "_dhlink.h"
#include "_portable.h"
#include "_threads.h"

/* No fused multiply-adds, as in the Python product: gcc in ISO C mode (-std=c11) does not
 * contract; clang does unless told. */
#ifdef __clang__
#pragma STDC FP_CONTRACT OFF
#endif

/* columns of the parameter rows (dhkin._dhproduct: CA, SA, A, D, OFFSET) */
enum { CA, SA, A, D, OFFSET, NCOL };

/* cos and sin without libm, so that a loop over many angles compiles to SIMD code (libm's calls
 * are one angle at a time). The angle is reduced by multiples k of π/2 (Cody & Waite: π/2 in three
 * parts, the first two of 30 significant bits, so k · part is exact for |k| < 2**23), then the
 * Taylor series to degree 17 / 18 on [−π/4, π/4] (truncation below 1e-19); the result is within
 * 2.3e-16 of libm's. Beyond REDUCE_LIMIT [rad] libm's cos and sin are used. The constants are
 * Python's repr of each double (the series' coefficients are (−1)^j / (2j+1)! and (−1)^j / (2j)!). */
#define PIO2_1 1.570796325802803      /* 0x1.921fb54p+0 */
#define PIO2_2 9.920935791635221e-10  /* 0x1.10b46118p-30 */
#define PIO2_3 5.170182981794105e-19  /* the rest of π/2 */
#define TWO_OVER_PI 0.6366197723675814
#define REDUCE_LIMIT 4.0e6 /* [rad]: |k| < 2**22 */
#define S3 -0.16666666666666666
#define S5 0.008333333333333333
#define S7 -0.0001984126984126984
#define S9 2.7557319223985893e-06
#define S11 -2.505210838544172e-08
#define S13 1.6059043836821613e-10
#define S15 -7.647163731819816e-13
#define S17 2.8114572543455206e-15
#define C4 0.041666666666666664
#define C6 -0.001388888888888889
#define C8 2.48015873015873e-05
#define C10 -2.755731922398589e-07
#define C12 2.08767569878681e-09
#define C14 -1.1470745597729725e-11
#define C16 4.779477332387385e-14
#define C18 -1.5619206968586225e-16
#define ROUNDER 6755399441055744.0 /* 1.5 · 2**52: y + ROUNDER − ROUNDER rounds y to an integer */

/* floor(y) for |y| < 2**51 without libm's floor: round to an integer by adding and removing
 * 1.5 · 2**52, then step down where that rounded up. */
static inline double floor_small(double y) {
    double k = (y + ROUNDER) - ROUNDER;
    return k - (k > y ? 1.0 : 0.0);
}

/* (cos x, sin x) for |x| <= REDUCE_LIMIT, branch-free, in doubles only (so that a loop of it
 * vectorises): k = floor(x · 2/π + 0.5), its quadrant k mod 4 = k − 4 · floor(k / 4) (exact). */
static inline void sincos_poly(double x, double *c, double *s) {
    double k = floor_small(x * TWO_OVER_PI + 0.5);
    double quadrant = k - 4.0 * floor_small(k * 0.25);
    double r = ((x - k * PIO2_1) - k * PIO2_2) - k * PIO2_3;
    double z = r * r;
    double sr = r + r * z *
        (S3 + z * (S5 + z * (S7 + z * (S9 + z * (S11 + z * (S13 + z * (S15 + z * S17)))))));
    double cr = 1.0 - 0.5 * z + z * z *
        (C4 + z * (C6 + z * (C8 + z * (C10 + z * (C12 + z * (C14 + z * (C16 + z * C18)))))));
    int odd = (quadrant == 1.0) | (quadrant == 3.0);
    double sv = odd ? cr : sr;
    double cv = odd ? sr : cr;
    *c = cv * (((quadrant == 1.0) | (quadrant == 2.0)) ? -1.0 : 1.0); /* exact: a sign */
    *s = sv * (quadrant >= 2.0 ? -1.0 : 1.0);
}

/* (cos x, sin x) of one angle: the same numbers as cos_sin_many gives. */
static inline void cos_sin(double x, double *c, double *s) {
    if (!(fabs(x) <= REDUCE_LIMIT)) {
        *c = cos(x);
        *s = sin(x);
        return;
    }
    sincos_poly(x, c, s);
}

/* C[j], S[j] ← cos, sin of X[j] for j < count: the series over all of them in one loop the
 * compiler vectorises (an angle beyond the limit enters it as 0), then libm for those beyond.
 * Where the platform has them (_portable.h), one clone of the loop per x86-64 instruction set. */
DHKIN_CLONES static void
cos_sin_series(const double *restrict X, double *restrict C, double *restrict S, npy_intp count) {
    for (npy_intp j = 0; j < count; j++) {
        double x = X[j];
        x = fabs(x) <= REDUCE_LIMIT ? x : 0.0;
        sincos_poly(x, &C[j], &S[j]);
    }
}

static void cos_sin_many(const double *X, double *C, double *S, npy_intp count, int beyond) {
    cos_sin_series(X, C, S, count);
    for (npy_intp j = 0; beyond && j < count; j++)
        if (!(fabs(X[j]) <= REDUCE_LIMIT)) {
            C[j] = cos(X[j]);
            S[j] = sin(X[j]);
        }
}

/* A frame: rotation row-major R[9], origin p[3] [m] (one frame of _dhlink.h's layout). */
typedef struct {
    double R[9];
    double p[3];
} Frame;

/* the links of P (n, NCOL), named */
static void read_links(const double *P, Py_ssize_t n, dhkin_link_t *links) {
    for (Py_ssize_t i = 0; i < n; i++) {
        const double *row = &P[NCOL * i];
        links[i] = (dhkin_link_t){row[CA], row[SA], row[A], row[D], row[OFFSET]};
    }
}

typedef struct {
    PyObject_HEAD
    Py_ssize_t n;
    int modified;
    int has_base, has_tool;
    Frame base, tool;
    dhkin_link_t *links; /* n */
} Chain;

/* The joint vector an argument holds: its values and their stride [bytes]. */
typedef struct {
    const char *data;
    npy_intp stride;
} Joints;

/* q's value i (read bytewise: an unaligned array is read as it is) */
static inline double joint(const Joints *q, Py_ssize_t i) {
    double x;
    memcpy(&x, q->data + i * q->stride, sizeof x);
    return x;
}

/* 1 if obj is a 1-D float64 ndarray of n values whose angles q + offset are all finite (then
 * *q points at them), else 0 (nothing raised). */
static int accept(const Chain *self, PyObject *obj, Joints *q) {
    if (!PyArray_CheckExact(obj)) return 0;
    PyArrayObject *array = (PyArrayObject *)obj;
    if (PyArray_NDIM(array) != 1 || PyArray_DIM(array, 0) != self->n ||
        PyArray_TYPE(array) != NPY_DOUBLE || !PyArray_ISNOTSWAPPED(array))
        return 0;
    q->data = PyArray_BYTES(array);
    q->stride = PyArray_STRIDE(array, 0);
    for (Py_ssize_t i = 0; i < self->n; i++) {
        double x = joint(q, i) + self->links[i].offset;
        if (!isfinite(x)) return 0;
    }
    return 1;
}

/* Apply link i of the chain at the joint vector q to F (z, o: see link). */
static inline void next_link(const Chain *self, const Joints *q, Py_ssize_t i, Frame *F, double *z,
                             double *o) {
    const dhkin_link_t *L = &self->links[i];
    double c, s;
    cos_sin(joint(q, i) + L->offset, &c, &s);
    dhkin_link(L, self->modified, 1, &c, &s, F->R, F->p, z, o);
}

static void start(const Chain *self, Frame *F) {
    static const Frame identity = {{1, 0, 0, 0, 1, 0, 0, 0, 1}, {0, 0, 0}};
    *F = self->has_base ? self->base : identity;
}

/* F ← F · tool */
static void apply_tool(const Chain *self, Frame *F) {
    const double *Rt = self->tool.R, *pt = self->tool.p;
    Frame out;
    for (int r = 0; r < 3; r++) {
        const double *Rr = &F->R[3 * r];
        for (int c = 0; c < 3; c++)
            out.R[3 * r + c] = Rr[0] * Rt[c] + Rr[1] * Rt[3 + c] + Rr[2] * Rt[6 + c];
        out.p[r] = Rr[0] * pt[0] + Rr[1] * pt[1] + Rr[2] * pt[2] + F->p[r];
    }
    *F = out;
}

static PyObject *new_array(npy_intp rows, npy_intp cols) {
    npy_intp dims[2] = {rows, cols};
    return PyArray_SimpleNew(2, dims, NPY_DOUBLE);
}

static int one_argument(Py_ssize_t nargs, const char *name) {
    if (nargs == 1) return 1;
    PyErr_Format(PyExc_TypeError, "Chain.%s() takes exactly one argument (%zd given)", name, nargs);
    return 0;
}

static PyObject *Chain_fk(Chain *self, PyObject *const *args, Py_ssize_t nargs) {
    if (!one_argument(nargs, "fk")) return NULL;
    Joints q;
    if (!accept(self, args[0], &q)) Py_RETURN_NONE;
    Frame F;
    start(self, &F);
    for (Py_ssize_t i = 0; i < self->n; i++) next_link(self, &q, i, &F, NULL, NULL);
    if (self->has_tool) apply_tool(self, &F);
    PyObject *out = new_array(4, 4);
    if (out == NULL) return NULL;
    double *T = (double *)PyArray_DATA((PyArrayObject *)out);
    for (int r = 0; r < 3; r++) {
        T[4 * r + 0] = F.R[3 * r + 0];
        T[4 * r + 1] = F.R[3 * r + 1];
        T[4 * r + 2] = F.R[3 * r + 2];
        T[4 * r + 3] = F.p[r];
    }
    T[12] = T[13] = T[14] = 0.0;
    T[15] = 1.0;
    return out;
}

static PyObject *Chain_jacobian(Chain *self, PyObject *const *args, Py_ssize_t nargs) {
    if (!one_argument(nargs, "jacobian")) return NULL;
    Joints q;
    if (!accept(self, args[0], &q)) Py_RETURN_NONE;
    Py_ssize_t n = self->n;
    PyObject *out = new_array(6, n);
    if (out == NULL) return NULL;
    double *J = (double *)PyArray_DATA((PyArrayObject *)out);
    Frame F;
    start(self, &F);
    /* the joint axes (rows 3-5 of J) and their points (rows 0-2 for now), in world axes */
    for (Py_ssize_t i = 0; i < n; i++) {
        double z[3], o[3];
        next_link(self, &q, i, &F, z, o);
        for (int k = 0; k < 3; k++) {
            J[k * n + i] = o[k];
            J[(3 + k) * n + i] = z[k];
        }
    }
    if (self->has_tool) apply_tool(self, &F);
    for (Py_ssize_t i = 0; i < n; i++) { /* column i at the TCP F.p */
        double z[3] = {J[3 * n + i], J[4 * n + i], J[5 * n + i]};
        double o[3] = {J[i], J[n + i], J[2 * n + i]}, col[6];
        dhkin_jacobian_column(z, o, F.p, 1, col);
        for (int r = 0; r < 6; r++) J[r * n + i] = col[r];
    }
    return out;
}

/* The joint axes at q, world axes: a (2, n, 3) array, each joint's unit axis (row 0) and the
 * origin of the frame it turns (row 1), as the Jacobian's columns are built from them. */
static PyObject *Chain_axes(Chain *self, PyObject *const *args, Py_ssize_t nargs) {
    if (!one_argument(nargs, "axes")) return NULL;
    Joints q;
    if (!accept(self, args[0], &q)) Py_RETURN_NONE;
    Py_ssize_t n = self->n;
    npy_intp dims[3] = {2, n, 3};
    PyObject *out = PyArray_SimpleNew(3, dims, NPY_DOUBLE);
    if (out == NULL) return NULL;
    double *u = (double *)PyArray_DATA((PyArrayObject *)out), *o = u + 3 * n;
    Frame F;
    start(self, &F);
    for (Py_ssize_t i = 0; i < n; i++) next_link(self, &q, i, &F, &u[3 * i], &o[3 * i]);
    return out;
}

/* A (4, 4) transform argument into F; None leaves *given at 0. Returns 0 on error. */
static int read_transform(PyObject *obj, const char *name, Frame *F, int *given) {
    *given = 0;
    if (obj == Py_None) return 1;
    PyArrayObject *T = (PyArrayObject *)PyArray_FROMANY(obj, NPY_DOUBLE, 2, 2, NPY_ARRAY_CARRAY_RO);
    if (T == NULL) return 0;
    if (PyArray_DIM(T, 0) != 4 || PyArray_DIM(T, 1) != 4) {
        PyErr_Format(PyExc_ValueError, "Chain: %s must be a (4, 4) array", name);
        Py_DECREF(T);
        return 0;
    }
    const double *t = (const double *)PyArray_DATA(T);
    for (int r = 0; r < 3; r++) {
        for (int c = 0; c < 3; c++) F->R[3 * r + c] = t[4 * r + c];
        F->p[r] = t[4 * r + 3];
    }
    Py_DECREF(T);
    *given = 1;
    return 1;
}

static PyObject *Chain_new(PyTypeObject *type, PyObject *args, PyObject *kwargs) {
    static char *keywords[] = {"P", "modified", "T_world_base", "T_flange_tcp", NULL};
    PyObject *P_obj, *base = Py_None, *tool = Py_None;
    int modified;
    if (!PyArg_ParseTupleAndKeywords(args, kwargs, "Op|OO:Chain", keywords, &P_obj, &modified,
                                     &base, &tool))
        return NULL;
    PyArrayObject *P = (PyArrayObject *)PyArray_FROMANY(P_obj, NPY_DOUBLE, 2, 2, NPY_ARRAY_CARRAY_RO);
    if (P == NULL) return NULL;
    Py_ssize_t n = PyArray_DIM(P, 0);
    if (n < 1 || PyArray_DIM(P, 1) != NCOL) {
        PyErr_SetString(PyExc_ValueError, "Chain: P must be an (n, 5) array with n >= 1");
        Py_DECREF(P);
        return NULL;
    }
    Chain *self = (Chain *)type->tp_alloc(type, 0);
    if (self == NULL) {
        Py_DECREF(P);
        return NULL;
    }
    self->n = n;
    self->modified = modified;
    self->links = PyMem_Malloc(sizeof(dhkin_link_t) * (size_t)n);
    if (self->links == NULL) {
        Py_DECREF(P);
        Py_DECREF(self);
        return PyErr_NoMemory();
    }
    read_links((const double *)PyArray_DATA(P), n, self->links);
    Py_DECREF(P);
    if (!read_transform(base, "T_world_base", &self->base, &self->has_base) ||
        !read_transform(tool, "T_flange_tcp", &self->tool, &self->has_tool)) {
        Py_DECREF(self);
        return NULL;
    }
    return (PyObject *)self;
}

static void Chain_dealloc(Chain *self) {
    PyMem_Free(self->links);
    Py_TYPE(self)->tp_free((PyObject *)self);
}

static PyObject *Chain_get_n(Chain *self, void *closure) { return PyLong_FromSsize_t(self->n); }

static PyMethodDef Chain_methods[] = {
    {"fk", (PyCFunction)(void (*)(void))Chain_fk, METH_FASTCALL,
     "fk(q) -> T_world_tcp (4, 4) [m] of one joint vector q (n,) [rad], or None when q is not a "
     "1-D float64 ndarray of n values whose angles are finite."},
    {"jacobian", (PyCFunction)(void (*)(void))Chain_jacobian, METH_FASTCALL,
     "jacobian(q) -> (6, n): rows 0-2 the TCP's linear velocity [m/s], rows 3-5 the angular "
     "velocity [rad/s], world axes, per unit joint speed; None as for fk."},
    {"axes", (PyCFunction)(void (*)(void))Chain_axes, METH_FASTCALL,
     "axes(q) -> (2, n, 3): each joint's unit axis (row 0) and a point of it [m] (row 1, the "
     "origin of the frame it turns), world axes, at the joint vector q (n,) [rad]; None as for "
     "fk."},
    {NULL, NULL, 0, NULL},
};

static PyGetSetDef Chain_getset[] = {
    {"n", (getter)Chain_get_n, NULL, "number of joints", NULL},
    {NULL, NULL, NULL, NULL, NULL},
};

static PyTypeObject ChainType = {
    PyVarObject_HEAD_INIT(NULL, 0)
    .tp_name = "dhkin._dhnative.Chain",
    .tp_doc = "Chain(P, modified, T_world_base=None, T_flange_tcp=None): a D-H chain's link "
              "parameters P (n, 5) (cos α, sin α, a [m], d [m], offset [rad]), its convention, "
              "and the mount and tool (4, 4) [m] (None: identity).",
    .tp_basicsize = sizeof(Chain),
    .tp_flags = Py_TPFLAGS_DEFAULT,
    .tp_new = Chain_new,
    .tp_dealloc = (destructor)Chain_dealloc,
    .tp_methods = Chain_methods,
    .tp_getset = Chain_getset,
};

/* ------------------------------------------------------------------ batches
 * fk, positions and jacobian run over a batch Q (N, n) into a preallocated output, block by block
 * (ROWS joint vectors: their angles, cosines and sines stay in cache), each thread claiming
 * CHUNK joint vectors at a time, the GIL released. A block's angles q + offset are checked first:
 * the first joint vector holding NaN or inf is returned (the caller raises), and no thread starts
 * a chunk after it. links gives each link's own transform at given angles (a few at a time). */
#define ROWS 256  /* joint vectors per block (a multiple of LANES) */
#define LANES 8   /* joint vectors whose link products run side by side */
#define CHUNK 4096
#define MAX_THREADS DHKIN_MAX_THREADS

enum { KIND_FK, KIND_POSITIONS, KIND_JACOBIAN };

typedef struct {
    int kind, modified;
    Py_ssize_t n;
    const dhkin_link_t *links;
    const double *Q;
    double *out;
    npy_intp count;
    dhkin_counter next; /* the first joint vector of the next chunk */
    dhkin_counter bad;  /* the first non-finite joint vector found so far, or count */
} Job;

/* X, C, S of the m joint vectors from `start`: angle i of joint vector k at i·ROWS + k (a link's
 * angles side by side, for the lanes of block_rows), then their cosines and sines. Returns the
 * first joint vector with a non-finite angle (and stops there), or -1. Slots k >= m up to the
 * next multiple of LANES hold angle 0 (lanes computed and not written). */
static npy_intp block_angles(const Job *job, npy_intp start, npy_intp m, double *X, double *C,
                             double *S) {
    Py_ssize_t n = job->n;
    const double *q = job->Q + start * n;
    int beyond = 0; /* an angle beyond REDUCE_LIMIT (libm's) */
    for (npy_intp k = 0; k < m; k++) {
        int finite = 1;
        for (Py_ssize_t i = 0; i < n; i++) {
            double x = q[k * n + i] + job->links[i].offset;
            finite &= isfinite(x) != 0;
            beyond |= !(fabs(x) <= REDUCE_LIMIT);
            X[i * ROWS + k] = x;
        }
        if (!finite) return start + k;
    }
    npy_intp used = (m + LANES - 1) / LANES * LANES;
    for (Py_ssize_t i = 0; i < n; i++)
        for (npy_intp k = m; k < used; k++) X[i * ROWS + k] = 0.0;
    for (Py_ssize_t i = 0; i < n; i++) /* the slots in use only */
        cos_sin_many(X + i * ROWS, C + i * ROWS, S + i * ROWS, used, beyond);
    return -1;
}

static const Frame IDENTITY_FRAME = {{1, 0, 0, 0, 1, 0, 0, 0, 1}, {0, 0, 0}};

static inline void write_pose(const Frame *F, double *T) {
    for (int r = 0; r < 3; r++) {
        T[4 * r + 0] = F->R[3 * r + 0];
        T[4 * r + 1] = F->R[3 * r + 1];
        T[4 * r + 2] = F->R[3 * r + 2];
        T[4 * r + 3] = F->p[r];
    }
    T[12] = T[13] = T[14] = 0.0;
    T[15] = 1.0;
}

/* One block of m joint vectors from `start`, LANES at a time (_dhlink.h's product over LANES
 * frames side by side), their cosines and sines in C, S (block_angles' layout). axes: 6 · n ·
 * LANES doubles of scratch for the Jacobian (each joint's axis, then its point). Cloned per
 * instruction set where the platform allows it (_portable.h). */
DHKIN_CLONES static void
block_rows(const Job *job, npy_intp start, npy_intp m, const double *C, const double *S,
           double *axes) {
    Py_ssize_t n = job->n;
    int modified = job->modified, kind = job->kind;
    for (npy_intp k0 = 0; k0 < m; k0 += LANES) {
        int lanes = m - k0 < LANES ? (int)(m - k0) : LANES;
        double R[9 * LANES], p[3 * LANES];
        dhkin_identity(R, p, LANES);
        for (Py_ssize_t i = 0; i < n; i++) {
            double *z = kind == KIND_JACOBIAN ? &axes[6 * LANES * i] : NULL;
            dhkin_link(&job->links[i], modified, LANES, &C[i * ROWS + k0], &S[i * ROWS + k0], R,
                       p, z, z == NULL ? NULL : z + 3 * LANES);
        }
        for (int l = 0; l < lanes; l++) {
            npy_intp row = start + k0 + l;
            if (kind == KIND_FK) {
                double *T = job->out + row * 16;
                for (int r = 0; r < 3; r++) {
                    T[4 * r + 0] = R[(3 * r + 0) * LANES + l];
                    T[4 * r + 1] = R[(3 * r + 1) * LANES + l];
                    T[4 * r + 2] = R[(3 * r + 2) * LANES + l];
                    T[4 * r + 3] = p[r * LANES + l];
                }
                T[12] = T[13] = T[14] = 0.0;
                T[15] = 1.0;
            } else if (kind == KIND_POSITIONS) {
                double *t = job->out + row * 3;
                t[0] = p[l], t[1] = p[LANES + l], t[2] = p[2 * LANES + l];
            }
        }
        if (kind != KIND_JACOBIAN) continue;
        /* the Jacobian: column i of every lane, each lane into its own (6, n) */
        for (Py_ssize_t i = 0; i < n; i++) {
            const double *z = &axes[6 * LANES * i];
            double col[6 * LANES];
            dhkin_jacobian_column(z, z + 3 * LANES, p, LANES, col);
            for (int l = 0; l < lanes; l++) {
                double *J = job->out + (start + k0 + l) * 6 * n + i;
                for (int r = 0; r < 6; r++) J[r * n] = col[r * LANES + l];
            }
        }
    }
}

typedef struct {
    Job *job;
    double *buffer; /* X, C, S of one block, then the Jacobian's axes (6 · n · LANES) */
} Worker;

static void *work(void *arg) {
    Worker *w = arg;
    Job *job = w->job;
    size_t size = (size_t)ROWS * (size_t)job->n;
    double *X = w->buffer, *C = X + size, *S = C + size, *axes = S + size;
    for (;;) {
        npy_intp first = (npy_intp)dhkin_counter_add(&job->next, CHUNK);
        if (first >= job->count || first >= dhkin_counter_load(&job->bad)) break;
        npy_intp stop = first + CHUNK < job->count ? first + CHUNK : job->count;
        for (npy_intp start = first; start < stop; start += ROWS) {
            npy_intp m = stop - start < ROWS ? stop - start : ROWS;
            npy_intp bad = block_angles(job, start, m, X, C, S);
            if (bad >= 0) {
                dhkin_counter_min(&job->bad, (long long)bad);
                break;
            }
            block_rows(job, start, m, C, S, axes);
        }
    }
    return NULL;
}

/* Run the job on `threads` threads (0: one per available core; never more than its chunks).
 * Returns the first non-finite joint vector or -1; -2 with MemoryError set. */
static npy_intp run(Job *job, long threads) {
    threads = dhkin_thread_count(threads, (long)((job->count + CHUNK - 1) / CHUNK));
    dhkin_counter_init(&job->next, 0);
    dhkin_counter_init(&job->bad, (long long)job->count);
    size_t doubles = (3 * (size_t)ROWS + 6 * (size_t)LANES) * (size_t)job->n;
    Worker workers[MAX_THREADS];
    long ready = 0;
    for (; ready < threads; ready++) { /* a buffer each; fewer threads if memory is short */
        workers[ready].job = job;
        workers[ready].buffer = malloc(doubles * sizeof(double));
        if (workers[ready].buffer == NULL) break;
    }
    if (ready == 0) {
        PyErr_NoMemory();
        return -2;
    }
    Py_BEGIN_ALLOW_THREADS
    dhkin_run_threads(work, workers, sizeof workers[0], ready);
    Py_END_ALLOW_THREADS
    for (long t = 0; t < ready; t++) free(workers[t].buffer);
    long long bad = dhkin_counter_load(&job->bad);
    return bad < job->count ? (npy_intp)bad : -1;
}

/* The parameter rows P (n, 5), n >= 1, and the convention; 0 with TypeError. */
static int chain_args(PyObject *const *args, const char *fname, const double **P, Py_ssize_t *n,
                      int *modified) {
    PyArrayObject *a = dhkin_array_arg(args[0], fname, "P", NPY_DOUBLE, 2, NULL, false);
    if (a == NULL) return 0;
    if (PyArray_DIM(a, 0) < 1 || PyArray_DIM(a, 1) != NCOL) {
        PyErr_Format(PyExc_TypeError, "%s: P must be an (n, 5) array with n >= 1", fname);
        return 0;
    }
    *P = (const double *)PyArray_DATA(a);
    *n = PyArray_DIM(a, 0);
    *modified = PyObject_IsTrue(args[1]);
    return *modified >= 0;
}

/* fk / positions / jacobian (P, modified, Q, out, threads) -> first non-finite row, or -1 */
static PyObject *batch(int kind, const char *fname, PyObject *const *args, Py_ssize_t nargs) {
    if (nargs != 5) {
        PyErr_Format(PyExc_TypeError, "%s() takes 5 arguments (%zd given)", fname, nargs);
        return NULL;
    }
    Job job;
    job.kind = kind;
    const double *P;
    if (!chain_args(args, fname, &P, &job.n, &job.modified)) return NULL;
    PyArrayObject *Q = dhkin_array_arg(args[2], fname, "Q", NPY_DOUBLE, 2, NULL, false);
    if (Q == NULL) return NULL;
    if (PyArray_DIM(Q, 1) != job.n) {
        PyErr_Format(PyExc_TypeError, "%s: Q must be (N, %zd)", fname, job.n);
        return NULL;
    }
    job.count = PyArray_DIM(Q, 0);
    npy_intp tail[2] = {4, 4};
    int ndim = 3;
    if (kind == KIND_POSITIONS) tail[0] = 3, ndim = 2;
    if (kind == KIND_JACOBIAN) tail[0] = 6, tail[1] = job.n;
    PyArrayObject *out = dhkin_array_arg(args[3], fname, "out", NPY_DOUBLE, ndim, NULL, true);
    if (out == NULL) return NULL;
    if (PyArray_DIM(out, 0) != job.count || PyArray_DIM(out, 1) != tail[0] ||
        (ndim == 3 && PyArray_DIM(out, 2) != tail[1])) {
        PyErr_Format(PyExc_TypeError, "%s: out must have the shape (N, %s) of Q's N", fname,
                     kind == KIND_FK ? "4, 4" : kind == KIND_POSITIONS ? "3" : "6, n");
        return NULL;
    }
    long threads = PyLong_AsLong(args[4]);
    if (threads == -1 && PyErr_Occurred()) return NULL;
    job.Q = (const double *)PyArray_DATA(Q);
    job.out = (double *)PyArray_DATA(out);
    if (job.count == 0) return PyLong_FromLong(-1);
    dhkin_link_t few[16], *links = job.n <= 16 ? few : malloc(sizeof(dhkin_link_t) * job.n);
    if (links == NULL) return PyErr_NoMemory();
    read_links(P, job.n, links);
    job.links = links;
    npy_intp bad = run(&job, threads);
    if (links != few) free(links);
    if (bad == -2) return NULL;
    return PyLong_FromSsize_t((Py_ssize_t)bad);
}

static PyObject *py_fk(PyObject *m, PyObject *const *args, Py_ssize_t nargs) {
    return batch(KIND_FK, "fk", args, nargs);
}

static PyObject *py_positions(PyObject *m, PyObject *const *args, Py_ssize_t nargs) {
    return batch(KIND_POSITIONS, "positions", args, nargs);
}

static PyObject *py_jacobian(PyObject *m, PyObject *const *args, Py_ssize_t nargs) {
    return batch(KIND_JACOBIAN, "jacobian", args, nargs);
}

/* links(P, modified, theta (N, n), out (N, n, 4, 4)) -> None: out[k, i] = link i's own transform
 * at the angle theta[k, i] (offset included), whatever the angle (NaN gives NaN). */
static PyObject *py_links(PyObject *m, PyObject *const *args, Py_ssize_t nargs) {
    if (nargs != 4) {
        PyErr_Format(PyExc_TypeError, "links() takes 4 arguments (%zd given)", nargs);
        return NULL;
    }
    const double *P;
    Py_ssize_t n;
    int modified;
    if (!chain_args(args, "links", &P, &n, &modified)) return NULL;
    PyArrayObject *theta = dhkin_array_arg(args[2], "links", "theta", NPY_DOUBLE, 2, NULL, false);
    PyArrayObject *out =
        theta ? dhkin_array_arg(args[3], "links", "out", NPY_DOUBLE, 4, NULL, true) : NULL;
    if (out == NULL) return NULL;
    npy_intp count = PyArray_DIM(theta, 0);
    if (PyArray_DIM(theta, 1) != n || PyArray_DIM(out, 0) != count || PyArray_DIM(out, 1) != n ||
        PyArray_DIM(out, 2) != 4 || PyArray_DIM(out, 3) != 4) {
        PyErr_SetString(PyExc_TypeError, "links: theta must be (N, n) and out (N, n, 4, 4)");
        return NULL;
    }
    const double *t = (const double *)PyArray_DATA(theta);
    double *T = (double *)PyArray_DATA(out);
    for (npy_intp k = 0; k < count * n; k++) {
        double c, s;
        cos_sin(t[k], &c, &s);
        Frame F = IDENTITY_FRAME;
        dhkin_link_t L;
        read_links(&P[NCOL * (k % n)], 1, &L);
        dhkin_link(&L, modified, 1, &c, &s, F.R, F.p, NULL, NULL);
        write_pose(&F, T + 16 * k);
    }
    Py_RETURN_NONE;
}

/* cos_sin(x (N,), out (N, 2)) -> None: out[k] = (cos, sin) of x[k] as the batches compute them. */
static PyObject *py_cos_sin(PyObject *m, PyObject *const *args, Py_ssize_t nargs) {
    if (nargs != 2) {
        PyErr_Format(PyExc_TypeError, "cos_sin() takes 2 arguments (%zd given)", nargs);
        return NULL;
    }
    PyArrayObject *x = dhkin_array_arg(args[0], "cos_sin", "x", NPY_DOUBLE, 1, NULL, false);
    PyArrayObject *out =
        x ? dhkin_array_arg(args[1], "cos_sin", "out", NPY_DOUBLE, 2, NULL, true) : NULL;
    if (out == NULL) return NULL;
    npy_intp count = PyArray_DIM(x, 0);
    if (PyArray_DIM(out, 0) != count || PyArray_DIM(out, 1) != 2) {
        PyErr_SetString(PyExc_TypeError, "cos_sin: out must be (N, 2) for x (N,)");
        return NULL;
    }
    double *C = malloc(2 * (size_t)(count ? count : 1) * sizeof(double));
    if (C == NULL) return PyErr_NoMemory();
    double *S = C + count, *o = (double *)PyArray_DATA(out);
    cos_sin_many((const double *)PyArray_DATA(x), C, S, count, 1);
    for (npy_intp k = 0; k < count; k++) o[2 * k] = C[k], o[2 * k + 1] = S[k];
    free(C);
    Py_RETURN_NONE;
}

static PyObject *py_cores(PyObject *m, PyObject *unused) {
    return PyLong_FromLong(dhkin_available_cores());
}

static PyMethodDef module_methods[] = {
    {"fk", (PyCFunction)(void (*)(void))py_fk, METH_FASTCALL,
     "fk(P, modified, Q, out, threads) -> int: out[k] (N, 4, 4) = T_0n [m] of Q[k] (N, n) [rad];\n"
     "the first joint vector with a non-finite angle (out is then incomplete), or -1.\n"
     "threads: 0 = one per available core."},
    {"positions", (PyCFunction)(void (*)(void))py_positions, METH_FASTCALL,
     "positions(P, modified, Q, out, threads) -> int: out[k] (N, 3) = the tip's origin [m]; as fk."},
    {"jacobian", (PyCFunction)(void (*)(void))py_jacobian, METH_FASTCALL,
     "jacobian(P, modified, Q, out, threads) -> int: out[k] (N, 6, n) = the tip's geometric\n"
     "Jacobian in the base's axes, linear rows [m/s] first, per unit joint speed; as fk."},
    {"links", (PyCFunction)(void (*)(void))py_links, METH_FASTCALL,
     "links(P, modified, theta, out) -> None: out[k, i] (N, n, 4, 4) = T_{i-1,i} at theta[k, i]\n"
     "[rad], the offset included."},
    {"cos_sin", (PyCFunction)(void (*)(void))py_cos_sin, METH_FASTCALL,
     "cos_sin(x, out) -> None: out[k] = (cos x[k], sin x[k]) as the kernels compute them."},
    {"available_cores", py_cores, METH_NOARGS,
     "The threads a batch runs on by default: DHKIN_NUM_THREADS, else the cores this process\n"
     "may run on."},
    {NULL, NULL, 0, NULL},
};

static struct PyModuleDef dhnative_module = {
    PyModuleDef_HEAD_INIT, "_dhnative",
    "The D-H link product, compiled: one joint vector (Chain) and batches (fk, positions,\n"
    "jacobian, links); see the C source.", -1, module_methods, NULL, NULL, NULL, NULL,
};

PyMODINIT_FUNC PyInit__dhnative(void) {
    import_array();
    if (PyType_Ready(&ChainType) < 0) return NULL;
    PyObject *module = PyModule_Create(&dhnative_module);
    if (module == NULL) return NULL;
    if (PyModule_AddIntConstant(module, "ROWS", ROWS) < 0 ||
        PyModule_AddIntConstant(module, "CHUNK", CHUNK) < 0) {
        Py_DECREF(module);
        return NULL;
    }
    Py_INCREF(&ChainType);
    if (PyModule_AddObject(module, "Chain", (PyObject *)&ChainType) < 0) {
        Py_DECREF(&ChainType);
        Py_DECREF(module);
        return NULL;
    }
    return module;
}
