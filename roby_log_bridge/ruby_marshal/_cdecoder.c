/*
 * Copyright 2026 The roby_log_bridge developers. Licensed under BSD-3-Clause.
 *
 * The compiled Ruby Marshal 4.8 decoder: the pure-Python decoder
 * (decoder.py) in C, producing exactly its objects. The hot types (nil,
 * booleans, integers, links, symbols, arrays, hashes, strings, typed
 * objects) are decoded here; rare ones call the same Python helpers the pure
 * decoder uses, so the two cannot drift apart. Every length is checked
 * against what remains of the data before anything is allocated, nesting is
 * bounded, and every failure is a Python DecodeError: never a crash.
 *
 * A Decoder given an expansion bound also bounds what its value asks of
 * whoever walks it as a tree (expansion.py): each container, once built, knows
 * its size and height with links expanded, counted as expansion.walk counts
 * them (its referents, through tp_traverse), so a link bomb or a value that
 * contains itself is refused while decoding, never expanded.
 */
#define PY_SSIZE_T_CLEAN
#include <Python.h>
#if PY_VERSION_HEX < 0x030C0000
#include <structmember.h>      /* PyMember_SetOne, in Python.h from 3.12 */
#define Py_T_OBJECT_EX T_OBJECT_EX
#define Py_READONLY READONLY
#endif
#include <string.h>

/* The size and height of a finished container, links expanded (see measure). */
typedef struct {
    PyObject *key;                /* a strong reference: no address is reused meanwhile */
    Py_ssize_t size;
    int height;
} Entry;

typedef struct {
    Entry *slots;                 /* open addressing; a power of two of them */
    size_t cap, used;
    size_t *filled;               /* the slots in use (at most cap / 2): reset in O(used) */
} Table;

/*
 * Python helpers, fetched by name from the namespace given to Decoder(): each
 * enum constant and its name come from one line of this list, so none can lack
 * the other.
 */
#define HELPERS(X) \
    X(H_SYMBOL, "Symbol") \
    X(H_PENDING, "PENDING") \
    X(H_DECODE_ERROR, "DecodeError") \
    X(H_MAKE_STRING, "make_string") \
    X(H_MAKE_TIME, "make_time") \
    X(H_RUBY_KEY, "ruby_key") \
    X(H_DISTINCT_KEY, "DistinctKey") \
    X(H_HASH_WITH_DEFAULT, "HashWithDefault") \
    X(H_RUBY_OBJECT, "RubyObject") \
    X(H_CORE_OBJECT, "core_object") \
    X(H_RUBY_USER_DEFINED, "RubyUserDefined") \
    X(H_USER_MARSHAL_VALUE, "user_marshal_value") \
    X(H_RUBY_MODULE, "RubyModule") \
    X(H_RUBY_STRUCT, "RubyStruct") \
    X(H_STRING_VALUE, "string_value") \
    X(H_SYMBOL_VALUE, "symbol_value") \
    X(H_BINARY_SYMBOL, "binary_symbol") \
    X(H_REGEXP_VALUE, "regexp_value") \
    X(H_WRAP_IVARS, "wrap_ivars") \
    X(H_EXTEND, "extend") \
    X(H_USER_CLASS, "UserClass") \
    X(H_RUBY_DATA, "RubyData") \
    X(H_PARSE_FLOAT, "parse_float") \
    X(H_NESTED_LOADER, "nested_loader") \
    X(H_RUBY_SET, "RubySet") \
    X(H_RUBY_TIME, "RubyTime") \
    X(H_SYMBOL_CACHE_MAX, "SYMBOL_CACHE_MAX") \
    X(H_POSITIONAL_OBJECT, "positional_object")
#define HELPER_ENUM(id, name) id,
enum { HELPERS(HELPER_ENUM) H_COUNT };
#define HELPER_NAME(id, name) [id] = name,
static const char *const HELPER_NAMES[H_COUNT] = {HELPERS(HELPER_NAME)};

/* Constructor arguments of up to this many ivars are gathered on the stack. */
#define MAX_POSITIONAL 32
/* A hard cap on C recursion, whatever max_depth the caller asks for. */
#define MAX_FRAMES 3000

typedef struct {
    PyObject_HEAD
    PyObject *registry;
    PyObject *positional, *objects, *user_defined, *user_marshal, *structs;
    PyObject *h[H_COUNT];
    PyObject *symbol_cache;       /* bytes -> Symbol: Symbols are immutable, shared */
    Py_ssize_t symbol_cache_max;  /* the pure decoder's bound */
    PyObject *str_E, *str_ivars, *str_members, *str_data, *str_default;
    PyObject *str_time, *str_range, *str_set, *kind_class, *kind_module,
             *kind_old_module;
    PyObject *user_marshal_slots; /* factory -> slot members, for U objects */
    PyObject *time_slots;         /* RubyTime's slot members */
    PyObject *hash_default_slot;  /* HashWithDefault.default's member */
    PyObject *str_hash, *str_rational, *empty_tuple;
    PyObject *time_ivars[5];      /* nano_num nano_den submicro offset zone */
    int max_depth;
    int frames;                   /* C frames in use, nested loads included */
    int max_frames;
    int bounded;                  /* an expansion bound was given */
    Py_ssize_t exp_base, exp_per_byte;  /* its limit: base + per_byte x size of the dump */
    Table table;                  /* kept across dumps, empty between them */
    int table_busy;               /* a dump uses it (another, meanwhile, uses its own) */
} Decoder;

typedef struct {
    Decoder *dec;
    const unsigned char *data;
    Py_ssize_t n, pos;
    PyObject *symbols;            /* list */
    PyObject *objs;               /* list */
    Py_ssize_t limit;             /* the expansion bound of this dump; -1: none */
    Table *table;                 /* the finished containers, when bounded */
    Table own;                    /* the table of a dump decoded while another uses dec's */
} State;

/* ---------------------------------------------------------------- errors */

static PyObject *
fail_at(State *st, Py_ssize_t at, const char *fmt, va_list va)
{
    PyObject *msg = PyUnicode_FromFormatV(fmt, va);
    if (msg == NULL)
        return NULL;
    PyObject *offset = PyLong_FromSsize_t(at);
    PyObject *kw = offset ? Py_BuildValue("{s:O}", "offset", offset) : NULL;
    PyObject *args = kw ? PyTuple_Pack(1, msg) : NULL;
    PyObject *exc = args ? PyObject_Call(st->dec->h[H_DECODE_ERROR], args, kw) : NULL;
    if (exc != NULL)
        PyErr_SetObject((PyObject *)Py_TYPE(exc), exc);
    Py_XDECREF(exc);
    Py_XDECREF(args);
    Py_XDECREF(kw);
    Py_XDECREF(offset);
    Py_DECREF(msg);
    return NULL;
}

static PyObject *
fail(State *st, const char *fmt, ...)
{
    va_list va;
    va_start(va, fmt);
    fail_at(st, st->pos < st->n ? st->pos : st->n, fmt, va);
    va_end(va);
    return NULL;
}

/* A refusal of the whole dump (offset 0), as expansion.walk's. */
static int
refuse(State *st, const char *fmt, ...)
{
    va_list va;
    va_start(va, fmt);
    fail_at(st, 0, fmt, va);
    va_end(va);
    return -1;
}

/*
 * The exception being raised, taken from the thread's state (a new reference;
 * NULL if none): PyErr_GetRaisedException from 3.12, before it PyErr_Fetch,
 * normalized.
 */
static PyObject *
take_exception(void)
{
#if PY_VERSION_HEX >= 0x030C0000
    return PyErr_GetRaisedException();
#else
    PyObject *type, *value, *tb;
    PyErr_Fetch(&type, &value, &tb);
    PyErr_NormalizeException(&type, &value, &tb);
    if (value != NULL && tb != NULL)
        PyException_SetTraceback(value, tb);
    Py_XDECREF(type);
    Py_XDECREF(tb);
    return value;
#endif
}

#define NEED(st, k) \
    do { if ((st)->n - (st)->pos < (k)) return fail((st), "unexpected end of Marshal data"); } while (0)

/* --------------------------------------------------------------- scalars */

/* Read a Marshal long; 0 on success, -1 with an error set. */
static int
r_long(State *st, long long *out)
{
    if (st->pos >= st->n) {
        fail(st, "unexpected end of Marshal data");
        return -1;
    }
    int c = (signed char)st->data[st->pos++];
    if (c == 0) {
        *out = 0;
        return 0;
    }
    if (c > 4) {
        *out = c - 5;
        return 0;
    }
    if (c < -4) {
        *out = c + 5;
        return 0;
    }
    int len = c > 0 ? c : -c;
    if (st->n - st->pos < len) {
        fail(st, "integer runs past the end of the data");
        return -1;
    }
    unsigned long long x = 0;
    for (int i = 0; i < len; i++)
        x |= (unsigned long long)st->data[st->pos + i] << (8 * i);
    st->pos += len;
    if (c > 0)
        *out = (long long)x;
    else
        *out = (long long)x - (1LL << (8 * len));
    return 0;
}

/* Read a length-prefixed byte run: pointer and length into the data. */
static int
r_span(State *st, const unsigned char **ptr, Py_ssize_t *len)
{
    long long size;
    if (r_long(st, &size) < 0)
        return -1;
    if (size < 0 || size > st->n - st->pos) {
        fail(st, "length %lld exceeds the %zd bytes left", size, st->n - st->pos);
        return -1;
    }
    *ptr = st->data + st->pos;
    *len = (Py_ssize_t)size;
    st->pos += (Py_ssize_t)size;
    return 0;
}

static PyObject *
r_bytes(State *st)
{
    const unsigned char *p;
    Py_ssize_t len;
    if (r_span(st, &p, &len) < 0)
        return NULL;
    return PyBytes_FromStringAndSize((const char *)p, len);
}

/* An element count whose elements take at least per_item bytes each. */
static int
r_count(State *st, int per_item, long long *out)
{
    if (r_long(st, out) < 0)
        return -1;
    if (*out < 0 || *out * per_item > st->n - st->pos) {
        fail(st, "element count %lld exceeds the %zd bytes left", *out, st->n - st->pos);
        return -1;
    }
    return 0;
}

static int
append_obj(State *st, PyObject *obj)
{
    return PyList_Append(st->objs, obj);
}

/* Replace an object-table slot (the list keeps its own reference). */
static int
set_obj(State *st, Py_ssize_t idx, PyObject *obj)
{
    Py_INCREF(obj);
    return PyList_SetItem(st->objs, idx, obj);
}

/*
 * A new instance of tp with its first slots (members: see slot_members) set
 * to values, stolen, and the slots after them to the defaults (a tuple), as
 * its __init__ would for arguments not given. Set through the public member
 * API (PyMember_SetOne), as the descriptors themselves would set them.
 */
static PyObject *
fill_slots_defaults(PyObject *type, PyObject *members, PyObject **values, Py_ssize_t count,
                    PyObject *defaults)
{
    PyTypeObject *tp = (PyTypeObject *)type;
    PyMemberDef *const *at = (PyMemberDef *const *)PyBytes_AS_STRING(members);
    PyObject *obj = tp->tp_alloc(tp, 0);
    Py_ssize_t k = 0;
    for (; obj != NULL && k < count; k++) {
        if (PyMember_SetOne((char *)obj, at[k], values[k]) < 0)
            break;
        Py_DECREF(values[k]);
    }
    if (obj == NULL || k < count) {
        for (; k < count; k++)
            Py_DECREF(values[k]);
        Py_XDECREF(obj);
        return NULL;
    }
    for (k = 0; defaults != NULL && k < PyTuple_GET_SIZE(defaults); k++)
        if (PyMember_SetOne((char *)obj, at[count + k], PyTuple_GET_ITEM(defaults, k)) < 0) {
            Py_DECREF(obj);
            return NULL;
        }
    return obj;
}

/* A new instance of tp with its slots (members) set to values, stolen. */
static PyObject *
fill_slots(PyObject *type, PyObject *members, PyObject **values, Py_ssize_t count)
{
    return fill_slots_defaults(type, members, values, count, NULL);
}

static int
enter(State *st)
{
    if (++st->dec->frames > st->dec->max_frames) {
        --st->dec->frames;
        fail(st, "nesting exceeds the recursion limit");
        return -1;
    }
    return 0;
}

#define LEAVE(st) (--(st)->dec->frames)

static int
check_depth(State *st, int depth)
{
    if (depth > st->dec->max_depth) {
        fail(st, "nesting deeper than %d levels", st->dec->max_depth);
        return -1;
    }
    return 0;
}

/* ------------------------------------------------------------- expansion */

/*
 * The bound on a value's size and depth with its links expanded, kept while
 * decoding: every container, once built, gets its size and height in the
 * state's table, computed from what it holds (tp_traverse, as
 * gc.get_referents sees it) as expansion.walk counts: each referent is one
 * value, and a container among them (tracked by the collector, not callable)
 * adds its own size. A container decoded earlier is found in the table (a link
 * costs a lookup, however large its target); one the reader built around
 * decoded values (an object's ivars dict, a nested load's values) is measured
 * in place. A link to a container still being built makes a value that
 * contains itself: refused at once, as too deep. (A container is measured once
 * built: a factory must not grow the values it is given, and none does.)
 */

static int
refuse_depth(State *st)
{
    return refuse(st, "the chunk nests deeper than %d levels once its links are expanded "
                  "(a value that contains itself?)", st->dec->max_depth);
}

static int
refuse_size(State *st)
{
    return refuse(st, "the chunk expands to more than %zd values (shared links): refused",
                  st->limit);
}

static size_t
slot_of(const Table *t, PyObject *key)
{
    size_t h = (size_t)(uintptr_t)key >> 4;
    h ^= h >> 17;
    h *= (size_t)0x9E3779B97F4A7C15ULL;
    return (h ^ (h >> 29)) & (t->cap - 1);
}

static Entry *
table_find(const Table *t, PyObject *key)
{
    if (t->cap == 0)
        return NULL;
    for (size_t i = slot_of(t, key);; i = (i + 1) & (t->cap - 1)) {
        if (t->slots[i].key == key)
            return &t->slots[i];
        if (t->slots[i].key == NULL)
            return NULL;
    }
}

static void
table_put(Table *t, Entry entry)
{
    size_t i = slot_of(t, entry.key);
    while (t->slots[i].key != NULL)
        i = (i + 1) & (t->cap - 1);
    t->slots[i] = entry;
    t->filled[t->used++] = i;
}

static int
table_add(Table *t, PyObject *key, Py_ssize_t size, int height)
{
    if (2 * (t->used + 1) > t->cap) {
        Table grown = {NULL, t->cap ? 2 * t->cap : 1024, 0, NULL};
        grown.slots = PyMem_Calloc(grown.cap, sizeof(Entry));
        grown.filled = PyMem_Malloc(grown.cap / 2 * sizeof(size_t));
        if (grown.slots == NULL || grown.filled == NULL) {
            PyMem_Free(grown.slots);
            PyMem_Free(grown.filled);
            PyErr_NoMemory();
            return -1;
        }
        for (size_t k = 0; k < t->used; k++)
            table_put(&grown, t->slots[t->filled[k]]);
        PyMem_Free(t->slots);
        PyMem_Free(t->filled);
        *t = grown;
    }
    Py_INCREF(key);
    table_put(t, (Entry){key, size, height});
    return 0;
}

/* Empty the table, its memory kept for the next dump. */
static void
table_reset(Table *t)
{
    for (size_t k = 0; k < t->used; k++) {
        Entry *e = &t->slots[t->filled[k]];
        PyObject *key = e->key;
        e->key = NULL;
        Py_DECREF(key);
    }
    t->used = 0;
}

static void
table_release(Table *t)
{
    table_reset(t);
    PyMem_Free(t->slots);
    PyMem_Free(t->filled);
    *t = (Table){NULL, 0, 0, NULL};
}

/* What the walk recurses into: a container the collector tracks, not a class. */
static inline int
is_container(PyObject *obj)
{
    return PyType_IS_GC(Py_TYPE(obj)) && PyObject_GC_IsTracked(obj) && !PyCallable_Check(obj);
}

typedef struct {
    State *st;
    Py_ssize_t size;              /* the value and its referents so far */
    int height;                   /* of its tallest container referent */
    int level;                    /* of the value, from the container being finished */
} Measure;

static int measure(State *st, PyObject *obj, int level, Py_ssize_t *size, int *height);

static int
measure_referent(PyObject *obj, void *arg)
{
    Measure *m = (Measure *)arg;
    Py_ssize_t size = 1;
    int height = 0;
    if (!PyType_IS_GC(Py_TYPE(obj))) {
        /* the most common: an int, a str, None, bytes (within the limit: see measure) */
    } else if (Py_IS_TYPE(obj, (PyTypeObject *)m->st->dec->h[H_SYMBOL])) {
        size = 2;   /* a Symbol holds its class only (a Symbol is a container: tracked) */
        height = 1;
    } else if (is_container(obj)) {
        Entry *e = table_find(m->st->table, obj);
        if (e != NULL) {
            size = e->size;
            height = e->height;
        } else if (measure(m->st, obj, m->level + 1, &size, &height) < 0) {
            return -1;
        }
    }
    m->size += size;   /* both at most the limit: no overflow (Decoder_init) */
    if (height > m->height)
        m->height = height;
    return m->size > m->st->limit ? refuse_size(m->st) : 0;
}

/* The size and height of a container, links expanded; -1 with an error if past a bound. */
static int
measure(State *st, PyObject *obj, int level, Py_ssize_t *size, int *height)
{
    if (level > st->dec->max_depth)
        return refuse_depth(st);
    if (level > MAX_FRAMES) {   /* whatever max_depth the caller asks for */
        fail(st, "nesting exceeds the recursion limit");
        return -1;
    }
    Measure m = {st, 1, 0, level};
    if (PyList_CheckExact(obj)) {
        /* the most common container, read as list_traverse visits it, without its calls */
        for (Py_ssize_t k = 0; k < PyList_GET_SIZE(obj); k++) {
            PyObject *item = PyList_GET_ITEM(obj, k);
            if (item != NULL && measure_referent(item, &m) != 0)
                return -1;
        }
    } else {
        traverseproc traverse = Py_TYPE(obj)->tp_traverse;
        if (traverse != NULL && traverse(obj, measure_referent, &m) != 0)
            return -1;
    }
    *size = m.size;
    *height = m.height + 1;
    return *height > st->dec->max_depth ? refuse_depth(st) : 0;
}

/*
 * A value just built (not a link, nor a Symbol: measure_referent knows its
 * size): a container is measured and recorded for the links to it. One a
 * factory returned again is recorded again, with the same size.
 */
static int
finish(State *st, PyObject *obj)
{
    Py_ssize_t size;
    int height;
    if (!is_container(obj) || Py_IS_TYPE(obj, (PyTypeObject *)st->dec->h[H_SYMBOL]))
        return 0;
    if (measure(st, obj, 1, &size, &height) < 0)
        return -1;
    return table_add(st->table, obj, size, height);
}

/* --------------------------------------------------------------- symbols */

static PyObject *r_object(State *st, int depth);
static PyObject *r_ivars(State *st, int depth);

/* A Symbol without ivars (type ':', binary), through the cache. */
static PyObject *
r_symreal_plain(State *st)
{
    const unsigned char *p;
    Py_ssize_t len;
    if (r_span(st, &p, &len) < 0)
        return NULL;
    Decoder *dec = st->dec;
    PyObject *key = PyBytes_FromStringAndSize((const char *)p, len);
    if (key == NULL)
        return NULL;
    PyObject *sym = PyDict_GetItemWithError(dec->symbol_cache, key);
    if (sym != NULL) {
        Py_INCREF(sym);
    } else if (PyErr_Occurred()) {
        Py_DECREF(key);
        return NULL;
    } else {
        Py_ssize_t i = 0;
        while (i < len && p[i] < 0x80)
            i++;
        if (i == len) {   /* ASCII: the text is the bytes */
            PyObject *text = PyUnicode_DecodeASCII((const char *)p, len, NULL);
            sym = text ? PyObject_CallOneArg(dec->h[H_SYMBOL], text) : NULL;
            Py_XDECREF(text);
        } else {          /* binary: the rule of names, in Python */
            sym = PyObject_CallOneArg(dec->h[H_BINARY_SYMBOL], key);
        }
        if (sym != NULL && PyDict_GET_SIZE(dec->symbol_cache) < dec->symbol_cache_max
                && PyDict_SetItem(dec->symbol_cache, key, sym) < 0)
            Py_CLEAR(sym);
    }
    Py_DECREF(key);
    if (sym != NULL && PyList_Append(st->symbols, sym) < 0)
        Py_CLEAR(sym);
    return sym;
}

/* A Symbol with ivars (its encoding), registered before them, as Ruby. */
static PyObject *
r_symreal_ivars(State *st, int depth)
{
    if (enter(st) < 0)
        return NULL;
    PyObject *raw = r_bytes(st), *sym = NULL, *ivars = NULL;
    Py_ssize_t idx = PyList_GET_SIZE(st->symbols);
    if (raw == NULL || PyList_Append(st->symbols, Py_None) < 0)
        goto done;
    ivars = r_ivars(st, depth);
    if (ivars == NULL)
        goto done;
    sym = PyObject_CallFunctionObjArgs(st->dec->h[H_SYMBOL_VALUE], raw, ivars, NULL);
    if (sym != NULL) {
        Py_INCREF(sym);
        if (PyList_SetItem(st->symbols, idx, sym) < 0)
            Py_CLEAR(sym);
    }
done:
    LEAVE(st);
    Py_XDECREF(raw);
    Py_XDECREF(ivars);
    return sym;
}

static PyObject *
symbol_link(State *st)
{
    long long i;
    if (r_long(st, &i) < 0)
        return NULL;
    if (i < 0 || i >= PyList_GET_SIZE(st->symbols))
        return fail(st, "symbol link %lld to an undefined symbol", i);
    PyObject *sym = PyList_GET_ITEM(st->symbols, i);
    Py_INCREF(sym);
    return sym;
}

/* A Symbol where only a Symbol may be (a class name, an ivar name). */
static PyObject *
r_symbol(State *st)
{
    NEED(st, 1);
    unsigned char c = st->data[st->pos++];
    if (c == ';')
        return symbol_link(st);
    if (c == ':')
        return r_symreal_plain(st);
    if (c == 'I' && st->pos < st->n && st->data[st->pos] == ':') {
        st->pos++;
        return r_symreal_ivars(st, 0);
    }
    return fail(st, "expected a Symbol, got type byte 0x%02x", c);
}

/* ----------------------------------------------------------------- ivars */

/* Read count ivar pairs into the dict ivars. */
static int
r_ivars_into(State *st, long long count, int depth, PyObject *ivars)
{
    if (count < 0 || 2 * count > st->n - st->pos) {
        fail(st, "element count %lld exceeds the %zd bytes left", count, st->n - st->pos);
        return -1;
    }
    for (long long k = 0; k < count; k++) {
        PyObject *key = r_symbol(st);
        if (key == NULL)
            return -1;
        PyObject *value = r_object(st, depth);
        if (value == NULL) {
            Py_DECREF(key);
            return -1;
        }
        int rc = PyDict_SetItem(ivars, key, value);
        Py_DECREF(key);
        Py_DECREF(value);
        if (rc < 0)
            return -1;
    }
    return 0;
}

static PyObject *
r_ivars(State *st, int depth)
{
    long long count;
    if (r_long(st, &count) < 0)
        return NULL;
    PyObject *ivars = PyDict_New();
    if (ivars != NULL && r_ivars_into(st, count, depth, ivars) < 0)
        Py_CLEAR(ivars);
    return ivars;
}

/* --------------------------------------------------------------- objects */

/* A Set (its elements are the keys of its @hash); NULL, no error: not one. */
static PyObject *
core_set(Decoder *dec, PyObject *name, PyObject *ivars)
{
    if (PyDict_GET_SIZE(ivars) != 1 || PyUnicode_Compare(name, dec->str_set) != 0)
        return NULL;
    PyObject *h = PyDict_GetItemWithError(ivars, dec->str_hash);
    if (h == NULL || !PyDict_Check(h))
        return NULL;
    PyTypeObject *tp = (PyTypeObject *)dec->h[H_RUBY_SET];
    PyObject *set = tp->tp_alloc(tp, 0), *key, *value;
    Py_ssize_t i = 0;
    while (set != NULL && PyDict_Next(h, &i, &key, &value)) {
        PyObject *item = Py_IS_TYPE(key, (PyTypeObject *)dec->h[H_DISTINCT_KEY])
            ? PyObject_GetAttrString(key, "value") : (Py_INCREF(key), key);
        if (item == NULL || PyList_Append(set, item) < 0)
            Py_CLEAR(set);
        Py_XDECREF(item);
    }
    return set;
}

/* An 'o' object of a class without a positional Python type. */
static PyObject *
r_plain_object(State *st, PyObject *name, int depth)
{
    Decoder *dec = st->dec;
    PyObject *make = PyDict_GetItemWithError(dec->objects, name);
    if (make == NULL && PyErr_Occurred())
        return NULL;
    if (make == NULL && PyUnicode_Compare(name, dec->str_range) != 0
            && PyUnicode_Compare(name, dec->str_set) != 0) {
        if (PyErr_Occurred())
            return NULL;
        PyObject *obj = PyObject_CallOneArg(dec->h[H_RUBY_OBJECT], name);
        if (obj == NULL)
            return NULL;
        PyObject *ivars = PyObject_GetAttr(obj, dec->str_ivars);
        long long count;
        if (ivars == NULL || append_obj(st, obj) < 0 || r_long(st, &count) < 0
                || r_ivars_into(st, count, depth, ivars) < 0) {
            Py_XDECREF(ivars);
            Py_DECREF(obj);
            return NULL;
        }
        Py_DECREF(ivars);
        return obj;
    }
    if (PyErr_Occurred())
        return NULL;
    Py_ssize_t idx = PyList_GET_SIZE(st->objs);
    if (append_obj(st, dec->h[H_PENDING]) < 0)
        return NULL;
    PyObject *ivars = r_ivars(st, depth);
    if (ivars == NULL)
        return NULL;
    PyObject *obj = make ? PyObject_CallOneArg(make, ivars)
        : core_set(dec, name, ivars);
    if (obj == NULL && !make && !PyErr_Occurred())
        obj = PyObject_CallFunctionObjArgs(dec->h[H_CORE_OBJECT], name, ivars, NULL);
    Py_DECREF(ivars);
    if (obj != NULL && set_obj(st, idx, obj) < 0)
        Py_CLEAR(obj);
    return obj;
}

/*
 * An 'o' object of a positional class: its ivars in the declared order give
 * the constructor's arguments (the fast path). Any other ivars, or another
 * order, are gathered by name and left to positional_object, the pure
 * decoder's own function, so both decoders build the same object.
 */
static PyObject *
r_positional(State *st, PyObject *name, PyObject *spec, int depth)
{
    Decoder *dec = st->dec;
    PyObject *order = PyTuple_GET_ITEM(spec, 0), *make = PyTuple_GET_ITEM(spec, 1);
    Py_ssize_t norder = PyTuple_GET_SIZE(order);
    Py_ssize_t idx = PyList_GET_SIZE(st->objs);
    PyObject *stack[MAX_POSITIONAL], **values = stack;
    Py_ssize_t got = 0;
    PyObject *obj = NULL, *ivars = NULL;
    long long count;

    if (append_obj(st, dec->h[H_PENDING]) < 0 || r_long(st, &count) < 0)
        return NULL;
    if (count != norder) {
        ivars = PyDict_New();
        if (ivars == NULL || r_ivars_into(st, count, depth, ivars) < 0)
            goto done;
        goto by_name;
    }
    if (norder > MAX_POSITIONAL && (values = PyMem_New(PyObject *, norder)) == NULL) {
        PyErr_NoMemory();
        goto done;
    }
    for (; got < norder; got++) {
        PyObject *key = r_symbol(st);
        if (key == NULL)
            goto done;
        PyObject *expected = PyTuple_GET_ITEM(order, got);
        int same = key == expected || PyUnicode_Compare(key, expected) == 0;
        if (!same && PyErr_Occurred()) {
            Py_DECREF(key);
            goto done;
        }
        if (!same) {
            /* another order or other ivars: gather them by name */
            ivars = PyDict_New();
            if (ivars == NULL) {
                Py_DECREF(key);
                goto done;
            }
            for (Py_ssize_t k = 0; k < got; k++)
                if (PyDict_SetItem(ivars, PyTuple_GET_ITEM(order, k), values[k]) < 0) {
                    Py_DECREF(key);
                    goto done;
                }
            PyObject *value = r_object(st, depth);
            int rc = value ? PyDict_SetItem(ivars, key, value) : -1;
            Py_DECREF(key);
            Py_XDECREF(value);
            if (rc < 0 || r_ivars_into(st, count - got - 1, depth, ivars) < 0)
                goto done;
            goto by_name;
        }
        Py_DECREF(key);
        values[got] = r_object(st, depth);
        if (values[got] == NULL)
            goto done;
    }
    if (PyTuple_GET_ITEM(spec, 2) != Py_None) {
        /* a plain slots dataclass: fill its slots, as its __init__ would */
        obj = fill_slots_defaults(make, PyTuple_GET_ITEM(spec, 2), values, norder,
                                  PyTuple_GET_ITEM(spec, 3));
        got = 0;  /* fill_slots_defaults took the values */
    } else {
        obj = PyObject_Vectorcall(make, values, norder, NULL);
    }
    goto done;
by_name: {
        PyObject *by_name = PyDict_GetItemWithError(dec->objects, name);
        if (by_name == NULL && PyErr_Occurred())
            goto done;
        obj = PyObject_CallFunctionObjArgs(dec->h[H_POSITIONAL_OBJECT], name, order, make,
                                           ivars, by_name ? by_name : Py_None, NULL);
    }
done:
    for (Py_ssize_t k = 0; k < got; k++)
        Py_DECREF(values[k]);
    if (values != stack)
        PyMem_Free(values);
    Py_XDECREF(ivars);
    if (obj != NULL && set_obj(st, idx, obj) < 0)
        Py_CLEAR(obj);
    return obj;
}

static PyObject *
r_object_o(State *st, int depth)
{
    PyObject *name = r_symbol(st);
    if (name == NULL)
        return NULL;
    PyObject *obj = NULL;
    if (check_depth(st, depth + 1) == 0) {
        PyObject *spec = PyDict_GetItemWithError(st->dec->positional, name);
        if (spec != NULL)
            obj = r_positional(st, name, spec, depth + 1);
        else if (!PyErr_Occurred())
            obj = r_plain_object(st, name, depth + 1);
    }
    Py_DECREF(name);
    return obj;
}

/* ------------------------------------------------------------ containers */

static PyObject *
r_array(State *st, int depth)
{
    long long size;
    if (r_long(st, &size) < 0)
        return NULL;
    if (size < 0 || size > st->n - st->pos)
        return fail(st, "element count %lld exceeds the %zd bytes left",
                    size, st->n - st->pos);
    if (check_depth(st, depth + 1) < 0)
        return NULL;
    PyObject *arr = PyList_New((Py_ssize_t)size);
    if (arr == NULL)
        return NULL;
    /* filled with None first: the list may be linked to while it is read */
    for (Py_ssize_t k = 0; k < size; k++) {
        Py_INCREF(Py_None);
        PyList_SET_ITEM(arr, k, Py_None);
    }
    if (append_obj(st, arr) < 0) {
        Py_DECREF(arr);
        return NULL;
    }
    for (Py_ssize_t k = 0; k < size; k++) {
        PyObject *item = r_object(st, depth + 1);
        if (item == NULL) {
            Py_DECREF(arr);
            return NULL;
        }
        PyObject *old = PyList_GET_ITEM(arr, k);
        PyList_SET_ITEM(arr, k, item);
        Py_DECREF(old);
    }
    return arr;
}

static PyObject *
r_hash(State *st, int depth, int with_default)
{
    Decoder *dec = st->dec;
    long long size;
    if (r_count(st, 2, &size) < 0 || check_depth(st, depth + 1) < 0)
        return NULL;
    PyObject *h;
    PyMemberDef *default_slot = NULL;
    if (!with_default) {
        h = PyDict_New();
    } else if (dec->hash_default_slot != Py_None) {
        /* HashWithDefault(): an empty dict subclass whose default slot is None */
        PyTypeObject *tp = (PyTypeObject *)dec->h[H_HASH_WITH_DEFAULT];
        default_slot = *(PyMemberDef *const *)PyBytes_AS_STRING(dec->hash_default_slot);
        h = tp->tp_new(tp, dec->empty_tuple, NULL);
        if (h != NULL && PyMember_SetOne((char *)h, default_slot, Py_None) < 0)
            Py_CLEAR(h);
    } else {
        h = PyObject_CallNoArgs(dec->h[H_HASH_WITH_DEFAULT]);
    }
    if (h == NULL)
        return NULL;
    if (append_obj(st, h) < 0)
        goto error;
    for (long long k = 0; k < size; k++) {
        PyObject *key = r_object(st, depth + 1);
        if (key == NULL)
            goto error;
        PyObject *value = r_object(st, depth + 1);
        if (value == NULL) {
            Py_DECREF(key);
            goto error;
        }
        int has = PyDict_Contains(h, key);
        PyObject *stored = NULL;
        if (has < 0 && PyErr_ExceptionMatches(PyExc_TypeError)) {
            PyErr_Clear();
            stored = PyObject_CallOneArg(dec->h[H_DISTINCT_KEY], key);
        } else if (has > 0) {
            stored = PyObject_CallFunctionObjArgs(dec->h[H_RUBY_KEY], h, key, NULL);
        } else if (has == 0) {
            stored = key;
            Py_INCREF(key);
        }
        Py_DECREF(key);
        int rc = stored ? PyDict_SetItem(h, stored, value) : -1;
        Py_XDECREF(stored);
        Py_DECREF(value);
        if (rc < 0)
            goto error;
    }
    if (with_default) {
        PyObject *value = r_object(st, depth + 1);
        if (value == NULL)
            goto error;
        int rc = default_slot ? PyMember_SetOne((char *)h, default_slot, value)
                              : PyObject_SetAttr(h, dec->str_default, value);
        Py_DECREF(value);
        if (rc < 0)
            goto error;
    }
    return h;
error:
    Py_DECREF(h);
    return NULL;
}

/* ----------------------------------------------------- strings and ivars */

/* 'I"': a String and its ivars; the common case, UTF-8, without a detour. */
static PyObject *
r_string_ivars(State *st, int depth)
{
    Decoder *dec = st->dec;
    const unsigned char *p;
    Py_ssize_t len;
    long long count;
    if (r_span(st, &p, &len) < 0)
        return NULL;
    Py_ssize_t idx = PyList_GET_SIZE(st->objs);
    PyObject *raw = NULL, *ivars = NULL, *value = NULL, *key = NULL;
    if (append_obj(st, Py_None) < 0 || r_long(st, &count) < 0)
        return NULL;
    if (count == 1) {
        key = r_symbol(st);
        if (key == NULL)
            return NULL;
        if (st->pos < st->n && st->data[st->pos] == 'T'
                && PyUnicode_Compare(key, dec->str_E) == 0) {
            st->pos++;
            Py_DECREF(key);
            value = PyUnicode_DecodeUTF8((const char *)p, len, NULL);
            if (value == NULL) {
                if (!PyErr_ExceptionMatches(PyExc_UnicodeDecodeError))
                    return NULL;
                PyErr_Clear();
                raw = PyBytes_FromStringAndSize((const char *)p, len);
                PyObject *utf8 = PyUnicode_FromString("UTF-8");
                value = raw && utf8 ? PyObject_CallFunctionObjArgs(
                    dec->h[H_MAKE_STRING], raw, utf8, NULL) : NULL;
                Py_XDECREF(utf8);
                Py_XDECREF(raw);
            }
            if (value != NULL && set_obj(st, idx, value) < 0)
                Py_CLEAR(value);
            return value;
        }
        if (PyErr_Occurred())
            goto done;
    }
    /* the bytes stand in the table while the ivars are read, as in Ruby */
    raw = PyBytes_FromStringAndSize((const char *)p, len);
    ivars = PyDict_New();
    if (raw == NULL || ivars == NULL || set_obj(st, idx, raw) < 0)
        goto done;
    if (key != NULL) {
        PyObject *v = r_object(st, depth);
        int rc = v ? PyDict_SetItem(ivars, key, v) : -1;
        Py_XDECREF(v);
        if (rc < 0)
            goto done;
        count--;
    }
    if (r_ivars_into(st, count, depth, ivars) < 0)
        goto done;
    value = PyObject_CallFunctionObjArgs(dec->h[H_STRING_VALUE], raw, ivars, NULL);
    if (value != NULL && set_obj(st, idx, value) < 0)
        Py_CLEAR(value);
done:
    Py_XDECREF(key);
    Py_XDECREF(raw);
    Py_XDECREF(ivars);
    return value;
}

static PyObject *
r_regexp(State *st, int has_ivars, int depth)
{
    PyObject *raw = r_bytes(st), *ivars = NULL, *obj = NULL, *options = NULL;
    if (raw == NULL)
        return NULL;
    if (st->pos >= st->n) {
        Py_DECREF(raw);
        return fail(st, "unexpected end of Marshal data");
    }
    options = PyLong_FromLong(st->data[st->pos++]);
    Py_ssize_t idx = PyList_GET_SIZE(st->objs);
    if (options == NULL || append_obj(st, st->dec->h[H_PENDING]) < 0)
        goto done;
    ivars = has_ivars ? r_ivars(st, depth) : PyDict_New();
    if (ivars == NULL)
        goto done;
    obj = PyObject_CallFunctionObjArgs(st->dec->h[H_REGEXP_VALUE], raw, options, ivars, NULL);
    if (obj != NULL && set_obj(st, idx, obj) < 0)
        Py_CLEAR(obj);
done:
    Py_DECREF(raw);
    Py_XDECREF(options);
    Py_XDECREF(ivars);
    return obj;
}

static long long
days_from_civil(long long y, long long m, long long d)
{
    y -= m <= 2;
    long long era = (y >= 0 ? y : y - 399) / 400;
    long long yoe = y - era * 400;
    long long doy = (153 * (m + (m > 2 ? -3 : 9)) + 2) / 5 + d - 1;
    long long doe = yoe * 365 + yoe / 4 - yoe / 100 + doy;
    return era * 146097 + doe - 719468;
}

/*
 * Time#_dump as make_time() decodes it, for the ivars Ruby writes (integer
 * nanosecond fraction, offset, zone). NULL without an error: let make_time
 * do it (other ivars, a fractional nanosecond, a bad payload).
 */
static PyObject *
fast_time(Decoder *dec, PyObject *payload, PyObject *ivars)
{
    if (dec->time_slots == Py_None || PyBytes_GET_SIZE(payload) != 8)
        return NULL;
    PyObject *found[5] = {NULL, NULL, NULL, NULL, NULL}, *key, *value;
    Py_ssize_t i = 0;
    while (PyDict_Next(ivars, &i, &key, &value)) {
        int k = 0;
        while (k < 5 && PyUnicode_Compare(key, dec->time_ivars[k]) != 0)
            k++;
        if (k == 5)
            return NULL;
        found[k] = value;
    }
    PyObject *num = found[0], *den = found[1], *offset = found[3], *zone = found[4];
    long long n = 0, d = 1;
    if (num != NULL) {
        if (!PyLong_CheckExact(num) || (den != NULL && !PyLong_CheckExact(den)))
            return NULL;
        int overflow = 0;
        n = PyLong_AsLongLongAndOverflow(num, &overflow);
        if (den != NULL && !overflow)
            d = PyLong_AsLongLongAndOverflow(den, &overflow);
        if (overflow || PyErr_Occurred() || n < 0 || d <= 0 || n % d) {
            PyErr_Clear();
            return NULL;
        }
    }
    if (offset != NULL && !PyLong_CheckExact(offset))
        return NULL;
    const unsigned char *b = (const unsigned char *)PyBytes_AS_STRING(payload);
    unsigned long p = b[0] | b[1] << 8 | b[2] << 16 | (unsigned long)b[3] << 24;
    unsigned long q = b[4] | b[5] << 8 | b[6] << 16 | (unsigned long)b[7] << 24;
    long long sec, usec;
    int utc = 0;
    if (!(p & 0x80000000UL)) {
        sec = (long long)p;
        usec = (long long)q;
    } else {
        utc = (p & 0x40000000UL) != 0;
        long long days = days_from_civil(((p >> 14) & 0xFFFF) + 1900, ((p >> 10) & 0xF) + 1,
                                         (p >> 5) & 0x1F);
        sec = days * 86400 + (long long)(p & 0x1F) * 3600 + (long long)((q >> 26) & 0x3F) * 60
            + (long long)((q >> 20) & 0x3F);
        usec = q & 0xFFFFF;
    }
    PyObject *values[6];
    values[0] = PyLong_FromLongLong(sec);
    values[1] = PyLong_FromLongLong(usec);
    values[2] = PyLong_FromLongLong(n / d);
    values[3] = PyBool_FromLong(utc);
    if (utc || offset == NULL)
        values[4] = PyLong_FromLong(0);
    else {
        Py_INCREF(offset);
        values[4] = offset;
    }
    if (utc && zone == NULL)
        values[5] = PyUnicode_FromString("UTC");
    else if (zone != NULL && PyBytes_Check(zone))
        values[5] = PyUnicode_DecodeLatin1(PyBytes_AS_STRING(zone), PyBytes_GET_SIZE(zone),
                                           NULL);
    else {
        values[5] = zone ? zone : Py_None;
        Py_INCREF(values[5]);
    }
    for (int k = 0; k < 6; k++)
        if (values[k] == NULL) {
            for (int j = 0; j < 6; j++)
                Py_XDECREF(values[j]);
            return NULL;
        }
    return fill_slots(dec->h[H_RUBY_TIME], dec->time_slots, values, 6);
}

/* 'u': an object dumped with _dump, registered after its payload's ivars. */
static PyObject *
r_userdef(State *st, int depth, int has_ivars)
{
    Decoder *dec = st->dec;
    if (check_depth(st, depth) < 0)
        return NULL;
    PyObject *name = r_symbol(st), *payload = NULL, *ivars = NULL, *obj = NULL;
    if (name == NULL || (payload = r_bytes(st)) == NULL)
        goto done;
    ivars = has_ivars ? r_ivars(st, depth) : PyDict_New();
    if (ivars == NULL)
        goto done;
    if (PyUnicode_Compare(name, dec->str_time) == 0) {
        obj = fast_time(dec, payload, ivars);
        if (obj == NULL && !PyErr_Occurred())
            obj = PyObject_CallFunctionObjArgs(dec->h[H_MAKE_TIME], payload, ivars, NULL);
    } else if (!PyErr_Occurred()) {
        PyObject *make = PyDict_GetItemWithError(dec->user_defined, name);
        if (make != NULL) {
            PyObject *load = PyObject_CallFunction(dec->h[H_NESTED_LOADER], "Oi",
                                                   (PyObject *)dec, depth + 1);
            if (load != NULL)
                obj = PyObject_CallFunctionObjArgs(make, payload, ivars, load, NULL);
            Py_XDECREF(load);
        } else if (!PyErr_Occurred()) {
            obj = PyObject_CallFunctionObjArgs(dec->h[H_RUBY_USER_DEFINED], name,
                                               payload, ivars, NULL);
        }
    }
    if (obj != NULL && append_obj(st, obj) < 0)
        Py_CLEAR(obj);
done:
    Py_XDECREF(name);
    Py_XDECREF(payload);
    Py_XDECREF(ivars);
    return obj;
}

/*
 * A wrapper takes the table slot of the object it wraps, if that object was
 * registered at idx. Consumes the references to inner and outer; returns outer.
 */
static PyObject *
rewrap(State *st, Py_ssize_t idx, PyObject *inner, PyObject *outer)
{
    if (outer != NULL && idx < PyList_GET_SIZE(st->objs)
            && PyList_GET_ITEM(st->objs, idx) == inner && set_obj(st, idx, outer) < 0)
        Py_CLEAR(outer);
    Py_DECREF(inner);
    return outer;
}

/* Read the next object, then register wrap(inner) in its table slot. */
static PyObject *
wrap_next(State *st, int depth, PyObject *wrap, PyObject *first)
{
    if (check_depth(st, depth + 1) < 0)
        return NULL;
    Py_ssize_t idx = PyList_GET_SIZE(st->objs);
    PyObject *inner = r_object(st, depth + 1);
    if (inner == NULL)
        return NULL;
    return rewrap(st, idx, inner, PyObject_CallFunctionObjArgs(wrap, first, inner, NULL));
}

/* 'I': an object followed by its ivars. */
static PyObject *
r_with_ivars(State *st, int depth)
{
    if (check_depth(st, depth) < 0)
        return NULL;
    NEED(st, 1);
    unsigned char t = st->data[st->pos];
    if (t == '"') {
        st->pos++;
        return r_string_ivars(st, depth);
    }
    if (t == 'u') {
        st->pos++;
        return r_userdef(st, depth, 1);
    }
    if (t == ':') {
        st->pos++;
        return r_symreal_ivars(st, depth);
    }
    if (t == '/') {
        st->pos++;
        return r_regexp(st, 1, depth);
    }
    Py_ssize_t idx = PyList_GET_SIZE(st->objs);
    PyObject *inner = r_object(st, depth);
    if (inner == NULL)
        return NULL;
    PyObject *ivars = r_ivars(st, depth), *outer = NULL;
    if (ivars != NULL)
        outer = PyObject_CallFunctionObjArgs(st->dec->h[H_WRAP_IVARS], inner, ivars, NULL);
    Py_XDECREF(ivars);
    return rewrap(st, idx, inner, outer);
}

/* ------------------------------------------------------------ the switch */

static PyObject *
r_link(State *st)
{
    long long i;
    if (r_long(st, &i) < 0)
        return NULL;
    if (i < 0 || i >= PyList_GET_SIZE(st->objs))
        return fail(st, "object link %lld to an undefined object", i);
    PyObject *obj = PyList_GET_ITEM(st->objs, i);
    if (obj == st->dec->h[H_PENDING])
        return fail(st, "object link %lld into an object still being decoded", i);
    if (st->limit >= 0 && is_container(obj) && table_find(st->table, obj) == NULL) {
        refuse_depth(st);   /* a container still being built: it would contain itself */
        return NULL;
    }
    Py_INCREF(obj);
    return obj;
}

/*
 * The unsigned int of n little-endian bytes. Up to 8 bytes (Ruby's object
 * hashes, most bignums of a log) from an unsigned long long; longer ones by
 * the public API of the Python version: PyLong_FromUnsignedNativeBytes
 * (3.13+), else int.from_bytes.
 */
static PyObject *
long_from_le_bytes(const unsigned char *p, Py_ssize_t n)
{
    if (n <= 8) {
        unsigned long long x = 0;
        for (Py_ssize_t i = 0; i < n; i++)
            x |= (unsigned long long)p[i] << (8 * i);
        return PyLong_FromUnsignedLongLong(x);
    }
#if PY_VERSION_HEX >= 0x030D0000
    return PyLong_FromUnsignedNativeBytes(p, (size_t)n, Py_ASNATIVEBYTES_LITTLE_ENDIAN
                                          | Py_ASNATIVEBYTES_UNSIGNED_BUFFER);
#else
    return PyObject_CallMethod((PyObject *)&PyLong_Type, "from_bytes", "y#s",
                               (const char *)p, n, "little");
#endif
}

static PyObject *
r_bignum(State *st)
{
    NEED(st, 1);
    unsigned char sign = st->data[st->pos++];
    long long words;
    if (r_long(st, &words) < 0)
        return NULL;
    if (words < 0 || words * 2 > st->n - st->pos)
        return fail(st, "bignum length %lld exceeds the %zd bytes left",
                    words * 2, st->n - st->pos);
    PyObject *v = long_from_le_bytes(st->data + st->pos, (Py_ssize_t)(words * 2));
    st->pos += (Py_ssize_t)(words * 2);
    if (v != NULL && sign == '-') {
        PyObject *neg = PyNumber_Negative(v);
        Py_DECREF(v);
        v = neg;
    }
    if (v != NULL && append_obj(st, v) < 0)
        Py_CLEAR(v);
    return v;
}

static PyObject *
r_float(State *st)
{
    const unsigned char *p;
    Py_ssize_t len;
    if (r_span(st, &p, &len) < 0)
        return NULL;
    /* plain decimal text, as Ruby writes finite floats: strtod gives float(text) */
    int plain = len > 0 && len < 64;
    char text[64];
    for (Py_ssize_t k = 0; plain && k < len; k++) {
        plain = strchr("0123456789.-+e", p[k]) != NULL && p[k] != 0;
        text[k] = (char)p[k];
    }
    if (plain) {
        char *end;
        text[len] = 0;
        double d = PyOS_string_to_double(text, &end, NULL);
        if (d == -1.0 && PyErr_Occurred())
            PyErr_Clear();
        else if (end == text + len) {
            PyObject *v = PyFloat_FromDouble(d);
            if (v != NULL && append_obj(st, v) < 0)
                Py_CLEAR(v);
            return v;
        }
    }
    PyObject *raw = PyBytes_FromStringAndSize((const char *)p, len);
    if (raw == NULL)
        return NULL;
    PyObject *v = PyObject_CallOneArg(st->dec->h[H_PARSE_FLOAT], raw);
    Py_DECREF(raw);
    if (v == NULL) {
        if (!PyErr_ExceptionMatches(PyExc_ValueError))
            return NULL;
        PyObject *value = take_exception();
        PyObject *msg = value ? PyObject_Str(value) : NULL;
        Py_XDECREF(value);
        if (msg == NULL)
            return NULL;
        fail(st, "%U", msg);
        Py_DECREF(msg);
        return NULL;
    }
    if (append_obj(st, v) < 0)
        Py_CLEAR(v);
    return v;
}

static PyObject *
r_user_marshal(State *st, int depth)
{
    PyObject *name = r_symbol(st), *value = NULL, *obj = NULL;
    if (name == NULL || check_depth(st, depth + 1) < 0)
        goto done;
    Py_ssize_t idx = PyList_GET_SIZE(st->objs);
    if (append_obj(st, st->dec->h[H_PENDING]) < 0)
        goto done;
    value = r_object(st, depth + 1);
    if (value == NULL)
        goto done;
    PyObject *make = PyDict_GetItemWithError(st->dec->user_marshal, name);
    PyObject *slots = make ? PyDict_GetItemWithError(st->dec->user_marshal_slots, make) : NULL;
    if (PyErr_Occurred())
        goto done;
    if (slots != NULL && PyBytes_GET_SIZE(slots) == sizeof(Py_ssize_t)
            && PyUnicode_Compare(name, st->dec->str_rational) != 0) {
        obj = fill_slots(make, slots, &value, 1);
        value = NULL;  /* fill_slots took it */
    } else {
        obj = PyObject_CallFunctionObjArgs(st->dec->h[H_USER_MARSHAL_VALUE], name, value,
                                           st->dec->user_marshal, NULL);
    }
    if (obj != NULL && set_obj(st, idx, obj) < 0)
        Py_CLEAR(obj);
done:
    Py_XDECREF(name);
    Py_XDECREF(value);
    return obj;
}

static PyObject *
r_module(State *st, unsigned char c)
{
    Decoder *dec = st->dec;
    const unsigned char *p;
    Py_ssize_t len;
    if (r_span(st, &p, &len) < 0)
        return NULL;
    PyObject *name = PyUnicode_DecodeLatin1((const char *)p, len, NULL);
    if (name == NULL)
        return NULL;
    PyObject *kind = c == 'c' ? dec->kind_class : c == 'm' ? dec->kind_module
        : dec->kind_old_module;
    PyObject *obj = PyObject_CallFunctionObjArgs(dec->h[H_RUBY_MODULE], name, kind, NULL);
    Py_DECREF(name);
    if (obj != NULL && append_obj(st, obj) < 0)
        Py_CLEAR(obj);
    return obj;
}

static PyObject *
r_struct(State *st, int depth)
{
    Decoder *dec = st->dec;
    long long size;
    PyObject *name = r_symbol(st), *obj = NULL, *members = NULL;
    if (name == NULL || r_count(st, 2, &size) < 0 || check_depth(st, depth + 1) < 0)
        goto done;
    PyObject *make = PyDict_GetItemWithError(dec->structs, name);
    if (make == NULL && PyErr_Occurred())
        goto done;
    Py_ssize_t idx = PyList_GET_SIZE(st->objs);
    if (make == NULL) {
        PyObject *made = PyObject_CallOneArg(dec->h[H_RUBY_STRUCT], name);
        if (made == NULL)
            goto done;
        members = PyObject_GetAttr(made, dec->str_members);
        if (members == NULL || append_obj(st, made) < 0) {
            Py_DECREF(made);
            goto done;
        }
        obj = made;
    } else {
        members = PyDict_New();
        if (members == NULL || append_obj(st, dec->h[H_PENDING]) < 0)
            goto done;
    }
    for (long long k = 0; k < size; k++) {
        PyObject *key = r_symbol(st);
        PyObject *value = key ? r_object(st, depth + 1) : NULL;
        int rc = value ? PyDict_SetItem(members, key, value) : -1;
        Py_XDECREF(key);
        Py_XDECREF(value);
        if (rc < 0) {
            Py_CLEAR(obj);
            goto done;
        }
    }
    if (make != NULL) {
        obj = PyObject_CallOneArg(make, members);
        if (obj != NULL && set_obj(st, idx, obj) < 0)
            Py_CLEAR(obj);
    }
done:
    Py_XDECREF(name);
    Py_XDECREF(members);
    return obj;
}

static PyObject *
r_data(State *st, int depth)
{
    PyObject *name = r_symbol(st), *obj = NULL;
    if (name == NULL || check_depth(st, depth + 1) < 0)
        goto done;
    obj = PyObject_CallOneArg(st->dec->h[H_RUBY_DATA], name);
    if (obj == NULL || append_obj(st, obj) < 0) {
        Py_CLEAR(obj);
        goto done;
    }
    PyObject *data = r_object(st, depth + 1);
    if (data == NULL || PyObject_SetAttr(obj, st->dec->str_data, data) < 0)
        Py_CLEAR(obj);
    Py_XDECREF(data);
done:
    Py_XDECREF(name);
    return obj;
}

static PyObject *
r_object_inner(State *st, int depth)
{
    NEED(st, 1);
    unsigned char c = st->data[st->pos++];
    long long v;
    switch (c) {
    case '0':
        Py_RETURN_NONE;
    case 'T':
        Py_RETURN_TRUE;
    case 'F':
        Py_RETURN_FALSE;
    case 'i':
        if (r_long(st, &v) < 0)
            return NULL;
        return PyLong_FromLongLong(v);
    case ';':
        return symbol_link(st);
    case '@':
        return r_link(st);
    case ':':
        return r_symreal_plain(st);
    case '[':
        return r_array(st, depth);
    case 'o':
        return r_object_o(st, depth);
    case 'I':
        return r_with_ivars(st, depth + 1);
    case '"': {
        PyObject *raw = r_bytes(st);
        if (raw != NULL && append_obj(st, raw) < 0)
            Py_CLEAR(raw);
        return raw;
    }
    case 'l':
        return r_bignum(st);
    case '{':
    case '}':
        return r_hash(st, depth, c == '}');
    case 'f':
        return r_float(st);
    case 'u':
        return r_userdef(st, depth + 1, 0);
    case 'U':
        return r_user_marshal(st, depth);
    case 'c':
    case 'm':
    case 'M':
        return r_module(st, c);
    case 'S':
        return r_struct(st, depth);
    case '/':
        return r_regexp(st, 0, depth);
    case 'e': {
        PyObject *module = r_symbol(st);
        if (module == NULL)
            return NULL;
        PyObject *obj = wrap_next(st, depth, st->dec->h[H_EXTEND], module);
        Py_DECREF(module);
        return obj;
    }
    case 'C': {
        PyObject *name = r_symbol(st);
        if (name == NULL)
            return NULL;
        PyObject *obj = wrap_next(st, depth, st->dec->h[H_USER_CLASS], name);
        Py_DECREF(name);
        return obj;
    }
    case 'd':
        return r_data(st, depth);
    default:
        st->pos--;
        return fail(st, "unknown Marshal type byte 0x%02x", c);
    }
}

static PyObject *
r_object(State *st, int depth)
{
    if (enter(st) < 0)
        return NULL;
    unsigned char type = st->pos < st->n ? st->data[st->pos] : 0;
    PyObject *obj = r_object_inner(st, depth);
    LEAVE(st);
    /* a link was checked by r_link, a Symbol needs no record */
    if (obj != NULL && st->limit >= 0 && type != '@' && type != ';' && type != ':'
            && finish(st, obj) < 0)
        Py_CLEAR(obj);
    return obj;
}

/* --------------------------------------------------------- Decoder type */

/* The expansion bound of a dump of n bytes (at most a quarter of the range: no overflow). */
static Py_ssize_t
expansion_limit(const Decoder *dec, Py_ssize_t n)
{
    const Py_ssize_t most = PY_SSIZE_T_MAX / 4;
    if (dec->exp_per_byte > 0 && n > (most - dec->exp_base) / dec->exp_per_byte)
        return most;
    Py_ssize_t limit = dec->exp_base + dec->exp_per_byte * n;
    return limit < 0 ? 0 : limit;
}

/* One dump; bounded: under the Decoder's expansion bound (a nested load is not). */
static PyObject *
decode(Decoder *dec, const unsigned char *data, Py_ssize_t n, int base_depth, int bounded)
{
    State st = {dec, data, n, 0, NULL, NULL, -1, NULL, {NULL, 0, 0, NULL}};
    if (bounded && dec->bounded) {
        st.limit = expansion_limit(dec, n);
        st.table = dec->table_busy ? &st.own : &dec->table;
        dec->table_busy = 1;
    }
    PyObject *value = NULL;
    if ((st.symbols = PyList_New(0)) == NULL || (st.objs = PyList_New(0)) == NULL)
        goto done;
    if (n < 2) {
        fail(&st, "data too short for a Marshal header");
        goto done;
    }
    if (data[0] != 4 || data[1] > 8) {
        fail(&st, "unsupported Marshal version %d.%d", data[0], data[1]);
        goto done;
    }
    st.pos = 2;
    /* the collector is left alone: the streaming entry points pace it (gc_pacing.py) */
    value = r_object(&st, base_depth);
    if (value != NULL && st.pos != n) {
        Py_CLEAR(value);
        fail(&st, "%zd bytes left after the Marshal data", n - st.pos);
    }
done:
    if (value == NULL && PyErr_Occurred()
            && !PyErr_ExceptionMatches(dec->h[H_DECODE_ERROR])
            && (PyErr_ExceptionMatches(PyExc_ValueError)
                || PyErr_ExceptionMatches(PyExc_TypeError)
                || PyErr_ExceptionMatches(PyExc_OverflowError)
                || PyErr_ExceptionMatches(PyExc_ZeroDivisionError)
                || PyErr_ExceptionMatches(PyExc_RecursionError))) {
        /* a helper refused the data: the same DecodeError as the pure decoder */
        PyObject *exc = take_exception();
        PyObject *msg = exc ? PyObject_Str(exc) : NULL;
        if (msg != NULL) {
            fail(&st, "invalid Marshal data: %U", msg);
            Py_DECREF(msg);
        }
        Py_XDECREF(exc);
    }
    if (st.table == &dec->table) {
        table_reset(st.table);
        dec->table_busy = 0;
    }
    table_release(&st.own);
    Py_XDECREF(st.symbols);
    Py_XDECREF(st.objs);
    return value;
}

static PyObject *
Decoder_loads(Decoder *self, PyObject *data)
{
    if (PyBytes_CheckExact(data))   /* a chunk as read: no buffer to take */
        return decode(self, (const unsigned char *)PyBytes_AS_STRING(data),
                      PyBytes_GET_SIZE(data), 0, 1);
    Py_buffer buf;
    if (PyObject_GetBuffer(data, &buf, PyBUF_SIMPLE) < 0)
        return NULL;
    PyObject *value = decode(self, buf.buf, buf.len, 0, 1);
    PyBuffer_Release(&buf);
    return value;
}

static PyObject *
Decoder_loads_nested(Decoder *self, PyObject *args)
{
    Py_buffer buf;
    int base_depth;
    if (!PyArg_ParseTuple(args, "y*i:loads_nested", &buf, &base_depth))
        return NULL;
    PyObject *value = decode(self, buf.buf, buf.len, base_depth, 0);
    PyBuffer_Release(&buf);
    return value;
}

static int
Decoder_traverse(Decoder *self, visitproc visit, void *arg)
{
    Py_VISIT(self->registry);
    Py_VISIT(self->positional);
    Py_VISIT(self->objects);
    Py_VISIT(self->user_defined);
    Py_VISIT(self->user_marshal);
    Py_VISIT(self->structs);
    Py_VISIT(self->symbol_cache);
    Py_VISIT(self->user_marshal_slots);
    for (int i = 0; i < H_COUNT; i++)
        Py_VISIT(self->h[i]);
    return 0;
}

static int
Decoder_clear(Decoder *self)
{
    table_release(&self->table);
    Py_CLEAR(self->registry);
    Py_CLEAR(self->positional);
    Py_CLEAR(self->objects);
    Py_CLEAR(self->user_defined);
    Py_CLEAR(self->user_marshal);
    Py_CLEAR(self->structs);
    Py_CLEAR(self->symbol_cache);
    Py_CLEAR(self->user_marshal_slots);
    Py_CLEAR(self->time_slots);
    Py_CLEAR(self->hash_default_slot);
    Py_CLEAR(self->str_hash);
    Py_CLEAR(self->str_rational);
    Py_CLEAR(self->empty_tuple);
    for (int k = 0; k < 5; k++)
        Py_CLEAR(self->time_ivars[k]);
    for (int i = 0; i < H_COUNT; i++)
        Py_CLEAR(self->h[i]);
    Py_CLEAR(self->str_E);
    Py_CLEAR(self->str_ivars);
    Py_CLEAR(self->str_members);
    Py_CLEAR(self->str_data);
    Py_CLEAR(self->str_default);
    Py_CLEAR(self->str_time);
    Py_CLEAR(self->str_range);
    Py_CLEAR(self->str_set);
    Py_CLEAR(self->kind_class);
    Py_CLEAR(self->kind_module);
    Py_CLEAR(self->kind_old_module);
    return 0;
}

static void
Decoder_dealloc(Decoder *self)
{
    PyObject_GC_UnTrack(self);
    Decoder_clear(self);
    Py_TYPE(self)->tp_free((PyObject *)self);
}

static PyObject *
dict_attr(PyObject *obj, const char *name)
{
    PyObject *v = PyObject_GetAttrString(obj, name);
    if (v != NULL && !PyDict_Check(v)) {
        PyErr_Format(PyExc_TypeError, "registry.%s must be a dict", name);
        Py_CLEAR(v);
    }
    return v;
}

/*
 * The members of a slots class's fields, from their member descriptors (a
 * slot of a base class is found too): PyMemberDef pointers in a bytes object.
 * They live as long as the class, which whoever holds them holds too. NULL
 * if any is not a writable object slot.
 */
static PyObject *
slot_members(PyObject *make, PyObject *names)
{
    if (!PyType_Check(make) || !PyTuple_Check(names))
        return NULL;
    Py_ssize_t k, count = PyTuple_GET_SIZE(names);
    PyObject *out = PyBytes_FromStringAndSize(NULL, count * (Py_ssize_t)sizeof(PyMemberDef *));
    if (out == NULL)
        return NULL;
    PyMemberDef **members = (PyMemberDef **)PyBytes_AS_STRING(out);
    for (k = 0; k < count; k++) {
        PyObject *descr = PyObject_GetAttr(make, PyTuple_GET_ITEM(names, k));
        if (descr == NULL)
            PyErr_Clear();
        PyMemberDef *def = descr != NULL && Py_IS_TYPE(descr, &PyMemberDescr_Type)
            ? ((PyMemberDescrObject *)descr)->d_member : NULL;
        Py_XDECREF(descr);
        if (def == NULL || def->type != Py_T_OBJECT_EX || (def->flags & Py_READONLY)) {
            Py_DECREF(out);
            return NULL;
        }
        members[k] = def;
    }
    return out;
}

/* The slot members of a factory named in slot_fields (by itself), or None. */
static PyObject *
members_or_none(PyObject *make, PyObject *slot_fields)
{
    PyObject *names = PyDict_GetItemWithError(slot_fields, make);
    PyObject *members = names ? slot_members(make, names) : NULL;
    if (members == NULL && !PyErr_Occurred())
        Py_RETURN_NONE;
    return members;
}

/* factory -> slot members for the U factories that have them. */
static PyObject *
user_marshal_slots(PyObject *user_marshal, PyObject *slot_fields)
{
    PyObject *out = PyDict_New(), *name, *make;
    Py_ssize_t i = 0;
    while (out != NULL && PyDict_Next(user_marshal, &i, &name, &make)) {
        PyObject *members = members_or_none(make, slot_fields);
        if (members == NULL || (members != Py_None && PyDict_SetItem(out, make, members) < 0))
            Py_CLEAR(out);
        Py_XDECREF(members);
    }
    return out;
}

/*
 * registry.positional as name -> (order, make, slot members or None, defaults):
 * the slots are the ivars' then those of the defaults (slot_defaults[make],
 * a tuple: the fields no ivar fills).
 */
static PyObject *
positional_specs(PyObject *registry, PyObject *slot_fields, PyObject *slot_defaults,
                 PyObject *empty)
{
    PyObject *positional = dict_attr(registry, "positional");
    PyObject *out = positional ? PyDict_New() : NULL;
    PyObject *name, *spec;
    Py_ssize_t i = 0;
    while (out != NULL && PyDict_Next(positional, &i, &name, &spec)) {
        if (!PyTuple_Check(spec) || PyTuple_GET_SIZE(spec) != 2
                || !PyTuple_Check(PyTuple_GET_ITEM(spec, 0))) {
            PyErr_SetString(PyExc_TypeError, "registry.positional values: (ivars, make)");
            Py_CLEAR(out);
            break;
        }
        PyObject *order = PyTuple_GET_ITEM(spec, 0), *make = PyTuple_GET_ITEM(spec, 1);
        PyObject *defaults = PyDict_GetItemWithError(slot_defaults, make);
        if (defaults == NULL && PyErr_Occurred()) {
            Py_CLEAR(out);
            break;
        }
        if (defaults == NULL || !PyTuple_Check(defaults))
            defaults = empty;
        PyObject *members = members_or_none(make, slot_fields);
        Py_ssize_t nslots = PyTuple_GET_SIZE(order) + PyTuple_GET_SIZE(defaults);
        if (members != NULL && members != Py_None
                && PyBytes_GET_SIZE(members) != nslots * (Py_ssize_t)sizeof(PyMemberDef *))
            Py_SETREF(members, Py_NewRef(Py_None));
        if (members == NULL) {
            Py_CLEAR(out);
            break;
        }
        PyObject *entry = PyTuple_Pack(4, order, make, members, defaults);
        Py_DECREF(members);
        if (entry == NULL || PyDict_SetItem(out, name, entry) < 0)
            Py_CLEAR(out);
        Py_XDECREF(entry);
    }
    Py_XDECREF(positional);
    return out;
}

static int
Decoder_init(Decoder *self, PyObject *args, PyObject *kwds)
{
    static char *kwlist[] = {"registry", "helpers", "max_depth", "slot_fields",
                             "slot_defaults", "expansion", NULL};
    PyObject *registry, *helpers, *slot_fields, *slot_defaults, *expansion = Py_None;
    int max_depth;
    if (!PyArg_ParseTupleAndKeywords(args, kwds, "OOiO!O!|O:Decoder", kwlist, &registry,
                                     &helpers, &max_depth, &PyDict_Type, &slot_fields,
                                     &PyDict_Type, &slot_defaults, &expansion))
        return -1;
    self->bounded = expansion != Py_None;
    self->exp_base = self->exp_per_byte = 0;
    if (self->bounded && !PyArg_ParseTuple(expansion, "nn:expansion (base, per_byte)",
                                          &self->exp_base, &self->exp_per_byte))
        return -1;
    if (self->exp_per_byte < 0 || self->exp_base > PY_SSIZE_T_MAX / 4
            || self->exp_base < -(PY_SSIZE_T_MAX / 4)) {
        PyErr_SetString(PyExc_ValueError, "expansion: per_byte >= 0, |base| < 2**61");
        return -1;
    }
    Decoder_clear(self);
    Py_INCREF(registry);
    self->registry = registry;
    self->max_depth = max_depth;
    self->max_frames = max_depth < (MAX_FRAMES - 100) / 2 ? 2 * max_depth + 100 : MAX_FRAMES;
    self->frames = 0;
    if (!(self->empty_tuple = PyTuple_New(0))
            || !(self->positional = positional_specs(registry, slot_fields, slot_defaults,
                                                     self->empty_tuple))
            || !(self->objects = dict_attr(registry, "objects"))
            || !(self->user_defined = dict_attr(registry, "user_defined"))
            || !(self->user_marshal = dict_attr(registry, "user_marshal"))
            || !(self->structs = dict_attr(registry, "structs")))
        return -1;
    for (int i = 0; i < H_COUNT; i++)
        if (!(self->h[i] = PyObject_GetAttrString(helpers, HELPER_NAMES[i])))
            return -1;
    /* the decoder builds these itself: they must be what it takes them for */
    if (!PyType_Check(self->h[H_RUBY_SET])
            || !PyType_IsSubtype((PyTypeObject *)self->h[H_RUBY_SET], &PyList_Type)
            || !PyType_Check(self->h[H_HASH_WITH_DEFAULT])
            || !PyType_IsSubtype((PyTypeObject *)self->h[H_HASH_WITH_DEFAULT], &PyDict_Type)
            || !PyType_Check(self->h[H_DISTINCT_KEY]) || !PyType_Check(self->h[H_RUBY_TIME])) {
        PyErr_SetString(PyExc_TypeError,
                        "helpers: RubySet, HashWithDefault, DistinctKey, RubyTime must be "
                        "the types of ruby_marshal.types");
        return -1;
    }
    self->symbol_cache_max = PyLong_AsSsize_t(self->h[H_SYMBOL_CACHE_MAX]);
    if (self->symbol_cache_max == -1 && PyErr_Occurred())
        return -1;
    static const char *const time_ivars[5] = {
        "nano_num", "nano_den", "submicro", "offset", "zone"};
    for (int k = 0; k < 5; k++)
        if (!(self->time_ivars[k] = PyUnicode_InternFromString(time_ivars[k])))
            return -1;
    if (!(self->user_marshal_slots = user_marshal_slots(self->user_marshal, slot_fields))
            || !(self->time_slots = members_or_none(self->h[H_RUBY_TIME], slot_fields))
            || !(self->hash_default_slot = members_or_none(self->h[H_HASH_WITH_DEFAULT],
                                                           slot_fields))
            || !(self->str_hash = PyUnicode_InternFromString("@hash"))
            || !(self->str_rational = PyUnicode_InternFromString("Rational")))
        return -1;
    if (!(self->symbol_cache = PyDict_New())
            || !(self->str_E = PyUnicode_InternFromString("E"))
            || !(self->str_ivars = PyUnicode_InternFromString("ivars"))
            || !(self->str_members = PyUnicode_InternFromString("members"))
            || !(self->str_data = PyUnicode_InternFromString("data"))
            || !(self->str_default = PyUnicode_InternFromString("default"))
            || !(self->str_time = PyUnicode_InternFromString("Time"))
            || !(self->str_range = PyUnicode_InternFromString("Range"))
            || !(self->str_set = PyUnicode_InternFromString("Set"))
            || !(self->kind_class = PyUnicode_InternFromString("class"))
            || !(self->kind_module = PyUnicode_InternFromString("module"))
            || !(self->kind_old_module = PyUnicode_InternFromString("old_module")))
        return -1;
    return 0;
}

static PyMethodDef Decoder_methods[] = {
    {"loads", (PyCFunction)Decoder_loads, METH_O,
     "loads(data): decode one Marshal dump (under the expansion bound, if given)."},
    {"loads_nested", (PyCFunction)Decoder_loads_nested, METH_VARARGS,
     "loads_nested(data, base_depth): a dump within a dump, at base_depth; its value is "
     "bounded with the value that holds it."},
    {NULL, NULL, 0, NULL},
};

static PyTypeObject DecoderType = {
    PyVarObject_HEAD_INIT(NULL, 0)
    .tp_name = "roby_log_bridge.ruby_marshal._cdecoder.Decoder",
    .tp_doc = "Decoder(registry, helpers, max_depth, slot_fields, slot_defaults, "
              "expansion=None): the compiled Marshal decoder (compiled.make_loads gives its "
              "arguments); expansion: (base, per_byte), the bound on a value's size with its "
              "links expanded, base + per_byte x the size of its dump (expansion.py).",
    .tp_basicsize = sizeof(Decoder),
    .tp_flags = Py_TPFLAGS_DEFAULT | Py_TPFLAGS_HAVE_GC,
    .tp_new = PyType_GenericNew,
    .tp_init = (initproc)Decoder_init,
    .tp_dealloc = (destructor)Decoder_dealloc,
    .tp_traverse = (traverseproc)Decoder_traverse,
    .tp_clear = (inquiry)Decoder_clear,
    .tp_methods = Decoder_methods,
};

/* ------------------------------------------------------ MessageBuilder type */

/*
 * The Messages of a decoded cycle chunk, as logfile.reader.messages_of builds
 * them (same checks, same errors, same time rule), in C: instances of its
 * Message class (a slots dataclass) with their slots filled, as its __init__
 * would fill them.
 */
typedef struct {
    PyObject_HEAD
    PyObject *message_type;
    PyObject *members;            /* name, sec, usec, args, raw_time: slot members */
    PyObject *decode_error;
    long long max_sec;
} MessageBuilder;

static int
MessageBuilder_init(MessageBuilder *self, PyObject *args, PyObject *kwds)
{
    static char *kwlist[] = {"message_type", "decode_error", "max_sec", NULL};
    PyObject *type, *error;
    long long max_sec;
    if (!PyArg_ParseTupleAndKeywords(args, kwds, "OOL:MessageBuilder", kwlist, &type, &error,
                                     &max_sec))
        return -1;
    PyObject *names = Py_BuildValue("(sssss)", "name", "sec", "usec", "args", "raw_time");
    PyObject *members = names ? slot_members(type, names) : NULL;
    Py_XDECREF(names);
    if (members == NULL) {
        if (!PyErr_Occurred())
            PyErr_SetString(PyExc_TypeError, "message_type: a slots dataclass of name, sec, "
                            "usec, args, raw_time");
        return -1;
    }
    Py_INCREF(type);
    Py_INCREF(error);
    Py_XSETREF(self->message_type, type);
    Py_XSETREF(self->decode_error, error);
    Py_XSETREF(self->members, members);
    self->max_sec = max_sec;
    return 0;
}

static PyObject *
builder_fail(MessageBuilder *self, PyObject *msg)
{
    if (msg != NULL) {
        PyObject *exc = PyObject_CallOneArg(self->decode_error, msg);
        if (exc != NULL)
            PyErr_SetObject((PyObject *)Py_TYPE(exc), exc);
        Py_XDECREF(exc);
        Py_DECREF(msg);
    }
    return NULL;
}

/* Whether an int is within [0, most]; -1 with an error set. */
static int
in_range(PyObject *v, long long most)
{
    int overflow;
    long long x = PyLong_AsLongLongAndOverflow(v, &overflow);
    if (x == -1 && PyErr_Occurred())
        return -1;
    return !overflow && x >= 0 && x <= most;
}

static PyObject *
MessageBuilder_call(MessageBuilder *self, PyObject *args, PyObject *kwds)
{
    PyObject *value, *last;
    if (!PyArg_ParseTuple(args, "OO!:build", &value, &PyList_Type, &last))
        return NULL;
    if (PyList_GET_SIZE(last) != 2) {
        PyErr_SetString(PyExc_TypeError, "last: a list [sec, usec]");
        return NULL;
    }
    if (!PyList_Check(value) || PyList_GET_SIZE(value) % 4)
        return builder_fail(self, PyUnicode_FromString(
            "chunk is not a flat array of name, sec, usec, args"));
    Py_ssize_t count = PyList_GET_SIZE(value) / 4;
    PyObject *messages = PyList_New(count);
    if (messages == NULL)
        return NULL;
    PyTypeObject *tp = (PyTypeObject *)self->message_type;
    PyMemberDef *const *at = (PyMemberDef *const *)PyBytes_AS_STRING(self->members);
    for (Py_ssize_t k = 0; k < count; k++) {
        /* the list may change under a slot's setter: read it again each time */
        if (PyList_GET_SIZE(value) < 4 * (k + 1)) {
            PyErr_SetString(PyExc_RuntimeError, "the chunk changed while read");
            goto error;
        }
        PyObject *quad[4];
        for (int j = 0; j < 4; j++)
            quad[j] = PyList_GET_ITEM(value, 4 * k + j);
        if (!PyUnicode_Check(quad[0]) || !PyLong_CheckExact(quad[1])
                || !PyLong_CheckExact(quad[2]) || !PyList_Check(quad[3])) {
            builder_fail(self, PyUnicode_FromFormat(
                "message %zd is not name, sec, usec, args", k));
            goto error;
        }
        int sec_ok = in_range(quad[1], self->max_sec);
        int usec_ok = sec_ok > 0 ? in_range(quad[2], 999999) : 0;
        if (sec_ok < 0 || usec_ok < 0)
            goto error;
        PyObject *slots[5] = {quad[0], NULL, NULL, quad[3], Py_None};
        PyObject *raw = NULL;
        if (usec_ok) {
            slots[1] = quad[1];
            slots[2] = quad[2];
            Py_INCREF(quad[1]);
            Py_INCREF(quad[2]);
            PyList_SetItem(last, 0, quad[1]);   /* steals; cannot fail: index 0 of 2 */
            PyList_SetItem(last, 1, quad[2]);
        } else {
            slots[1] = PyList_GET_ITEM(last, 0);
            slots[2] = PyList_GET_ITEM(last, 1);
            raw = slots[4] = PyTuple_Pack(2, quad[1], quad[2]);
            if (raw == NULL)
                goto error;
        }
        for (int j = 0; j < 5; j++)
            Py_INCREF(slots[j]);   /* kept across the setters, which may run code */
        PyObject *msg = tp->tp_alloc(tp, 0);
        int j = 0;
        while (msg != NULL && j < 5 && PyMember_SetOne((char *)msg, at[j], slots[j]) == 0)
            j++;
        for (int i = 0; i < 5; i++)
            Py_DECREF(slots[i]);
        Py_XDECREF(raw);
        if (msg == NULL || j < 5) {
            Py_XDECREF(msg);
            goto error;
        }
        PyList_SET_ITEM(messages, k, msg);
    }
    return messages;
error:
    Py_DECREF(messages);
    return NULL;
}

static int
MessageBuilder_traverse(MessageBuilder *self, visitproc visit, void *arg)
{
    Py_VISIT(self->message_type);
    Py_VISIT(self->decode_error);
    return 0;
}

static int
MessageBuilder_clear(MessageBuilder *self)
{
    Py_CLEAR(self->message_type);
    Py_CLEAR(self->decode_error);
    Py_CLEAR(self->members);
    return 0;
}

static void
MessageBuilder_dealloc(MessageBuilder *self)
{
    PyObject_GC_UnTrack(self);
    MessageBuilder_clear(self);
    Py_TYPE(self)->tp_free((PyObject *)self);
}

static PyTypeObject MessageBuilderType = {
    PyVarObject_HEAD_INIT(NULL, 0)
    .tp_name = "roby_log_bridge.ruby_marshal._cdecoder.MessageBuilder",
    .tp_doc = "MessageBuilder(message_type, decode_error, max_sec): build(value, last), "
              "the Messages of a decoded cycle chunk (logfile.reader.messages_of, compiled).",
    .tp_basicsize = sizeof(MessageBuilder),
    .tp_flags = Py_TPFLAGS_DEFAULT | Py_TPFLAGS_HAVE_GC,
    .tp_new = PyType_GenericNew,
    .tp_init = (initproc)MessageBuilder_init,
    .tp_call = (ternaryfunc)MessageBuilder_call,
    .tp_dealloc = (destructor)MessageBuilder_dealloc,
    .tp_traverse = (traverseproc)MessageBuilder_traverse,
    .tp_clear = (inquiry)MessageBuilder_clear,
};

static struct PyModuleDef module = {
    PyModuleDef_HEAD_INIT, "_cdecoder",
    "The compiled Ruby Marshal decoder, and the Messages of a cycle chunk (see compiled.py).",
    -1, NULL,
};

PyMODINIT_FUNC
PyInit__cdecoder(void)
{
    if (PyType_Ready(&DecoderType) < 0 || PyType_Ready(&MessageBuilderType) < 0)
        return NULL;
    PyObject *m = PyModule_Create(&module);
    if (m == NULL)
        return NULL;
    if (PyModule_AddObjectRef(m, "Decoder", (PyObject *)&DecoderType) < 0
            || PyModule_AddObjectRef(m, "MessageBuilder", (PyObject *)&MessageBuilderType) < 0) {
        Py_DECREF(m);
        return NULL;
    }
    return m;
}
