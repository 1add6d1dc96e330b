/* The argument checks of dhkin's C modules (included, each gets its own static copy).
 *
 * The compiled entry points read memory they are handed directly, so they take only arrays they
 * can read as they are: C-contiguous, aligned, native byte order, of one dtype; anything else
 * raises TypeError naming the argument, and the Python callers convert and retry. Requires
 * Python.h and numpy/arrayobject.h included before it.
 */
#ifndef DHKIN_CARGS_H
#define DHKIN_CARGS_H

#include <stdbool.h>
#include <string.h>

static inline const char *dhkin_dtype_name(int type) {
    switch (type) {
    case NPY_FLOAT64:
        return "float64";
    case NPY_BOOL:
        return "bool";
    case NPY_UINT8:
        return "uint8";
    case NPY_INT64:
        return "int64";
    default:
        return "numeric";
    }
}

/* obj as a C-contiguous, aligned, native-order array of dtype `type` with `ndim` dimensions
 * whose sizes match `shape` (NULL: any sizes; an entry −1: any size there); writable if asked.
 * NULL with a TypeError otherwise: "[fname: ]name must be …; this one is …" (what it is not)
 * or "… has the wrong shape". */
static inline PyArrayObject *dhkin_array_arg(PyObject *obj, const char *fname,
                                             const char *name, int type, int ndim,
                                             const npy_intp *shape, bool writable) {
    const char *sep = fname == NULL ? "" : ": ";
    fname = fname == NULL ? "" : fname;
    if (!PyArray_Check(obj)) {
        PyErr_Format(PyExc_TypeError, "%s%s%s must be a numpy array", fname, sep, name);
        return NULL;
    }
    PyArrayObject *a = (PyArrayObject *)obj;
    int need = NPY_ARRAY_C_CONTIGUOUS | NPY_ARRAY_ALIGNED | (writable ? NPY_ARRAY_WRITEABLE : 0);
    if (PyArray_TYPE(a) != type || PyArray_NDIM(a) != ndim ||
        (PyArray_FLAGS(a) & need) != need || PyArray_ISBYTESWAPPED(a)) {
        char why[160] = "";
        const char *parts[6] = {PyArray_TYPE(a) != type ? "of another dtype" : "",
                                PyArray_NDIM(a) != ndim ? "of another number of dims" : "",
                                PyArray_IS_C_CONTIGUOUS(a) ? "" : "not C-contiguous",
                                PyArray_ISALIGNED(a) ? "" : "not aligned",
                                PyArray_ISBYTESWAPPED(a) ? "byte-swapped" : "",
                                writable && !PyArray_ISWRITEABLE(a) ? "read-only" : ""};
        for (int i = 0; i < 6; i++)
            if (parts[i][0] != '\0') {
                if (why[0] != '\0')
                    strncat(why, ", ", sizeof why - strlen(why) - 1);
                strncat(why, parts[i], sizeof why - strlen(why) - 1);
            }
        PyErr_Format(PyExc_TypeError,
                     "%s%s%s must be a C-contiguous%s %s array of %d dims, aligned and in native "
                     "byte order; this one is %s",
                     fname, sep, name, writable ? ", writable" : "", dhkin_dtype_name(type), ndim,
                     why);
        return NULL;
    }
    if (shape != NULL)
        for (int i = 0; i < ndim; i++)
            if (shape[i] >= 0 && PyArray_DIM(a, i) != shape[i]) {
                PyErr_Format(PyExc_TypeError, "%s%s%s has the wrong shape", fname, sep, name);
                return NULL;
            }
    return a;
}

/* a Python float (or anything with __float__) into *out; false with a TypeError otherwise:
 * "[fname: ]name must be a real number, not <its type>" */
static inline bool dhkin_double_arg(PyObject *obj, const char *fname, const char *name,
                                    double *out) {
    *out = PyFloat_AsDouble(obj);
    if (!(*out == -1.0 && PyErr_Occurred()))
        return true;
    PyErr_Clear();
    PyErr_Format(PyExc_TypeError, "%s%s%s must be a real number, not %s",
                 fname == NULL ? "" : fname, fname == NULL ? "" : ": ", name,
                 Py_TYPE(obj)->tp_name);
    return false;
}

#endif
