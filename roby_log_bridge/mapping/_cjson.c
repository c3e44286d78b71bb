/*
 * Copyright 2026 The roby_log_bridge developers. Licensed under BSD-3-Clause.
 *
 * The compiled canonical JSON encoder: encode(value, hook) returns exactly
 * json.dumps(to_canonical(value, hook), ensure_ascii=False,
 * separators=(',', ':')), in one pass and without building the
 * intermediate dicts. The common decoded types (nil, booleans, integers,
 * floats, UTF-8 strings, arrays, hashes, Symbols, typed Roby objects through
 * the hook) are encoded here; any other value goes through the Python
 * to_canonical and its result is encoded as plain JSON, as json.dumps would.
 */
#include "../_buffer.h"
#include <math.h>

#define MAX_DEPTH 1000

typedef struct {
    PyObject_HEAD
    PyObject *symbol_type, *distinct_key_type, *hash_with_default_type;
    PyObject *typed;        /* frozenset of the typed Roby classes */
    PyObject *to_canonical; /* the Python walk, for every other type */
    PyObject *str_value, *str_default;
    /* set_refs: DRobyIDs of the plan's objects written here (NULL: all by the hook) */
    PyObject *droby_id_type, *remote_id_type, *objects, *models, *ref_kinds;
    PyObject *str_droby_id, *str_id, *str_model_name, *str_task, *str_symbol, *str_name, *str_kind;
} Encoder;

#define PUT_LITERAL(out, s) put((out), (s), (Py_ssize_t)sizeof(s) - 1)

/* A JSON string as json.dumps(ensure_ascii=False) writes it. */
static int
put_string(Buffer *out, PyObject *s)
{
    Py_ssize_t n;
    const char *p = PyUnicode_AsUTF8AndSize(s, &n);
    if (p == NULL)
        return -1;
    if (grow(out, n + 2) < 0)
        return -1;
    out->buf[out->len++] = '"';
    Py_ssize_t start = 0;
    for (Py_ssize_t i = 0; i < n; i++) {
        unsigned char c = (unsigned char)p[i];
        if (c >= 0x20 && c != '"' && c != '\\')
            continue;
        if (put(out, p + start, i - start) < 0)
            return -1;
        char esc[7];
        switch (c) {
        case '"': if (put(out, "\\\"", 2) < 0) return -1; break;
        case '\\': if (put(out, "\\\\", 2) < 0) return -1; break;
        case '\b': if (put(out, "\\b", 2) < 0) return -1; break;
        case '\f': if (put(out, "\\f", 2) < 0) return -1; break;
        case '\n': if (put(out, "\\n", 2) < 0) return -1; break;
        case '\r': if (put(out, "\\r", 2) < 0) return -1; break;
        case '\t': if (put(out, "\\t", 2) < 0) return -1; break;
        default:
            snprintf(esc, sizeof esc, "\\u%04x", c);
            if (put(out, esc, 6) < 0)
                return -1;
        }
        start = i + 1;
    }
    if (put(out, p + start, n - start) < 0 || put(out, "\"", 1) < 0)
        return -1;
    return 0;
}

static int
put_repr(Buffer *out, PyObject *repr)
{
    if (repr == NULL)
        return -1;
    Py_ssize_t n;
    const char *p = PyUnicode_AsUTF8AndSize(repr, &n);
    int rc = p ? put(out, p, n) : -1;
    Py_DECREF(repr);
    return rc;
}

/* A finite float as float.__repr__; json's NaN / Infinity otherwise. */
static int
put_float(Buffer *out, double d)
{
    if (isnan(d))
        return PUT_LITERAL(out, "NaN");
    if (isinf(d))
        return d > 0 ? PUT_LITERAL(out, "Infinity") : PUT_LITERAL(out, "-Infinity");
    char *text = PyOS_double_to_string(d, 'r', 0, Py_DTSF_ADD_DOT_0, NULL);
    if (text == NULL)
        return -1;
    int rc = put(out, text, (Py_ssize_t)strlen(text));
    PyMem_Free(text);
    return rc;
}

static int
enter(Buffer *out)
{
    if (++out->depth > MAX_DEPTH) {
        PyErr_SetString(PyExc_RecursionError, "value nested too deeply for JSON");
        return -1;
    }
    return 0;
}

/* Already canonical data (hook results, Python fallbacks): json.dumps' rules. */
static int
plain(Encoder *enc, Buffer *out, PyObject *v)
{
    if (v == Py_None)
        return PUT_LITERAL(out, "null");
    if (v == Py_True)
        return PUT_LITERAL(out, "true");
    if (v == Py_False)
        return PUT_LITERAL(out, "false");
    if (PyUnicode_Check(v))
        return put_string(out, v);
    if (PyLong_Check(v))
        return put_repr(out, PyLong_Type.tp_repr(v));
    if (PyFloat_Check(v))
        return put_float(out, PyFloat_AS_DOUBLE(v));
    if (enter(out) < 0)
        return -1;
    int rc = 0;
    if (PyList_Check(v) || PyTuple_Check(v)) {
        PyObject *seq = PySequence_Fast(v, "");
        if (seq == NULL)
            return -1;
        Py_ssize_t n = PySequence_Fast_GET_SIZE(seq);
        rc = put(out, "[", 1);
        for (Py_ssize_t i = 0; rc == 0 && i < n; i++) {
            if (i)
                rc = put(out, ",", 1);
            if (rc == 0)
                rc = plain(enc, out, PySequence_Fast_GET_ITEM(seq, i));
        }
        Py_DECREF(seq);
        if (rc == 0)
            rc = put(out, "]", 1);
    } else if (PyDict_Check(v)) {
        PyObject *key, *item;
        Py_ssize_t pos = 0, i = 0;
        rc = put(out, "{", 1);
        while (rc == 0 && PyDict_Next(v, &pos, &key, &item)) {
            if (!PyUnicode_Check(key)) {
                /* canonical forms have string keys only; let json decide */
                PyErr_SetString(PyExc_TypeError, "non-string key");
                rc = -1;
                break;
            }
            if (i++)
                rc = put(out, ",", 1);
            if (rc == 0)
                rc = put_string(out, key);
            if (rc == 0)
                rc = put(out, ":", 1);
            if (rc == 0)
                rc = plain(enc, out, item);
        }
        if (rc == 0)
            rc = put(out, "}", 1);
    } else {
        PyErr_Format(PyExc_TypeError, "not JSON: %s", Py_TYPE(v)->tp_name);
        rc = -1;
    }
    out->depth--;
    return rc;
}

static int canonical(Encoder *enc, Buffer *out, PyObject *v, PyObject *hook);

/* Any type without a path here: the Python walk, then its result as plain JSON. */
static int
fallback(Encoder *enc, Buffer *out, PyObject *v, PyObject *hook)
{
    PyObject *done = PyObject_CallFunctionObjArgs(enc->to_canonical, v, hook, NULL);
    if (done == NULL)
        return -1;
    int rc = plain(enc, out, done);
    Py_DECREF(done);
    return rc;
}

/* {"_hash":[[k,v],...]} (plus "default" for a Hash with a default value). */
static int
canonical_hash(Encoder *enc, Buffer *out, PyObject *v, PyObject *hook, int with_default)
{
    PyObject *key, *item;
    Py_ssize_t pos = 0, i = 0;
    int rc = PUT_LITERAL(out, "{\"_hash\":[");
    while (rc == 0 && PyDict_Next(v, &pos, &key, &item)) {
        PyObject *k = key, *unwrapped = NULL;
        if (Py_IS_TYPE(key, (PyTypeObject *)enc->distinct_key_type)) {
            unwrapped = PyObject_GetAttr(key, enc->str_value);
            if (unwrapped == NULL)
                return -1;
            k = unwrapped;
        }
        rc = i++ ? put(out, ",[", 2) : put(out, "[", 1);
        if (rc == 0)
            rc = canonical(enc, out, k, hook);
        if (rc == 0)
            rc = put(out, ",", 1);
        if (rc == 0)
            rc = canonical(enc, out, item, hook);
        if (rc == 0)
            rc = put(out, "]", 1);
        Py_XDECREF(unwrapped);
    }
    if (rc == 0)
        rc = put(out, "]", 1);
    if (rc == 0 && with_default) {
        PyObject *d = PyObject_GetAttr(v, enc->str_default);
        rc = d ? PUT_LITERAL(out, ",\"default\":") : -1;
        if (rc == 0)
            rc = canonical(enc, out, d, hook);
        Py_XDECREF(d);
    }
    if (rc == 0)
        rc = put(out, "}", 1);
    return rc;
}

/* PREFIX then plain(getattr(obj, name)) */
static int
put_attr(Encoder *enc, Buffer *out, const char *prefix, PyObject *obj, PyObject *name)
{
    if (put(out, prefix, (Py_ssize_t)strlen(prefix)) < 0)
        return -1;
    PyObject *v = PyObject_GetAttr(obj, name);
    if (v == NULL)
        return -1;
    int rc = plain(enc, out, v);
    Py_DECREF(v);
    return rc;
}

/*
 * A DRobyID (or a RemoteDRobyID of a DRobyID) of an object of the plan, as
 * values.ref(plan.resolve(v)) then json.dumps: 0 when written, 1 when it is
 * for the hook (an unknown id, an object of another kind), -1 on error. The
 * kinds are values.REF_KINDS.
 */
static int
direct_ref(Encoder *enc, Buffer *out, PyObject *v)
{
    PyObject *ident;
    if (Py_IS_TYPE(v, (PyTypeObject *)enc->remote_id_type)) {
        PyObject *inner = PyObject_GetAttr(v, enc->str_droby_id);
        if (inner == NULL)
            return -1;
        if (!Py_IS_TYPE(inner, (PyTypeObject *)enc->droby_id_type)) {
            Py_DECREF(inner);
            return 1;
        }
        ident = PyObject_GetAttr(inner, enc->str_id);
        Py_DECREF(inner);
    } else {
        ident = PyObject_GetAttr(v, enc->str_id);
    }
    if (ident == NULL)
        return -1;
    PyObject *found = PyDict_GetItemWithError(enc->objects, ident);
    if (found == NULL && !PyErr_Occurred())
        found = PyDict_GetItemWithError(enc->models, ident);
    Py_DECREF(ident);
    if (found == NULL)
        return PyErr_Occurred() ? -1 : 1;
    PyObject *kind = PyDict_GetItemWithError(enc->ref_kinds, (PyObject *)Py_TYPE(found));
    if (kind == NULL)
        return PyErr_Occurred() ? -1 : 1;
    Py_INCREF(found);
    int rc;
    switch (PyLong_AsLong(kind)) {
    case 0:   /* Task */
        rc = put_attr(enc, out, "{\"_task\":", found, enc->str_id);
        if (rc == 0)
            rc = put_attr(enc, out, ",\"model\":", found, enc->str_model_name);
        break;
    case 1: { /* TaskEvent */
        PyObject *task = PyObject_GetAttr(found, enc->str_task);
        rc = task ? put_attr(enc, out, "{\"_task_event\":", found, enc->str_id) : -1;
        if (rc == 0)
            rc = put_attr(enc, out, ",\"task\":", task, enc->str_id);
        if (rc == 0)
            rc = put_attr(enc, out, ",\"model\":", task, enc->str_model_name);
        if (rc == 0)
            rc = put_attr(enc, out, ",\"symbol\":", found, enc->str_symbol);
        Py_XDECREF(task);
        break;
    }
    case 2:   /* FreeEvent */
        rc = put_attr(enc, out, "{\"_free_event\":", found, enc->str_id);
        if (rc == 0)
            rc = put_attr(enc, out, ",\"model\":", found, enc->str_model_name);
        break;
    case 3:   /* Model */
        rc = put_attr(enc, out, "{\"_model\":", found, enc->str_name);
        break;
    case 4:   /* Plan */
        rc = put_attr(enc, out, "{\"_plan\":", found, enc->str_id);
        if (rc == 0)
            rc = put_attr(enc, out, ",\"kind\":", found, enc->str_kind);
        break;
    default:
        PyErr_SetString(PyExc_ValueError, "unknown reference kind");
        rc = -1;
    }
    Py_DECREF(found);
    return rc == 0 ? put(out, "}", 1) : -1;
}

/* A decoded value, as to_canonical(value, hook) then json.dumps. */
static int
canonical(Encoder *enc, Buffer *out, PyObject *v, PyObject *hook)
{
    PyTypeObject *t = Py_TYPE(v);
    if (v == Py_None || v == Py_True || v == Py_False)
        return plain(enc, out, v);
    if (t == &PyLong_Type)
        return put_repr(out, PyLong_Type.tp_repr(v));
    if (t == &PyUnicode_Type)
        return put_string(out, v);
    if (t == &PyFloat_Type) {
        double d = PyFloat_AS_DOUBLE(v);
        if (isnan(d))
            return PUT_LITERAL(out, "{\"_float\":\"nan\"}");
        if (isinf(d))
            return d > 0 ? PUT_LITERAL(out, "{\"_float\":\"inf\"}")
                         : PUT_LITERAL(out, "{\"_float\":\"-inf\"}");
        if (d == 0 && signbit(d))
            return PUT_LITERAL(out, "{\"_float\":\"-0.0\"}");
        return put_float(out, d);
    }
    if (enter(out) < 0)
        return -1;
    int rc;
    if (t == &PyList_Type) {
        rc = put(out, "[", 1);
        for (Py_ssize_t i = 0; rc == 0 && i < PyList_GET_SIZE(v); i++) {
            if (i)
                rc = put(out, ",", 1);
            if (rc == 0) {
                PyObject *item = PyList_GET_ITEM(v, i);
                Py_INCREF(item);
                rc = canonical(enc, out, item, hook);
                Py_DECREF(item);
            }
        }
        if (rc == 0)
            rc = put(out, "]", 1);
    } else if (t == (PyTypeObject *)enc->symbol_type) {
        rc = PUT_LITERAL(out, "{\"_sym\":");
        if (rc == 0)
            rc = put_string(out, v);
        if (rc == 0)
            rc = put(out, "}", 1);
    } else if (t == &PyDict_Type) {
        rc = canonical_hash(enc, out, v, hook, 0);
    } else if (t == (PyTypeObject *)enc->hash_with_default_type) {
        rc = canonical_hash(enc, out, v, hook, 1);
    } else {
        rc = 1;   /* a reference to an object of the plan: written here */
        if (enc->objects != NULL && hook != Py_None
                && (t == (PyTypeObject *)enc->droby_id_type
                    || t == (PyTypeObject *)enc->remote_id_type))
            rc = direct_ref(enc, out, v);
        int typed = rc == 1 ? PySet_Contains(enc->typed, (PyObject *)t) : 0;
        if (rc != 1) {
            /* written, or failed */
        } else if (typed < 0) {
            rc = -1;
        } else if (typed && hook != Py_None) {
            PyObject *done = PyObject_CallOneArg(hook, v);
            if (done == NULL)
                rc = -1;
            else if (done != Py_None)
                rc = plain(enc, out, done);
            else
                rc = fallback(enc, out, v, hook);
            Py_XDECREF(done);
        } else {
            rc = fallback(enc, out, v, hook);
        }
    }
    out->depth--;
    return rc;
}

/* json.dumps(dict(head, key=to_canonical(value, hook))), key not in head. */
static PyObject *
Encoder_encode_in(Encoder *self, PyObject *const *args, Py_ssize_t nargs)
{
    if (nargs != 4 || !PyDict_Check(args[0]) || !PyUnicode_Check(args[1])) {
        PyErr_SetString(PyExc_TypeError, "encode_in(head: dict, key: str, value, hook)");
        return NULL;
    }
    int has = PyDict_Contains(args[0], args[1]);
    if (has != 0) {
        if (has > 0)
            PyErr_SetString(PyExc_ValueError, "key already in head");
        return NULL;
    }
    Buffer out = {NULL, 0, 0, 0};
    PyObject *text = NULL;
    int rc = plain(self, &out, args[0]);
    if (rc == 0) {
        out.len--;   /* the head's closing brace */
        rc = PyDict_GET_SIZE(args[0]) ? put(&out, ",", 1) : 0;
    }
    if (rc == 0)
        rc = put_string(&out, args[1]);
    if (rc == 0)
        rc = put(&out, ":", 1);
    if (rc == 0)
        rc = canonical(self, &out, args[2], args[3]);
    if (rc == 0)
        rc = put(&out, "}", 1);
    if (rc == 0)
        text = PyUnicode_DecodeUTF8(out.buf, out.len, NULL);
    PyMem_Free(out.buf);
    return text;
}

static PyObject *
Encoder_encode(Encoder *self, PyObject *const *args, Py_ssize_t nargs)
{
    if (nargs != 2) {
        PyErr_SetString(PyExc_TypeError, "encode(value, hook)");
        return NULL;
    }
    Buffer out = {NULL, 0, 0, 0};
    PyObject *text = NULL;
    if (canonical(self, &out, args[0], args[1]) == 0)
        text = PyUnicode_DecodeUTF8(out.buf ? out.buf : "", out.len, NULL);
    PyMem_Free(out.buf);
    return text;
}

static int
Encoder_init(Encoder *self, PyObject *args, PyObject *kwds)
{
    static char *kwlist[] = {"symbol", "distinct_key", "hash_with_default", "typed",
                             "to_canonical", NULL};
    PyObject *symbol, *distinct_key, *hash_with_default, *typed, *to_canonical;
    if (!PyArg_ParseTupleAndKeywords(args, kwds, "O!O!O!O!O:Encoder", kwlist,
                                     &PyType_Type, &symbol, &PyType_Type, &distinct_key,
                                     &PyType_Type, &hash_with_default,
                                     &PyFrozenSet_Type, &typed, &to_canonical))
        return -1;
    Py_XSETREF(self->symbol_type, Py_NewRef(symbol));
    Py_XSETREF(self->distinct_key_type, Py_NewRef(distinct_key));
    Py_XSETREF(self->hash_with_default_type, Py_NewRef(hash_with_default));
    Py_XSETREF(self->typed, Py_NewRef(typed));
    Py_XSETREF(self->to_canonical, Py_NewRef(to_canonical));
    Py_XSETREF(self->str_value, PyUnicode_InternFromString("value"));
    Py_XSETREF(self->str_default, PyUnicode_InternFromString("default"));
    return self->str_value && self->str_default ? 0 : -1;
}

static PyObject *
Encoder_set_refs(Encoder *self, PyObject *args)
{
    PyObject *droby_id, *remote_id, *objects, *models, *kinds;
    if (!PyArg_ParseTuple(args, "O!O!O!O!O!:set_refs", &PyType_Type, &droby_id,
                          &PyType_Type, &remote_id, &PyDict_Type, &objects, &PyDict_Type,
                          &models, &PyDict_Type, &kinds))
        return NULL;
    Py_XSETREF(self->droby_id_type, Py_NewRef(droby_id));
    Py_XSETREF(self->remote_id_type, Py_NewRef(remote_id));
    Py_XSETREF(self->objects, Py_NewRef(objects));
    Py_XSETREF(self->models, Py_NewRef(models));
    Py_XSETREF(self->ref_kinds, Py_NewRef(kinds));
    PyObject **names[] = {&self->str_droby_id, &self->str_id, &self->str_model_name,
                          &self->str_task, &self->str_symbol, &self->str_name,
                          &self->str_kind};
    const char *texts[] = {"droby_id", "id", "model_name", "task", "symbol", "name", "kind"};
    for (size_t i = 0; i < 7; i++) {
        Py_XSETREF(*names[i], PyUnicode_InternFromString(texts[i]));
        if (*names[i] == NULL)
            return NULL;
    }
    Py_RETURN_NONE;
}

static int
Encoder_traverse(Encoder *self, visitproc visit, void *arg)
{
    Py_VISIT(self->droby_id_type);
    Py_VISIT(self->remote_id_type);
    Py_VISIT(self->objects);
    Py_VISIT(self->models);
    Py_VISIT(self->ref_kinds);
    Py_VISIT(self->symbol_type);
    Py_VISIT(self->distinct_key_type);
    Py_VISIT(self->hash_with_default_type);
    Py_VISIT(self->typed);
    Py_VISIT(self->to_canonical);
    return 0;
}

static int
Encoder_clear(Encoder *self)
{
    Py_CLEAR(self->symbol_type);
    Py_CLEAR(self->distinct_key_type);
    Py_CLEAR(self->hash_with_default_type);
    Py_CLEAR(self->typed);
    Py_CLEAR(self->to_canonical);
    Py_CLEAR(self->str_value);
    Py_CLEAR(self->str_default);
    Py_CLEAR(self->droby_id_type);
    Py_CLEAR(self->remote_id_type);
    Py_CLEAR(self->str_droby_id);
    Py_CLEAR(self->objects);
    Py_CLEAR(self->models);
    Py_CLEAR(self->ref_kinds);
    Py_CLEAR(self->str_id);
    Py_CLEAR(self->str_model_name);
    Py_CLEAR(self->str_task);
    Py_CLEAR(self->str_symbol);
    Py_CLEAR(self->str_name);
    Py_CLEAR(self->str_kind);
    return 0;
}

static void
Encoder_dealloc(Encoder *self)
{
    PyObject_GC_UnTrack(self);
    Encoder_clear(self);
    Py_TYPE(self)->tp_free((PyObject *)self);
}

static PyMethodDef Encoder_methods[] = {
    {"encode", (PyCFunction)(void (*)(void))Encoder_encode, METH_FASTCALL,
     "encode(value, hook): json.dumps(to_canonical(value, hook)), compact."},
    {"encode_in", (PyCFunction)(void (*)(void))Encoder_encode_in, METH_FASTCALL,
     "encode_in(head, key, value, hook): json.dumps(dict(head, key=to_canonical(...)))."},
    {"set_refs", (PyCFunction)Encoder_set_refs, METH_VARARGS,
     "set_refs(droby_id, remote_droby_id, objects, models, kinds): refs written here."},
    {NULL, NULL, 0, NULL},
};

static PyTypeObject EncoderType = {
    PyVarObject_HEAD_INIT(NULL, 0)
    .tp_name = "roby_log_bridge.mapping._cjson.Encoder",
    .tp_doc = "Encoder(symbol, distinct_key, hash_with_default, typed, to_canonical).",
    .tp_basicsize = sizeof(Encoder),
    .tp_flags = Py_TPFLAGS_DEFAULT | Py_TPFLAGS_HAVE_GC,
    .tp_new = PyType_GenericNew,
    .tp_init = (initproc)Encoder_init,
    .tp_dealloc = (destructor)Encoder_dealloc,
    .tp_traverse = (traverseproc)Encoder_traverse,
    .tp_clear = (inquiry)Encoder_clear,
    .tp_methods = Encoder_methods,
};

static struct PyModuleDef module = {
    PyModuleDef_HEAD_INIT, "_cjson",
    "The compiled canonical JSON encoder (see encoding.py).", -1, NULL,
};

PyMODINIT_FUNC
PyInit__cjson(void)
{
    if (PyType_Ready(&EncoderType) < 0)
        return NULL;
    PyObject *m = PyModule_Create(&module);
    if (m == NULL)
        return NULL;
    Py_INCREF(&EncoderType);
    if (PyModule_AddObject(m, "Encoder", (PyObject *)&EncoderType) < 0) {
        Py_DECREF(&EncoderType);
        Py_DECREF(m);
        return NULL;
    }
    return m;
}
