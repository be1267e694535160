/* A minimal FMI 2.0 co-simulation host (the life cycle a C tool runs): load the FMU's
 * binary, instantiate, set up, initialize, step, terminate, free, unload, exit.
 * usage: fmi2_host BINARY RESOURCE_URI GUID IDENTIFIER STEPS STEP_SIZE
 * Exit 0 when every call returned fmi2OK; the FMU's messages go to stdout. */
#include <dlfcn.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

typedef void *fmi2Component;
typedef int fmi2Status;      /* 0 OK, 1 Warning, 2 Discard, 3 Error, 4 Fatal, 5 Pending */
typedef struct {
    void (*logger)(void *, const char *, fmi2Status, const char *, const char *, ...);
    void *(*allocateMemory)(size_t, size_t);
    void (*freeMemory)(void *);
    void (*stepFinished)(void *, fmi2Status);
    void *componentEnvironment;
} fmi2CallbackFunctions;

static void logger(void *environment, const char *instance, fmi2Status status,
                   const char *category, const char *message, ...) {
    va_list arguments;
    (void)environment;
    printf("[%d] %s (%s): ", status, instance, category ? category : "");
    va_start(arguments, message);
    vprintf(message, arguments);
    va_end(arguments);
    printf("\n");
    fflush(stdout);
}

#define LOAD(name) name##_t name = (name##_t)dlsym(library, #name); \
    if (!name) { fprintf(stderr, "no symbol %s\n", #name); return 2; }

typedef fmi2Component (*fmi2Instantiate_t)(const char *, int, const char *, const char *,
                                            const fmi2CallbackFunctions *, int, int);
typedef fmi2Status (*fmi2SetupExperiment_t)(fmi2Component, int, double, double, int, double);
typedef fmi2Status (*fmi2EnterInitializationMode_t)(fmi2Component);
typedef fmi2Status (*fmi2ExitInitializationMode_t)(fmi2Component);
typedef fmi2Status (*fmi2DoStep_t)(fmi2Component, double, double, int);
typedef fmi2Status (*fmi2Terminate_t)(fmi2Component);
typedef void (*fmi2FreeInstance_t)(fmi2Component);

int main(int argc, char **argv) {
    if (argc != 7) {
        fprintf(stderr, "usage: %s BINARY RESOURCE_URI GUID IDENTIFIER STEPS STEP_SIZE\n", argv[0]);
        return 2;
    }
    void *library = dlopen(argv[1], RTLD_NOW | RTLD_LOCAL);
    if (!library) { fprintf(stderr, "dlopen: %s\n", dlerror()); return 2; }
    LOAD(fmi2Instantiate) LOAD(fmi2SetupExperiment) LOAD(fmi2EnterInitializationMode)
    LOAD(fmi2ExitInitializationMode) LOAD(fmi2DoStep) LOAD(fmi2Terminate) LOAD(fmi2FreeInstance)
    fmi2CallbackFunctions callbacks = {logger, calloc, free, NULL, NULL};
    int steps = atoi(argv[5]);
    double step = atof(argv[6]), time = 0.0;
    fmi2Component instance = fmi2Instantiate(argv[4], 1 /* fmi2CoSimulation */, argv[3],
                                             argv[2], &callbacks, 0, 0);
    if (!instance) { fprintf(stderr, "fmi2Instantiate returned NULL\n"); return 3; }
    fmi2Status status = fmi2SetupExperiment(instance, 0, 0.0, 0.0, 0, 0.0);
    if (!status) status = fmi2EnterInitializationMode(instance);
    if (!status) status = fmi2ExitInitializationMode(instance);
    for (int k = 0; k < steps && !status; ++k, time += step)
        status = fmi2DoStep(instance, time, step, 1);
    if (!status) status = fmi2Terminate(instance);
    fmi2FreeInstance(instance);
    if (dlclose(library)) { fprintf(stderr, "dlclose: %s\n", dlerror()); return 4; }
    printf("done: status %d after %.4f s\n", status, time);
    return status ? 5 : 0;
}
