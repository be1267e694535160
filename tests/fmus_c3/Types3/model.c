/* Types3: every FMI 3.0 variable type a co-simulation moves (Float32, Float64, Int8..UInt64,
 * Boolean, String, Binary, arrays) around a stateful integrator with event-driven discrete
 * outputs. x' = gain u while `enabled` (exact for the input held over the step);
 * `counter` = number of integers x has crossed; the IntN outputs are their inputs plus
 * `counter` (start values near each type's limits); x32 = (float)x * scale in Float32
 * arithmetic; xw = x w (Float64[3]); grid = counter [1 2; 3 4] (Int16[2,2]); `above` = x >
 * threshold; label = "<prefix>:<counter>"; digest = key XOR counter, then counter (Binary). */
#include <math.h>
#include <stdio.h>

#include "model3.h"

const char *MODEL_TOKEN = "{hht-corpus3-types-1}";

enum { U, X, GAIN, THRESHOLD, X0, W, XW = W + 3 };               /* f64 slots */
enum { SCALE, X32 };                                              /* f32 slots */
enum { IN, OUT };                                                 /* integer slots */
enum { ENABLED, ABOVE };                                          /* boolean slots */
enum { PREFIX, LABEL };                                           /* string slots */
enum { KEY, DIGEST };                                             /* binary slots */
enum { GRID = 1 };                                                /* i16 slots after IN, OUT */

const Variable MODEL_VARIABLES[] = {
    {1, F64, U, 1}, {2, F64, X, 1}, {3, F64, GAIN, 1}, {4, F32, SCALE, 1},
    {5, F32, X32, 1}, {6, F64, W, 3}, {7, F64, XW, 3}, {8, I32, 2, 1},
    {10, I8, IN, 1}, {11, U8, IN, 1}, {12, I16, IN, 1}, {13, U16, IN, 1},
    {14, I32, IN, 1}, {15, U32, IN, 1}, {16, I64, IN, 1}, {17, U64, IN, 1},
    {20, I8, OUT, 1}, {21, U8, OUT, 1}, {22, I16, OUT, 1}, {23, U16, OUT, 1},
    {24, I32, OUT, 1}, {25, U32, OUT, 1}, {26, I64, OUT, 1}, {27, U64, OUT, 1},
    {30, BOOL, ENABLED, 1}, {31, BOOL, ABOVE, 1}, {32, F64, THRESHOLD, 1},
    {40, STR, PREFIX, 1}, {41, STR, LABEL, 1}, {50, BIN, KEY, 1}, {51, BIN, DIGEST, 1},
    {60, I16, GRID + 1, 4}, {61, F64, X0, 1},
};
const size_t MODEL_VARIABLE_COUNT = sizeof MODEL_VARIABLES / sizeof MODEL_VARIABLES[0];

#define COUNTER i32[2]

void model_start(ModelState *s) {
    s->f64[U] = 1.0;
    s->f64[GAIN] = 2.5;
    s->f64[THRESHOLD] = 1.5;
    s->f64[X0] = 0.0;
    for (int k = 0; k < 3; k++) s->f64[W + k] = k + 1.0;
    s->f32[SCALE] = 0.1f;
    s->i8[IN] = -100;
    s->u8[IN] = 250;
    s->i16[IN] = -32000;
    s->u16[IN] = 65000;
    s->i32[IN] = -2000000000;
    s->u32[IN] = 4000000000u;
    s->i64[IN] = INT64_MIN + 7;
    s->u64[IN] = UINT64_MAX - 1000;
    s->boolean[ENABLED] = fmi3True;
    snprintf(s->str[PREFIX], TEXT_LENGTH, "n");
    s->bin[KEY][0] = 0x0a;
    s->bin[KEY][1] = 0x0b;
    s->bin[KEY][2] = 0x0c;
    s->bin_size[KEY] = 3;
    s->f64[X] = s->f64[X0];
}

void model_initialize(ModelState *s) {
    s->f64[X] = s->f64[X0];
    s->COUNTER = 0;
}

void model_outputs(ModelState *s) {
    int n = s->COUNTER;
    s->f32[X32] = (float)s->f64[X] * s->f32[SCALE];
    for (int k = 0; k < 3; k++) s->f64[XW + k] = s->f64[X] * s->f64[W + k];
    s->i8[OUT] = (fmi3Int8)(s->i8[IN] + n);
    s->u8[OUT] = (fmi3UInt8)(s->u8[IN] + n);
    s->i16[OUT] = (fmi3Int16)(s->i16[IN] + n);
    s->u16[OUT] = (fmi3UInt16)(s->u16[IN] + n);
    s->i32[OUT] = s->i32[IN] + n;
    s->u32[OUT] = s->u32[IN] + (fmi3UInt32)n;
    s->i64[OUT] = s->i64[IN] + n;
    s->u64[OUT] = s->u64[IN] + (fmi3UInt64)n;
    for (int k = 0; k < 4; k++) s->i16[GRID + 1 + k] = (fmi3Int16)(n * (k + 1));
    s->boolean[ABOVE] = s->f64[X] > s->f64[THRESHOLD];
    snprintf(s->str[LABEL], TEXT_LENGTH, "%.20s:%d", s->str[PREFIX], n);
    size_t size = s->bin_size[KEY] < TEXT_LENGTH - 1 ? s->bin_size[KEY] : TEXT_LENGTH - 1;
    for (size_t k = 0; k < size; k++) s->bin[DIGEST][k] = s->bin[KEY][k] ^ (fmi3Byte)n;
    s->bin[DIGEST][size] = (fmi3Byte)n;
    s->bin_size[DIGEST] = size + 1;
}

fmi3Status model_step(void *instance, ModelState *s, double h, fmi3Boolean *terminate) {
    double before = floor(s->f64[X]);
    if (s->boolean[ENABLED]) s->f64[X] += s->f64[GAIN] * s->f64[U] * h;
    s->COUNTER += (int)fabs(floor(s->f64[X]) - before);
    return fmi3OK;
}
