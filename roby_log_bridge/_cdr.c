/*
 * Copyright 2026 The roby_log_bridge developers. Licensed under BSD-3-Clause.
 *
 * The CDR of the two message types that make nearly every message of a bag,
 * compiled: string_cdr(text) is std_msgs/String's, diagnostic_array_cdr(plain)
 * DiagnosticArray's, byte for byte what ros_types' pure-Python versions
 * return (tested on every corpus message). Little-endian, 4-byte header;
 * only 4-byte alignment occurs in either, so it is by the buffer's length.
 */
#include "_buffer.h"
#include <stdint.h>

static PyObject *k_header, *k_stamp, *k_sec, *k_nanosec, *k_frame_id, *k_status, *k_level,
    *k_name, *k_message, *k_hardware_id, *k_values, *k_key, *k_value;

static void
put_u32(char *at, uint32_t v)
{
    at[0] = (char)(v & 0xff);
    at[1] = (char)((v >> 8) & 0xff);
    at[2] = (char)((v >> 16) & 0xff);
    at[3] = (char)((v >> 24) & 0xff);
}

/* pad to 4, then a uint32 */
static int
put_uint32(Buffer *b, uint32_t v)
{
    Py_ssize_t pad = (4 - b->len % 4) % 4;
    if (grow(b, pad + 4) < 0)
        return -1;
    memset(b->buf + b->len, 0, pad);
    put_u32(b->buf + b->len + pad, v);
    b->len += pad + 4;
    return 0;
}

/* pad to 4, then uint32 size with the NUL, UTF-8 bytes, NUL */
static int
put_string(Buffer *b, PyObject *text)
{
    Py_ssize_t n;
    if (!PyUnicode_Check(text)) {
        PyErr_Format(PyExc_TypeError, "a CDR string must be str, not %.100s",
                     Py_TYPE(text)->tp_name);
        return -1;
    }
    const char *data = PyUnicode_AsUTF8AndSize(text, &n);
    if (data == NULL)
        return -1;
    if (n >= UINT32_MAX) {
        PyErr_SetString(PyExc_OverflowError, "a CDR string of 4 GiB or more");
        return -1;
    }
    if (put_uint32(b, (uint32_t)(n + 1)) < 0 || grow(b, n + 1) < 0)
        return -1;
    memcpy(b->buf + b->len, data, n);
    b->buf[b->len + n] = 0;
    b->len += n + 1;
    return 0;
}

/* an item as plain[key] does (KeyError for a missing key) */
static PyObject *
item(PyObject *plain, PyObject *key)
{
    return PyObject_GetItem(plain, key);
}

static int
put_item_string(Buffer *b, PyObject *plain, PyObject *key)
{
    PyObject *v = item(plain, key);
    if (v == NULL)
        return -1;
    int rc = put_string(b, v);
    Py_DECREF(v);
    return rc;
}

/* an int in [lo, hi], as int.to_bytes and bytearray.append check */
static int
int_in(PyObject *v, long long lo, long long hi, PyObject *error, long long *out)
{
    if (!PyLong_Check(v)) {
        PyErr_Format(PyExc_TypeError, "an integer is required, not %.100s",
                     Py_TYPE(v)->tp_name);
        return -1;
    }
    int overflow;
    long long x = PyLong_AsLongLongAndOverflow(v, &overflow);
    if (x == -1 && PyErr_Occurred())
        return -1;
    if (overflow || x < lo || x > hi) {
        PyErr_SetString(error, "value out of range");
        return -1;
    }
    *out = x;
    return 0;
}

/* the bytes of a message: the encapsulation header, then write(plain) */
static PyObject *
message_cdr(int (*write)(Buffer *, PyObject *), PyObject *plain)
{
    Buffer b = {NULL, 0, 0, 0};
    if (grow(&b, 4) < 0)
        return NULL;
    memcpy(b.buf, "\x00\x01\x00\x00", 4);
    b.len = 4;
    PyObject *out = NULL;
    if (write(&b, plain) == 0)
        out = PyBytes_FromStringAndSize(b.buf, b.len);
    PyMem_Free(b.buf);
    return out;
}

static PyObject *
string_cdr(PyObject *self, PyObject *text)
{
    return message_cdr(put_string, text);
}

/* the values of a status: a sequence of {key, value} */
static int
put_values(Buffer *b, PyObject *values)
{
    PyObject *seq = PySequence_Fast(values, "values must be a sequence");
    if (seq == NULL)
        return -1;
    Py_ssize_t n = PySequence_Fast_GET_SIZE(seq);
    int rc = put_uint32(b, (uint32_t)n);
    for (Py_ssize_t i = 0; rc == 0 && i < n; i++) {
        PyObject *kv = PySequence_Fast_GET_ITEM(seq, i);
        rc = put_item_string(b, kv, k_key);
        if (rc == 0)
            rc = put_item_string(b, kv, k_value);
    }
    Py_DECREF(seq);
    return rc;
}

static int
put_status(Buffer *b, PyObject *status)
{
    long long level;
    PyObject *v = item(status, k_level);
    if (v == NULL)
        return -1;
    int rc = int_in(v, 0, 255, PyExc_ValueError, &level);
    Py_DECREF(v);
    if (rc < 0 || grow(b, 1) < 0)
        return -1;
    b->buf[b->len++] = (char)level;
    if (put_item_string(b, status, k_name) < 0 || put_item_string(b, status, k_message) < 0
            || put_item_string(b, status, k_hardware_id) < 0)
        return -1;
    v = item(status, k_values);
    if (v == NULL)
        return -1;
    rc = put_values(b, v);
    Py_DECREF(v);
    return rc;
}

static int
put_header(Buffer *b, PyObject *header)
{
    long long sec, nanosec;
    PyObject *stamp = item(header, k_stamp);
    if (stamp == NULL)
        return -1;
    PyObject *s = item(stamp, k_sec);
    int rc = s == NULL ? -1 : int_in(s, INT32_MIN, INT32_MAX, PyExc_OverflowError, &sec);
    Py_XDECREF(s);
    if (rc == 0) {
        PyObject *ns = item(stamp, k_nanosec);
        rc = ns == NULL ? -1 : int_in(ns, 0, UINT32_MAX, PyExc_OverflowError, &nanosec);
        Py_XDECREF(ns);
    }
    Py_DECREF(stamp);
    if (rc < 0 || grow(b, 8) < 0)
        return -1;
    put_u32(b->buf + b->len, (uint32_t)(int32_t)sec);
    put_u32(b->buf + b->len + 4, (uint32_t)nanosec);
    b->len += 8;
    return put_item_string(b, header, k_frame_id);
}

static int
put_array(Buffer *b, PyObject *plain)
{
    PyObject *header = item(plain, k_header);
    if (header == NULL)
        return -1;
    int rc = put_header(b, header);
    Py_DECREF(header);
    if (rc < 0)
        return -1;
    PyObject *statuses = item(plain, k_status);
    if (statuses == NULL)
        return -1;
    PyObject *seq = PySequence_Fast(statuses, "status must be a sequence");
    Py_DECREF(statuses);
    if (seq == NULL)
        return -1;
    Py_ssize_t n = PySequence_Fast_GET_SIZE(seq);
    rc = put_uint32(b, (uint32_t)n);
    for (Py_ssize_t i = 0; rc == 0 && i < n; i++)
        rc = put_status(b, PySequence_Fast_GET_ITEM(seq, i));
    Py_DECREF(seq);
    return rc;
}

static PyObject *
diagnostic_array_cdr(PyObject *self, PyObject *plain)
{
    return message_cdr(put_array, plain);
}

static PyMethodDef methods[] = {
    {"string_cdr", string_cdr, METH_O,
     "string_cdr(text): the CDR bytes of a std_msgs/String holding text."},
    {"diagnostic_array_cdr", diagnostic_array_cdr, METH_O,
     "diagnostic_array_cdr(plain): the CDR bytes of a DiagnosticArray (plain dicts)."},
    {NULL, NULL, 0, NULL},
};

static struct PyModuleDef module = {
    PyModuleDef_HEAD_INIT, "_cdr",
    "The compiled CDR of std_msgs/String and DiagnosticArray (see ros_types.py).", -1,
    methods,
};

PyMODINIT_FUNC
PyInit__cdr(void)
{
    PyObject **keys[] = {&k_header, &k_stamp, &k_sec, &k_nanosec, &k_frame_id, &k_status,
                         &k_level, &k_name, &k_message, &k_hardware_id, &k_values, &k_key,
                         &k_value};
    const char *names[] = {"header", "stamp", "sec", "nanosec", "frame_id", "status",
                           "level", "name", "message", "hardware_id", "values", "key",
                           "value"};
    for (size_t i = 0; i < sizeof(keys) / sizeof(keys[0]); i++) {
        *keys[i] = PyUnicode_InternFromString(names[i]);
        if (*keys[i] == NULL)
            return NULL;
    }
    return PyModule_Create(&module);
}
