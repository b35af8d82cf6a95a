/* The physics steps of a control period, with the MX-28 law between them, as one call.

   The episode loop in Python spent as long between two world.step() calls as a quarter of the step
   itself: the interpreter's work around four dartpy calls. Here the same calls are made from C, in
   the same order as symgait.sim._actuator's Python stepper (positions into the log, velocities, the
   law, the forces, the optional pre-step call, the step, the optional force sample), so an episode
   is the same bit for bit. Loaded through ctypes.PyDLL: the GIL stays held and a Python exception
   raised by any call (a step hook's, a blown-up world's) propagates. Needs Python.h; without it the
   Python stepper runs the compiled law (_kernel). */

#define PY_SSIZE_T_CLEAN
#include <Python.h>
#include <string.h>

#include "_servo.h"

/* Call `vector()` and copy its n doubles into `out`; -1 with an exception set on failure. */
static int read_vector(PyObject *vector, double *out, long n) {
    PyObject *value = PyObject_CallNoArgs(vector);
    if (value == NULL) return -1;
    Py_buffer view;
    if (PyObject_GetBuffer(value, &view, PyBUF_C_CONTIGUOUS | PyBUF_FORMAT) < 0) {
        Py_DECREF(value);
        return -1;
    }
    int ok = view.itemsize == (Py_ssize_t)sizeof(double) && view.len == n * (Py_ssize_t)sizeof(double)
             && view.format != NULL && strcmp(view.format, "d") == 0;
    if (ok) memcpy(out, view.buf, (size_t)view.len);
    PyBuffer_Release(&view);
    Py_DECREF(value);
    if (!ok) {
        PyErr_Format(PyExc_ValueError, "the stepper expected %ld float64 values from %R", n, vector);
        return -1;
    }
    return 0;
}

static int call(PyObject *function, PyObject *argument) {
    PyObject *result = argument == NULL ? PyObject_CallNoArgs(function)
                                        : PyObject_CallOneArg(function, argument);
    if (result == NULL) return -1;
    Py_DECREF(result);
    return 0;
}

/* Physics steps row0 .. row1 - 1 of the period. positions, velocities: the skeleton's getters;
   set_forces(force): its setter, with `force` the numpy array the law writes (s->force); step: the
   world's step (or a hook's); pre: None or a call before each step (a push); sample: None or a call
   after each step whose mask byte is set (the foot-force sampling). */
int mx28_run(mx28_servo *s, long row0, long row1, PyObject *positions, PyObject *velocities,
             PyObject *set_forces, PyObject *force, PyObject *step, PyObject *pre, PyObject *sample,
             const unsigned char *mask) {
    const long n = s->n;
    for (long row = row0; row < row1; ++row) {
        if (read_vector(positions, s->q_log + row * n, n) < 0) return -1;
        if (read_vector(velocities, s->omega, n) < 0) return -1;
        mx28_apply_row(s, row);
        if (call(set_forces, force) < 0) return -1;
        if (pre != Py_None && call(pre, NULL) < 0) return -1;
        if (call(step, NULL) < 0) return -1;
        if (sample != Py_None && mask[row] && call(sample, NULL) < 0) return -1;
    }
    return 0;
}
