/* A plain C importer of the two FMUs' binaries, built for Linux (dlopen) and for Windows
 * (LoadLibrary, run under wine) by tests/win64.rs, which compares what the two write.
 *
 * It runs the closed loop of the README example (60 s, h = 5 ms, WoB ramped to 15 t over the
 * first 40 s, omega_R_op = 6.283 rad/s), and exercises the FMU state calls: the state of
 * both FMUs at 30 s is taken with fmi2GetFMUstate and serialized; the run is continued
 * twice from there, once after fmi2SetFMUstate of the kept state and once after
 * fmi2DeSerializeFMUstate of the bytes; and the refusals of a wrong GUID (fmi2Instantiate)
 * and of the plant's serialized state offered to the controller (fmi2DeSerializeFMUstate).
 *
 * Usage: closed_loop PLANT_LIB CONTROLLER_LIB PLANT_GUID CONTROLLER_GUID LOOP_VRS
 *        PLANT_REALS PLANT_BOOLS CONTROLLER_REALS CONTROLLER_INTEGERS OUT_FILE
 * LOOP_VRS: the value references p.m_1R,p.WoB,p.omega_1,p.m_1,c.omega_R_op,c.omega_1,c.m_1,
 * c.m_1R; the other lists: the value references to report (comma-separated). Every value
 * is written as "<label> <fmu>.<vr> <%.17g> <IEEE bits in hex>", every call status as
 * "<label> <status>"; the exit code is 0 when the program ran to its end.
 *
 * The FMI 2.0 types are declared here (fmi2TypesPlatform.h, "default" platform) so that the
 * program needs nothing but a C compiler. */
#include <inttypes.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#ifdef _WIN32
#include <windows.h>
typedef HMODULE lib_t;
static lib_t lib_open(const char *p) { return LoadLibraryA(p); }
static void *lib_sym(lib_t l, const char *s) { return (void *)GetProcAddress(l, s); }
#else
#include <dlfcn.h>
typedef void *lib_t;
static lib_t lib_open(const char *p) { return dlopen(p, RTLD_NOW | RTLD_LOCAL); }
static void *lib_sym(lib_t l, const char *s) { return dlsym(l, s); }
#endif

typedef void *fmi2Component;
typedef void *fmi2ComponentEnvironment;
typedef void *fmi2FMUstate;
typedef unsigned int fmi2ValueReference;
typedef double fmi2Real;
typedef int fmi2Integer;
typedef int fmi2Boolean;
typedef char fmi2Byte;
typedef const char *fmi2String;
typedef int fmi2Status; /* fmi2OK = 0, fmi2Warning, fmi2Discard, fmi2Error, fmi2Fatal */
enum { fmi2CoSimulation = 1 };
enum { fmi2DoStepStatus = 0, fmi2LastSuccessfulTime = 2 };

typedef struct {
    void (*logger)(fmi2ComponentEnvironment, fmi2String, fmi2Status, fmi2String, fmi2String, ...);
    void *(*allocateMemory)(size_t, size_t);
    void (*freeMemory)(void *);
    void (*stepFinished)(fmi2ComponentEnvironment, fmi2Status);
    fmi2ComponentEnvironment componentEnvironment;
} fmi2CallbackFunctions;

typedef struct {
    const char *name;
    lib_t lib;
    fmi2Component (*instantiate)(fmi2String, int, fmi2String, fmi2String,
                                 const fmi2CallbackFunctions *, fmi2Boolean, fmi2Boolean);
    void (*free_instance)(fmi2Component);
    fmi2Status (*set_debug_logging)(fmi2Component, fmi2Boolean, size_t, const fmi2String *);
    fmi2Status (*setup)(fmi2Component, fmi2Boolean, fmi2Real, fmi2Real, fmi2Boolean, fmi2Real);
    fmi2Status (*enter)(fmi2Component);
    fmi2Status (*exit)(fmi2Component);
    fmi2Status (*terminate)(fmi2Component);
    fmi2Status (*get_real)(fmi2Component, const fmi2ValueReference *, size_t, fmi2Real *);
    fmi2Status (*set_real)(fmi2Component, const fmi2ValueReference *, size_t, const fmi2Real *);
    fmi2Status (*get_integer)(fmi2Component, const fmi2ValueReference *, size_t, fmi2Integer *);
    fmi2Status (*get_boolean)(fmi2Component, const fmi2ValueReference *, size_t, fmi2Boolean *);
    fmi2Status (*do_step)(fmi2Component, fmi2Real, fmi2Real, fmi2Boolean);
    fmi2Status (*get_state)(fmi2Component, fmi2FMUstate *);
    fmi2Status (*set_state)(fmi2Component, fmi2FMUstate);
    fmi2Status (*free_state)(fmi2Component, fmi2FMUstate *);
    fmi2Status (*state_size)(fmi2Component, fmi2FMUstate, size_t *);
    fmi2Status (*serialize)(fmi2Component, fmi2FMUstate, fmi2Byte *, size_t);
    fmi2Status (*deserialize)(fmi2Component, const fmi2Byte *, size_t, fmi2FMUstate *);
    fmi2Status (*get_status)(fmi2Component, int, fmi2Status *);
    fmi2Status (*get_real_status)(fmi2Component, int, fmi2Real *);
} Api;

static FILE *out;
static char last_log[1024];

static void fail(const char *what) {
    fprintf(stderr, "closed_loop: %s\n", what);
    if (out) {
        fprintf(out, "failed %s\n", what);
        fclose(out);
    }
    exit(1);
}

static void logger(fmi2ComponentEnvironment env, fmi2String name, fmi2Status status,
                   fmi2String category, fmi2String message, ...) {
    va_list ap;
    (void)env;
    (void)name;
    (void)status;
    (void)category;
    va_start(ap, message);
    vsnprintf(last_log, sizeof last_log, message, ap);
    va_end(ap);
}

static const fmi2CallbackFunctions callbacks = {logger, calloc, free, NULL, NULL};

static void *need(lib_t l, const char *s) {
    void *p = lib_sym(l, s);
    if (!p) fail(s);
    return p;
}

static Api load(const char *name, const char *path) {
    Api a;
    a.name = name;
    a.lib = lib_open(path);
    if (!a.lib) fail(path);
#define SYM(field, sym) *(void **)(&a.field) = need(a.lib, sym)
    SYM(instantiate, "fmi2Instantiate");
    SYM(free_instance, "fmi2FreeInstance");
    SYM(set_debug_logging, "fmi2SetDebugLogging");
    SYM(setup, "fmi2SetupExperiment");
    SYM(enter, "fmi2EnterInitializationMode");
    SYM(exit, "fmi2ExitInitializationMode");
    SYM(terminate, "fmi2Terminate");
    SYM(get_real, "fmi2GetReal");
    SYM(set_real, "fmi2SetReal");
    SYM(get_integer, "fmi2GetInteger");
    SYM(get_boolean, "fmi2GetBoolean");
    SYM(do_step, "fmi2DoStep");
    SYM(get_state, "fmi2GetFMUstate");
    SYM(set_state, "fmi2SetFMUstate");
    SYM(free_state, "fmi2FreeFMUstate");
    SYM(state_size, "fmi2SerializedFMUstateSize");
    SYM(serialize, "fmi2SerializeFMUstate");
    SYM(deserialize, "fmi2DeSerializeFMUstate");
    SYM(get_status, "fmi2GetStatus");
    SYM(get_real_status, "fmi2GetRealStatus");
#undef SYM
    return a;
}

static void check(fmi2Status s, const char *what) {
    if (s != 0) {
        char msg[1200];
        snprintf(msg, sizeof msg, "%s returned %d (log: %s)", what, s, last_log);
        fail(msg);
    }
}

/* a comma-separated list of value references */
static size_t parse_vrs(const char *s, fmi2ValueReference *vr, size_t cap) {
    size_t n = 0;
    while (*s && n < cap) {
        char *end;
        vr[n++] = (fmi2ValueReference)strtoul(s, &end, 10);
        if (end == s) fail("bad value reference list");
        s = *end == ',' ? end + 1 : end;
    }
    return n;
}

static uint64_t bits(double x) {
    uint64_t b;
    memcpy(&b, &x, sizeof b);
    return b;
}

static uint64_t fnv1a(const fmi2Byte *p, size_t n) {
    uint64_t h = 0xcbf29ce484222325ULL;
    size_t i;
    for (i = 0; i < n; i++) {
        h ^= (unsigned char)p[i];
        h *= 0x100000001b3ULL;
    }
    return h;
}

#define MAX_VR 256
typedef struct {
    fmi2ValueReference reals[MAX_VR], ints[MAX_VR];
    size_t n_reals, n_ints;
    int ints_are_booleans;
} Report;

static void report(const char *label, const Api *a, fmi2Component c, const Report *r) {
    size_t i;
    for (i = 0; i < r->n_reals; i++) {
        fmi2Real v;
        check(a->get_real(c, &r->reals[i], 1, &v), "fmi2GetReal");
        fprintf(out, "%s %s.%u %.17g %016" PRIx64 "\n", label, a->name, r->reals[i], v,
                bits(v));
    }
    for (i = 0; i < r->n_ints; i++) {
        fmi2Integer v;
        if (r->ints_are_booleans)
            check(a->get_boolean(c, &r->ints[i], 1, &v), "fmi2GetBoolean");
        else
            check(a->get_integer(c, &r->ints[i], 1, &v), "fmi2GetInteger");
        fprintf(out, "%s %s.%u %d\n", label, a->name, r->ints[i], v);
    }
}

/* the loop's value references */
enum { P_M_1R, P_WOB, P_OMEGA_1, P_M_1, C_OMEGA_R_OP, C_OMEGA_1, C_M_1, C_M_1R, N_LOOP };

static const double H = 0.005, OMEGA_R_OP = 6.283;
static const fmi2String error_category = "logStatusError";

/* steps k0 .. k1 - 1 of the README example's closed loop */
static void run(const Api *p, fmi2Component pc, const Api *c, fmi2Component cc,
                const fmi2ValueReference *vr, int k0, int k1) {
    int k;
    for (k = k0; k < k1; k++) {
        double y[2], u_c[3], m_1R, u_p[2], wob = 15.0 * (k * H) / 40.0;
        check(p->get_real(pc, &vr[P_OMEGA_1], 1, &y[0]), "plant fmi2GetReal");
        check(p->get_real(pc, &vr[P_M_1], 1, &y[1]), "plant fmi2GetReal");
        u_c[0] = OMEGA_R_OP;
        u_c[1] = y[0];
        u_c[2] = y[1];
        check(c->set_real(cc, &vr[C_OMEGA_R_OP], 1, &u_c[0]), "controller fmi2SetReal");
        check(c->set_real(cc, &vr[C_OMEGA_1], 1, &u_c[1]), "controller fmi2SetReal");
        check(c->set_real(cc, &vr[C_M_1], 1, &u_c[2]), "controller fmi2SetReal");
        check(c->get_real(cc, &vr[C_M_1R], 1, &m_1R), "controller fmi2GetReal");
        u_p[0] = m_1R;
        u_p[1] = wob < 15.0 ? wob : 15.0;
        check(p->set_real(pc, &vr[P_M_1R], 1, &u_p[0]), "plant fmi2SetReal");
        check(p->set_real(pc, &vr[P_WOB], 1, &u_p[1]), "plant fmi2SetReal");
        check(p->do_step(pc, k * H, H, 1), "plant fmi2DoStep");
        check(c->do_step(cc, k * H, H, 1), "controller fmi2DoStep");
    }
}

static fmi2Component start(const Api *a, const char *guid) {
    fmi2Component c = a->instantiate(a->name, fmi2CoSimulation, guid, "file:///unused",
                                     &callbacks, 0, 0);
    if (!c) fail("fmi2Instantiate");
    check(a->setup(c, 0, 0.0, 0.0, 0, 0.0), "fmi2SetupExperiment");
    check(a->enter(c), "fmi2EnterInitializationMode");
    check(a->exit(c), "fmi2ExitInitializationMode");
    return c;
}

/* serialized form of a state, in a malloc'ed buffer */
static fmi2Byte *serialize(const Api *a, fmi2Component c, fmi2FMUstate s, size_t *n) {
    fmi2Byte *buf;
    check(a->state_size(c, s, n), "fmi2SerializedFMUstateSize");
    buf = malloc(*n);
    if (!buf) fail("out of memory");
    check(a->serialize(c, s, buf, *n), "fmi2SerializeFMUstate");
    return buf;
}

static void status_after_restore(const char *label, const Api *a, fmi2Component c) {
    fmi2Status st = -1, s1, s2;
    fmi2Real t = -1.0;
    s1 = a->get_status(c, fmi2DoStepStatus, &st);
    s2 = a->get_real_status(c, fmi2LastSuccessfulTime, &t);
    fprintf(out, "%s %s.fmi2GetStatus %d %d\n", label, a->name, s1, st);
    fprintf(out, "%s %s.fmi2GetRealStatus %d %.17g\n", label, a->name, s2, t);
}

int main(int argc, char **argv) {
    Api p, c;
    fmi2Component pc, cc, bad;
    fmi2ValueReference loop[MAX_VR];
    Report rp, rc;
    fmi2FMUstate sp = NULL, sc = NULL, dp = NULL, dc = NULL, refused = NULL;
    fmi2Byte *bp, *bc;
    size_t np, nc;
    const int half = 6000, end = 12000; /* 30 s and 60 s of 5 ms steps */

    if (argc != 11) {
        fprintf(stderr, "usage: see the comment at the top of closed_loop.c\n");
        return 2;
    }
    out = fopen(argv[10], "w");
    if (!out) fail(argv[10]);
    p = load("plant", argv[1]);
    c = load("controller", argv[2]);
    if (parse_vrs(argv[5], loop, MAX_VR) != N_LOOP) fail("LOOP_VRS needs 8 entries");
    rp.n_reals = parse_vrs(argv[6], rp.reals, MAX_VR);
    rp.n_ints = parse_vrs(argv[7], rp.ints, MAX_VR);
    rp.ints_are_booleans = 1;
    rc.n_reals = parse_vrs(argv[8], rc.reals, MAX_VR);
    rc.n_ints = parse_vrs(argv[9], rc.ints, MAX_VR);
    rc.ints_are_booleans = 0;

    /* a wrong GUID is refused with a message */
    last_log[0] = 0;
    bad = p.instantiate("plant", fmi2CoSimulation, "{00000000-0000-0000-0000-000000000000}",
                        "file:///unused", &callbacks, 0, 1);
    fprintf(out, "wrong_guid plant.instance %s\n", bad ? "created" : "NULL");
    fprintf(out, "wrong_guid plant.log %s\n", last_log);

    pc = start(&p, argv[3]);
    cc = start(&c, argv[4]);
    report("initial", &p, pc, &rp);
    report("initial", &c, cc, &rc);

    run(&p, pc, &c, cc, loop, 0, half);
    check(p.get_state(pc, &sp), "plant fmi2GetFMUstate");
    check(c.get_state(cc, &sc), "controller fmi2GetFMUstate");
    bp = serialize(&p, pc, sp, &np);
    bc = serialize(&c, cc, sc, &nc);
    fprintf(out, "serialized plant.bytes %lu %016" PRIx64 "\n", (unsigned long)np, fnv1a(bp, np));
    fprintf(out, "serialized controller.bytes %lu %016" PRIx64 "\n", (unsigned long)nc,
            fnv1a(bc, nc));
    report("half", &p, pc, &rp);
    report("half", &c, cc, &rc);

    run(&p, pc, &c, cc, loop, half, end);
    report("final", &p, pc, &rp);
    report("final", &c, cc, &rc);

    /* back to 30 s from the kept states */
    check(p.set_state(pc, sp), "plant fmi2SetFMUstate");
    check(c.set_state(cc, sc), "controller fmi2SetFMUstate");
    status_after_restore("set_state", &p, pc);
    status_after_restore("set_state", &c, cc);
    run(&p, pc, &c, cc, loop, half, end);
    report("after_set_state", &p, pc, &rp);
    report("after_set_state", &c, cc, &rc);

    /* back to 30 s from the serialized bytes */
    check(p.deserialize(pc, bp, np, &dp), "plant fmi2DeSerializeFMUstate");
    check(c.deserialize(cc, bc, nc, &dc), "controller fmi2DeSerializeFMUstate");
    check(p.set_state(pc, dp), "plant fmi2SetFMUstate");
    check(c.set_state(cc, dc), "controller fmi2SetFMUstate");
    status_after_restore("deserialized", &p, pc);
    status_after_restore("deserialized", &c, cc);
    run(&p, pc, &c, cc, loop, half, end);
    report("after_deserialize", &p, pc, &rp);
    report("after_deserialize", &c, cc, &rc);

    /* the plant's bytes are not a state of the controller */
    check(c.set_debug_logging(cc, 1, 1, &error_category), "fmi2SetDebugLogging");
    last_log[0] = 0;
    fprintf(out, "foreign_state controller.status %d\n",
            c.deserialize(cc, bp, np, &refused));
    fprintf(out, "foreign_state controller.log %s\n", last_log);

    check(p.free_state(pc, &sp), "fmi2FreeFMUstate");
    check(p.free_state(pc, &dp), "fmi2FreeFMUstate");
    check(c.free_state(cc, &dc), "fmi2FreeFMUstate");
    check(c.free_state(cc, &sc), "fmi2FreeFMUstate");
    free(bp);
    free(bc);
    p.free_instance(pc);
    c.free_instance(cc);
    fprintf(out, "done\n");
    fclose(out);
    return 0;
}
