/* TypesCounter: every FMI 2.0 type as input, output and parameter, with event-driven
 * discrete outputs. x' = gain u s(mode) while `enabled` (s = +1, 0, -1 for mode
 * integrate, hold, reverse; exact for inputs held over the step); `level` = floor(x)
 * (a discrete Real that jumps at events), `counter` += increment at every level
 * crossing, `above` = x > threshold, `phase` = rising/falling/idle, and `label` =
 * "<prefix>:<counter>:<tag>". */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>

#include "model.h"

const char *MODEL_GUID = "{hht-corpus-typescounter-1}";

enum { U, X, GAIN, LEVEL, THRESHOLD, X0, INCREMENT, COUNTER, ENABLED, ABOVE, MODE, PHASE,
       PREFIX, LABEL, TAG };
enum { INTEGRATE = 1, HOLD = 2, REVERSE = 3 };
enum { RISING = 1, FALLING = 2, IDLE = 3 };

void model_start(ModelState *s) {
    s->real[U] = 1.0;
    s->real[GAIN] = 2.1;
    s->real[THRESHOLD] = 1.5;
    s->real[X0] = 0.0;
    s->integer[INCREMENT] = 1;
    s->boolean[ENABLED] = 1;
    s->integer[MODE] = INTEGRATE;
    snprintf(s->string[PREFIX], STRING_LENGTH, "n");
    snprintf(s->string[TAG], STRING_LENGTH, "corpus");
    s->real[X] = s->real[X0];
}

void model_initialize(ModelState *s) {
    s->real[X] = s->real[X0];
    s->integer[COUNTER] = 0;
}

static double rate(const ModelState *s) {
    if (!s->boolean[ENABLED]) return 0.0;
    double sign = s->integer[MODE] == INTEGRATE ? 1.0 : s->integer[MODE] == REVERSE ? -1.0 : 0.0;
    return s->real[GAIN] * s->real[U] * sign;
}

void model_outputs(void *instance, ModelState *s) {
    double r = rate(s);
    s->real[LEVEL] = floor(s->real[X]);
    s->boolean[ABOVE] = s->real[X] > s->real[THRESHOLD];
    s->integer[PHASE] = r > 0 ? RISING : r < 0 ? FALLING : IDLE;
    snprintf(s->string[LABEL], STRING_LENGTH, "%.20s:%d:%.20s", s->string[PREFIX],
             s->integer[COUNTER], s->string[TAG]);
}

fmi2Status model_step(void *instance, ModelState *s, double t, double h) {
    double before = floor(s->real[X]);
    s->real[X] += rate(s) * h;
    s->integer[COUNTER] += s->integer[INCREMENT] * (int)fabs(floor(s->real[X]) - before);
    return fmi2OK;
}
