/* A do-nothing FMI 2.0 co-simulation FMU, for measuring a master's own cost per step.
 *
 * NULL_N_IN real inputs u[1..n] (value references 0 .. NULL_N_IN-1) and NULL_N_OUT real
 * outputs y[1..m] (value references NULL_N_IN .. NULL_N_IN+NULL_N_OUT-1).  fmi2DoStep
 * copies u[i] to y[i] for the first min(n, m) outputs and writes t + h to the others:
 * a few loads and stores, so that whatever a host spends per step is the host's.
 *
 * The sizes and the GUID come from the compiler command line (-DNULL_N_IN=6
 * -DNULL_N_OUT=12 -DNULL_GUID="..."), written by benchmarks/null_fmu/build.py together
 * with the matching modelDescription.xml: one source for both.
 *
 * No global mutable state: any number of instances may run at once.  Only the calls a
 * co-simulation host makes do something; the optional ones (FMU state, derivatives)
 * return fmi2Error.
 */
#include <stdlib.h>
#include <string.h>

#include "fmi2Functions.h"

#ifndef NULL_N_IN
#error "define NULL_N_IN (number of real inputs)"
#endif
#ifndef NULL_N_OUT
#error "define NULL_N_OUT (number of real outputs)"
#endif
#ifndef NULL_GUID
#error "define NULL_GUID (the modelDescription's guid, as a C string)"
#endif

#define N_VARS (NULL_N_IN + NULL_N_OUT)
#define N_COPY (NULL_N_IN < NULL_N_OUT ? NULL_N_IN : NULL_N_OUT)

typedef struct {
    fmi2CallbackFunctions cb;
    char name[64];
    double x[N_VARS];   /* by value reference: inputs, then outputs */
    double time;
} Null;

static void say(Null *m, fmi2Status status, const char *msg) {
    if (m && m->cb.logger) m->cb.logger(m->cb.componentEnvironment, m->name, status, "logStatusError", "%s", msg);
}

const char *fmi2GetTypesPlatform(void) { return fmi2TypesPlatform; }
const char *fmi2GetVersion(void) { return fmi2Version; }

fmi2Status fmi2SetDebugLogging(fmi2Component c, fmi2Boolean loggingOn, size_t n, const fmi2String categories[]) {
    (void)c; (void)loggingOn; (void)n; (void)categories;
    return fmi2OK;
}

fmi2Component fmi2Instantiate(fmi2String instanceName, fmi2Type fmuType, fmi2String fmuGUID,
                              fmi2String resourceLocation, const fmi2CallbackFunctions *functions,
                              fmi2Boolean visible, fmi2Boolean loggingOn) {
    (void)resourceLocation; (void)visible; (void)loggingOn;
    if (fmuType != fmi2CoSimulation || !fmuGUID || strcmp(fmuGUID, NULL_GUID) != 0) {
        if (functions && functions->logger)
            functions->logger(functions->componentEnvironment, instanceName, fmi2Error, "logStatusError",
                              "null FMU: wrong FMU type or GUID");
        return NULL;
    }
    Null *m = calloc(1, sizeof *m);
    if (!m) return NULL;
    if (functions) m->cb = *functions;
    strncpy(m->name, instanceName ? instanceName : "null", sizeof m->name - 1);
    return m;
}

void fmi2FreeInstance(fmi2Component c) { free(c); }

fmi2Status fmi2SetupExperiment(fmi2Component c, fmi2Boolean toleranceDefined, fmi2Real tolerance,
                               fmi2Real startTime, fmi2Boolean stopTimeDefined, fmi2Real stopTime) {
    (void)toleranceDefined; (void)tolerance; (void)stopTimeDefined; (void)stopTime;
    ((Null *)c)->time = startTime;
    return fmi2OK;
}

fmi2Status fmi2EnterInitializationMode(fmi2Component c) { (void)c; return fmi2OK; }
fmi2Status fmi2ExitInitializationMode(fmi2Component c) { (void)c; return fmi2OK; }
fmi2Status fmi2Terminate(fmi2Component c) { (void)c; return fmi2OK; }

fmi2Status fmi2Reset(fmi2Component c) {
    Null *m = c;
    memset(m->x, 0, sizeof m->x);
    m->time = 0.0;
    return fmi2OK;
}

fmi2Status fmi2GetReal(fmi2Component c, const fmi2ValueReference vr[], size_t n, fmi2Real value[]) {
    Null *m = c;
    for (size_t i = 0; i < n; i++) {
        if (vr[i] >= N_VARS) { say(m, fmi2Error, "fmi2GetReal: unknown value reference"); return fmi2Error; }
        value[i] = m->x[vr[i]];
    }
    return fmi2OK;
}

fmi2Status fmi2SetReal(fmi2Component c, const fmi2ValueReference vr[], size_t n, const fmi2Real value[]) {
    Null *m = c;
    for (size_t i = 0; i < n; i++) {
        if (vr[i] >= NULL_N_IN) { say(m, fmi2Error, "fmi2SetReal: not an input"); return fmi2Error; }
        m->x[vr[i]] = value[i];
    }
    return fmi2OK;
}

static fmi2Status none(fmi2Component c, const char *what) {
    say(c, fmi2Error, what);
    return fmi2Error;
}

fmi2Status fmi2GetInteger(fmi2Component c, const fmi2ValueReference vr[], size_t n, fmi2Integer v[]) {
    (void)vr; (void)v; return n ? none(c, "fmi2GetInteger: the null FMU has no integers") : fmi2OK;
}
fmi2Status fmi2GetBoolean(fmi2Component c, const fmi2ValueReference vr[], size_t n, fmi2Boolean v[]) {
    (void)vr; (void)v; return n ? none(c, "fmi2GetBoolean: the null FMU has no Booleans") : fmi2OK;
}
fmi2Status fmi2GetString(fmi2Component c, const fmi2ValueReference vr[], size_t n, fmi2String v[]) {
    (void)vr; (void)v; return n ? none(c, "fmi2GetString: the null FMU has no strings") : fmi2OK;
}
fmi2Status fmi2SetInteger(fmi2Component c, const fmi2ValueReference vr[], size_t n, const fmi2Integer v[]) {
    (void)vr; (void)v; return n ? none(c, "fmi2SetInteger: the null FMU has no integers") : fmi2OK;
}
fmi2Status fmi2SetBoolean(fmi2Component c, const fmi2ValueReference vr[], size_t n, const fmi2Boolean v[]) {
    (void)vr; (void)v; return n ? none(c, "fmi2SetBoolean: the null FMU has no Booleans") : fmi2OK;
}
fmi2Status fmi2SetString(fmi2Component c, const fmi2ValueReference vr[], size_t n, const fmi2String v[]) {
    (void)vr; (void)v; return n ? none(c, "fmi2SetString: the null FMU has no strings") : fmi2OK;
}

fmi2Status fmi2GetFMUstate(fmi2Component c, fmi2FMUstate *s) { (void)s; return none(c, "no FMU state"); }
fmi2Status fmi2SetFMUstate(fmi2Component c, fmi2FMUstate s) { (void)s; return none(c, "no FMU state"); }
fmi2Status fmi2FreeFMUstate(fmi2Component c, fmi2FMUstate *s) { (void)s; return none(c, "no FMU state"); }
fmi2Status fmi2SerializedFMUstateSize(fmi2Component c, fmi2FMUstate s, size_t *size) {
    (void)s; (void)size; return none(c, "no FMU state");
}
fmi2Status fmi2SerializeFMUstate(fmi2Component c, fmi2FMUstate s, fmi2Byte b[], size_t size) {
    (void)s; (void)b; (void)size; return none(c, "no FMU state");
}
fmi2Status fmi2DeSerializeFMUstate(fmi2Component c, const fmi2Byte b[], size_t size, fmi2FMUstate *s) {
    (void)b; (void)size; (void)s; return none(c, "no FMU state");
}
fmi2Status fmi2GetDirectionalDerivative(fmi2Component c, const fmi2ValueReference u[], size_t nu,
                                        const fmi2ValueReference z[], size_t nz, const fmi2Real dv[],
                                        fmi2Real dz[]) {
    (void)u; (void)nu; (void)z; (void)nz; (void)dv; (void)dz; return none(c, "no directional derivatives");
}
fmi2Status fmi2SetRealInputDerivatives(fmi2Component c, const fmi2ValueReference vr[], size_t n,
                                       const fmi2Integer order[], const fmi2Real value[]) {
    (void)vr; (void)n; (void)order; (void)value; return none(c, "no input derivatives");
}
fmi2Status fmi2GetRealOutputDerivatives(fmi2Component c, const fmi2ValueReference vr[], size_t n,
                                        const fmi2Integer order[], fmi2Real value[]) {
    (void)vr; (void)n; (void)order; (void)value; return none(c, "no output derivatives");
}

fmi2Status fmi2DoStep(fmi2Component c, fmi2Real t, fmi2Real h, fmi2Boolean noSetPrior) {
    (void)noSetPrior;
    Null *m = c;
    for (int i = 0; i < N_COPY; i++) m->x[NULL_N_IN + i] = m->x[i];
    for (int i = N_COPY; i < NULL_N_OUT; i++) m->x[NULL_N_IN + i] = t + h;
    m->time = t + h;
    return fmi2OK;
}

fmi2Status fmi2CancelStep(fmi2Component c) { return none(c, "fmi2CancelStep: steps never run asynchronously"); }

fmi2Status fmi2GetStatus(fmi2Component c, const fmi2StatusKind s, fmi2Status *value) {
    (void)s; (void)value; return none(c, "fmi2GetStatus: steps never run asynchronously");
}
fmi2Status fmi2GetRealStatus(fmi2Component c, const fmi2StatusKind s, fmi2Real *value) {
    if (s == fmi2LastSuccessfulTime) { *value = ((Null *)c)->time; return fmi2OK; }
    return none(c, "fmi2GetRealStatus: steps never run asynchronously");
}
fmi2Status fmi2GetIntegerStatus(fmi2Component c, const fmi2StatusKind s, fmi2Integer *value) {
    (void)s; (void)value; return none(c, "fmi2GetIntegerStatus: steps never run asynchronously");
}
fmi2Status fmi2GetBooleanStatus(fmi2Component c, const fmi2StatusKind s, fmi2Boolean *value) {
    (void)s; (void)value; return none(c, "fmi2GetBooleanStatus: steps never run asynchronously");
}
fmi2Status fmi2GetStringStatus(fmi2Component c, const fmi2StatusKind s, fmi2String *value) {
    (void)s; (void)value; return none(c, "fmi2GetStringStatus: steps never run asynchronously");
}
