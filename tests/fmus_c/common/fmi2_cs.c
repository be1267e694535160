/* A small FMI 2.0 co-simulation runtime for the tests' own C FMUs (the corpus of
 * behaviours our pythonfmu FMUs do not have: Enumeration and String variables, a
 * terminate request, discards without termination, no FMU state, fixed steps only).
 * Each model (../<Model>/model.c) fills a ModelState's value arrays, indexed by value
 * reference, and implements model_start, model_outputs and model_step. Written for the
 * tests from the FMI 2.0 standard; the headers come from fmpy's c-code folder. */
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "fmi2Functions.h"
#include "model.h"

typedef struct {
    ModelState state;
    fmi2CallbackFunctions callbacks;
    char instance_name[128];
    fmi2Boolean logging_on;
    double stop_time;
    int has_stop_time;
} Instance;

void model_log(void *instance, fmi2Status status, const char *format, ...) {
    Instance *self = (Instance *)instance;
    char text[512];
    va_list args;
    va_start(args, format);
    vsnprintf(text, sizeof text, format, args);
    va_end(args);
    if (self->callbacks.logger && (self->logging_on || status > fmi2OK))
        self->callbacks.logger(self->callbacks.componentEnvironment, self->instance_name,
                               status, status > fmi2Warning ? "logStatusError" : "logAll",
                               "%s", text);
}

double model_stop_time(void *instance, int *known) {
    Instance *self = (Instance *)instance;
    *known = self->has_stop_time;
    return self->stop_time;
}

const char *fmi2GetTypesPlatform(void) { return fmi2TypesPlatform; }
const char *fmi2GetVersion(void) { return fmi2Version; }

fmi2Status fmi2SetDebugLogging(fmi2Component c, fmi2Boolean on, size_t n, const fmi2String c2[]) {
    ((Instance *)c)->logging_on = on;
    return fmi2OK;
}

fmi2Component fmi2Instantiate(fmi2String name, fmi2Type type, fmi2String guid,
                              fmi2String resources, const fmi2CallbackFunctions *callbacks,
                              fmi2Boolean visible, fmi2Boolean logging_on) {
    if (type != fmi2CoSimulation || strcmp(guid, MODEL_GUID) != 0) return NULL;
    Instance *self = calloc(1, sizeof(Instance));
    if (!self) return NULL;
    self->callbacks = *callbacks;
    snprintf(self->instance_name, sizeof self->instance_name, "%s", name ? name : "");
    self->logging_on = logging_on;
    model_start(&self->state);
    model_outputs(self, &self->state);
    return self;
}

void fmi2FreeInstance(fmi2Component c) { free(c); }

fmi2Status fmi2SetupExperiment(fmi2Component c, fmi2Boolean tolerance_defined, fmi2Real tolerance,
                               fmi2Real start, fmi2Boolean stop_defined, fmi2Real stop) {
    Instance *self = (Instance *)c;
    self->state.time = start;
    self->has_stop_time = stop_defined;
    self->stop_time = stop;
    return fmi2OK;
}

fmi2Status fmi2EnterInitializationMode(fmi2Component c) { return fmi2OK; }

fmi2Status fmi2ExitInitializationMode(fmi2Component c) {
    Instance *self = (Instance *)c;
    model_initialize(&self->state);
    model_outputs(self, &self->state);
    return fmi2OK;
}

fmi2Status fmi2Terminate(fmi2Component c) { return fmi2OK; }

fmi2Status fmi2Reset(fmi2Component c) {
    Instance *self = (Instance *)c;
    memset(&self->state, 0, sizeof self->state);
    model_start(&self->state);
    model_outputs(self, &self->state);
    return fmi2OK;
}

#define CHECK_VR(vr) if ((vr) >= MAX_VARIABLES) { model_log(c, fmi2Error, "bad value reference %u", (unsigned)(vr)); return fmi2Error; }

fmi2Status fmi2GetReal(fmi2Component c, const fmi2ValueReference vr[], size_t n, fmi2Real v[]) {
    for (size_t k = 0; k < n; k++) { CHECK_VR(vr[k]); v[k] = ((Instance *)c)->state.real[vr[k]]; }
    return fmi2OK;
}
fmi2Status fmi2GetInteger(fmi2Component c, const fmi2ValueReference vr[], size_t n, fmi2Integer v[]) {
    for (size_t k = 0; k < n; k++) { CHECK_VR(vr[k]); v[k] = ((Instance *)c)->state.integer[vr[k]]; }
    return fmi2OK;
}
fmi2Status fmi2GetBoolean(fmi2Component c, const fmi2ValueReference vr[], size_t n, fmi2Boolean v[]) {
    for (size_t k = 0; k < n; k++) { CHECK_VR(vr[k]); v[k] = ((Instance *)c)->state.boolean[vr[k]]; }
    return fmi2OK;
}
fmi2Status fmi2GetString(fmi2Component c, const fmi2ValueReference vr[], size_t n, fmi2String v[]) {
    for (size_t k = 0; k < n; k++) { CHECK_VR(vr[k]); v[k] = ((Instance *)c)->state.string[vr[k]]; }
    return fmi2OK;
}

static fmi2Status after_set(fmi2Component c) {
    model_outputs(c, &((Instance *)c)->state);
    return fmi2OK;
}
fmi2Status fmi2SetReal(fmi2Component c, const fmi2ValueReference vr[], size_t n, const fmi2Real v[]) {
    for (size_t k = 0; k < n; k++) { CHECK_VR(vr[k]); ((Instance *)c)->state.real[vr[k]] = v[k]; }
    return after_set(c);
}
fmi2Status fmi2SetInteger(fmi2Component c, const fmi2ValueReference vr[], size_t n, const fmi2Integer v[]) {
    for (size_t k = 0; k < n; k++) { CHECK_VR(vr[k]); ((Instance *)c)->state.integer[vr[k]] = v[k]; }
    return after_set(c);
}
fmi2Status fmi2SetBoolean(fmi2Component c, const fmi2ValueReference vr[], size_t n, const fmi2Boolean v[]) {
    for (size_t k = 0; k < n; k++) { CHECK_VR(vr[k]); ((Instance *)c)->state.boolean[vr[k]] = v[k]; }
    return after_set(c);
}
fmi2Status fmi2SetString(fmi2Component c, const fmi2ValueReference vr[], size_t n, const fmi2String v[]) {
    for (size_t k = 0; k < n; k++) {
        CHECK_VR(vr[k]);
        snprintf(((Instance *)c)->state.string[vr[k]], STRING_LENGTH, "%s", v[k] ? v[k] : "");
    }
    return after_set(c);
}

fmi2Status fmi2GetFMUstate(fmi2Component c, fmi2FMUstate *state) {
#ifdef MODEL_HAS_NO_STATE
    model_log(c, fmi2Error, "fmi2GetFMUstate: not supported (canGetAndSetFMUstate=false)");
    return fmi2Error;
#else
    if (!*state) *state = malloc(sizeof(ModelState));
    memcpy(*state, &((Instance *)c)->state, sizeof(ModelState));
    return fmi2OK;
#endif
}
fmi2Status fmi2SetFMUstate(fmi2Component c, fmi2FMUstate state) {
#ifdef MODEL_HAS_NO_STATE
    model_log(c, fmi2Error, "fmi2SetFMUstate: not supported (canGetAndSetFMUstate=false)");
    return fmi2Error;
#else
    memcpy(&((Instance *)c)->state, state, sizeof(ModelState));
    return fmi2OK;
#endif
}
fmi2Status fmi2FreeFMUstate(fmi2Component c, fmi2FMUstate *state) {
    free(*state);
    *state = NULL;
    return fmi2OK;
}
fmi2Status fmi2SerializedFMUstateSize(fmi2Component c, fmi2FMUstate s, size_t *size) {
    model_log(c, fmi2Error, "fmi2SerializedFMUstateSize: not supported");
    return fmi2Error;
}
fmi2Status fmi2SerializeFMUstate(fmi2Component c, fmi2FMUstate s, fmi2Byte b[], size_t n) {
    model_log(c, fmi2Error, "fmi2SerializeFMUstate: not supported");
    return fmi2Error;
}
fmi2Status fmi2DeSerializeFMUstate(fmi2Component c, const fmi2Byte b[], size_t n, fmi2FMUstate *s) {
    model_log(c, fmi2Error, "fmi2DeSerializeFMUstate: not supported");
    return fmi2Error;
}
fmi2Status fmi2GetDirectionalDerivative(fmi2Component c, const fmi2ValueReference u[], size_t nu,
                                        const fmi2ValueReference z[], size_t nz,
                                        const fmi2Real du[], fmi2Real dz[]) {
    model_log(c, fmi2Error, "fmi2GetDirectionalDerivative: not supported");
    return fmi2Error;
}
fmi2Status fmi2SetRealInputDerivatives(fmi2Component c, const fmi2ValueReference vr[], size_t n,
                                       const fmi2Integer order[], const fmi2Real v[]) {
    model_log(c, fmi2Error, "fmi2SetRealInputDerivatives: not supported");
    return fmi2Error;
}
fmi2Status fmi2GetRealOutputDerivatives(fmi2Component c, const fmi2ValueReference vr[], size_t n,
                                        const fmi2Integer order[], fmi2Real v[]) {
    model_log(c, fmi2Error, "fmi2GetRealOutputDerivatives: not supported");
    return fmi2Error;
}

fmi2Status fmi2DoStep(fmi2Component c, fmi2Real t, fmi2Real h, fmi2Boolean no_set_prior) {
    Instance *self = (Instance *)c;
    if (self->state.terminated) {
        model_log(c, fmi2Error, "fmi2DoStep after the model ended the simulation");
        return fmi2Error;
    }
    fmi2Status status = model_step(self, &self->state, t, h);
    if (status <= fmi2Warning) {
        self->state.time = t + h;
        self->state.last_successful_time = t + h;
    }
    model_outputs(self, &self->state);
    return status;
}

fmi2Status fmi2CancelStep(fmi2Component c) { return fmi2Error; }
fmi2Status fmi2GetStatus(fmi2Component c, const fmi2StatusKind s, fmi2Status *value) {
    return fmi2Discard;
}
fmi2Status fmi2GetRealStatus(fmi2Component c, const fmi2StatusKind s, fmi2Real *value) {
    if (s != fmi2LastSuccessfulTime) return fmi2Discard;
    *value = ((Instance *)c)->state.last_successful_time;
    return fmi2OK;
}
fmi2Status fmi2GetIntegerStatus(fmi2Component c, const fmi2StatusKind s, fmi2Integer *value) {
    return fmi2Discard;
}
fmi2Status fmi2GetBooleanStatus(fmi2Component c, const fmi2StatusKind s, fmi2Boolean *value) {
    if (s != fmi2Terminated) return fmi2Discard;
    *value = ((Instance *)c)->state.terminated ? fmi2True : fmi2False;
    return fmi2OK;
}
fmi2Status fmi2GetStringStatus(fmi2Component c, const fmi2StatusKind s, fmi2String *value) {
    return fmi2Discard;
}
