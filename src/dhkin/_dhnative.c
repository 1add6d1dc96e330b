/* The D-H link product of one joint vector, compiled: the single-pose FK and Jacobian of a robot
 * built from a D-H table (dhkin.Robot.fk / Robot.jacobian of one q at the TCP).
 *
 * A Chain holds a table's link parameters (the layout of dhkin._dhproduct.parameters: per link
 * cos α, sin α, a [m], d [m], offset [rad]), its convention, and the robot's mount T_world_base
 * and tool T_flange_tcp when they are not the identity. Chain.fk(q) returns T_world_tcp, a new
 * C-contiguous (4, 4) float64 array; Chain.jacobian(q) the (6, n) geometric Jacobian of the TCP in
 * world axes (linear rows first). Both take only a 1-D float64 ndarray of n finite values (any
 * stride) and return None for anything else -- another type, dtype, shape, NaN or inf, or an
 * angle q + offset that overflows -- so that the caller runs its full argument check (and its
 * messages) on exactly those inputs. No error is raised for a joint vector.
 *
 * The link product is dhkin._dhproduct.link's, operation for operation, and cos/sin are the batch
 * kernels' (dhkin._dhkernel._sincos, libm beyond 4e6 rad), so that one pose without mount and tool
 * is bit for bit the pose the batch kernels give. The mount is the frame the product starts from
 * (T_world_base · T_01 ⋯), the tool is multiplied on the right at the end.
 */
#define PY_SSIZE_T_CLEAN
#include <Python.h>
#include <math.h>
#include <numpy/arrayobject.h>

/* No fused multiply-adds, so that the rounding is the batch kernels': gcc in ISO C mode (-std=c11)
 * does not contract; clang does unless told. */
#ifdef __clang__
#pragma STDC FP_CONTRACT OFF
#endif

/* columns of the parameter rows (dhkin._dhproduct: CA, SA, A, D, OFFSET) */
enum { CA, SA, A, D, OFFSET, NCOL };

/* cos and sin: the reduction by multiples of π/2 in three parts and the Taylor series to degree
 * 17 / 18 of dhkin._dhkernel._sincos, with the same constants (Python's repr of each double). */
#define PIO2_1 1.570796325802803
#define PIO2_2 9.920935791635221e-10
#define PIO2_3 5.170182981794105e-19
#define TWO_OVER_PI 0.6366197723675814
#define REDUCE_LIMIT 4.0e6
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

static inline void cos_sin(double x, double *c, double *s) {
    if (!(fabs(x) <= REDUCE_LIMIT)) {
        *c = cos(x);
        *s = sin(x);
        return;
    }
    double k = floor(x * TWO_OVER_PI + 0.5);
    double r = ((x - k * PIO2_1) - k * PIO2_2) - k * PIO2_3;
    double z = r * r;
    double sr = r + r * z *
        (S3 + z * (S5 + z * (S7 + z * (S9 + z * (S11 + z * (S13 + z * (S15 + z * S17)))))));
    double cr = 1.0 - 0.5 * z + z * z *
        (C4 + z * (C6 + z * (C8 + z * (C10 + z * (C12 + z * (C14 + z * (C16 + z * C18)))))));
    long long quadrant = (long long)k & 3;
    double sv = (quadrant & 1) ? cr : sr;
    double cv = (quadrant & 1) ? sr : cr;
    *c = ((quadrant + 1) & 2) ? -cv : cv;
    *s = (quadrant & 2) ? -sv : sv;
}

/* A frame: rotation row-major R[9], origin p[3] [m]. */
typedef struct {
    double R[9];
    double p[3];
} Frame;

/* Rotate the columns (i, j) of R by the angle whose cosine and sine are c and s:
 * col_i' = c·col_i + s·col_j, col_j' = c·col_j − s·col_i (a rotation about the third axis). */
static inline void turn(double *R, int i, int j, double c, double s) {
    for (int row = 0; row < 3; row++) {
        double ri = R[3 * row + i], rj = R[3 * row + j];
        R[3 * row + i] = ri * c + rj * s;
        R[3 * row + j] = rj * c - ri * s;
    }
}

/* Apply one link (its parameter row) at (ct, st) to F (dhkin._dhproduct.link); z and o: the joint's axis and a point
 * of it, in F's frame before the link (may be NULL). */
static inline void dh_link(const double *row, int modified, double ct, double st, Frame *F, double *z,
                        double *o) {
    double ca = row[CA], sa = row[SA], a = row[A], d = row[D];
    double *R = F->R, *p = F->p;
    if (modified) { /* Rx(α) · Tx(a) · Rz(θ) · Tz(d) */
        turn(R, 1, 2, ca, sa);
        p[0] = p[0] + a * R[0];
        p[1] = p[1] + a * R[3];
        p[2] = p[2] + a * R[6];
        if (z) {
            z[0] = R[2], z[1] = R[5], z[2] = R[8];
            o[0] = p[0], o[1] = p[1], o[2] = p[2];
        }
        turn(R, 0, 1, ct, st);
        p[0] = p[0] + d * R[2];
        p[1] = p[1] + d * R[5];
        p[2] = p[2] + d * R[8];
    } else { /* Rz(θ) · Tz(d) · Tx(a) · Rx(α) */
        if (z) {
            z[0] = R[2], z[1] = R[5], z[2] = R[8];
            o[0] = p[0], o[1] = p[1], o[2] = p[2];
        }
        turn(R, 0, 1, ct, st);
        p[0] = p[0] + d * R[2] + a * R[0];
        p[1] = p[1] + d * R[5] + a * R[3];
        p[2] = p[2] + d * R[8] + a * R[6];
        turn(R, 1, 2, ca, sa);
    }
}

typedef struct {
    PyObject_HEAD
    Py_ssize_t n;
    int modified;
    int has_base, has_tool;
    Frame base, tool;
    double *P; /* n rows of NCOL */
} Chain;

/* The joint vector an argument holds: its values and their stride [bytes]. */
typedef struct {
    const char *data;
    npy_intp stride;
} Joints;

/* 1 if obj is a 1-D float64 ndarray of n values whose angles q + offset are all finite (then
 * *q points at them), else 0 (nothing raised). */
static int accept(const Chain *self, PyObject *obj, Joints *q) {
    if (!PyArray_CheckExact(obj)) return 0;
    PyArrayObject *array = (PyArrayObject *)obj;
    if (PyArray_NDIM(array) != 1 || PyArray_DIM(array, 0) != self->n ||
        PyArray_TYPE(array) != NPY_DOUBLE || !PyArray_ISNOTSWAPPED(array) ||
        !PyArray_ISALIGNED(array))
        return 0;
    q->data = PyArray_BYTES(array);
    q->stride = PyArray_STRIDE(array, 0);
    for (Py_ssize_t i = 0; i < self->n; i++) {
        double x = *(const double *)(q->data + i * q->stride) + self->P[NCOL * i + OFFSET];
        if (!isfinite(x)) return 0;
    }
    return 1;
}

/* Apply link i of the chain at the joint vector q to F (z, o: see link). */
static inline void next_link(const Chain *self, const Joints *q, Py_ssize_t i, Frame *F, double *z,
                             double *o) {
    const double *row = &self->P[NCOL * i];
    double c, s;
    cos_sin(*(const double *)(q->data + i * q->stride) + row[OFFSET], &c, &s);
    dh_link(row, self->modified, c, s, F, z, o);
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
    const double *p = F.p; /* the TCP */
    for (Py_ssize_t i = 0; i < n; i++) {
        double zx = J[3 * n + i], zy = J[4 * n + i], zz = J[5 * n + i];
        double rx = p[0] - J[i], ry = p[1] - J[n + i], rz = p[2] - J[2 * n + i];
        J[i] = zy * rz - zz * ry;
        J[n + i] = zz * rx - zx * rz;
        J[2 * n + i] = zx * ry - zy * rx;
    }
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
    self->P = PyMem_Malloc(sizeof(double) * (size_t)(NCOL * n));
    if (self->P == NULL) {
        Py_DECREF(P);
        Py_DECREF(self);
        return PyErr_NoMemory();
    }
    memcpy(self->P, PyArray_DATA(P), sizeof(double) * (size_t)(NCOL * n));
    Py_DECREF(P);
    if (!read_transform(base, "T_world_base", &self->base, &self->has_base) ||
        !read_transform(tool, "T_flange_tcp", &self->tool, &self->has_tool)) {
        Py_DECREF(self);
        return NULL;
    }
    return (PyObject *)self;
}

static void Chain_dealloc(Chain *self) {
    PyMem_Free(self->P);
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

static struct PyModuleDef dhnative_module = {
    PyModuleDef_HEAD_INIT, "_dhnative",
    "The D-H product of one joint vector, compiled (see Chain).", -1, NULL, NULL, NULL, NULL, NULL,
};

PyMODINIT_FUNC PyInit__dhnative(void) {
    import_array();
    if (PyType_Ready(&ChainType) < 0) return NULL;
    PyObject *module = PyModule_Create(&dhnative_module);
    if (module == NULL) return NULL;
    Py_INCREF(&ChainType);
    if (PyModule_AddObject(module, "Chain", (PyObject *)&ChainType) < 0) {
        Py_DECREF(&ChainType);
        Py_DECREF(module);
        return NULL;
    }
    return module;
}
