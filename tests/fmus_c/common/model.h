/* The interface between tests/fmus_c/common/fmi2_cs.c and one model's model.c. */
#ifndef CORPUS_MODEL_H
#define CORPUS_MODEL_H

#include "fmi2Functions.h"

#define MAX_VARIABLES 16
#define STRING_LENGTH 64

typedef struct {
    double real[MAX_VARIABLES];          /* indexed by value reference */
    int integer[MAX_VARIABLES];          /* Integer and Enumeration */
    int boolean[MAX_VARIABLES];
    char string[MAX_VARIABLES][STRING_LENGTH];
    double time;
    double last_successful_time;
    int terminated;                      /* the model ended the simulation */
} ModelState;

extern const char *MODEL_GUID;
void model_start(ModelState *s);                  /* start values */
void model_initialize(ModelState *s);             /* at fmi2ExitInitializationMode */
void model_outputs(void *instance, ModelState *s);  /* outputs from inputs and state */
fmi2Status model_step(void *instance, ModelState *s, double t, double h);

void model_log(void *instance, fmi2Status status, const char *format, ...);
double model_stop_time(void *instance, int *known);

#endif
