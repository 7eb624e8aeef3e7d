/* Typed access to a parsed data file, problems collected; see ves_datafile.h and
 * components/datafile.py (the same checks and texts). */
#include "ves_datafile.h"

#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

const char *ves_repr_double(double x, char *buf, size_t len)
{
    if (isnan(x)) {
        snprintf(buf, len, "nan");
        return buf;
    }
    if (isinf(x)) {
        snprintf(buf, len, x > 0 ? "inf" : "-inf");
        return buf;
    }
    for (int prec = 1; prec <= 17; ++prec) {
        snprintf(buf, len, "%.*g", prec, x);
        if (strtod(buf, NULL) == x) break;
    }
    /* Python's repr of a float always shows it is one */
    if (!strpbrk(buf, ".eninf") && strlen(buf) + 3 < len) strcat(buf, ".0");
    return buf;
}

static const char *repr(const VesToml *v, char *buf, size_t len)
{
    if (v && v->type == VES_TOML_FLOAT) return ves_repr_double(v->d, buf, len);
    if (v && v->type == VES_TOML_BOOLEAN) {
        snprintf(buf, len, "%s", v->b ? "True" : "False");   /* Python's repr, as the Python FMU says */
        return buf;
    }
    return ves_toml_repr(v, buf, len);
}

int ves_line(const VesToml *v) { return v ? v->line : 0; }

void ves_reader_problem(VesReader *rd, int line, const char *field, const char *fmt, ...)
{
    char text[1024];
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(text, sizeof text, fmt, ap);
    va_end(ap);
    char entry[1400];
    int k;
    if (line > 0) k = snprintf(entry, sizeof entry, "line %d: %s: %s", line, field, text);
    else k = snprintf(entry, sizeof entry, "%s: %s", field, text);
    if (k < 0) return;
    size_t n = strlen(entry);
    if (rd->len + n + 2 > rd->cap) {
        size_t cap = rd->cap ? 2 * rd->cap : 1024;
        while (rd->len + n + 2 > cap) cap *= 2;
        char *t = (char *)realloc(rd->text, cap);
        if (!t) return;
        rd->text = t;
        rd->cap = cap;
    }
    memcpy(rd->text + rd->len, entry, n);
    rd->len += n;
    rd->text[rd->len++] = '\n';
    rd->text[rd->len] = '\0';
    rd->count++;
}

int ves_reader_open(VesReader *rd, const char *path, const char *what, char *msg, size_t len)
{
    memset(rd, 0, sizeof *rd);
    rd->path = path;
    rd->what = what;
    char err[1024];
    rd->root = ves_toml_parse_file(path, err, sizeof err);
    if (!rd->root) {
        /* the parser's text carries its own line and column */
        char entry[1100];
        snprintf(entry, sizeof entry, "%s", err);
        size_t n = strlen(entry);
        rd->text = (char *)malloc(n + 2);
        if (rd->text) {
            memcpy(rd->text, entry, n);
            rd->text[n] = '\n';
            rd->text[n + 1] = '\0';
            rd->len = n + 1;
            rd->cap = n + 2;
        }
        rd->count = 1;
        ves_reader_finish(rd, msg, len);
        ves_reader_free(rd);
        return -1;
    }
    return 0;
}

void ves_reader_free(VesReader *rd)
{
    free(rd->text);
    ves_toml_free(rd->root);
    memset(rd, 0, sizeof *rd);
}

int ves_reader_problems(const VesReader *rd) { return rd->count; }

int ves_reader_finish(VesReader *rd, char *msg, size_t len)
{
    if (rd->count == 0) return 0;
    size_t k = (size_t)snprintf(msg, len, "%s: invalid %s (%d problem(s)):", rd->path, rd->what, rd->count);
    const char *p = rd->text ? rd->text : "";
    while (*p && k < len) {
        const char *e = strchr(p, '\n');
        size_t n = e ? (size_t)(e - p) : strlen(p);
        k += (size_t)snprintf(msg + k, len - k, "\n  %s: %.*s", rd->path, (int)n, p);
        p += n + (e ? 1 : 0);
    }
    return -1;
}

const VesToml *ves_reader_table(VesReader *rd, const VesToml *parent, const char *key, const char *field,
                                int required)
{
    const VesToml *v = (parent && parent->type == VES_TOML_TABLE) ? ves_toml_get(parent, key) : NULL;
    if (!v) {
        if (required) ves_reader_problem(rd, 0, field, "missing table");
        return NULL;
    }
    if (v->type != VES_TOML_TABLE) {
        ves_reader_problem(rd, v->line, field, "must be a table");
        return NULL;
    }
    return v;
}

/* The raw value, or NULL: absent (a problem when required). */
static const VesToml *raw(VesReader *rd, const VesToml *t, const char *key, const char *field, unsigned flags)
{
    const VesToml *v = (t && t->type == VES_TOML_TABLE) ? ves_toml_get(t, key) : NULL;
    if (!v && (flags & VES_REQUIRED)) ves_reader_problem(rd, ves_line(t), field, "missing");
    return v;
}

static int finite_number(const VesToml *v, double *x)
{
    if (v->type == VES_TOML_INTEGER) *x = (double)v->i;
    else if (v->type == VES_TOML_FLOAT) *x = v->d;
    else return 0;
    return isfinite(*x);
}

int ves_reader_number(VesReader *rd, const VesToml *t, const char *key, const char *field, unsigned flags,
                      double deflt, double *out)
{
    const VesToml *v = raw(rd, t, key, field, flags);
    char b[64];
    if (!v) {
        if (flags & VES_REQUIRED) return 0;
        *out = deflt;
        return 1;
    }
    double x;
    if (!finite_number(v, &x)) {
        ves_reader_problem(rd, v->line, field, "must be a finite number, got %s", repr(v, b, sizeof b));
        return 0;
    }
    if ((flags & VES_POSITIVE) && !(x > 0)) {
        ves_reader_problem(rd, v->line, field, "must be positive, got %s", repr(v, b, sizeof b));
        return 0;
    }
    if ((flags & VES_NONNEG) && x < 0) {
        ves_reader_problem(rd, v->line, field, "must not be negative, got %s", repr(v, b, sizeof b));
        return 0;
    }
    *out = x;
    return 1;
}

int ves_reader_integer(VesReader *rd, const VesToml *t, const char *key, const char *field, unsigned flags,
                       int has_minimum, long long minimum, long long deflt, long long *out)
{
    const VesToml *v = raw(rd, t, key, field, flags);
    char b[64];
    if (!v) {
        if (flags & VES_REQUIRED) return 0;
        *out = deflt;
        return 1;
    }
    if (v->type != VES_TOML_INTEGER) {
        ves_reader_problem(rd, v->line, field, "must be an integer, got %s", repr(v, b, sizeof b));
        return 0;
    }
    if (has_minimum && v->i < minimum) {
        ves_reader_problem(rd, v->line, field, "must be at least %lld, got %lld", minimum, v->i);
        return 0;
    }
    *out = v->i;
    return 1;
}

int ves_reader_boolean(VesReader *rd, const VesToml *t, const char *key, const char *field, unsigned flags,
                       int deflt, int *out)
{
    const VesToml *v = raw(rd, t, key, field, flags);
    char b[64];
    if (!v) {
        if (flags & VES_REQUIRED) return 0;
        *out = deflt;
        return 1;
    }
    if (v->type != VES_TOML_BOOLEAN) {
        ves_reader_problem(rd, v->line, field, "must be true or false, got %s", repr(v, b, sizeof b));
        return 0;
    }
    *out = v->b;
    return 1;
}

int ves_reader_string(VesReader *rd, const VesToml *t, const char *key, const char *field, unsigned flags,
                      const char *const *choices, const char *deflt, const char **out)
{
    const VesToml *v = raw(rd, t, key, field, flags);
    char b[256];
    if (!v) {
        if (flags & VES_REQUIRED) return 0;
        *out = deflt;
        return 1;
    }
    if (v->type != VES_TOML_STRING) {
        ves_reader_problem(rd, v->line, field, "must be a string, got %s", repr(v, b, sizeof b));
        return 0;
    }
    if (choices) {
        int ok = 0;
        char list[512] = "";
        for (const char *const *c = choices; *c; ++c) {
            if (strcmp(*c, v->s) == 0) ok = 1;
            if (strlen(list) + strlen(*c) + 3 < sizeof list) {
                if (c != choices) strcat(list, ", ");
                strcat(list, *c);
            }
        }
        if (!ok) {
            ves_reader_problem(rd, v->line, field, "must be one of %s, got %s", list, repr(v, b, sizeof b));
            return 0;
        }
    }
    *out = v->s;
    return 1;
}

static void shape_text(int rows, int cols, char *buf, size_t len)
{
    if (cols == 0) {
        if (rows < 0) snprintf(buf, len, "(n,)");
        else snprintf(buf, len, "(%d,)", rows);
    } else if (rows < 0) {
        snprintf(buf, len, "(n, %d)", cols);
    } else {
        snprintf(buf, len, "(%d, %d)", rows, cols);
    }
}

/* The shape numpy gives a nested list (ragged: -1), and whether it holds a boolean or a
 * non-number. */
static int shape_of(const VesToml *v, int *dims, int depth, int *ndim, int *bad_item, int *has_bool)
{
    if (v->type == VES_TOML_BOOLEAN) *has_bool = 1;
    if (v->type != VES_TOML_ARRAY) {
        if (v->type != VES_TOML_INTEGER && v->type != VES_TOML_FLOAT && v->type != VES_TOML_BOOLEAN) *bad_item = 1;
        if (*ndim < 0) *ndim = depth;
        else if (*ndim != depth) return 0;
        return 1;
    }
    if (depth >= 4) return 0;
    if (dims[depth] < 0) dims[depth] = v->n;
    else if (dims[depth] != v->n) return 0;
    if (v->n == 0) {
        if (*ndim < 0) *ndim = depth + 1;
        else if (*ndim != depth + 1) return 0;
    }
    for (int k = 0; k < v->n; ++k)
        if (!shape_of(v->items[k], dims, depth + 1, ndim, bad_item, has_bool)) return 0;
    return 1;
}

int ves_reader_array(VesReader *rd, const VesToml *t, const char *key, const char *field, unsigned flags,
                     int rows, int cols, int max_rows, double *out, int *n_rows)
{
    const VesToml *v = raw(rd, t, key, field, flags);
    if (!v) return (flags & VES_REQUIRED) ? 0 : 2;
    char want[32];
    shape_text(rows, cols, want, sizeof want);
    int dims[4] = {-1, -1, -1, -1}, ndim = -1, bad_item = 0, has_bool = 0;
    const int regular = shape_of(v, dims, 0, &ndim, &bad_item, &has_bool);
    if (!regular || bad_item) {
        ves_reader_problem(rd, v->line, field, "must be an array of numbers of shape %s", want);
        return 0;
    }
    const int want_ndim = cols ? 2 : 1;
    int size = 1;
    for (int d = 0; d < ndim; ++d) size *= dims[d] < 0 ? 0 : dims[d];
    int ok = v->type == VES_TOML_ARRAY && ndim == want_ndim && size > 0 && !has_bool;
    if (ok && rows >= 0 && dims[0] != rows) ok = 0;
    if (ok && rows < 0 && dims[0] > max_rows) ok = 0;
    if (ok && cols && dims[1] != cols) ok = 0;
    if (!ok) {
        char got[64];
        if (ndim <= 0) snprintf(got, sizeof got, "()");
        else if (ndim == 1) snprintf(got, sizeof got, "(%d,)", dims[0] < 0 ? 0 : dims[0]);
        else if (ndim == 2) snprintf(got, sizeof got, "(%d, %d)", dims[0], dims[1] < 0 ? 0 : dims[1]);
        else snprintf(got, sizeof got, "(%d, %d, %d)", dims[0], dims[1], dims[2] < 0 ? 0 : dims[2]);
        if (rows < 0 && ndim == want_ndim && dims[0] > max_rows && size > 0 && !has_bool)
            ves_reader_problem(rd, v->line, field, "must have at most %d rows, got %d", max_rows, dims[0]);
        else
            ves_reader_problem(rd, v->line, field, "must be an array of numbers of shape %s, got shape %s",
                               want, got);
        return 0;
    }
    const int n = dims[0];
    const int m = cols ? cols : 1;
    int finite = 1, pos = 1, nonneg = 1;
    for (int i = 0; i < n; ++i) {
        for (int j = 0; j < m; ++j) {
            const VesToml *e = cols ? v->items[i]->items[j] : v->items[i];
            double x = e->type == VES_TOML_INTEGER ? (double)e->i : e->d;
            if (!isfinite(x)) finite = 0;
            if (!(x > 0)) pos = 0;
            if (x < 0) nonneg = 0;
            out[i * m + j] = x;
        }
    }
    if (!finite) {
        ves_reader_problem(rd, v->line, field, "must contain finite numbers only");
        return 0;
    }
    if ((flags & VES_POSITIVE) && !pos) {
        ves_reader_problem(rd, v->line, field, "must be positive");
        return 0;
    }
    if ((flags & VES_NONNEG) && !nonneg) {
        ves_reader_problem(rd, v->line, field, "must not be negative");
        return 0;
    }
    if (n_rows) *n_rows = n;
    return 1;
}

static int cmp_str(const void *a, const void *b) { return strcmp(*(const char *const *)a, *(const char *const *)b); }

void ves_reader_unknown_keys(VesReader *rd, const VesToml *table, const char *const *allowed, const char *where)
{
    if (!table || table->type != VES_TOML_TABLE) return;
    int n = 0;
    while (allowed[n]) ++n;
    const char *sorted[64];
    if (n > 64) n = 64;
    for (int i = 0; i < n; ++i) sorted[i] = allowed[i];
    qsort(sorted, (size_t)n, sizeof sorted[0], cmp_str);
    char list[1024] = "";
    for (int i = 0; i < n; ++i) {
        if (strlen(list) + strlen(sorted[i]) + 3 >= sizeof list) break;
        if (i) strcat(list, ", ");
        strcat(list, sorted[i]);
    }
    for (int k = 0; k < table->n; ++k) {
        int ok = 0;
        for (int i = 0; i < n; ++i)
            if (strcmp(table->keys[k], sorted[i]) == 0) ok = 1;
        if (!ok) {
            char field[300];
            if (where && where[0]) snprintf(field, sizeof field, "%s.%s", where, table->keys[k]);
            else snprintf(field, sizeof field, "%s", table->keys[k]);
            ves_reader_problem(rd, table->items[k]->line, field, "unknown field; expected one of %s", list);
        }
    }
}
