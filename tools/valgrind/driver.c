/* Memcheck driver: loads the FMU's shared library with dlopen and runs N
 * cycles of instantiate -> initialize -> 100 steps -> get/serialize/deserialize/set
 * FMU state -> a few refused calls -> terminate -> free, through the FMI 2.0 C API only.
 *
 * usage: driver LIBRARY RESOURCE_URI GUID [CYCLES]   (RAE_DLCLOSE=1: dlclose at the end)
 * Exit 0 when every call returned what FMI requires; valgrind judges the memory. */
#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "../fmi2_host.h"

static long log_lines, error_lines;

static void logger(void *env, const char *name, fmi2Status status, const char *category, const char *message, ...) {
    char buf[2048];
    va_list ap;
    (void)env; (void)name; (void)category;
    va_start(ap, message);
    vsnprintf(buf, sizeof buf, message, ap); /* the message is a printf format */
    va_end(ap);
    log_lines++;
    if (status == 3) error_lines++;
}

#define EXPECT(call, want) do { fmi2Status s_ = (call); if (s_ != (want)) { fprintf(stderr, "cycle %d: %s returned %d, expected %d\n", cycle, #call, s_, (want)); return 1; } } while (0)

int main(int argc, char **argv) {
    if (argc < 4) { fprintf(stderr, "usage: %s LIBRARY RESOURCE_URI GUID [CYCLES]\n", argv[0]); return 2; }
    int cycles = argc > 4 ? atoi(argv[4]) : 1000;
    void *lib = open_library(argv[1]);
    if (!lib) { fprintf(stderr, "dlopen: %s\n", dlerror()); return 2; }
    SYM(fmi2Instantiate);
    SYM(fmi2FreeInstance);
    SYM(fmi2SetupExperiment);
    SYM(fmi2EnterInitializationMode);
    SYM(fmi2ExitInitializationMode);
    SYM(fmi2Terminate);
    SYM(fmi2DoStep);
    SYM(fmi2SetReal);
    SYM(fmi2GetReal);
    SYM(fmi2GetBoolean);
    SYM(fmi2SetString);
    SYM(fmi2GetFMUstate);
    SYM(fmi2SetFMUstate);
    SYM(fmi2FreeFMUstate);
    SYM(fmi2SerializedFMUstateSize);
    SYM(fmi2SerializeFMUstate);
    SYM(fmi2DeSerializeFMUstate);

    fmi2CallbackFunctions cb = { logger, calloc, free, NULL, NULL };
    const fmi2ValueReference in_vr[13] = {0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12};
    const fmi2ValueReference out_vr[9] = {100, 101, 102, 103, 104, 105, 106, 107, 108};
    const fmi2ValueReference valid_vr = 110, bad_vr = 4242, table_vr = 2000;
    long steps = 0;
    int cycle;
    for (cycle = 0; cycle < cycles; cycle++) {
        char name[32];
        snprintf(name, sizeof name, "memcheck%d", cycle);
        fmi2Component c = fmi2Instantiate(name, 1, argv[3], argv[2], &cb, 0, cycle % 2);
        if (!c) { fprintf(stderr, "cycle %d: instantiate returned NULL\n", cycle); return 1; }
        /* Every other cycle a missing rackTableFile first: refused, then corrected. */
        EXPECT(fmi2SetupExperiment(c, 0, 0.0, 0.0, 0, 0.0), 0);
        EXPECT(fmi2EnterInitializationMode(c), 0);
        if (cycle % 2) {
            const char *missing = "/nonexistent/table.json", *shipped = "";
            EXPECT(fmi2SetString(c, &table_vr, 1, &missing), 0);
            EXPECT(fmi2ExitInitializationMode(c), 3);
            EXPECT(fmi2SetString(c, &table_vr, 1, &shipped), 0);
        }
        EXPECT(fmi2ExitInitializationMode(c), 0);
        double t = 0.0, out[9];
        int valid;
        for (int k = 0; k < 100; k++, steps++) {
            double delta = 0.1 * sin(0.05 * (k + cycle)), v = 15.0, r = v * delta / 2.6, rack = delta / 8.0;
            double u[13] = {delta, v, 0.0, v * r, r, 0.0, v / 0.354, v / 0.354, v / 0.354, v / 0.354,
                            rack / 0.0078 * 16.5, rack, 60000.0 * delta * 0.0078 / 16.5};
            if (k == 50) u[k % 13] = NAN; /* one garbage sample per cycle */
            EXPECT(fmi2SetReal(c, in_vr, 13, u), 0);
            EXPECT(fmi2DoStep(c, t, 0.001, 1), 0);
            t += 0.001;
            EXPECT(fmi2GetReal(c, out_vr, 9, out), 0);
            EXPECT(fmi2GetBoolean(c, &valid_vr, 1, &valid), 0);
            for (int i = 0; i < 9; i++)
                if (!isfinite(out[i])) { fprintf(stderr, "cycle %d: output %d not finite\n", cycle, i); return 1; }
        }
        /* FMU state: get, serialize, deserialize into a second state, restore, free both. */
        fmi2FMUstate s1 = NULL, s2 = NULL;
        size_t size = 0;
        EXPECT(fmi2GetFMUstate(c, &s1), 0);
        EXPECT(fmi2GetFMUstate(c, &s1), 0); /* overwrite in place */
        EXPECT(fmi2SerializedFMUstateSize(c, s1, &size), 0);
        char *bytes = malloc(size);
        EXPECT(fmi2SerializeFMUstate(c, s1, bytes, size), 0);
        EXPECT(fmi2DeSerializeFMUstate(c, bytes, size - 1, &s2), 3); /* truncated: refused */
        bytes[size / 2] ^= 1;
        EXPECT(fmi2DeSerializeFMUstate(c, bytes, size, &s2), 3); /* flipped: refused */
        bytes[size / 2] ^= 1;
        EXPECT(fmi2DeSerializeFMUstate(c, bytes, size, &s2), 0);
        EXPECT(fmi2SetFMUstate(c, s2), 0);
        free(bytes);
        EXPECT(fmi2FreeFMUstate(c, &s1), 0);
        EXPECT(fmi2FreeFMUstate(c, &s2), 0);
        /* Refused calls: unknown vr, NULL array, step of 1e300 s. */
        EXPECT(fmi2GetReal(c, &bad_vr, 1, out), 3);
        EXPECT(fmi2GetReal(c, NULL, 2, out), 3);
        EXPECT(fmi2DoStep(c, t, 1e300, 1), 3);
        EXPECT(fmi2Terminate(c), 0);
        EXPECT(fmi2DoStep(c, t, 0.001, 1), 3); /* after terminate */
        fmi2FreeInstance(c);
    }
    /* A refused instantiate (wrong GUID) must not leak either. */
    fmi2Component none = fmi2Instantiate("bad", 1, "{not-the-guid}", argv[2], &cb, 0, 0);
    if (none) { fprintf(stderr, "wrong GUID accepted\n"); return 1; }
    /* Kept loaded by default: the library caches its GUID and model description in
     * process-lifetime statics (about 11 KB, once per load); after dlclose valgrind would
     * count those as "definitely lost". RAE_DLCLOSE=1 unloads, to measure that cache. */
    if (getenv("RAE_DLCLOSE")) dlclose(lib);
    printf("memcheck driver: %d cycles, %ld steps, %ld log lines (%ld errors)\n", cycles, steps, log_lines, error_lines);
    return 0;
}
