/* FMI 2.0 co-simulation interface of the native actuators FMU (ves_actuators_c).
 *
 * A C twin of the pythonfmu "actuators" FMU (components/actuators/fmu.py): the same
 * variables (names, value references, units, start values, from the generated header
 * ves_actuators_generated.h, which ves_cosim/builders/native.py writes from Actuators.VARIABLES),
 * the same rest-state initialization from the leg commands present at initialization,
 * and per FMU step a whole number of 2900 Hz servo ticks, each followed by forward
 * kinematics of pose, velocity and acceleration.
 *
 * Everything lives in the instance (no global mutable state), so any number of instances
 * may run at once, in one thread each.  Values are stored by value reference in one array
 * (reals, integers and Booleans as doubles, as the Python adapter does), strings apart.
 *
 * Lifecycle (FMI 2.0 section 4.2.4): instantiated -> initialization mode -> step mode ->
 * terminated; any fmi2Error moves the instance to the error state, where only getting
 * values, fmi2Reset and fmi2FreeInstance are allowed.  Messages go through the logger
 * callback: errors and warnings always, debug messages when logging is on for their
 * category.
 */
#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "fmi2Functions.h"
#define VES_GENERATED_TABLES
#include "ves_actuators_generated.h"
#include "ves_kinematics.h"
#include "ves_servo.h"

typedef enum {
    ST_INSTANTIATED = 1 << 0,
    ST_INIT = 1 << 1,
    ST_STEP = 1 << 2,
    ST_TERMINATED = 1 << 3,
    ST_ERROR = 1 << 4,
    ST_FATAL = 1 << 5
} InstanceState;

#define ST_ANY (ST_INSTANTIATED | ST_INIT | ST_STEP | ST_TERMINATED | ST_ERROR)
#define ST_GET (ST_INIT | ST_STEP | ST_TERMINATED | ST_ERROR)

/* log categories of the model description (ves_cosim/builders/model_description.py LOG_CATEGORIES) */
enum { CAT_WARNING, CAT_DISCARD, CAT_ERROR, CAT_FATAL, CAT_ALL, N_CATEGORIES };
static const char *const CATEGORY_NAMES[N_CATEGORIES] = {
    "logStatusWarning", "logStatusDiscard", "logStatusError", "logStatusFatal", "logAll"};

typedef struct {
    fmi2CallbackLogger logger;
    fmi2ComponentEnvironment env;
    char *name;
    int logging_on;
    int category_on[N_CATEGORIES];
    InstanceState state;
    double x[VES_N_VARS];      /* reals, integers, Booleans by value reference */
    char *str[VES_N_VARS];     /* strings by value reference (NULL for other kinds) */
    int needs_init;            /* initialization mode: a value changed since the last initialize */
    double time;               /* last successful communication point */
    long long ticks_done;
    VesGeometry geom;
    VesServoParams sp;
    VesServoState ss;
    double pose[6];
    char msg[1024];
} Instance;

static const char *const LOCATION_NAMES[4] = {"reference", "velocity", "acceleration", "none"};

/* -- logging ------------------------------------------------------------------------- */

static void vlog(Instance *c, fmi2Status status, int category, const char *fmt, va_list ap)
{
    if (!c || !c->logger) return;
    if (status < fmi2Warning && !(c->logging_on && (c->category_on[category] || c->category_on[CAT_ALL])))
        return;
    char buf[2048];
    vsnprintf(buf, sizeof buf, fmt, ap);
    /* the logger takes a printf format: pass the text as an argument, never as the format */
    c->logger(c->env, c->name ? c->name : "", status, CATEGORY_NAMES[category], "%s", buf);
}

static void log_debug(Instance *c, const char *fmt, ...)
{
    va_list ap;
    va_start(ap, fmt);
    vlog(c, fmi2OK, CAT_ALL, fmt, ap);
    va_end(ap);
}

/* Log an error, move to the error state and return fmi2Error. */
static fmi2Status fail(Instance *c, const char *fmt, ...)
{
    va_list ap;
    va_start(ap, fmt);
    vlog(c, fmi2Error, CAT_ERROR, fmt, ap);
    va_end(ap);
    if (c) c->state = ST_ERROR;
    return fmi2Error;
}

static const char *state_name(InstanceState s)
{
    switch (s) {
    case ST_INSTANTIATED: return "instantiated";
    case ST_INIT: return "initialization mode";
    case ST_STEP: return "step mode";
    case ST_TERMINATED: return "terminated";
    case ST_ERROR: return "error";
    case ST_FATAL: return "fatal";
    }
    return "unknown";
}

/* Is fn allowed in the current state?  Logs and fails if not. */
static int allowed(Instance *c, const char *fn, int mask)
{
    if (!c) return 0;
    if (c->state & mask) return 1;
    fail(c, "%s is not allowed in the %s state (FMI 2.0 section 4.2.4)", fn, state_name(c->state));
    return 0;
}

/* -- values -------------------------------------------------------------------------- */

static char *dup_string(const char *s)
{
    size_t n = strlen(s) + 1;
    char *d = (char *)malloc(n);
    if (d) memcpy(d, s, n);
    return d;
}

static int set_start_values(Instance *c)
{
    for (int vr = 0; vr < VES_N_VARS; ++vr) {
        free(c->str[vr]);
        c->str[vr] = NULL;
        c->x[vr] = VES_VARS[vr].start;
        if (VES_VARS[vr].kind == VES_KIND_STRING) {
            c->str[vr] = dup_string(VES_VARS[vr].start_string ? VES_VARS[vr].start_string : "");
            if (!c->str[vr]) return 0;
        }
    }
    return 1;
}

static const char *kind_name(int kind)
{
    static const char *const names[] = {"Real", "Integer", "Boolean", "String"};
    return kind >= 0 && kind < 4 ? names[kind] : "?";
}

/* Common checks of a set call: state, value reference, kind, causality. */
static int check_set(Instance *c, const char *fn, fmi2ValueReference vr, int kind)
{
    if (vr >= VES_N_VARS) {
        fail(c, "%s: no variable has value reference %u", fn, (unsigned)vr);
        return 0;
    }
    const VesVarInfo *v = &VES_VARS[vr];
    if (v->kind != kind) {
        fail(c, "%s: variable '%s' (valueReference %u) is %s, not %s", fn, v->name, (unsigned)vr,
             kind_name(v->kind), kind_name(kind));
        return 0;
    }
    if (v->causality == VES_CAUSALITY_OUTPUT) {
        fail(c, "%s: '%s' is an output and cannot be set", fn, v->name);
        return 0;
    }
    if (v->causality == VES_CAUSALITY_PARAMETER && !(c->state & (ST_INSTANTIATED | ST_INIT))) {
        fail(c, "%s: '%s' is a fixed parameter; it can only be set before fmi2ExitInitializationMode "
             "(now in the %s state)", fn, v->name, state_name(c->state));
        return 0;
    }
    if (v->causality == VES_CAUSALITY_INPUT && !(c->state & (ST_INSTANTIATED | ST_INIT | ST_STEP))) {
        fail(c, "%s: '%s' cannot be set in the %s state", fn, v->name, state_name(c->state));
        return 0;
    }
    return 1;
}

static int check_get(Instance *c, const char *fn, fmi2ValueReference vr, int kind)
{
    if (vr >= VES_N_VARS) {
        fail(c, "%s: no variable has value reference %u", fn, (unsigned)vr);
        return 0;
    }
    if (VES_VARS[vr].kind != kind) {
        fail(c, "%s: variable '%s' (valueReference %u) is %s, not %s", fn, VES_VARS[vr].name,
             (unsigned)vr, kind_name(VES_VARS[vr].kind), kind_name(kind));
        return 0;
    }
    return 1;
}

/* -- the model ----------------------------------------------------------------------- */

static void publish_legs(Instance *c, const double *counts, const double *length, const double *vel,
                         const double *acc, const double *da, const double *cur)
{
    for (int i = 0; i < 6; ++i) {
        c->x[VR_LEG_COUNTS + i] = counts[i];
        c->x[VR_LEG_LENGTH + i] = length[i];
        c->x[VR_LEG_VELOCITY + i] = vel[i];
        c->x[VR_LEG_ACCELERATION + i] = acc[i];
        c->x[VR_LEG_DA_WORD + i] = da[i];
        c->x[VR_LEG_CURRENT + i] = cur[i];
    }
}

/* Actuators._publish_platform: FK from the previous pose, then velocity and acceleration. */
static int platform(Instance *c, const double *L, const double *Ld, const double *Ldd)
{
    double twist[6], twist_dot[6];
    if (ves_forward_kinematics(&c->geom, L, c->pose, c->pose, c->msg, sizeof c->msg) != 0) return 0;
    if (ves_forward_velocity(&c->geom, c->pose, Ld, twist, c->msg, sizeof c->msg) != 0) return 0;
    if (ves_forward_acceleration(&c->geom, c->pose, twist, Ldd, twist_dot, c->msg, sizeof c->msg) != 0)
        return 0;
    for (int i = 0; i < 6; ++i) {
        c->x[VR_PLATFORM_POSE + i] = c->pose[i];
        c->x[VR_PLATFORM_VELOCITY + i] = twist[i];
        c->x[VR_PLATFORM_ACCELERATION + i] = twist_dot[i];
    }
    return 1;
}

static fmi2Status check_outputs_finite(Instance *c, const char *when)
{
    for (int vr = 0; vr < VES_N_VARS; ++vr) {
        if (VES_VARS[vr].causality == VES_CAUSALITY_OUTPUT && !isfinite(c->x[vr]))
            return fail(c, "%s: output %s is %g", when, VES_VARS[vr].name, c->x[vr]);
    }
    return fmi2OK;
}

/* Actuators.initialize: parameters -> servo parameters, rest state at the leg commands. */
static fmi2Status initialize(Instance *c)
{
    if (c->str[VR_GEOMETRY_FILE] && c->str[VR_GEOMETRY_FILE][0])
        return fail(c, "geometry.file = '%s': " VES_GEOMETRY_REFUSAL, c->str[VR_GEOMETRY_FILE]);
    static const int real_params[] = {VR_KP, VR_KD, VR_VALVE_GAIN_EXTEND, VR_VALVE_GAIN_RETRACT, VR_VALVE_TAU};
    for (size_t k = 0; k < sizeof real_params / sizeof real_params[0]; ++k) {
        int vr = real_params[k];
        if (!isfinite(c->x[vr])) return fail(c, "parameter %s is %g; it must be finite", VES_VARS[vr].name, c->x[vr]);
    }
    int locations[3], orders[3];
    double cutoffs[3];
    for (int k = 0; k < 3; ++k) {
        const char *loc = c->str[VR_FILTER_LOCATION[k]];
        locations[k] = -1;
        for (int j = 0; j < 4; ++j)
            if (loc && strcmp(loc, LOCATION_NAMES[j]) == 0) locations[k] = j;
        if (locations[k] < 0)
            return fail(c, "%s: filter location '%s' not one of ('reference', 'velocity', 'acceleration', "
                        "'none')", VES_VARS[VR_FILTER_LOCATION[k]].name, loc ? loc : "");
        double ord = c->x[VR_FILTER_ORDER[k]];
        orders[k] = (fabs(ord) < 1e9) ? (int)nearbyint(ord) : 0;
        cutoffs[k] = c->x[VR_FILTER_CUTOFF[k]];
    }
    VesServoParams *p = &c->sp;
    memset(p, 0, sizeof *p);
    p->leg_offset_m = VES_LEG_OFFSET_M;
    p->counts_per_inch = VES_COUNTS_PER_INCH;
    p->leg_min_m = VES_LEG_MIN_M;
    p->leg_max_m = VES_LEG_MAX_M;
    p->counter_bits = VES_COUNTER_BITS;
    p->kp = c->x[VR_KP];
    p->kd = c->x[VR_KD];
    p->sample_period_s = VES_SAMPLE_PERIOD_S;
    p->samples_per_update = VES_SAMPLES_PER_UPDATE;
    p->samples_averaged = VES_SAMPLES_AVERAGED;
    p->derivative_lag = VES_DERIVATIVE_LAG;
    p->da_prescale = VES_DA_PRESCALE;
    p->da_max_word = VES_DA_MAX_WORD;
    p->da_volts_per_digit = VES_DA_VOLTS_PER_DIGIT;
    p->servo_amp_mA_per_V = VES_SERVO_AMP_MA_PER_V;
    p->gain_extend = c->x[VR_VALVE_GAIN_EXTEND];
    p->gain_retract = c->x[VR_VALVE_GAIN_RETRACT];
    p->tau = c->x[VR_VALVE_TAU];
    p->quantize_transducer = c->x[VR_QUANTIZE_TRANSDUCER] != 0.0;
    p->quantize_da = c->x[VR_QUANTIZE_DA] != 0.0;
    p->quantize_command = c->x[VR_QUANTIZE_COMMAND] != 0.0;
    if (ves_servo_setup(p, locations, orders, cutoffs, c->msg, sizeof c->msg) != 0)
        return fail(c, "%s", c->msg);
    double command[6];
    for (int i = 0; i < 6; ++i) {
        command[i] = c->x[VR_LEG_COMMAND + i];
        if (!isfinite(command[i]))
            return fail(c, "initialization: input %s is %g", VES_VARS[VR_LEG_COMMAND + i].name, command[i]);
    }
    if (ves_servo_rest(p, command, &c->ss, c->msg, sizeof c->msg) != 0) return fail(c, "%s", c->msg);
    memcpy(c->pose, c->geom.home, sizeof c->pose);
    const double zeros[6] = {0};
    publish_legs(c, c->ss.counts, c->ss.length, zeros, zeros, zeros, zeros);
    if (!platform(c, c->ss.length, zeros, zeros)) return fail(c, "initialization: %s", c->msg);
    c->needs_init = 0;
    c->ticks_done = 0;
    log_debug(c, "initialized at rest: leg lengths [%.9f, %.9f, %.9f, %.9f, %.9f, %.9f] m; filters "
              "reference %d, velocity %d, acceleration %d states", c->ss.length[0], c->ss.length[1],
              c->ss.length[2], c->ss.length[3], c->ss.length[4], c->ss.length[5], p->ref.n, p->vel.n, p->acc.n);
    return check_outputs_finite(c, "initialization");
}

static fmi2Status ensure_initialized(Instance *c)
{
    return c->needs_init ? initialize(c) : fmi2OK;
}

/* -- common functions ---------------------------------------------------------------- */

const char *fmi2GetTypesPlatform(void) { return fmi2TypesPlatform; }

const char *fmi2GetVersion(void) { return fmi2Version; }

fmi2Status fmi2SetDebugLogging(fmi2Component comp, fmi2Boolean loggingOn, size_t nCategories,
                               const fmi2String categories[])
{
    Instance *c = (Instance *)comp;
    if (!allowed(c, "fmi2SetDebugLogging", ST_ANY)) return fmi2Error;
    c->logging_on = loggingOn ? 1 : 0;
    if (nCategories == 0) {
        for (int k = 0; k < N_CATEGORIES; ++k) c->category_on[k] = c->logging_on;
        return fmi2OK;
    }
    for (int k = 0; k < N_CATEGORIES; ++k) c->category_on[k] = 0;
    for (size_t i = 0; i < nCategories; ++i) {
        int found = 0;
        for (int k = 0; k < N_CATEGORIES; ++k) {
            if (categories[i] && strcmp(categories[i], CATEGORY_NAMES[k]) == 0) {
                c->category_on[k] = c->logging_on;
                found = 1;
            }
        }
        if (!found) return fail(c, "fmi2SetDebugLogging: unknown log category '%s'", categories[i] ? categories[i] : "(null)");
    }
    return fmi2OK;
}

fmi2Component fmi2Instantiate(fmi2String instanceName, fmi2Type fmuType, fmi2String fmuGUID,
                              fmi2String fmuResourceLocation, const fmi2CallbackFunctions *functions,
                              fmi2Boolean visible, fmi2Boolean loggingOn)
{
    (void)fmuResourceLocation;
    (void)visible;
    Instance tmp;
    memset(&tmp, 0, sizeof tmp);
    tmp.logger = functions ? functions->logger : NULL;
    tmp.env = functions ? functions->componentEnvironment : NULL;
    tmp.name = (char *)(instanceName ? instanceName : "");
    if (!instanceName || !instanceName[0]) {
        fail(&tmp, "fmi2Instantiate: missing instance name");
        return NULL;
    }
    if (fmuType != fmi2CoSimulation) {
        fail(&tmp, "fmi2Instantiate: %s implements co-simulation only, not model exchange", VES_MODEL_IDENTIFIER);
        return NULL;
    }
    if (!fmuGUID || strcmp(fmuGUID, VES_GUID) != 0) {
        fail(&tmp, "fmi2Instantiate: GUID '%s' does not match this binary's %s (a model description "
             "from another build?)", fmuGUID ? fmuGUID : "(null)", VES_GUID);
        return NULL;
    }
    Instance *c = (Instance *)calloc(1, sizeof(Instance));
    if (!c) {
        fail(&tmp, "fmi2Instantiate: out of memory");
        return NULL;
    }
    c->logger = tmp.logger;
    c->env = tmp.env;
    c->name = dup_string(instanceName);
    c->logging_on = loggingOn ? 1 : 0;
    for (int k = 0; k < N_CATEGORIES; ++k) c->category_on[k] = c->logging_on;
    if (!c->name || !set_start_values(c)) {
        fail(&tmp, "fmi2Instantiate: out of memory");
        fmi2FreeInstance(c);
        return NULL;
    }
    memcpy(c->geom.base, VES_BASE_JOINTS, sizeof c->geom.base);
    memcpy(c->geom.plat, VES_PLATFORM_JOINTS, sizeof c->geom.plat);
    memcpy(c->geom.home, VES_HOME_POSE, sizeof c->geom.home);
    c->state = ST_INSTANTIATED;
    c->needs_init = 1;
    log_debug(c, "instantiated %s (geometry compiled in from %s, sha256 %s)", VES_MODEL_IDENTIFIER,
              VES_GEOMETRY_SOURCE, VES_GEOMETRY_SHA256);
    return c;
}

void fmi2FreeInstance(fmi2Component comp)
{
    Instance *c = (Instance *)comp;
    if (!c) return;
    for (int vr = 0; vr < VES_N_VARS; ++vr) free(c->str[vr]);
    free(c->name);
    free(c);
}

fmi2Status fmi2SetupExperiment(fmi2Component comp, fmi2Boolean toleranceDefined, fmi2Real tolerance,
                               fmi2Real startTime, fmi2Boolean stopTimeDefined, fmi2Real stopTime)
{
    Instance *c = (Instance *)comp;
    (void)toleranceDefined;
    (void)tolerance;
    (void)stopTimeDefined;
    (void)stopTime;
    if (!allowed(c, "fmi2SetupExperiment", ST_INSTANTIATED)) return fmi2Error;
    if (!isfinite(startTime)) return fail(c, "fmi2SetupExperiment: start time %g is not finite", startTime);
    c->time = startTime;
    return fmi2OK;
}

fmi2Status fmi2EnterInitializationMode(fmi2Component comp)
{
    Instance *c = (Instance *)comp;
    if (!allowed(c, "fmi2EnterInitializationMode", ST_INSTANTIATED)) return fmi2Error;
    c->state = ST_INIT;
    c->needs_init = 1;
    return fmi2OK;
}

fmi2Status fmi2ExitInitializationMode(fmi2Component comp)
{
    Instance *c = (Instance *)comp;
    if (!allowed(c, "fmi2ExitInitializationMode", ST_INIT)) return fmi2Error;
    fmi2Status st = ensure_initialized(c);
    if (st != fmi2OK) return st;
    c->state = ST_STEP;
    return fmi2OK;
}

fmi2Status fmi2Terminate(fmi2Component comp)
{
    Instance *c = (Instance *)comp;
    if (!allowed(c, "fmi2Terminate", ST_STEP)) return fmi2Error;
    c->state = ST_TERMINATED;
    return fmi2OK;
}

fmi2Status fmi2Reset(fmi2Component comp)
{
    Instance *c = (Instance *)comp;
    if (!allowed(c, "fmi2Reset", ST_ANY)) return fmi2Error;
    if (!set_start_values(c)) return fail(c, "fmi2Reset: out of memory");
    c->state = ST_INSTANTIATED;
    c->needs_init = 1;
    c->time = 0.0;
    c->ticks_done = 0;
    return fmi2OK;
}

/* -- getting and setting values ------------------------------------------------------ */

static fmi2Status prepare_get(Instance *c, const char *fn, size_t nvr)
{
    if (!allowed(c, fn, ST_GET)) return fmi2Error;
    if (nvr == 0) return fmi2OK;
    if (c->state == ST_INIT) return ensure_initialized(c);
    return fmi2OK;
}

fmi2Status fmi2GetReal(fmi2Component comp, const fmi2ValueReference vr[], size_t nvr, fmi2Real value[])
{
    Instance *c = (Instance *)comp;
    fmi2Status st = prepare_get(c, "fmi2GetReal", nvr);
    if (st != fmi2OK) return st;
    for (size_t i = 0; i < nvr; ++i) {
        if (!check_get(c, "fmi2GetReal", vr[i], VES_KIND_REAL)) return fmi2Error;
        value[i] = c->x[vr[i]];
    }
    return fmi2OK;
}

fmi2Status fmi2GetInteger(fmi2Component comp, const fmi2ValueReference vr[], size_t nvr, fmi2Integer value[])
{
    Instance *c = (Instance *)comp;
    fmi2Status st = prepare_get(c, "fmi2GetInteger", nvr);
    if (st != fmi2OK) return st;
    for (size_t i = 0; i < nvr; ++i) {
        if (!check_get(c, "fmi2GetInteger", vr[i], VES_KIND_INTEGER)) return fmi2Error;
        value[i] = (fmi2Integer)nearbyint(c->x[vr[i]]);
    }
    return fmi2OK;
}

fmi2Status fmi2GetBoolean(fmi2Component comp, const fmi2ValueReference vr[], size_t nvr, fmi2Boolean value[])
{
    Instance *c = (Instance *)comp;
    fmi2Status st = prepare_get(c, "fmi2GetBoolean", nvr);
    if (st != fmi2OK) return st;
    for (size_t i = 0; i < nvr; ++i) {
        if (!check_get(c, "fmi2GetBoolean", vr[i], VES_KIND_BOOLEAN)) return fmi2Error;
        value[i] = c->x[vr[i]] != 0.0 ? fmi2True : fmi2False;
    }
    return fmi2OK;
}

fmi2Status fmi2GetString(fmi2Component comp, const fmi2ValueReference vr[], size_t nvr, fmi2String value[])
{
    Instance *c = (Instance *)comp;
    fmi2Status st = prepare_get(c, "fmi2GetString", nvr);
    if (st != fmi2OK) return st;
    for (size_t i = 0; i < nvr; ++i) {
        if (!check_get(c, "fmi2GetString", vr[i], VES_KIND_STRING)) return fmi2Error;
        value[i] = c->str[vr[i]];
    }
    return fmi2OK;
}

static fmi2Status prepare_set(Instance *c, const char *fn)
{
    if (!allowed(c, fn, ST_INSTANTIATED | ST_INIT | ST_STEP)) return fmi2Error;
    return fmi2OK;
}

static void after_set(Instance *c, size_t nvr)
{
    if (c->state == ST_INIT && nvr > 0) c->needs_init = 1;
}

fmi2Status fmi2SetReal(fmi2Component comp, const fmi2ValueReference vr[], size_t nvr, const fmi2Real value[])
{
    Instance *c = (Instance *)comp;
    if (prepare_set(c, "fmi2SetReal") != fmi2OK) return fmi2Error;
    for (size_t i = 0; i < nvr; ++i) {
        if (!check_set(c, "fmi2SetReal", vr[i], VES_KIND_REAL)) return fmi2Error;
        c->x[vr[i]] = value[i];
    }
    after_set(c, nvr);
    return fmi2OK;
}

fmi2Status fmi2SetInteger(fmi2Component comp, const fmi2ValueReference vr[], size_t nvr, const fmi2Integer value[])
{
    Instance *c = (Instance *)comp;
    if (prepare_set(c, "fmi2SetInteger") != fmi2OK) return fmi2Error;
    for (size_t i = 0; i < nvr; ++i) {
        if (!check_set(c, "fmi2SetInteger", vr[i], VES_KIND_INTEGER)) return fmi2Error;
        c->x[vr[i]] = (double)value[i];
    }
    after_set(c, nvr);
    return fmi2OK;
}

fmi2Status fmi2SetBoolean(fmi2Component comp, const fmi2ValueReference vr[], size_t nvr, const fmi2Boolean value[])
{
    Instance *c = (Instance *)comp;
    if (prepare_set(c, "fmi2SetBoolean") != fmi2OK) return fmi2Error;
    for (size_t i = 0; i < nvr; ++i) {
        if (!check_set(c, "fmi2SetBoolean", vr[i], VES_KIND_BOOLEAN)) return fmi2Error;
        c->x[vr[i]] = value[i] ? 1.0 : 0.0;
    }
    after_set(c, nvr);
    return fmi2OK;
}

fmi2Status fmi2SetString(fmi2Component comp, const fmi2ValueReference vr[], size_t nvr, const fmi2String value[])
{
    Instance *c = (Instance *)comp;
    if (prepare_set(c, "fmi2SetString") != fmi2OK) return fmi2Error;
    for (size_t i = 0; i < nvr; ++i) {
        if (!check_set(c, "fmi2SetString", vr[i], VES_KIND_STRING)) return fmi2Error;
        const char *s = value[i] ? value[i] : "";
        if (vr[i] == VR_GEOMETRY_FILE && s[0])
            return fail(c, "geometry.file = '%s': " VES_GEOMETRY_REFUSAL, s);
        char *d = dup_string(s);
        if (!d) return fail(c, "fmi2SetString: out of memory");
        free(c->str[vr[i]]);
        c->str[vr[i]] = d;
    }
    after_set(c, nvr);
    return fmi2OK;
}

/* -- FMU state and derivatives: not provided (canGetAndSetFMUstate = false, ...) ------ */

static fmi2Status unsupported(fmi2Component comp, const char *fn, const char *why)
{
    Instance *c = (Instance *)comp;
    if (!c) return fmi2Error;
    return fail(c, "%s is not supported (%s in the model description)", fn, why);
}

fmi2Status fmi2GetFMUstate(fmi2Component c, fmi2FMUstate *s)
{
    (void)s;
    return unsupported(c, "fmi2GetFMUstate", "canGetAndSetFMUstate = false");
}

fmi2Status fmi2SetFMUstate(fmi2Component c, fmi2FMUstate s)
{
    (void)s;
    return unsupported(c, "fmi2SetFMUstate", "canGetAndSetFMUstate = false");
}

fmi2Status fmi2FreeFMUstate(fmi2Component c, fmi2FMUstate *s)
{
    (void)s;
    return unsupported(c, "fmi2FreeFMUstate", "canGetAndSetFMUstate = false");
}

fmi2Status fmi2SerializedFMUstateSize(fmi2Component c, fmi2FMUstate s, size_t *size)
{
    (void)s;
    (void)size;
    return unsupported(c, "fmi2SerializedFMUstateSize", "canSerializeFMUstate = false");
}

fmi2Status fmi2SerializeFMUstate(fmi2Component c, fmi2FMUstate s, fmi2Byte b[], size_t size)
{
    (void)s;
    (void)b;
    (void)size;
    return unsupported(c, "fmi2SerializeFMUstate", "canSerializeFMUstate = false");
}

fmi2Status fmi2DeSerializeFMUstate(fmi2Component c, const fmi2Byte b[], size_t size, fmi2FMUstate *s)
{
    (void)b;
    (void)size;
    (void)s;
    return unsupported(c, "fmi2DeSerializeFMUstate", "canSerializeFMUstate = false");
}

fmi2Status fmi2GetDirectionalDerivative(fmi2Component c, const fmi2ValueReference u[], size_t nu,
                                        const fmi2ValueReference k[], size_t nk, const fmi2Real dk[],
                                        fmi2Real du[])
{
    (void)u; (void)nu; (void)k; (void)nk; (void)dk; (void)du;
    return unsupported(c, "fmi2GetDirectionalDerivative", "providesDirectionalDerivative = false");
}

fmi2Status fmi2SetRealInputDerivatives(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                                       const fmi2Integer order[], const fmi2Real value[])
{
    (void)vr; (void)nvr; (void)order; (void)value;
    return unsupported(c, "fmi2SetRealInputDerivatives", "canInterpolateInputs = false");
}

fmi2Status fmi2GetRealOutputDerivatives(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                                        const fmi2Integer order[], fmi2Real value[])
{
    (void)vr; (void)nvr; (void)order; (void)value;
    return unsupported(c, "fmi2GetRealOutputDerivatives", "maxOutputDerivativeOrder = 0");
}

/* -- co-simulation ------------------------------------------------------------------- */

fmi2Status fmi2DoStep(fmi2Component comp, fmi2Real t, fmi2Real h, fmi2Boolean noSetFMUStatePriorToCurrentPoint)
{
    Instance *c = (Instance *)comp;
    (void)noSetFMUStatePriorToCurrentPoint;
    if (!allowed(c, "fmi2DoStep", ST_STEP)) return fmi2Error;
    const double sp = c->sp.sample_period_s;
    if (!(isfinite(h) && h > 0.0))
        return fail(c, "fmi2DoStep: communication step size %g s must be positive and finite", h);
    if (!isfinite(t)) return fail(c, "fmi2DoStep: communication point %g is not finite", t);
    const double q = h / sp;
    if (!(q < 1e12))
        return fail(c, "fmi2DoStep: step %g s is %g servo ticks; too many for one step", h, q);
    const long long ticks = (long long)nearbyint(q);   /* Python round(): half to even */
    /* 1 ns per tick, as the Python FMU: libcosim's whole-nanosecond 344 827 ns ticks, and the
       round-off of h = t_next - t late in long runs (4.5e-13 s at t = 2048 s), must pass */
    if (ticks < 1 || fabs((double)ticks * sp - h) > 1e-9 * (double)ticks)
        return fail(c, "actuators step %.17g s is not a whole number of servo ticks (%.17g s, 2900 Hz)",
                    h, sp);
    double command[6];
    for (int i = 0; i < 6; ++i) {
        command[i] = c->x[VR_LEG_COMMAND + i];
        if (!isfinite(command[i]))
            return fail(c, "fmi2DoStep at t = %.17g s: input %s is %g", t, VES_VARS[VR_LEG_COMMAND + i].name,
                        command[i]);
    }
    VesServoOutputs out;
    for (long long k = 0; k < ticks; ++k) {
        ves_servo_step(&c->sp, &c->ss, command, &out);
        if (!platform(c, out.length, out.velocity_fk, out.acceleration_fk))
            return fail(c, "fmi2DoStep at t = %.17g s, tick %lld of %lld: %s", t, k + 1, ticks, c->msg);
    }
    publish_legs(c, out.counts, out.length, out.velocity, out.acceleration, out.da_word, out.current_mA);
    c->ticks_done += ticks;
    if (check_outputs_finite(c, "fmi2DoStep") != fmi2OK) return fmi2Error;
    c->time = t + h;
    return fmi2OK;
}

fmi2Status fmi2CancelStep(fmi2Component c)
{
    return unsupported(c, "fmi2CancelStep", "fmi2DoStep never returns fmi2Pending");
}

fmi2Status fmi2GetStatus(fmi2Component comp, const fmi2StatusKind s, fmi2Status *value)
{
    Instance *c = (Instance *)comp;
    if (!allowed(c, "fmi2GetStatus", ST_STEP | ST_TERMINATED)) return fmi2Error;
    if (s == fmi2DoStepStatus) {
        *value = fmi2OK;   /* doStep is synchronous: never pending */
        return fmi2OK;
    }
    return fmi2Discard;
}

fmi2Status fmi2GetRealStatus(fmi2Component comp, const fmi2StatusKind s, fmi2Real *value)
{
    Instance *c = (Instance *)comp;
    if (!allowed(c, "fmi2GetRealStatus", ST_STEP | ST_TERMINATED)) return fmi2Error;
    if (s == fmi2LastSuccessfulTime) {
        *value = c->time;
        return fmi2OK;
    }
    return fmi2Discard;
}

fmi2Status fmi2GetIntegerStatus(fmi2Component comp, const fmi2StatusKind s, fmi2Integer *value)
{
    (void)s;
    (void)value;
    Instance *c = (Instance *)comp;
    if (!allowed(c, "fmi2GetIntegerStatus", ST_STEP | ST_TERMINATED)) return fmi2Error;
    return fmi2Discard;
}

fmi2Status fmi2GetBooleanStatus(fmi2Component comp, const fmi2StatusKind s, fmi2Boolean *value)
{
    Instance *c = (Instance *)comp;
    if (!allowed(c, "fmi2GetBooleanStatus", ST_STEP | ST_TERMINATED)) return fmi2Error;
    if (s == fmi2Terminated) {
        *value = fmi2False;   /* the slave never asks to end the simulation */
        return fmi2OK;
    }
    return fmi2Discard;
}

fmi2Status fmi2GetStringStatus(fmi2Component comp, const fmi2StatusKind s, fmi2String *value)
{
    (void)s;
    (void)value;
    Instance *c = (Instance *)comp;
    if (!allowed(c, "fmi2GetStringStatus", ST_STEP | ST_TERMINATED)) return fmi2Error;
    return fmi2Discard;
}
