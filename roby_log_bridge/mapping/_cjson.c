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
 * log_run is the mapping's loop over the messages logged as is (mapper.py):
 * their handler, text and OutMessage without a Python call per message.
 */
#include "_buffer.h"
#include <math.h>
#include <structmember.h>   /* PyMember_GetOne, SetOne: in Python.h from 3.12 */

#define MAX_DEPTH 1000

/*
 * The attributes of the plan's objects that a reference reads, one cache per
 * place read: the type last seen there and its slot, while the type is
 * unchanged (its version tag, which any change of the type's attributes
 * resets), so that a slot is read as its descriptor would read it.
 */
enum { A_DROBY_ID, A_REMOTE_INNER, A_TASK_ID, A_TASK_MODEL, A_MODEL_NAME, A_EVENT_TASK,
       A_EVENT_ID, A_EVENT_SYMBOL, A_FREE_ID, A_FREE_MODEL, A_PLAN_ID, A_PLAN_KIND,
       A_DUMP_GENERATOR, A_DUMP_TIME, A_DUMP_PROPAGATION, A_TIME_SEC, A_TIME_USEC, A_COUNT };

typedef struct {
    PyTypeObject *type;   /* not a reference: a version tag is never given twice */
    unsigned int version;
    PyMemberDef *member;
} SlotCache;

typedef struct {
    PyObject_HEAD
    SlotCache slots[A_COUNT];
    PyObject *symbol_type, *distinct_key_type, *hash_with_default_type, *ruby_set_type;
    PyObject *typed;        /* frozenset of the typed Roby classes */
    PyObject *to_canonical; /* the Python walk, for every other type */
    PyObject *str_value, *str_default;
    /* set_refs: DRobyIDs of the plan's objects written here (NULL: all by the hook) */
    PyObject *droby_id_type, *remote_id_type, *objects, *models, *ref_kinds;
    PyObject *str_droby_id, *str_id, *str_model, *str_task, *str_symbol, *str_name, *str_kind;
    /* and the emitted events (EventDump) whose generator is one of them */
    PyObject *event_dump_type, *ruby_time_type;
    PyObject *str_generator, *str_propagation_id, *str_time, *str_sec, *str_usec;
    /* set_log_run: the mapping's loop over messages logged as is (log_run) */
    PyObject *message_type, *out_type, *as_is, *content_errors, *refused_log, *log_hook;
    PyObject *message_members, *out_members;   /* PyMemberDef pointers, in bytes */
    PyObject *str_data, *str_timepoint;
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

/* An int as int.__repr__ (json.dumps writes int subclasses so too). */
static int
put_int(Buffer *out, PyObject *v)
{
    int overflow;
    long long x = PyLong_AsLongLongAndOverflow(v, &overflow);
    if (overflow)
        return put_repr(out, PyLong_Type.tp_repr(v));
    if (x == -1 && PyErr_Occurred())
        return -1;
    char digits[24];
    int n = 0;
    unsigned long long u = x < 0 ? 0ULL - (unsigned long long)x : (unsigned long long)x;
    do {
        digits[sizeof digits - 1 - n++] = (char)('0' + u % 10);
        u /= 10;
    } while (u);
    if (x < 0)
        digits[sizeof digits - 1 - n++] = '-';
    return put(out, digits + sizeof digits - n, n);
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

/*
 * The float sec + usec / 1e6 (a log time) as float.__repr__ writes it.
 *
 * The shortest text that reads back as that double is "sec.usec" (trailing
 * zeros dropped) whenever that decimal rounds to it and the double's
 * spacing is below 1e-6 (1 <= sec < 2**32, so that no other decimal of six
 * places or fewer is as near, and repr uses no exponent): checked exactly,
 * in integers. Otherwise (the division's rounding made another double), the
 * general repr.
 */
static int
put_log_time(Buffer *out, long long sec, long long usec)
{
    double d = (double)sec + (double)usec / 1e6;
    if (sec < 1 || sec >= (1LL << 32) || usec < 0 || usec >= 1000000)
        return put_float(out, d);
    int e;
    double f = frexp(d, &e);                         /* d = f * 2**e, 0.5 <= f < 1 */
    long long m = (long long)ldexp(f, 53);           /* d = m / 2**k, exactly */
    int k = 53 - e;                                  /* 20 <= k <= 52 here */
    __int128 exact = (__int128)(sec * 1000000 + usec) << k;
    __int128 diff = (__int128)m * 1000000 - exact;   /* 10**6 * 2**k * (d - decimal) */
    if (diff < 0)
        diff = -diff;
    if (2 * diff >= 1000000)                         /* not within half a spacing */
        return put_float(out, d);
    char text[24];   /* "sec.usec", written by hand: snprintf cost more than the rest */
    int n = sizeof text - 7;
    for (int i = 0; i < 6; i++, usec /= 10)
        text[n + 1 + 5 - i] = (char)('0' + usec % 10);
    text[n] = '.';
    int end = n + 7;
    while (text[end - 1] == '0' && text[end - 2] != '.')
        end--;
    do {
        text[--n] = (char)('0' + sec % 10);
        sec /= 10;
    } while (sec);
    return put(out, text + n, end - n);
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
        return put_int(out, v);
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

/*
 * getattr(obj, name), read at the place `at`: straight from its slot when its
 * type is the one last seen there, unchanged since; else by PyObject_GetAttr,
 * after which the slot is kept for the next read if the attribute is one
 * (a member descriptor of the type, no __getattribute__ of its own).
 */
static PyObject *
get_attr(Encoder *enc, int at, PyObject *obj, PyObject *name)
{
    SlotCache *c = &enc->slots[at];
    PyTypeObject *t = Py_TYPE(obj);
    if (t == c->type && t->tp_version_tag == c->version)
        return PyMember_GetOne((char *)obj, c->member);
    if (t->tp_getattro == PyObject_GenericGetAttr) {
        PyObject *descr = PyObject_GetAttr((PyObject *)t, name);
        if (descr == NULL)
            PyErr_Clear();
        else if (Py_IS_TYPE(descr, &PyMemberDescr_Type)
                 && PyType_IsSubtype(t, PyDescr_TYPE(descr))
                 && ((PyMemberDescrObject *)descr)->d_member->type == T_OBJECT_EX
                 && PyType_HasFeature(t, Py_TPFLAGS_VALID_VERSION_TAG)
                 && t->tp_version_tag != 0) {
            c->type = t;
            c->version = t->tp_version_tag;
            c->member = ((PyMemberDescrObject *)descr)->d_member;
        }
        Py_XDECREF(descr);
    }
    return PyObject_GetAttr(obj, name);
}

/* PREFIX then plain(getattr(obj, name)), read at `at` */
static int
put_attr(Encoder *enc, Buffer *out, const char *prefix, PyObject *obj, int at, PyObject *name)
{
    if (put(out, prefix, (Py_ssize_t)strlen(prefix)) < 0)
        return -1;
    PyObject *v = get_attr(enc, at, obj, name);
    if (v == NULL)
        return -1;
    int rc = plain(enc, out, v);
    Py_DECREF(v);
    return rc;
}

/* ,"model": then the name of obj's model (objects.py's model_name: model.name) */
static int
put_model_name(Encoder *enc, Buffer *out, PyObject *obj, int at)
{
    PyObject *model = get_attr(enc, at, obj, enc->str_model);
    if (model == NULL)
        return -1;
    int rc = put_attr(enc, out, ",\"model\":", model, A_MODEL_NAME, enc->str_name);
    Py_DECREF(model);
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
        PyObject *inner = get_attr(enc, A_REMOTE_INNER, v, enc->str_droby_id);
        if (inner == NULL)
            return -1;
        if (!Py_IS_TYPE(inner, (PyTypeObject *)enc->droby_id_type)) {
            Py_DECREF(inner);
            return 1;
        }
        ident = get_attr(enc, A_DROBY_ID, inner, enc->str_id);
        Py_DECREF(inner);
    } else {
        ident = get_attr(enc, A_DROBY_ID, v, enc->str_id);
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
        rc = put_attr(enc, out, "{\"_task\":", found, A_TASK_ID, enc->str_id);
        if (rc == 0)
            rc = put_model_name(enc, out, found, A_TASK_MODEL);
        break;
    case 1: { /* TaskEvent */
        PyObject *task = get_attr(enc, A_EVENT_TASK, found, enc->str_task);
        rc = task ? put_attr(enc, out, "{\"_task_event\":", found, A_EVENT_ID, enc->str_id)
                  : -1;
        if (rc == 0)
            rc = put_attr(enc, out, ",\"task\":", task, A_TASK_ID, enc->str_id);
        if (rc == 0)
            rc = put_model_name(enc, out, task, A_TASK_MODEL);
        if (rc == 0)
            rc = put_attr(enc, out, ",\"symbol\":", found, A_EVENT_SYMBOL, enc->str_symbol);
        Py_XDECREF(task);
        break;
    }
    case 2:   /* FreeEvent */
        rc = put_attr(enc, out, "{\"_free_event\":", found, A_FREE_ID, enc->str_id);
        if (rc == 0)
            rc = put_model_name(enc, out, found, A_FREE_MODEL);
        break;
    case 3:   /* Model */
        rc = put_attr(enc, out, "{\"_model\":", found, A_MODEL_NAME, enc->str_name);
        break;
    case 4:   /* Plan */
        rc = put_attr(enc, out, "{\"_plan\":", found, A_PLAN_ID, enc->str_id);
        if (rc == 0)
            rc = put_attr(enc, out, ",\"kind\":", found, A_PLAN_KIND, enc->str_kind);
        break;
    default:
        PyErr_SetString(PyExc_ValueError, "unknown reference kind");
        rc = -1;
    }
    Py_DECREF(found);
    return rc == 0 ? put(out, "}", 1) : -1;
}

/*
 * An EventDump whose generator is an object of the plan and whose time is a
 * Ruby Time, as the hook writes it ({"_emitted": ref, "propagation_id",
 * "time": [sec, usec]}): 0 when written, 1 when it is for the hook (nothing
 * written then), -1 on error.
 */
static int
direct_event(Encoder *enc, Buffer *out, PyObject *v)
{
    Py_ssize_t start = out->len;
    PyObject *gen = get_attr(enc, A_DUMP_GENERATOR, v, enc->str_generator);
    if (gen == NULL)
        return -1;
    int rc = 1;
    if (Py_IS_TYPE(gen, (PyTypeObject *)enc->droby_id_type)
            || Py_IS_TYPE(gen, (PyTypeObject *)enc->remote_id_type)) {
        rc = PUT_LITERAL(out, "{\"_emitted\":");
        if (rc == 0)
            rc = direct_ref(enc, out, gen);
    }
    Py_DECREF(gen);
    PyObject *when = NULL;
    if (rc == 0) {
        when = get_attr(enc, A_DUMP_TIME, v, enc->str_time);
        if (when == NULL)
            rc = -1;
        else if (!Py_IS_TYPE(when, (PyTypeObject *)enc->ruby_time_type))
            rc = 1;
    }
    if (rc == 0)
        rc = put_attr(enc, out, ",\"propagation_id\":", v, A_DUMP_PROPAGATION,
                      enc->str_propagation_id);
    if (rc == 0)
        rc = put_attr(enc, out, ",\"time\":[", when, A_TIME_SEC, enc->str_sec);
    if (rc == 0)
        rc = put_attr(enc, out, ",", when, A_TIME_USEC, enc->str_usec);
    Py_XDECREF(when);
    if (rc == 1)
        out->len = start;   /* for the hook: as if nothing was written */
    return rc == 0 ? PUT_LITERAL(out, "]}") : rc;
}

/* the items of a list (an Array, or a RubySet's members), comma-separated */
static int
put_items(Encoder *enc, Buffer *out, PyObject *v, PyObject *hook)
{
    int rc = 0;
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
    return rc;
}

/* A decoded value, as to_canonical(value, hook) then json.dumps. */
static int
canonical(Encoder *enc, Buffer *out, PyObject *v, PyObject *hook)
{
    PyTypeObject *t = Py_TYPE(v);
    if (v == Py_None || v == Py_True || v == Py_False)
        return plain(enc, out, v);
    if (t == &PyLong_Type)
        return put_int(out, v);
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
        if (rc == 0)
            rc = put_items(enc, out, v, hook);
        if (rc == 0)
            rc = put(out, "]", 1);
    } else if (t == (PyTypeObject *)enc->ruby_set_type) {   /* {"_set": [...]} */
        rc = PUT_LITERAL(out, "{\"_set\":[");
        if (rc == 0)
            rc = put_items(enc, out, v, hook);
        if (rc == 0)
            rc = PUT_LITERAL(out, "]}");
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
        if (enc->objects != NULL && hook != Py_None) {
            if (t == (PyTypeObject *)enc->droby_id_type
                    || t == (PyTypeObject *)enc->remote_id_type)
                rc = direct_ref(enc, out, v);
            else if (t == (PyTypeObject *)enc->event_dump_type)
                rc = direct_event(enc, out, v);
        }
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

/* The text of the buffer, which is then freed; NULL (and freed) if rc failed. */
static PyObject *
text_of(Buffer *out, int rc)
{
    PyObject *text = rc == 0 ? PyUnicode_DecodeUTF8(out->buf ? out->buf : "", out->len, NULL)
                             : NULL;
    PyMem_Free(out->buf);
    return text;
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
    return text_of(&out, rc);
}

/*
 * json.dumps(dict(head, key=to_canonical(value, hook))) where key is in head
 * already: its value is written in its place.
 */
static PyObject *
Encoder_encode_with(Encoder *self, PyObject *const *args, Py_ssize_t nargs)
{
    if (nargs != 4 || !PyDict_CheckExact(args[0]) || !PyUnicode_Check(args[1])) {
        PyErr_SetString(PyExc_TypeError, "encode_with(head: dict, key: str, value, hook)");
        return NULL;
    }
    int has = PyDict_Contains(args[0], args[1]);
    if (has != 1) {
        if (has == 0)
            PyErr_SetString(PyExc_ValueError, "key not in head");
        return NULL;
    }
    Buffer out = {NULL, 0, 0, 0};
    PyObject *key, *item;
    Py_ssize_t pos = 0, i = 0;
    int rc = put(&out, "{", 1);
    while (rc == 0 && PyDict_Next(args[0], &pos, &key, &item)) {
        if (!PyUnicode_Check(key)) {
            PyErr_SetString(PyExc_TypeError, "non-string key");
            rc = -1;
            break;
        }
        if (i++)
            rc = put(&out, ",", 1);
        if (rc == 0)
            rc = put_string(&out, key);
        if (rc == 0)
            rc = put(&out, ":", 1);
        if (rc != 0)
            break;
        int at = PyUnicode_Compare(key, args[1]);
        if (at == -1 && PyErr_Occurred())
            rc = -1;
        else
            rc = at == 0 ? canonical(self, &out, args[2], args[3]) : plain(self, &out, item);
    }
    if (rc == 0)
        rc = put(&out, "}", 1);
    return text_of(&out, rc);
}

/*
 * The log topic's text of a message: json.dumps({"name": name, "time": sec
 * + usec / 1e6, "cycle": cycle, "cycle_index": cycle_index, "args":
 * to_canonical(args, hook)}), without the head dict. sec and usec are the
 * reader's log times: 0 <= sec <= MAX_SEC, 0 <= usec < 10**6.
 */
static PyObject *
log_text(Encoder *self, PyObject *name, long long sec, long long usec, PyObject *cycle,
         PyObject *cycle_index, PyObject *args, PyObject *hook)
{
    Buffer out = {NULL, 0, 0, 0};
    int rc = PUT_LITERAL(&out, "{\"name\":");
    if (rc == 0)
        rc = put_string(&out, name);
    if (rc == 0)
        rc = PUT_LITERAL(&out, ",\"time\":");
    if (rc == 0)
        rc = put_log_time(&out, sec, usec);
    if (rc == 0)
        rc = PUT_LITERAL(&out, ",\"cycle\":");
    if (rc == 0)
        rc = plain(self, &out, cycle);
    if (rc == 0)
        rc = PUT_LITERAL(&out, ",\"cycle_index\":");
    if (rc == 0)
        rc = plain(self, &out, cycle_index);
    if (rc == 0)
        rc = PUT_LITERAL(&out, ",\"args\":");
    if (rc == 0)
        rc = canonical(self, &out, args, hook);
    if (rc == 0)
        rc = put(&out, "}", 1);
    return text_of(&out, rc);
}

static PyObject *
Encoder_encode_log(Encoder *self, PyObject *const *args, Py_ssize_t nargs)
{
    if (nargs != 7 || !PyUnicode_Check(args[0]) || !PyLong_Check(args[1])
            || !PyLong_Check(args[2])) {
        PyErr_SetString(PyExc_TypeError,
                        "encode_log(name: str, sec: int, usec: int, cycle, cycle_index, "
                        "args, hook)");
        return NULL;
    }
    long long sec = PyLong_AsLongLong(args[1]), usec;
    if (sec == -1 && PyErr_Occurred())
        return NULL;
    usec = PyLong_AsLongLong(args[2]);
    if (usec == -1 && PyErr_Occurred())
        return NULL;
    return log_text(self, args[0], sec, usec, args[3], args[4], args[5], args[6]);
}

/*
 * The PyMemberDef of each name of a slots class, as pointers in a bytes
 * object (they live as long as the class, which the encoder holds). NULL
 * with TypeError if any is not a writable object slot.
 */
static PyObject *
slot_members(PyObject *type, const char *const *names, Py_ssize_t count)
{
    PyObject *out = PyBytes_FromStringAndSize(NULL, count * (Py_ssize_t)sizeof(PyMemberDef *));
    if (out == NULL)
        return NULL;
    PyMemberDef **members = (PyMemberDef **)PyBytes_AS_STRING(out);
    for (Py_ssize_t k = 0; k < count; k++) {
        PyObject *descr = PyObject_GetAttrString(type, names[k]);
        PyErr_Clear();
        PyMemberDef *def = descr != NULL && Py_IS_TYPE(descr, &PyMemberDescr_Type)
            ? ((PyMemberDescrObject *)descr)->d_member : NULL;
        Py_XDECREF(descr);
        if (def == NULL || def->type != T_OBJECT_EX || (def->flags & READONLY)) {
            PyErr_Format(PyExc_TypeError, "%R: no writable slot %s", type, names[k]);
            Py_DECREF(out);
            return NULL;
        }
        members[k] = def;
    }
    return out;
}

#define MEMBER(members, k) (((PyMemberDef *const *)PyBytes_AS_STRING(members))[k])
enum { M_NAME, M_SEC, M_USEC, M_ARGS, M_RAW_TIME };   /* Message's slots */
enum { O_TOPIC, O_TYPE, O_STAMP_NS, O_MSG };             /* OutMessage's */

/* The exception being raised, normalized, with its traceback; none raised after. */
static PyObject *
take_exception(void)
{
    PyObject *type, *value, *tb;
    PyErr_Fetch(&type, &value, &tb);
    PyErr_NormalizeException(&type, &value, &tb);
    if (tb != NULL && value != NULL)
        PyException_SetTraceback(value, tb);
    Py_XDECREF(type);
    Py_XDECREF(tb);
    return value;
}

/*
 * One message of log_run: 0 when logged as is (appended to out), 1 when it
 * is for the general path (nothing done), 2 when its handler or its text
 * raised a content error (*problem: the exception; the handler may have
 * run), -1 on any other error.
 */
static int
log_one(Encoder *self, PyObject *msg, PyObject *routes, PyObject *const *args, PyObject *out,
        PyObject **problem)
{
    if (!Py_IS_TYPE(msg, (PyTypeObject *)self->message_type))
        return 1;
    PyObject *slots[5] = {NULL, NULL, NULL, NULL, NULL};
    PyObject *route = NULL, *text = NULL, *fields[4] = {NULL, NULL, NULL, NULL};
    int rc = -1, j;
    for (j = 0; j < 5; j++)
        if ((slots[j] = PyMember_GetOne((char *)msg, MEMBER(self->message_members, j))) == NULL)
            goto done;
    PyObject *name = slots[M_NAME], *args_ = slots[M_ARGS];
    rc = 1;
    long long sec, usec;
    if (slots[M_RAW_TIME] != Py_None || !PyUnicode_Check(name) || !PyList_Check(args_)
            || !PyLong_CheckExact(slots[M_SEC]) || !PyLong_CheckExact(slots[M_USEC]))
        goto done;
    sec = PyLong_AsLongLong(slots[M_SEC]);
    usec = PyLong_AsLongLong(slots[M_USEC]);
    if (PyErr_Occurred()) {   /* out of long long: for the general path */
        PyErr_Clear();
        goto done;
    }
    if (sec < 0 || sec >= (1LL << 32) || usec < 0 || usec >= 1000000)
        goto done;
    route = PyDict_GetItemWithError(routes, name);
    if (route == NULL && PyErr_Occurred()) {
        rc = -1;
        goto done;
    }
    route = Py_NewRef(route != NULL ? route : self->as_is);
    if (route == Py_None || !PyTuple_CheckExact(route) || PyTuple_GET_SIZE(route) != 2
            || !PyLong_CheckExact(PyTuple_GET_ITEM(route, 1)))
        goto done;
    if (route == self->as_is) {
        Py_ssize_t timepoint = PyUnicode_Tailmatch(name, self->str_timepoint, 0,
                                                   PY_SSIZE_T_MAX, -1);
        if (timepoint != 0) {
            rc = timepoint < 0 ? -1 : 1;
            goto done;
        }
    }
    PyObject *handler = PyTuple_GET_ITEM(route, 0);
    if (handler != Py_None) {
        Py_ssize_t arity = PyLong_AsSsize_t(PyTuple_GET_ITEM(route, 1));
        if (arity == -1 && PyErr_Occurred()) {
            PyErr_Clear();
            goto done;
        }
        if (PyList_GET_SIZE(args_) >= arity) {
            PyObject *r = PyObject_CallOneArg(handler, args_);
            if (r == NULL)
                goto failed;
            Py_DECREF(r);
        }
    }
    /* args: log_run's from cycle on (cycle, cycle_index, log_name, log_type) */
    text = log_text(self, name, sec, usec, args[0], args[1], args_, self->log_hook);
    if (text == NULL && (PyErr_ExceptionMatches(PyExc_TypeError)
                || PyErr_ExceptionMatches(PyExc_ValueError)
                || PyErr_ExceptionMatches(PyExc_RecursionError))) {
        /* refused by this encoder: JsonEncoder's Python walk, as encode_log */
        PyErr_Clear();
        PyObject *call[7] = {name, slots[M_SEC], slots[M_USEC], args[0], args[1], args_,
                             self->log_hook};
        text = PyObject_Vectorcall(self->refused_log, call, 7, NULL);
    }
    if (text == NULL)
        goto failed;
    fields[O_TOPIC] = Py_NewRef(args[2]);
    fields[O_TYPE] = Py_NewRef(args[3]);
    fields[O_STAMP_NS] = PyLong_FromLongLong(sec * 1000000000LL + usec * 1000);
    fields[O_MSG] = PyDict_New();
    rc = -1;
    if (fields[O_STAMP_NS] == NULL || fields[O_MSG] == NULL
            || PyDict_SetItem(fields[O_MSG], self->str_data, text) < 0)
        goto done;
    /* an OutMessage with its slots set, as its __init__ (no other code) sets them */
    PyTypeObject *tp = (PyTypeObject *)self->out_type;
    PyObject *made = tp->tp_alloc(tp, 0);
    if (made == NULL)
        goto done;
    for (j = 0; j < 4; j++)
        if (PyMember_SetOne((char *)made, MEMBER(self->out_members, j), fields[j]) < 0)
            break;
    if (j == 4 && PyList_Append(out, made) == 0)
        rc = 0;
    Py_DECREF(made);
    goto done;
failed:
    rc = -1;
    if (PyErr_ExceptionMatches(self->content_errors)) {
        *problem = take_exception();
        rc = 2;
    }
done:
    for (j = 0; j < 5; j++)
        Py_XDECREF(slots[j]);
    for (j = 0; j < 4; j++)
        Py_XDECREF(fields[j]);
    Py_XDECREF(route);
    Py_XDECREF(text);
    return rc;
}

/*
 * Mapper.map_cycle's loop for the messages logged as is, from messages[start]
 * on: each message whose route (routes.get(name, as_is)) logs it as is gets
 * its handler called and its OutMessage appended to out, as the Python loop
 * does; stops at the first message for the general path (or one this loop
 * does not take: the Python loop then does) and returns (its index, None),
 * or (its index, the exception) when its handler or its text raised one of
 * the content errors.
 */
static PyObject *
Encoder_log_run(Encoder *self, PyObject *const *args, Py_ssize_t nargs)
{
    /* routes read as a dict: a subclass's get would be ignored */
    if (nargs != 8 || !PyList_Check(args[0]) || !PyDict_CheckExact(args[2])
            || !PyList_Check(args[7])) {
        PyErr_SetString(PyExc_TypeError, "log_run(messages: list, start: int, routes: dict, "
                        "cycle, cycle_index, log_name, log_type, out: list)");
        return NULL;
    }
    if (self->message_type == NULL) {
        PyErr_SetString(PyExc_TypeError, "log_run before set_log_run");
        return NULL;
    }
    Py_ssize_t i = PyLong_AsSsize_t(args[1]);
    if (i == -1 && PyErr_Occurred())
        return NULL;
    PyObject *problem = NULL;
    for (; i < PyList_GET_SIZE(args[0]); i++) {
        PyObject *msg = Py_NewRef(PyList_GET_ITEM(args[0], i));
        int rc = log_one(self, msg, args[2], args + 3, args[7], &problem);
        Py_DECREF(msg);
        if (rc < 0)
            return NULL;
        if (rc > 0)
            break;
    }
    PyObject *result = Py_BuildValue("(nO)", i, problem ? problem : Py_None);
    Py_XDECREF(problem);
    return result;
}

static PyObject *
Encoder_set_log_run(Encoder *self, PyObject *args)
{
    PyObject *message_type, *out_type, *as_is, *errors, *refused, *hook;
    if (!PyArg_ParseTuple(args, "O!O!OO!OO:set_log_run", &PyType_Type, &message_type,
                          &PyType_Type, &out_type, &as_is, &PyTuple_Type, &errors, &refused,
                          &hook))
        return NULL;
    static const char *const message_slots[] = {"name", "sec", "usec", "args", "raw_time"};
    static const char *const out_slots[] = {"topic", "type", "stamp_ns", "msg"};
    PyObject *message_members = slot_members(message_type, message_slots, 5);
    PyObject *out_members = message_members ? slot_members(out_type, out_slots, 4) : NULL;
    if (out_members == NULL) {
        Py_XDECREF(message_members);
        return NULL;
    }
    Py_XSETREF(self->message_members, message_members);
    Py_XSETREF(self->out_members, out_members);
    Py_XSETREF(self->message_type, Py_NewRef(message_type));
    Py_XSETREF(self->out_type, Py_NewRef(out_type));
    Py_XSETREF(self->as_is, Py_NewRef(as_is));
    Py_XSETREF(self->content_errors, Py_NewRef(errors));
    Py_XSETREF(self->refused_log, Py_NewRef(refused));
    Py_XSETREF(self->log_hook, Py_NewRef(hook));
    Py_XSETREF(self->str_data, PyUnicode_InternFromString("data"));
    Py_XSETREF(self->str_timepoint, PyUnicode_InternFromString("timepoint"));
    if (self->str_data == NULL || self->str_timepoint == NULL)
        return NULL;
    Py_RETURN_NONE;
}

static PyObject *
Encoder_encode(Encoder *self, PyObject *const *args, Py_ssize_t nargs)
{
    if (nargs != 2) {
        PyErr_SetString(PyExc_TypeError, "encode(value, hook)");
        return NULL;
    }
    Buffer out = {NULL, 0, 0, 0};
    return text_of(&out, canonical(self, &out, args[0], args[1]));
}

static int
Encoder_init(Encoder *self, PyObject *args, PyObject *kwds)
{
    static char *kwlist[] = {"symbol", "distinct_key", "hash_with_default", "ruby_set",
                             "typed", "to_canonical", NULL};
    PyObject *symbol, *distinct_key, *hash_with_default, *ruby_set, *typed, *to_canonical;
    if (!PyArg_ParseTupleAndKeywords(args, kwds, "O!O!O!O!O!O:Encoder", kwlist,
                                     &PyType_Type, &symbol, &PyType_Type, &distinct_key,
                                     &PyType_Type, &hash_with_default, &PyType_Type, &ruby_set,
                                     &PyFrozenSet_Type, &typed, &to_canonical))
        return -1;
    if (!PyType_IsSubtype((PyTypeObject *)ruby_set, &PyList_Type)) {
        PyErr_SetString(PyExc_TypeError, "ruby_set: a list subclass");
        return -1;
    }
    Py_XSETREF(self->ruby_set_type, Py_NewRef(ruby_set));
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
    PyObject *droby_id, *remote_id, *objects, *models, *kinds, *event_dump, *ruby_time;
    if (!PyArg_ParseTuple(args, "O!O!O!O!O!O!O!:set_refs", &PyType_Type, &droby_id,
                          &PyType_Type, &remote_id, &PyDict_Type, &objects, &PyDict_Type,
                          &models, &PyDict_Type, &kinds, &PyType_Type, &event_dump,
                          &PyType_Type, &ruby_time))
        return NULL;
    Py_XSETREF(self->event_dump_type, Py_NewRef(event_dump));
    Py_XSETREF(self->ruby_time_type, Py_NewRef(ruby_time));
    Py_XSETREF(self->droby_id_type, Py_NewRef(droby_id));
    Py_XSETREF(self->remote_id_type, Py_NewRef(remote_id));
    Py_XSETREF(self->objects, Py_NewRef(objects));
    Py_XSETREF(self->models, Py_NewRef(models));
    Py_XSETREF(self->ref_kinds, Py_NewRef(kinds));
    PyObject **names[] = {&self->str_droby_id, &self->str_id, &self->str_model,
                          &self->str_task, &self->str_symbol, &self->str_name,
                          &self->str_kind, &self->str_generator, &self->str_propagation_id,
                          &self->str_time, &self->str_sec, &self->str_usec};
    const char *texts[] = {"droby_id", "id", "model", "task", "symbol", "name", "kind",
                           "generator", "propagation_id", "time", "sec", "usec"};
    for (size_t i = 0; i < sizeof(texts) / sizeof(texts[0]); i++) {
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
    Py_VISIT(self->event_dump_type);
    Py_VISIT(self->ruby_time_type);
    Py_VISIT(self->symbol_type);
    Py_VISIT(self->distinct_key_type);
    Py_VISIT(self->hash_with_default_type);
    Py_VISIT(self->ruby_set_type);
    Py_VISIT(self->typed);
    Py_VISIT(self->to_canonical);
    Py_VISIT(self->message_type);
    Py_VISIT(self->out_type);
    Py_VISIT(self->as_is);
    Py_VISIT(self->content_errors);
    Py_VISIT(self->refused_log);
    Py_VISIT(self->log_hook);
    return 0;
}

static int
Encoder_clear(Encoder *self)
{
    Py_CLEAR(self->symbol_type);
    Py_CLEAR(self->distinct_key_type);
    Py_CLEAR(self->hash_with_default_type);
    Py_CLEAR(self->ruby_set_type);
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
    Py_CLEAR(self->str_model);
    Py_CLEAR(self->str_task);
    Py_CLEAR(self->str_symbol);
    Py_CLEAR(self->str_name);
    Py_CLEAR(self->str_kind);
    Py_CLEAR(self->event_dump_type);
    Py_CLEAR(self->ruby_time_type);
    Py_CLEAR(self->str_generator);
    Py_CLEAR(self->str_propagation_id);
    Py_CLEAR(self->str_time);
    Py_CLEAR(self->str_sec);
    Py_CLEAR(self->str_usec);
    Py_CLEAR(self->message_type);
    Py_CLEAR(self->out_type);
    Py_CLEAR(self->as_is);
    Py_CLEAR(self->content_errors);
    Py_CLEAR(self->refused_log);
    Py_CLEAR(self->log_hook);
    Py_CLEAR(self->message_members);
    Py_CLEAR(self->out_members);
    Py_CLEAR(self->str_data);
    Py_CLEAR(self->str_timepoint);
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
    {"encode_with", (PyCFunction)(void (*)(void))Encoder_encode_with, METH_FASTCALL,
     "encode_with(head, key, value, hook): head's JSON, to_canonical(value) as head[key]."},
    {"encode_log", (PyCFunction)(void (*)(void))Encoder_encode_log, METH_FASTCALL,
     "encode_log(name, sec, usec, cycle, cycle_index, args, hook): a log topic's text."},
    {"log_run", (PyCFunction)(void (*)(void))Encoder_log_run, METH_FASTCALL,
     "log_run(messages, start, routes, cycle, cycle_index, log_name, log_type, out): "
     "the messages logged as is from start on; (where it stopped, content error or None)."},
    {"set_log_run", (PyCFunction)Encoder_set_log_run, METH_VARARGS,
     "set_log_run(message_type, out_type, as_is, content_errors, refused_log, hook): "
     "what log_run needs of the mapping."},
    {"set_refs", (PyCFunction)Encoder_set_refs, METH_VARARGS,
     "set_refs(droby_id, remote_droby_id, objects, models, kinds, event_dump, ruby_time): "
     "refs (and events emitted by them) written here."},
    {NULL, NULL, 0, NULL},
};

static PyTypeObject EncoderType = {
    PyVarObject_HEAD_INIT(NULL, 0)
    .tp_name = "roby_log_bridge.mapping._cjson.Encoder",
    .tp_doc = "Encoder(symbol, distinct_key, hash_with_default, ruby_set, typed, "
              "to_canonical).",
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
