/*
 * Copyright 2026 The roby_log_bridge developers. Licensed under BSD-3-Clause.
 *
 * The CDR of the two message types that make nearly every message of a bag,
 * compiled: string_message_cdr(plain) is std_msgs/String's,
 * diagnostic_array_cdr(plain) DiagnosticArray's, byte for
 * byte what ros_types' pure-Python versions return (tested on every corpus
 * message). Little-endian, 4-byte header;
 * only 4-byte alignment occurs in either, so it is by the buffer's length.
 */
#include "_buffer.h"
#include <stdint.h>

static PyObject *k_data, *k_header, *k_stamp, *k_sec, *k_nanosec, *k_frame_id, *k_status,
    *k_level, *k_name, *k_message, *k_hardware_id, *k_values, *k_key, *k_value;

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

/* a message's buffer, begun with the encapsulation header */
static int
begin(Buffer *b)
{
    if (grow(b, 4) < 0)
        return -1;
    memcpy(b->buf, "\x00\x01\x00\x00", 4);
    b->len = 4;
    return 0;
}

/* the bytes of a message (if rc is 0); the buffer is freed */
static PyObject *
finish(Buffer *b, int rc)
{
    PyObject *out = rc == 0 ? PyBytes_FromStringAndSize(b->buf, b->len) : NULL;
    PyMem_Free(b->buf);
    return out;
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

/* a status after its level byte: name, message, hardware_id, values (4-aligned) */
static int
put_status_body(Buffer *b, PyObject *status)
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

/*
 * The statuses of a topic's previous message ({id: (status, body bytes)}),
 * and those of this one: a status that is the same object as before is
 * taken as unchanged (the mapping makes a new one for any change), its body
 * copied. The body begins 4-aligned, so its bytes do not depend on where.
 */
typedef struct {
    PyObject *before, *now;
} Bodies;

/* the body of a status from the previous message, or made now; NULL on error */
static PyObject *
body_of(PyObject *status, Bodies *bodies)
{
    PyObject *key = PyLong_FromVoidPtr(status);
    if (key == NULL)
        return NULL;
    PyObject *entry = PyDict_GetItemWithError(bodies->before, key);
    if (entry != NULL && PyTuple_GET_ITEM(entry, 0) == status) {
        Py_INCREF(entry);
    } else if (PyErr_Occurred()) {
        Py_DECREF(key);
        return NULL;
    } else {
        Buffer t = {NULL, 0, 0, 0};
        int rc = put_status_body(&t, status);
        PyObject *body = rc == 0 ? PyBytes_FromStringAndSize(t.buf, t.len) : NULL;
        PyMem_Free(t.buf);
        entry = body ? PyTuple_Pack(2, status, body) : NULL;
        Py_XDECREF(body);
    }
    if (entry == NULL || PyDict_SetItem(bodies->now, key, entry) < 0) {
        Py_DECREF(key);
        Py_XDECREF(entry);
        return NULL;
    }
    Py_DECREF(key);
    PyObject *body = Py_NewRef(PyTuple_GET_ITEM(entry, 1));
    Py_DECREF(entry);
    return body;
}

static int
put_status(Buffer *b, PyObject *status, Bodies *bodies)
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
    if (bodies == NULL)
        return put_status_body(b, status);
    PyObject *body = body_of(status, bodies);
    if (body == NULL)
        return -1;
    Py_ssize_t pad = (4 - b->len % 4) % 4, n = PyBytes_GET_SIZE(body);
    rc = grow(b, pad + n);
    if (rc == 0) {
        memset(b->buf + b->len, 0, pad);
        memcpy(b->buf + b->len + pad, PyBytes_AS_STRING(body), n);
        b->len += pad + n;
    }
    Py_DECREF(body);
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
put_array(Buffer *b, PyObject *plain, Bodies *bodies)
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
        rc = put_status(b, PySequence_Fast_GET_ITEM(seq, i), bodies);
    Py_DECREF(seq);
    return rc;
}

/*
 * diagnostic_array_cdr(plain, bodies=None): with bodies (a dict kept per
 * topic, empty at first), the unchanged statuses of the topic's previous
 * message are copied, not written again; bodies then holds this message's.
 */
static PyObject *
diagnostic_array_cdr(PyObject *self, PyObject *const *args, Py_ssize_t nargs,
                     PyObject *kwnames)
{
    PyObject *plain = nargs >= 1 ? args[0] : NULL, *given = nargs >= 2 ? args[1] : Py_None;
    Py_ssize_t nkw = kwnames ? PyTuple_GET_SIZE(kwnames) : 0;
    int bad = nargs < 1 || nargs > 2 || nkw > 1 || (nkw == 1 && nargs == 2);
    if (!bad && nkw == 1) {
        bad = !PyUnicode_Check(PyTuple_GET_ITEM(kwnames, 0))
            || PyUnicode_CompareWithASCIIString(PyTuple_GET_ITEM(kwnames, 0), "bodies") != 0;
        given = args[nargs];
    }
    if (bad || (given != Py_None && !PyDict_CheckExact(given))) {
        PyErr_SetString(PyExc_TypeError, "diagnostic_array_cdr(plain, bodies: dict = None)");
        return NULL;
    }
    Bodies bodies = {given != Py_None ? given : NULL, NULL};
    if (bodies.before != NULL && (bodies.now = PyDict_New()) == NULL)
        return NULL;
    Buffer b = {NULL, 0, 0, 0};
    int rc = begin(&b) < 0 ? -1 : put_array(&b, plain, bodies.before ? &bodies : NULL);
    if (rc == 0 && bodies.before != NULL) {
        PyDict_Clear(bodies.before);
        rc = PyDict_Update(bodies.before, bodies.now);
    }
    Py_XDECREF(bodies.now);
    return finish(&b, rc);
}

/* string_message_cdr(plain): a std_msgs/String of its plain dict, {"data": text} */
static PyObject *
string_message_cdr(PyObject *self, PyObject *plain)
{
    PyObject *text = item(plain, k_data);
    if (text == NULL)
        return NULL;
    Buffer b = {NULL, 0, 0, 0};
    PyObject *out = finish(&b, begin(&b) < 0 ? -1 : put_string(&b, text));
    Py_DECREF(text);
    return out;
}

static PyMethodDef methods[] = {
    {"string_message_cdr", string_message_cdr, METH_O,
     "string_message_cdr(plain): the CDR bytes of a std_msgs/String given as {'data': text}."},
    {"diagnostic_array_cdr", (PyCFunction)(void (*)(void))diagnostic_array_cdr,
     METH_FASTCALL | METH_KEYWORDS,
     "diagnostic_array_cdr(plain, bodies=None): the CDR bytes of a DiagnosticArray (plain "
     "dicts); bodies: a dict per topic, to copy the statuses its previous message had."},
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
    PyObject **keys[] = {&k_data, &k_header, &k_stamp, &k_sec, &k_nanosec, &k_frame_id,
                         &k_status, &k_level, &k_name, &k_message, &k_hardware_id, &k_values,
                         &k_key, &k_value};
    const char *names[] = {"data", "header", "stamp", "sec", "nanosec", "frame_id", "status",
                           "level", "name", "message", "hardware_id", "values", "key",
                           "value"};
    for (size_t i = 0; i < sizeof(keys) / sizeof(keys[0]); i++) {
        *keys[i] = PyUnicode_InternFromString(names[i]);
        if (*keys[i] == NULL)
            return NULL;
    }
    return PyModule_Create(&module);
}
