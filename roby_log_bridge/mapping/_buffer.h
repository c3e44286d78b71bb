/*
 * Copyright 2026 The roby_log_bridge developers. Licensed under BSD-3-Clause.
 *
 * The growable output buffer of the compiled writers (the canonical JSON
 * encoder, mapping/_cjson.c, and the CDR, _cdr.c): one definition, included
 * by both. Memory comes from PyMem; grow() raises MemoryError on failure.
 */
#ifndef ROBY_LOG_BRIDGE_BUFFER_H
#define ROBY_LOG_BRIDGE_BUFFER_H

#define PY_SSIZE_T_CLEAN
#include <Python.h>
#include <string.h>

typedef struct {
    char *buf;
    Py_ssize_t len, cap;
    int depth;   /* nesting of the value being written (the JSON encoder's guard) */
} Buffer;

/* Room for extra more bytes: 0, or -1 with MemoryError set. */
static inline int
grow(Buffer *out, Py_ssize_t extra)
{
    if (out->len + extra <= out->cap)
        return 0;
    Py_ssize_t cap = out->cap ? out->cap : 256;
    while (cap < out->len + extra) {
        if (cap > PY_SSIZE_T_MAX / 2) {
            PyErr_NoMemory();
            return -1;
        }
        cap *= 2;
    }
    char *buf = PyMem_Realloc(out->buf, cap);
    if (buf == NULL) {
        PyErr_NoMemory();
        return -1;
    }
    out->buf = buf;
    out->cap = cap;
    return 0;
}

/* Append n bytes. */
static inline int
put(Buffer *out, const char *text, Py_ssize_t n)
{
    if (grow(out, n) < 0)
        return -1;
    memcpy(out->buf + out->len, text, n);
    out->len += n;
    return 0;
}

#endif
