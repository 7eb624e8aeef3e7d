/* Typed access to a parsed VES data file that collects problems instead of stopping at the
 * first: the C twin of components/datafile.py's Reader, with the same checks and the same
 * texts, plus the line of each field.  A loader pulls its values out, then
 * ves_reader_finish writes one message naming the file and every bad field, as the Python
 * FMUs' DataFileError does:
 *
 *   <path>: invalid robot file (2 problem(s)):
 *     <path>: line 57: links[2].mass_kg: must not be negative, got -1
 *     <path>: line 60: links[2].com_m: must be an array of numbers of shape (3,), got shape (2,)
 */
#ifndef VES_DATAFILE_H
#define VES_DATAFILE_H

#include <stddef.h>

#include "ves_toml.h"

enum { VES_REQUIRED = 1u << 0, VES_POSITIVE = 1u << 1, VES_NONNEG = 1u << 2 };

typedef struct {
    const char *path;
    const char *what;          /* "robot file", "sensor data file", ... */
    char *text;                /* the problems, one per line */
    size_t len, cap;
    int count;
    VesToml *root;             /* the parsed file (owned) */
} VesReader;

/* Read and parse the file; 0 on success.  On failure (file not found, not TOML ...) the
 * DataFileError text is in msg, the reader is freed and -1 returned: the loader returns. */
int ves_reader_open(VesReader *rd, const char *path, const char *what, char *msg, size_t len);
void ves_reader_free(VesReader *rd);

/* Record a problem of a field (line 0: none known). */
void ves_reader_problem(VesReader *rd, int line, const char *field, const char *fmt, ...)
#if defined(__GNUC__)
    __attribute__((format(printf, 4, 5)))
#endif
    ;

/* The line of a table for problems of its missing fields (0 for NULL). */
int ves_line(const VesToml *v);

/* The sub-table parent[key]; NULL (a problem if required) when missing or not a table. */
const VesToml *ves_reader_table(VesReader *rd, const VesToml *parent, const char *key, const char *field,
                                int required);

/* Each getter returns 1 with the value in *out (the file's, or the default when the key is
 * absent and not required), or 0 when there is none: missing and required, or malformed
 * (both recorded as problems). */
int ves_reader_number(VesReader *rd, const VesToml *t, const char *key, const char *field, unsigned flags,
                      double deflt, double *out);
int ves_reader_integer(VesReader *rd, const VesToml *t, const char *key, const char *field, unsigned flags,
                       int has_minimum, long long minimum, long long deflt, long long *out);
int ves_reader_boolean(VesReader *rd, const VesToml *t, const char *key, const char *field, unsigned flags,
                       int deflt, int *out);
/* *out points into the parsed file (valid until ves_reader_free) or at deflt. */
int ves_reader_string(VesReader *rd, const VesToml *t, const char *key, const char *field, unsigned flags,
                      const char *const *choices, const char *deflt, const char **out);
/* An array of finite numbers of shape (rows,) (cols == 0) or (rows, cols); rows == -1
 * means any length >= 1 (then at most max_rows).  Row-major into out; *n_rows receives the
 * length.  With a default (not required and absent) nothing is written and 2 returned. */
int ves_reader_array(VesReader *rd, const VesToml *t, const char *key, const char *field, unsigned flags,
                     int rows, int cols, int max_rows, double *out, int *n_rows);
/* Every key of table not in allowed (NULL-terminated) is a problem "unknown field". */
void ves_reader_unknown_keys(VesReader *rd, const VesToml *table, const char *const *allowed, const char *where);

/* The number of problems recorded. */
int ves_reader_problems(const VesReader *rd);
/* 0 when there is no problem; otherwise the DataFileError text into msg and -1. */
int ves_reader_finish(VesReader *rd, char *msg, size_t len);

/* The text of a number as Python's repr prints it (17 significant digits at most, the
 * shortest that reads back). */
const char *ves_repr_double(double x, char *buf, size_t len);

#endif
