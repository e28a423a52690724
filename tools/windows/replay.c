/* Replays recorded inputs through the FMU's shared library, the same C source for both
 * platforms: gcc for linux64 (dlopen), mingw for win64 (LoadLibrary, run under wine).
 *
 * usage: replay LIBRARY RESOURCE_URI GUID INPUTS OUTPUTS STEP IN_VRS REAL_VRS INT_VRS BOOL_VRS [SETTING...]
 *   INPUTS   raw little-endian doubles, one row of len(IN_VRS) per communication step
 *   OUTPUTS  written as raw doubles, one row of REAL, INT, BOOL outputs per step
 *   *_VRS    comma-separated value references ("-" for none)
 *   SETTING  r:VR=NUMBER, i:VR=NUMBER, b:VR=0|1 or s:VR=TEXT, set before initialization
 *   RESOURCE_URI "-" passes NULL (the library falls back to the folder beside itself).
 * Every FMI call must return fmi2OK; the first that does not ends the run with exit 1.
 * Log lines go to stderr as "log <status> <category>: <message>". */
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "../fmi2_host.h"

static void logger(void *env, const char *name, fmi2Status status, const char *category, const char *message, ...) {
    char buf[4096];
    va_list ap;
    (void)env; (void)name;
    va_start(ap, message);
    vsnprintf(buf, sizeof buf, message, ap); /* the message is a printf format */
    va_end(ap);
    fprintf(stderr, "log %d %s: %s\n", status, category, buf);
}

/* "1,2,3" or "-" into vrs[]; returns the count. */
static size_t parse_vrs(const char *s, fmi2ValueReference *vrs, size_t max) {
    size_t n = 0;
    if (strcmp(s, "-") == 0) return 0;
    while (*s && n < max) {
        char *end;
        vrs[n++] = (fmi2ValueReference)strtoul(s, &end, 10);
        s = *end == ',' ? end + 1 : end;
    }
    return n;
}

#define MAXV 64
#define CALL(call) do { fmi2Status s_ = (call); if (s_ != 0) { fprintf(stderr, "step %ld: %s returned %d\n", k, #call, s_); return 1; } } while (0)

int main(int argc, char **argv) {
    if (argc < 11) {
        fprintf(stderr, "usage: %s LIBRARY RESOURCE_URI GUID INPUTS OUTPUTS STEP IN_VRS REAL_VRS INT_VRS BOOL_VRS [SETTING...]\n", argv[0]);
        return 2;
    }
    void *lib = open_library(argv[1]);
    if (!lib) { fprintf(stderr, "cannot load %s\n", argv[1]); return 2; }
    SYM(fmi2GetVersion);
    SYM(fmi2GetTypesPlatform);
    SYM(fmi2Instantiate);
    SYM(fmi2FreeInstance);
    SYM(fmi2SetupExperiment);
    SYM(fmi2EnterInitializationMode);
    SYM(fmi2ExitInitializationMode);
    SYM(fmi2Terminate);
    SYM(fmi2DoStep);
    SYM(fmi2SetReal);
    SYM(fmi2SetInteger);
    SYM(fmi2SetBoolean);
    SYM(fmi2SetString);
    SYM(fmi2GetReal);
    SYM(fmi2GetInteger);
    SYM(fmi2GetBoolean);

    fmi2ValueReference in_vr[MAXV], real_vr[MAXV], int_vr[MAXV], bool_vr[MAXV];
    size_t n_in = parse_vrs(argv[7], in_vr, MAXV), n_real = parse_vrs(argv[8], real_vr, MAXV);
    size_t n_int = parse_vrs(argv[9], int_vr, MAXV), n_bool = parse_vrs(argv[10], bool_vr, MAXV);
    double step = strtod(argv[6], NULL), u[MAXV], row[3 * MAXV];
    int ints[MAXV];
    long k = -1; /* -1: before the first step, in CALL's messages */

    FILE *in = fopen(argv[4], "rb"), *out = fopen(argv[5], "wb");
    if (!in || !out) { fprintf(stderr, "cannot open %s or %s\n", argv[4], argv[5]); return 2; }
    printf("replay: FMI %s, types platform %s\n", fmi2GetVersion(), fmi2GetTypesPlatform());
    fmi2CallbackFunctions cb = { logger, calloc, free, NULL, NULL };
    const char *uri = strcmp(argv[2], "-") == 0 ? NULL : argv[2];
    fmi2Component c = fmi2Instantiate("replay", 1, argv[3], uri, &cb, 0, 1);
    if (!c) { fprintf(stderr, "fmi2Instantiate returned NULL\n"); return 1; }
    CALL(fmi2SetupExperiment(c, 0, 0.0, 0.0, 0, 0.0));
    for (int a = 11; a < argc; a++) {
        char kind = argv[a][0], *eq = strchr(argv[a], '=');
        fmi2ValueReference vr = (fmi2ValueReference)strtoul(argv[a] + 2, NULL, 10);
        if (!eq || argv[a][1] != ':') { fprintf(stderr, "bad setting %s\n", argv[a]); return 2; }
        const char *text = eq + 1;
        double x = strtod(text, NULL);
        int i = (int)x;
        if (kind == 'r') CALL(fmi2SetReal(c, &vr, 1, &x));
        else if (kind == 'i') CALL(fmi2SetInteger(c, &vr, 1, &i));
        else if (kind == 'b') CALL(fmi2SetBoolean(c, &vr, 1, &i));
        else if (kind == 's') CALL(fmi2SetString(c, &vr, 1, &text));
        else { fprintf(stderr, "bad setting %s\n", argv[a]); return 2; }
    }
    CALL(fmi2EnterInitializationMode(c));
    CALL(fmi2ExitInitializationMode(c));
    for (k = 0; fread(u, sizeof(double), n_in, in) == n_in; k++) {
        size_t m = 0;
        CALL(fmi2SetReal(c, in_vr, n_in, u));
        CALL(fmi2DoStep(c, (double)k * step, step, 1)); /* t_k = k * step, as the Python driver */
        CALL(fmi2GetReal(c, real_vr, n_real, row));
        m = n_real;
        CALL(fmi2GetInteger(c, int_vr, n_int, ints));
        for (size_t j = 0; j < n_int; j++) row[m++] = ints[j];
        CALL(fmi2GetBoolean(c, bool_vr, n_bool, ints));
        for (size_t j = 0; j < n_bool; j++) row[m++] = ints[j];
        if (fwrite(row, sizeof(double), m, out) != m) { fprintf(stderr, "cannot write %s\n", argv[5]); return 2; }
    }
    CALL(fmi2Terminate(c));
    fmi2FreeInstance(c);
    fclose(in);
    if (fclose(out) != 0) { fprintf(stderr, "cannot write %s\n", argv[5]); return 2; }
    printf("replay: %ld steps\n", k);
    return 0;
}
