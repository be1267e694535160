/* StepLimited: x' = u; a step longer than `max_step` is refused with fmi2Discard and the
 * state left as it was (not a termination: fmi2Terminated stays false), so a master
 * with rollback must retry it shorter. Built twice: as StepLimited, and with
 * MODEL_HAS_NO_STATE as FixedStepOnly (no FMU state, no variable steps, `steps` counts
 * them and a step of another size than the first is an fmi2Error, except the last one,
 * which may end early at the stop time). */
#include <math.h>

#include "model.h"

#ifdef MODEL_HAS_NO_STATE
const char *MODEL_GUID = "{hht-corpus-fixedsteponly-1}";
#else
const char *MODEL_GUID = "{hht-corpus-steplimited-1}";
#endif

enum { U, X, MAX_STEP, FIRST_STEP };
enum { STEPS = 4 };

void model_start(ModelState *s) {
    s->real[U] = 1.0;
#ifdef MODEL_HAS_NO_STATE
    s->real[MAX_STEP] = 1.0;
#else
    s->real[MAX_STEP] = 0.01;
#endif
}

void model_initialize(ModelState *s) { s->real[X] = 0.0; }

void model_outputs(void *instance, ModelState *s) {}

fmi2Status model_step(void *instance, ModelState *s, double t, double h) {
    if (h > s->real[MAX_STEP] * (1.0 + 1e-12)) return fmi2Discard;
#ifdef MODEL_HAS_NO_STATE
    int known;
    double stop = model_stop_time(instance, &known);
    if (s->integer[STEPS] == 0) {
        s->real[FIRST_STEP] = h;
    } else if (fabs(h - s->real[FIRST_STEP]) > 1e-9 * s->real[FIRST_STEP]
               && !(known && fabs(t + h - stop) < 1e-9 && h < s->real[FIRST_STEP])) {
        model_log(instance, fmi2Error, "step %g s at t = %g s: this FMU only takes its first "
                  "step size %g s (canHandleVariableCommunicationStepSize=false)", h, t,
                  s->real[FIRST_STEP]);
        return fmi2Error;
    }
    s->integer[STEPS] += 1;
#endif
    s->real[X] += s->real[U] * h;
    return fmi2OK;
}
