/* The interface between tests/fmus_c3/common/fmi3_cs.c and one model's model.c: the
 * model's values live in typed arrays of a ModelState; MODEL_VARIABLES maps each value
 * reference to its type, its first slot and its number of values (an array: several). */
#ifndef CORPUS_MODEL3_H
#define CORPUS_MODEL3_H

#include <stddef.h>
#include <stdint.h>

#include "fmi3Functions.h"

#define SLOTS 16
#define TEXT_LENGTH 64

typedef enum { F32, F64, I8, U8, I16, U16, I32, U32, I64, U64, BOOL, STR, BIN } Kind;

typedef struct {
    fmi3ValueReference reference;
    Kind kind;
    int slot;
    int count;
} Variable;

typedef struct {
    fmi3Float32 f32[SLOTS];
    fmi3Float64 f64[SLOTS];
    fmi3Int8 i8[SLOTS];
    fmi3UInt8 u8[SLOTS];
    fmi3Int16 i16[SLOTS];
    fmi3UInt16 u16[SLOTS];
    fmi3Int32 i32[SLOTS];
    fmi3UInt32 u32[SLOTS];
    fmi3Int64 i64[SLOTS];
    fmi3UInt64 u64[SLOTS];
    fmi3Boolean boolean[SLOTS];
    char str[SLOTS][TEXT_LENGTH];
    fmi3Byte bin[SLOTS][TEXT_LENGTH];
    size_t bin_size[SLOTS];
    double time;
} ModelState;

extern const char *MODEL_TOKEN;
extern const Variable MODEL_VARIABLES[];
extern const size_t MODEL_VARIABLE_COUNT;
void model_start(ModelState *s);                  /* start values */
void model_initialize(ModelState *s);             /* at fmi3ExitInitializationMode */
void model_outputs(ModelState *s);                /* outputs from inputs and state */
/* one step of h from s->time; *terminate: the model ends the simulation */
fmi3Status model_step(void *instance, ModelState *s, double h, fmi3Boolean *terminate);

void model_log(void *instance, fmi3Status status, const char *format, ...);

#endif
