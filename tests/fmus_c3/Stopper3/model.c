/* Stopper3: x' = 1 (exact), and the model ends the simulation (fmi3DoStep's
 * terminateSimulation) at the first step that reaches t = stop_at, logging so once. */
#include "model3.h"

const char *MODEL_TOKEN = "{hht-corpus3-stopper-1}";

enum { X, STOP_AT };

const Variable MODEL_VARIABLES[] = {{1, F64, X, 1}, {2, F64, STOP_AT, 1}};
const size_t MODEL_VARIABLE_COUNT = sizeof MODEL_VARIABLES / sizeof MODEL_VARIABLES[0];

void model_start(ModelState *s) { s->f64[STOP_AT] = 0.5; }
void model_initialize(ModelState *s) { s->f64[X] = 0.0; }
void model_outputs(ModelState *s) {}

fmi3Status model_step(void *instance, ModelState *s, double h, fmi3Boolean *terminate) {
    s->f64[X] += h;
    if (s->time + h >= s->f64[STOP_AT] - 1e-12) {
        *terminate = fmi3True;
        model_log(instance, fmi3OK, "end of simulation at t = %g s", s->time + h);
    }
    return fmi3OK;
}
