/*
 * Copyright 2026 The roby_log_bridge developers. Licensed under BSD-3-Clause.
 *
 * The CDR of the two message types that make nearly every message of a bag,
 * compiled: string_cdr(text) is std_msgs/String's, diagnostic_array_cdr(plain)
 * DiagnosticArray's, byte for byte what ros_types' pure-Python versions
 * return (tested on every corpus message). Little-endian, 4-byte header;
 * only 4-byte alignment occurs in either, so it is by the buffer's length.
 */
#define PY_SSIZE_T_CLEAN
#include <Python.h>
#include <stdint.h>
#include <string.h>

typedef struct {
    char *buf;
    Py_ssize_t len, cap;
} Buf;

static PyObject *k_header, *k_stamp, *k_sec, *k_nanosec, *k_frame_id, *k_status, *k_level,
    *k_name, *k_message, *k_hardware_id, *k_values, *k_key, *k_value;

static int
grow(Buf *b, Py_ssize_t extra)
{
    if (b->len + extra <= b->cap)
        return 0;
    Py_ssize_t cap = b->cap ? b->cap : 512;
    while (cap < b->len + extra) {
        if (cap > PY_SSIZE_T_MAX / 2) {
            PyErr_NoMemory();
            return -1;
        }
        cap *= 2;
    }
    char *buf = PyMem_Realloc(b->buf, cap);
    if (buf == NULL) {
        PyErr_NoMemory();
        return -1;
    }
    b->buf = buf;
    b->cap = cap;
    return 0;
}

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
put_uint32(Buf *b, uint32_t v)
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
put_string(Buf *b, PyObject *text)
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
put_item_string(Buf *b, PyObject *plain, PyObject *key)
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

/* the bytes of a message: the encapsulation header, then put(plain) */
static PyObject *
message_cdr(int (*put)(Buf *, PyObject *), PyObject *plain)
{
    Buf b = {NULL, 0, 0};
    if (grow(&b, 4) < 0)
        return NULL;
    memcpy(b.buf, "\x00\x01\x00\x00", 4);
    b.len = 4;
    PyObject *out = NULL;
    if (put(&b, plain) == 0)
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
put_values(Buf *b, PyObject *values)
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
put_level(Buf *b, PyObject *status)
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
    return 0;
}

/* what follows a status's level: it starts 4-aligned (its name's size), so its
   bytes are the same wherever the status is in the array */
static int
put_status_rest(Buf *b, PyObject *status)
{
    if (put_item_string(b, status, k_name) < 0 || put_item_string(b, status, k_message) < 0
            || put_item_string(b, status, k_hardware_id) < 0)
        return -1;
    PyObject *v = item(status, k_values);
    if (v == NULL)
        return -1;
    int rc = put_values(b, v);
    Py_DECREF(v);
    return rc;
}

static int
put_status(Buf *b, PyObject *status)
{
    return put_level(b, status) < 0 ? -1 : put_status_rest(b, status);
}

/*
 * A status through the cache {id(status): (status, its rest's bytes)}: the
 * plan view repeats, message after message, the same status objects of the
 * tasks that did not change (the mapping never changes a status once made),
 * and most of a long log's bag is the plan view. The entry holds the status,
 * so its id is not reused while cached; ``used`` gets the entries of this call.
 */
static int
put_status_cached(Buf *b, PyObject *status, PyObject *cache, PyObject *used)
{
    PyObject *key = PyLong_FromVoidPtr(status);
    if (key == NULL)
        return -1;
    PyObject *entry = PyDict_GetItemWithError(cache, key);   /* borrowed */
    PyObject *rest = NULL;
    int rc = -1;
    if (entry != NULL && PyTuple_CheckExact(entry) && PyTuple_GET_SIZE(entry) == 2
            && PyTuple_GET_ITEM(entry, 0) == status
            && PyBytes_CheckExact(PyTuple_GET_ITEM(entry, 1))) {
        rest = PyTuple_GET_ITEM(entry, 1);
        Py_INCREF(rest);
    } else if (!PyErr_Occurred()) {
        Buf t = {NULL, 0, 0};
        if (put_status_rest(&t, status) == 0)
            rest = PyBytes_FromStringAndSize(t.buf, t.len);
        PyMem_Free(t.buf);
    }
    if (rest != NULL && put_level(b, status) == 0) {
        Py_ssize_t pad = (4 - b->len % 4) % 4, n = PyBytes_GET_SIZE(rest);
        if (grow(b, pad + n) == 0) {
            memset(b->buf + b->len, 0, pad);
            memcpy(b->buf + b->len + pad, PyBytes_AS_STRING(rest), n);
            b->len += pad + n;
            PyObject *kept = PyTuple_Pack(2, status, rest);
            rc = kept == NULL ? -1 : PyDict_SetItem(used, key, kept);
            Py_XDECREF(kept);
        }
    }
    Py_XDECREF(rest);
    Py_DECREF(key);
    return rc;
}

static int
put_header(Buf *b, PyObject *header)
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

/* the array; ``cache`` (a dict, or NULL) as put_status_cached's, left with this array's */
static int
put_array_cached(Buf *b, PyObject *plain, PyObject *cache)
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
    PyObject *used = cache == NULL ? NULL : PyDict_New();
    if (cache != NULL && used == NULL)
        rc = -1;
    for (Py_ssize_t i = 0; rc == 0 && i < n; i++) {
        PyObject *status = PySequence_Fast_GET_ITEM(seq, i);
        rc = used == NULL ? put_status(b, status) : put_status_cached(b, status, cache, used);
    }
    Py_DECREF(seq);
    if (rc == 0 && used != NULL) {
        PyDict_Clear(cache);
        rc = PyDict_Update(cache, used);
    }
    Py_XDECREF(used);
    return rc;
}

static PyObject *
diagnostic_array_cdr(PyObject *self, PyObject *const *args, Py_ssize_t nargs)
{
    if (nargs < 1 || nargs > 2) {
        PyErr_SetString(PyExc_TypeError, "diagnostic_array_cdr(plain, cache=None)");
        return NULL;
    }
    PyObject *cache = nargs == 2 && args[1] != Py_None ? args[1] : NULL;
    if (cache != NULL && !PyDict_CheckExact(cache)) {
        PyErr_SetString(PyExc_TypeError, "the cache must be a dict");
        return NULL;
    }
    Buf b = {NULL, 0, 0};
    if (grow(&b, 4) < 0)
        return NULL;
    memcpy(b.buf, "\x00\x01\x00\x00", 4);
    b.len = 4;
    PyObject *out = NULL;
    if (put_array_cached(&b, args[0], cache) == 0)
        out = PyBytes_FromStringAndSize(b.buf, b.len);
    PyMem_Free(b.buf);
    return out;
}

static PyMethodDef methods[] = {
    {"string_cdr", string_cdr, METH_O,
     "string_cdr(text): the CDR bytes of a std_msgs/String holding text."},
    {"diagnostic_array_cdr", (PyCFunction)(void (*)(void))diagnostic_array_cdr, METH_FASTCALL,
     "diagnostic_array_cdr(plain, cache=None): the CDR bytes of a DiagnosticArray (plain\n"
     "dicts); cache: a dict kept from one call to the next, for arrays that repeat\n"
     "status objects (the plan view), which it then holds."},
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
