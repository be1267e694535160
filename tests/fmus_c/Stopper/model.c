/* Stopper: x' = u until `end_time`, where the model ends the simulation: the step that
 * crosses it is computed up to end_time, then fmi2DoStep returns fmi2Discard with
 * fmi2Terminated set and fmi2LastSuccessfulTime = end_time (FMI 2.0 §4.2.3). */
#include "model.h"

const char *MODEL_GUID = "{hht-corpus-stopper-1}";

enum { U, X, END_TIME };

void model_start(ModelState *s) {
    s->real[U] = 1.0;
    s->real[END_TIME] = 0.5;
}

void model_initialize(ModelState *s) { s->real[X] = 0.0; }

void model_outputs(void *instance, ModelState *s) {}

fmi2Status model_step(void *instance, ModelState *s, double t, double h) {
    double end = s->real[END_TIME];
    if (t + h > end + 1e-12 * (1.0 + end)) {
        s->real[X] += s->real[U] * (end - t);
        s->time = end;
        s->last_successful_time = end;
        s->terminated = 1;
        model_log(instance, fmi2OK, "end of simulation at t = %g s", end);
        return fmi2Discard;
    }
    s->real[X] += s->real[U] * h;
    return fmi2OK;
}
