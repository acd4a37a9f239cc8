/* Leaves FMU states to fmi2FreeInstance, for a leak check under valgrind (tests/reliability.rs,
 * `fmu_states_are_freed_with_their_instance_under_valgrind`): an instance of the FMU binary
 * LIB is made, initialized and stepped; three FMU states are taken (one of them through
 * fmi2DeSerializeFMUstate), one is freed, and the handles of the other two are forgotten
 * before fmi2FreeInstance, so that a state the instance did not free is a block nothing
 * points to: "definitely lost" for valgrind.
 *
 * Usage: state_leak LIB GUID; exit code 0 when every call answered fmi2OK. */
#include <dlfcn.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

typedef void *fmi2Component;
typedef void *fmi2FMUstate;
typedef int fmi2Status;
typedef char fmi2Byte;
typedef struct {
    void (*logger)(void *, const char *, fmi2Status, const char *, const char *, ...);
    void *(*allocateMemory)(size_t, size_t);
    void (*freeMemory)(void *);
    void (*stepFinished)(void *, fmi2Status);
    void *componentEnvironment;
} fmi2CallbackFunctions;

static void logger(void *env, const char *name, fmi2Status s, const char *cat, const char *fmt,
                   ...) {
    va_list ap;
    (void)env;
    fprintf(stderr, "%s [%s] %d: ", name, cat, s);
    va_start(ap, fmt);
    vfprintf(stderr, fmt, ap);
    va_end(ap);
    fputc('\n', stderr);
}

typedef fmi2Component (*Instantiate)(const char *, int, const char *, const char *,
                                     const fmi2CallbackFunctions *, int, int);
typedef fmi2Status (*Setup)(fmi2Component, int, double, double, int, double);
typedef fmi2Status (*Simple)(fmi2Component);
typedef fmi2Status (*DoStep)(fmi2Component, double, double, int);
typedef fmi2Status (*StateSlot)(fmi2Component, fmi2FMUstate *);
typedef fmi2Status (*Size)(fmi2Component, fmi2FMUstate, size_t *);
typedef fmi2Status (*Serialize)(fmi2Component, fmi2FMUstate, fmi2Byte *, size_t);
typedef fmi2Status (*DeSerialize)(fmi2Component, const fmi2Byte *, size_t, fmi2FMUstate *);
typedef void (*Free)(fmi2Component);

#define SYM(T, n)                                                                          \
    T n = (T)dlsym(lib, #n);                                                               \
    if (!n) {                                                                              \
        fprintf(stderr, "no %s\n", #n);                                                    \
        return 2;                                                                          \
    }
#define OK(call)                                                                           \
    if ((call) != 0) {                                                                     \
        fprintf(stderr, "%s failed\n", #call);                                             \
        return 1;                                                                          \
    }

int main(int argc, char **argv) {
    void *lib;
    fmi2Component c;
    fmi2FMUstate a = NULL, b = NULL, d = NULL;
    size_t size = 0;
    fmi2Byte *bytes;
    fmi2CallbackFunctions cb = {logger, calloc, free, NULL, NULL};
    if (argc != 3) return 2;
    lib = dlopen(argv[1], RTLD_NOW | RTLD_LOCAL);
    if (!lib) { fprintf(stderr, "%s\n", dlerror()); return 2; }
    {
        SYM(Instantiate, fmi2Instantiate)
        SYM(Setup, fmi2SetupExperiment)
        SYM(Simple, fmi2EnterInitializationMode)
        SYM(Simple, fmi2ExitInitializationMode)
        SYM(DoStep, fmi2DoStep)
        SYM(StateSlot, fmi2GetFMUstate)
        SYM(StateSlot, fmi2FreeFMUstate)
        SYM(Size, fmi2SerializedFMUstateSize)
        SYM(Serialize, fmi2SerializeFMUstate)
        SYM(DeSerialize, fmi2DeSerializeFMUstate)
        SYM(Free, fmi2FreeInstance)
        c = fmi2Instantiate("leak", 1, argv[2], "", &cb, 0, 0);
        if (!c) return 1;
        OK(fmi2SetupExperiment(c, 0, 0.0, 0.0, 0, 0.0))
        OK(fmi2EnterInitializationMode(c))
        OK(fmi2ExitInitializationMode(c))
        OK(fmi2DoStep(c, 0.0, 0.01, 1))
        OK(fmi2GetFMUstate(c, &a))
        OK(fmi2GetFMUstate(c, &b))
        OK(fmi2SerializedFMUstateSize(c, a, &size))
        bytes = malloc(size);
        OK(fmi2SerializeFMUstate(c, a, bytes, size))
        OK(fmi2DeSerializeFMUstate(c, bytes, size, &d))
        free(bytes);
        OK(fmi2FreeFMUstate(c, &b))
        /* a and d are the instance's to free: forget them */
        a = d = NULL;
        fmi2FreeInstance(c);
    }
    /* the library stays loaded (as in most importers): its own static data is reachable */
    return a == NULL && d == NULL ? 0 : 1;
}
