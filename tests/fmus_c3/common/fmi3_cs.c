/* A small FMI 3.0 co-simulation runtime for the tests' own C FMUs (tests/corpus_fmus3.py):
 * typed get/set of scalars and arrays by value reference, fmi3DoStep with
 * terminateSimulation, FMU state as a copy of the ModelState. No event mode, no early
 * return, no clocks (the modelDescriptions say so). Written for the tests from the FMI 3.0
 * standard (§2.2, §4); the headers are the Modelica Association's, shipped by fmpy
 * (fmpy/c-code, 2-Clause BSD licence in each header). */
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "model3.h"

typedef struct {
    ModelState state;
    fmi3InstanceEnvironment environment;
    fmi3LogMessageCallback logger;
    char name[128];
    fmi3Boolean logging_on;
} Instance;

void model_log(void *instance, fmi3Status status, const char *format, ...) {
    Instance *self = (Instance *)instance;
    char text[512];
    va_list args;
    va_start(args, format);
    vsnprintf(text, sizeof text, format, args);
    va_end(args);
    if (self->logger && (self->logging_on || status > fmi3OK))
        self->logger(self->environment, status, status > fmi3Warning ? "logStatusError"
                     : "logEvents", text);
}

static const Variable *variable(Instance *self, fmi3ValueReference reference, Kind kind) {
    for (size_t i = 0; i < MODEL_VARIABLE_COUNT; i++)
        if (MODEL_VARIABLES[i].reference == reference)
            return MODEL_VARIABLES[i].kind == kind ? &MODEL_VARIABLES[i] : NULL;
    return NULL;
}

static fmi3Status refuse(Instance *self, fmi3ValueReference reference, const char *what) {
    model_log(self, fmi3Error, "%s: no variable of this type with value reference %u or too "
              "few values", what, reference);
    return fmi3Error;
}

const char *fmi3GetVersion(void) { return fmi3Version; }

fmi3Status fmi3SetDebugLogging(fmi3Instance c, fmi3Boolean on, size_t n,
                               const fmi3String categories[]) {
    ((Instance *)c)->logging_on = on;
    return fmi3OK;
}

fmi3Instance fmi3InstantiateCoSimulation(
    fmi3String name, fmi3String token, fmi3String resources, fmi3Boolean visible,
    fmi3Boolean logging_on, fmi3Boolean event_mode_used, fmi3Boolean early_return_allowed,
    const fmi3ValueReference required[], size_t n_required,
    fmi3InstanceEnvironment environment, fmi3LogMessageCallback logger,
    fmi3IntermediateUpdateCallback intermediate_update) {
    if (!token || strcmp(token, MODEL_TOKEN) != 0 || event_mode_used) return NULL;
    Instance *self = calloc(1, sizeof(Instance));
    if (!self) return NULL;
    self->environment = environment;
    self->logger = logger;
    self->logging_on = logging_on;
    snprintf(self->name, sizeof self->name, "%s", name ? name : "");
    model_start(&self->state);
    model_outputs(&self->state);
    return self;
}

void fmi3FreeInstance(fmi3Instance c) { free(c); }

fmi3Status fmi3EnterInitializationMode(fmi3Instance c, fmi3Boolean tolerance_defined,
                                       fmi3Float64 tolerance, fmi3Float64 start,
                                       fmi3Boolean stop_defined, fmi3Float64 stop) {
    ((Instance *)c)->state.time = start;
    return fmi3OK;
}

fmi3Status fmi3ExitInitializationMode(fmi3Instance c) {
    Instance *self = (Instance *)c;
    model_initialize(&self->state);
    model_outputs(&self->state);
    return fmi3OK;
}

fmi3Status fmi3Terminate(fmi3Instance c) { return fmi3OK; }

fmi3Status fmi3Reset(fmi3Instance c) {
    Instance *self = (Instance *)c;
    memset(&self->state, 0, sizeof self->state);
    model_start(&self->state);
    model_outputs(&self->state);
    return fmi3OK;
}

/* fmi3Get<Type> and fmi3Set<Type> of a fixed-size type stored in ModelState.field */
#define NUMBERS(Type, KIND, field)                                                          \
fmi3Status fmi3Get##Type(fmi3Instance c, const fmi3ValueReference vr[], size_t nvr,         \
                         fmi3##Type values[], size_t n) {                                  \
    Instance *self = (Instance *)c;                                                         \
    size_t k = 0;                                                                           \
    for (size_t i = 0; i < nvr; i++) {                                                      \
        const Variable *v = variable(self, vr[i], KIND);                                    \
        if (!v || k + v->count > n) return refuse(self, vr[i], "fmi3Get" #Type);            \
        for (int j = 0; j < v->count; j++) values[k++] = self->state.field[v->slot + j];    \
    }                                                                                       \
    return k == n ? fmi3OK : refuse(self, 0, "fmi3Get" #Type);                              \
}                                                                                           \
fmi3Status fmi3Set##Type(fmi3Instance c, const fmi3ValueReference vr[], size_t nvr,         \
                         const fmi3##Type values[], size_t n) {                            \
    Instance *self = (Instance *)c;                                                         \
    size_t k = 0;                                                                           \
    for (size_t i = 0; i < nvr; i++) {                                                      \
        const Variable *v = variable(self, vr[i], KIND);                                    \
        if (!v || k + v->count > n) return refuse(self, vr[i], "fmi3Set" #Type);            \
        for (int j = 0; j < v->count; j++) self->state.field[v->slot + j] = values[k++];    \
    }                                                                                       \
    model_outputs(&self->state);                                                            \
    return k == n ? fmi3OK : refuse(self, 0, "fmi3Set" #Type);                              \
}

NUMBERS(Float32, F32, f32)
NUMBERS(Float64, F64, f64)
NUMBERS(Int8, I8, i8)
NUMBERS(UInt8, U8, u8)
NUMBERS(Int16, I16, i16)
NUMBERS(UInt16, U16, u16)
NUMBERS(Int32, I32, i32)
NUMBERS(UInt32, U32, u32)
NUMBERS(Int64, I64, i64)
NUMBERS(UInt64, U64, u64)
NUMBERS(Boolean, BOOL, boolean)

fmi3Status fmi3GetString(fmi3Instance c, const fmi3ValueReference vr[], size_t nvr,
                         fmi3String values[], size_t n) {
    Instance *self = (Instance *)c;
    size_t k = 0;
    for (size_t i = 0; i < nvr; i++) {
        const Variable *v = variable(self, vr[i], STR);
        if (!v || k + v->count > n) return refuse(self, vr[i], "fmi3GetString");
        for (int j = 0; j < v->count; j++) values[k++] = self->state.str[v->slot + j];
    }
    return fmi3OK;
}

fmi3Status fmi3SetString(fmi3Instance c, const fmi3ValueReference vr[], size_t nvr,
                         const fmi3String values[], size_t n) {
    Instance *self = (Instance *)c;
    size_t k = 0;
    for (size_t i = 0; i < nvr; i++) {
        const Variable *v = variable(self, vr[i], STR);
        if (!v || k + v->count > n) return refuse(self, vr[i], "fmi3SetString");
        for (int j = 0; j < v->count; j++)
            snprintf(self->state.str[v->slot + j], TEXT_LENGTH, "%s", values[k++]);
    }
    model_outputs(&self->state);
    return fmi3OK;
}

fmi3Status fmi3GetBinary(fmi3Instance c, const fmi3ValueReference vr[], size_t nvr,
                         size_t sizes[], fmi3Binary values[], size_t n) {
    Instance *self = (Instance *)c;
    size_t k = 0;
    for (size_t i = 0; i < nvr; i++) {
        const Variable *v = variable(self, vr[i], BIN);
        if (!v || k + v->count > n) return refuse(self, vr[i], "fmi3GetBinary");
        for (int j = 0; j < v->count; j++, k++) {
            values[k] = self->state.bin[v->slot + j];
            sizes[k] = self->state.bin_size[v->slot + j];
        }
    }
    return fmi3OK;
}

fmi3Status fmi3SetBinary(fmi3Instance c, const fmi3ValueReference vr[], size_t nvr,
                         const size_t sizes[], const fmi3Binary values[], size_t n) {
    Instance *self = (Instance *)c;
    size_t k = 0;
    for (size_t i = 0; i < nvr; i++) {
        const Variable *v = variable(self, vr[i], BIN);
        if (!v || k + v->count > n) return refuse(self, vr[i], "fmi3SetBinary");
        for (int j = 0; j < v->count; j++, k++) {
            if (sizes[k] > TEXT_LENGTH) return refuse(self, vr[i], "fmi3SetBinary (too long)");
            memcpy(self->state.bin[v->slot + j], values[k], sizes[k]);
            self->state.bin_size[v->slot + j] = sizes[k];
        }
    }
    model_outputs(&self->state);
    return fmi3OK;
}

fmi3Status fmi3DoStep(fmi3Instance c, fmi3Float64 t, fmi3Float64 h,
                      fmi3Boolean no_set_state_prior, fmi3Boolean *event_handling_needed,
                      fmi3Boolean *terminate, fmi3Boolean *early_return,
                      fmi3Float64 *last_successful_time) {
    Instance *self = (Instance *)c;
    *event_handling_needed = fmi3False;
    *early_return = fmi3False;
    *terminate = fmi3False;
    self->state.time = t;
    fmi3Status status = model_step(self, &self->state, h, terminate);
    if (status <= fmi3Warning) self->state.time = t + h;
    *last_successful_time = self->state.time;
    model_outputs(&self->state);
    return status;
}

fmi3Status fmi3GetFMUState(fmi3Instance c, fmi3FMUState *state) {
    ModelState *copy = *state ? (ModelState *)*state : malloc(sizeof(ModelState));
    if (!copy) return fmi3Error;
    *copy = ((Instance *)c)->state;
    *state = copy;
    return fmi3OK;
}

fmi3Status fmi3SetFMUState(fmi3Instance c, fmi3FMUState state) {
    ((Instance *)c)->state = *(ModelState *)state;
    return fmi3OK;
}

fmi3Status fmi3FreeFMUState(fmi3Instance c, fmi3FMUState *state) {
    free(*state);
    *state = NULL;
    return fmi3OK;
}
