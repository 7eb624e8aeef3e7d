/* The compiled tick loop (master/tickloop.py builds and loads it; docs/ARCHITECTURE.md).
 *
 * It executes the schedule the execution built once before the run: per phase of the
 * period, a list of operations encoded as 64-bit words (the layout is written and read in
 * one place each: master/tickloop.py's Program and the OP_* cases below). It works on the
 * very ctypes buffers the Python loop uses, so Python and C can take turns at any
 * operation boundary: whatever C does not do (an isolated instance, a string, an
 * operation it does not know, every failure and every rare event) it hands back to Python
 * with an event code and the point to resume at, and Python does it with the code of
 * the Python loop. Both loops therefore give the same bits.
 *
 * It is called through ctypes with the GIL released: FMUs of Python tools (pythonfmu)
 * take the GIL themselves in every FMI call (PyGILState_Ensure), native ones need none,
 * and the watchdog's thread keeps running while a call is stuck.
 */
#define _POSIX_C_SOURCE 200809L
#include <errno.h>
#include <math.h>
#include <signal.h>
#include <stdbool.h>
#include <stddef.h>
#include <stdint.h>
#include <string.h>
#include <time.h>

#define TL_VERSION 1

/* operations (the first word of each; the second is the slot, the third the index of the
 * Python operation that does the same) */
enum { OP_END = 0, OP_MID = 1, OP_PUBLISH = 2, OP_RECORD = 3, OP_STOP = 4, OP_INPUTS = 5,
       OP_STEP = 6, OP_READ = 7, OP_PY = 8 };

/* why tl_run returned */
enum { EV_DONE = 0, EV_CHUNK = 1, EV_PY = 2, EV_INTERRUPT = 3, EV_STEP = 4, EV_IO = 5,
       EV_NONFINITE = 6, EV_NONFINITE_LATER = 7, EV_PUBLISH = 8, EV_STOP = 9, EV_FLUSH = 10,
       EV_RESTORE = 11 };

/* the FMI call the loop is in (the watchdog reads it) */
enum { CALL_NONE = 0, CALL_SET = 1, CALL_STEP = 2, CALL_GET = 3 };

/* element types of buffers */
enum { T_F64 = 0, T_F32 = 1, T_I8 = 2, T_U8 = 3, T_I16 = 4, T_U16 = 5, T_I32 = 6, T_U32 = 7,
       T_I64 = 8, T_U64 = 9, T_BOOL = 10 };

/* comparison operators of stop conditions */
enum { CMP_EQ = 0, CMP_NE = 1, CMP_LT = 2, CMP_LE = 3, CMP_GT = 4, CMP_GE = 5 };

typedef int (*fmi2_step_t)(void *, double, double, int);
typedef int (*fmi2_io_t)(void *, const unsigned int *, size_t, void *);
typedef int (*fmi3_step_t)(void *, double, double, bool, bool *, bool *, bool *, double *);
typedef int (*fmi3_io_t)(void *, const unsigned int *, size_t, void *, size_t);

typedef struct {
    void *component;
    void *do_step;
    int64_t fmi3;
    int64_t decimation;
    int64_t terminated;        /* set by Python: a step of it goes back to Python */
    int64_t nonfinite_pending; /* set by Python: its publication goes back to Python */
    int64_t check_on_publish;  /* a non-finite output stops the run when published */
    int64_t steps;
    double seconds;            /* inside its FMI calls (set, step, get) */
    double time;               /* after its last successful step */
    int64_t status;            /* of the last step that went back to Python */
    bool event, terminate, early;
    double last_successful;
} tl_slot;

typedef struct {
    const int64_t *code;
    const int64_t *phase_offset;  /* per phase of the period: where its operations start */
    int64_t period;
    const double *literals;       /* the stop conditions' numbers */
    tl_slot *slots;
    double grid_a, grid_b, grid_q;    /* t_k = (a + k b) / q, all whole numbers below 2^53 */
    int64_t k;                    /* the tick being run, or the next */
    int64_t n_ticks;              /* the run ends when k reaches it (Python may lower it) */
    int64_t stop_at;              /* return EV_CHUNK before starting this tick */
    int64_t resume;               /* offset in code to resume tick k at, or -1: its start */
    int64_t restore_every;
    int64_t *heartbeat;
    /* the recorder's block */
    double *block;
    int64_t block_rows, width, rows, last_tick;
    double flush_interval, last_flush;
    /* real-time pacing: simulated time no further ahead than factor x wall time */
    double rt_factor, rt_origin, rt_largest_lag;
    int64_t rt_late;
    /* signals */
    int64_t handle_signals;
    int64_t signal_pending;       /* SIGINT or SIGTERM seen (or set by Python) */
    /* what went back to Python */
    int64_t event, ev_slot, ev_arg, ev_status;
    /* the call in progress, for the watchdog */
    int64_t active, call_slot, call_function;
} tl_state;

int tl_version(void) { return TL_VERSION; }
size_t tl_state_size(void) { return sizeof(tl_state); }
size_t tl_slot_size(void) { return sizeof(tl_slot); }

static double now_s(void) {
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

/* -- signals: the run's Python handlers stay; a handler of ours in front of them notes
 * the signal for the loop and calls them (they set the run's flag) --------------------- */
static volatile sig_atomic_t g_pending = 0;
static struct sigaction g_previous[2];
static const int g_signals[2] = {SIGINT, SIGTERM};
static int g_installed = 0;

static void chain(int signum, siginfo_t *info, void *context) {
    int i = signum == SIGINT ? 0 : 1;
    g_pending = signum;
    struct sigaction *p = &g_previous[i];
    if (p->sa_flags & SA_SIGINFO) {
        if (p->sa_sigaction != NULL) p->sa_sigaction(signum, info, context);
    } else if (p->sa_handler != SIG_DFL && p->sa_handler != SIG_IGN && p->sa_handler != NULL) {
        p->sa_handler(signum);
    }
}

static void install(void) {
    for (int i = 0; i < 2; i++) {
        struct sigaction ours;
        sigaction(g_signals[i], NULL, &g_previous[i]);
        memset(&ours, 0, sizeof ours);
        ours.sa_sigaction = chain;
        ours.sa_mask = g_previous[i].sa_mask;
        ours.sa_flags = (g_previous[i].sa_flags & ~SA_RESETHAND) | SA_SIGINFO;
        sigaction(g_signals[i], &ours, NULL);
    }
    g_installed = 1;
}

static void uninstall(void) {
    if (!g_installed) return;
    for (int i = 0; i < 2; i++) {
        struct sigaction now;
        sigaction(g_signals[i], NULL, &now);
        /* put the run's handler back only where ours still stands: one an FMU installed
         * meanwhile is for Python's restore() to see and replace */
        if ((now.sa_flags & SA_SIGINFO) && now.sa_sigaction == chain)
            sigaction(g_signals[i], &g_previous[i], NULL);
    }
    g_installed = 0;
}

/* whether an FMU replaced our handler (then Python's restore() must run) */
static int changed(void) {
    for (int i = 0; i < 2; i++) {
        struct sigaction now;
        if (sigaction(g_signals[i], NULL, &now) != 0) continue;
        if (!((now.sa_flags & SA_SIGINFO) && now.sa_sigaction == chain)) return 1;
    }
    return 0;
}

/* -- values -------------------------------------------------------------------------------- */
static double as_double(const void *p, int64_t type) {
    switch (type) {
    case T_F64: return *(const double *)p;
    case T_F32: return (double)*(const float *)p;
    case T_I8: return (double)*(const int8_t *)p;
    case T_U8: return (double)*(const uint8_t *)p;
    case T_I16: return (double)*(const int16_t *)p;
    case T_U16: return (double)*(const uint16_t *)p;
    case T_I32: return (double)*(const int32_t *)p;
    case T_U32: return (double)*(const uint32_t *)p;
    case T_I64: return (double)*(const int64_t *)p;
    case T_U64: return (double)*(const uint64_t *)p;
    case T_BOOL: return *(const bool *)p ? 1.0 : 0.0;
    }
    return NAN;
}

static int compare(double a, int64_t op, double b) {
    switch (op) {
    case CMP_EQ: return a == b;
    case CMP_NE: return a != b;
    case CMP_LT: return a < b;
    case CMP_LE: return a <= b;
    case CMP_GT: return a > b;
    case CMP_GE: return a >= b;
    }
    return 0;
}

static inline double grid_time(const tl_state *st, int64_t k) {
    return (st->grid_a + (double)k * st->grid_b) / st->grid_q;
}

/* Pacing: wait until tick k is due (origin + (t_k - t_0) / factor); a tick reached after
 * that is late. The wait goes in slices, each bumping the heartbeat (a wait is no FMU call
 * the watchdog should bound); a signal ends it (the tick's interrupt check follows). */
#define PACE_SLICE_S 0.05
static void pace(tl_state *st, int64_t k) {
    double due = st->rt_origin + ((double)k * st->grid_b / st->grid_q) / st->rt_factor;
    double now = now_s();
    if (now > due) {
        double lag = now - due;
        if (lag > st->rt_largest_lag) st->rt_largest_lag = lag;
        st->rt_late++;
        return;
    }
    while (now < due && !g_pending && !st->signal_pending) {
        double until = due - now > PACE_SLICE_S ? now + PACE_SLICE_S : due;
        struct timespec ts;
        ts.tv_sec = (time_t)until;
        ts.tv_nsec = (long)((until - (double)ts.tv_sec) * 1e9);
        if (ts.tv_nsec >= 1000000000L) { ts.tv_sec += 1; ts.tv_nsec -= 1000000000L; }
        clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &ts, NULL);   /* EINTR: look again */
        *st->heartbeat = ~*st->heartbeat;
        now = now_s();
    }
    *st->heartbeat = k;
}

/* One fmi2/fmi3 Get* or Set* call of a port: ``c`` holds the function, the value
 * references, their count, the values and their count (FMI 3.0 arrays). */
static inline int io_call(tl_state *st, const tl_slot *sl, int64_t s, int64_t call, const int64_t *c) {
    st->call_slot = s;
    st->call_function = call;
    int status = sl->fmi3
        ? ((fmi3_io_t)(intptr_t)c[0])(sl->component, (const unsigned int *)(intptr_t)c[1], (size_t)c[2],
                                     (void *)(intptr_t)c[3], (size_t)c[4])
        : ((fmi2_io_t)(intptr_t)c[0])(sl->component, (const unsigned int *)(intptr_t)c[1], (size_t)c[2],
                                     (void *)(intptr_t)c[3]);
    st->call_function = CALL_NONE;
    return status;
}

#define BACK(ev, slot, arg, at) do { st->event = (ev); st->ev_slot = (slot); st->ev_arg = (arg); \
    st->resume = (at); goto out; } while (0)

/* Run ticks from st->k until n_ticks, stop_at or an event for Python. */
int tl_run(tl_state *st) {
    const int64_t *code = st->code;
    tl_slot *slots = st->slots;
    /* Each instance's time inside its FMI calls (set, step, get). Consecutive timed
     * operations share their boundary's clock reading (a reading costs 20-50 ns, a
     * large part of a native tick); ``mark`` is it, or negative after anything else. */
    double mark = -1.0;
#define T_START() (mark >= 0.0 ? mark : now_s())
#define T_END(sl, t0) do { mark = now_s(); (sl)->seconds += mark - (t0); } while (0)
    if (st->handle_signals) {
        g_pending = 0;
        install();
    }
    st->active = 1;
    st->event = EV_DONE;
    while (st->k < st->n_ticks) {
        int64_t k = st->k;
        int64_t pc = st->resume;
        if (pc < 0) {
            if (k >= st->stop_at) { st->event = EV_CHUNK; st->resume = -1; goto out; }
            *st->heartbeat = k;
            if (st->rt_factor > 0) pace(st, k);
            if (st->handle_signals && k % st->restore_every == 0 && changed()) {
                st->event = EV_RESTORE;
                st->resume = st->phase_offset[k % st->period];
                goto out;
            }
            pc = st->phase_offset[k % st->period];
        }
        st->resume = -1;
        mark = -1.0;
        for (;;) {
            const int64_t *op = code + pc;
            int64_t s = op[1];
            int64_t len;
            switch (op[0]) {
            case OP_END:
                goto next_tick;
            case OP_MID:
                mark = -1.0;
                if (g_pending && !st->signal_pending) st->signal_pending = g_pending;
                if (st->signal_pending) BACK(EV_INTERRUPT, -1, st->signal_pending, pc + 3);
                len = 3;
                break;
            case OP_PUBLISH: {
                tl_slot *sl = &slots[s];
                mark = -1.0;
                int64_t n = op[3];
                if (sl->nonfinite_pending) BACK(EV_PUBLISH, s, op[2], pc + 4 + 3 * n);
                for (int64_t i = 0; i < n; i++) {
                    const int64_t *c = op + 4 + 3 * i;
                    memcpy((void *)(intptr_t)c[0], (const void *)(intptr_t)c[1], (size_t)c[2]);
                }
                len = 4 + 3 * n;
                break;
            }
            case OP_RECORD: {
                int64_t n = op[3];
                mark = -1.0;
                double *row = st->block + st->rows * st->width;
                row[0] = grid_time(st, k);
                for (int64_t i = 0; i < n; i++)
                    row[1 + i] = as_double((const void *)(intptr_t)op[4 + 2 * i], op[5 + 2 * i]);
                st->rows++;
                st->last_tick = k;
                len = 4 + 2 * n;
                if (st->rows == st->block_rows || now_s() - st->last_flush >= st->flush_interval)
                    BACK(EV_FLUSH, -1, 0, pc + len);
                break;
            }
            case OP_STOP: {
                int64_t n = op[3];
                mark = -1.0;
                for (int64_t i = 0; i < n; i++) {
                    const int64_t *c = op + 4 + 4 * i;  /* address, type, comparison, literal */
                    double v = as_double((const void *)(intptr_t)c[0], c[1]);
                    double lit = st->literals[c[3]];
                    int holds;
                    if (c[2] >= 100)   /* a Boolean literal: compare truth values, as Python's bool() */
                        holds = compare(v != 0.0 ? 1.0 : 0.0, c[2] % 100, lit);
                    else
                        holds = compare(v, c[2], lit);
                    if (holds) BACK(EV_STOP, s, op[2], pc + 4 + 4 * n);
                }
                len = 4 + 4 * n;
                break;
            }
            case OP_INPUTS: {
                tl_slot *sl = &slots[s];
                int64_t nports = op[3];
                const int64_t *c = op + 4;
                double t0 = T_START();
                for (int64_t p = 0; p < nports; p++) {
                    int64_t ncopy = c[0];
                    for (int64_t i = 0; i < ncopy; i++)
                        memmove((void *)(intptr_t)c[1 + 3 * i], (const void *)(intptr_t)c[2 + 3 * i],
                                (size_t)c[3 + 3 * i]);
                    c += 1 + 3 * ncopy;
                    int64_t nconv = c[0];   /* Float32 <-> Float64, element by element */
                    for (int64_t i = 0; i < nconv; i++) {
                        const int64_t *v = c + 1 + 5 * i;  /* dst, dst type, src, src type, count */
                        for (int64_t j = 0; j < v[4]; j++) {
                            double x = v[3] == T_F32 ? (double)((const float *)(intptr_t)v[2])[j]
                                                     : ((const double *)(intptr_t)v[2])[j];
                            if (v[1] == T_F32) ((float *)(intptr_t)v[0])[j] = (float)x;
                            else ((double *)(intptr_t)v[0])[j] = x;
                        }
                    }
                    c += 1 + 5 * nconv;
                    int status = io_call(st, sl, s, CALL_SET, c);   /* c: fn, vrs, nvr, values, n, port id */
                    if (status > 1) {
                        T_END(sl, t0);
                        st->ev_status = status;
                        BACK(EV_IO, s, c[5], -1);
                    }
                    c += 6;
                }
                T_END(sl, t0);
                len = c - op;
                break;
            }
            case OP_STEP: {
                tl_slot *sl = &slots[s];
                if (sl->terminated) BACK(EV_PY, s, op[2], pc + 3);
                double t = grid_time(st, k);
                double h = grid_time(st, k + sl->decimation) - t;
                double t0 = T_START();
                st->call_slot = s;
                st->call_function = CALL_STEP;
                int status;
                int back;
                if (sl->fmi3) {
                    sl->event = sl->terminate = sl->early = false;
                    sl->last_successful = 0.0;
                    status = ((fmi3_step_t)(intptr_t)sl->do_step)(sl->component, t, h, true, &sl->event,
                                                                 &sl->terminate, &sl->early,
                                                                 &sl->last_successful);
                    back = status > 1 || sl->terminate || sl->early;
                } else {
                    status = ((fmi2_step_t)(intptr_t)sl->do_step)(sl->component, t, h, 1);
                    back = status > 1;
                }
                st->call_function = CALL_NONE;
                T_END(sl, t0);
                sl->steps++;
                if (back) {
                    sl->status = status;
                    BACK(EV_STEP, s, op[2], pc + 3);
                }
                sl->time = t + h;
                len = 3;
                break;
            }
            case OP_READ: {
                tl_slot *sl = &slots[s];
                int64_t nports = op[3];
                const int64_t *c = op + 4;   /* per port: fn, vrs, nvr, values, n values, port id, real */
                double t0 = T_START();
                for (int64_t p = 0; p < nports; p++, c += 7) {
                    int status = io_call(st, sl, s, CALL_GET, c);
                    if (status > 1) {
                        T_END(sl, t0);
                        st->ev_status = status;
                        BACK(EV_IO, s, c[5], -1);
                    }
                }
                T_END(sl, t0);
                len = 4 + 7 * nports;
                if (!sl->nonfinite_pending) {
                    c = op + 4;
                    for (int64_t p = 0; p < nports; p++, c += 7) {
                        if (!c[6]) continue;
                        int64_t n = c[4];
                        int bad = 0;
                        if (c[6] == 1) {
                            const double *v = (const double *)(intptr_t)c[3];
                            for (int64_t i = 0; i < n; i++) bad |= !isfinite(v[i]);
                        } else {
                            const float *v = (const float *)(intptr_t)c[3];
                            for (int64_t i = 0; i < n; i++) bad |= !isfinite(v[i]);
                        }
                        if (bad)
                            BACK(sl->check_on_publish ? EV_NONFINITE_LATER : EV_NONFINITE, s, c[5], pc + len);
                    }
                }
                break;
            }
            case OP_PY:
            default:
                BACK(EV_PY, s, op[2], pc + 3);
            }
            pc += len;
        }
    next_tick:
        st->k = k + 1;
        st->resume = -1;
    }
    st->event = EV_DONE;
out:
#undef T_START
#undef T_END
    st->active = 0;
    st->call_function = CALL_NONE;
    if (st->handle_signals) {
        if (g_pending && !st->signal_pending) st->signal_pending = g_pending;
        uninstall();
    }
    return (int)st->event;
}
