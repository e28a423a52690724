/* The FMI 2.0 C types the test drivers (tools/valgrind/driver.c, tools/windows/replay.c)
 * need as a host, with the layouts of fmi2TypesPlatform.h and fmi2FunctionTypes.h, and
 * the library loading both use: dlopen on Linux, LoadLibrary on Windows. */
#ifndef FMI2_HOST_H
#define FMI2_HOST_H
#include <stddef.h>
#include <stdio.h>

typedef void *fmi2Component;
typedef void *fmi2FMUstate;
typedef unsigned int fmi2ValueReference;
typedef int fmi2Status; /* 0 OK, 1 Warning, 2 Discard, 3 Error, 4 Fatal */
typedef struct {
    void (*logger)(void *, const char *, fmi2Status, const char *, const char *, ...);
    void *(*allocateMemory)(size_t, size_t);
    void (*freeMemory)(void *);
    void (*stepFinished)(void *, fmi2Status);
    void *componentEnvironment;
} fmi2CallbackFunctions;

typedef const char *fmi2GetVersionTYPE(void);
typedef const char *fmi2GetTypesPlatformTYPE(void);
typedef fmi2Component fmi2InstantiateTYPE(const char *, int, const char *, const char *, const fmi2CallbackFunctions *, int, int);
typedef void fmi2FreeInstanceTYPE(fmi2Component);
typedef fmi2Status fmi2SetupExperimentTYPE(fmi2Component, int, double, double, int, double);
typedef fmi2Status fmi2EnterInitializationModeTYPE(fmi2Component);
typedef fmi2Status fmi2ExitInitializationModeTYPE(fmi2Component);
typedef fmi2Status fmi2TerminateTYPE(fmi2Component);
typedef fmi2Status fmi2DoStepTYPE(fmi2Component, double, double, int);
typedef fmi2Status fmi2SetRealTYPE(fmi2Component, const fmi2ValueReference *, size_t, const double *);
typedef fmi2Status fmi2SetIntegerTYPE(fmi2Component, const fmi2ValueReference *, size_t, const int *);
typedef fmi2Status fmi2SetBooleanTYPE(fmi2Component, const fmi2ValueReference *, size_t, const int *);
typedef fmi2Status fmi2SetStringTYPE(fmi2Component, const fmi2ValueReference *, size_t, const char **);
typedef fmi2Status fmi2GetRealTYPE(fmi2Component, const fmi2ValueReference *, size_t, double *);
typedef fmi2Status fmi2GetIntegerTYPE(fmi2Component, const fmi2ValueReference *, size_t, int *);
typedef fmi2Status fmi2GetBooleanTYPE(fmi2Component, const fmi2ValueReference *, size_t, int *);
typedef fmi2Status fmi2GetFMUstateTYPE(fmi2Component, fmi2FMUstate *);
typedef fmi2Status fmi2SetFMUstateTYPE(fmi2Component, fmi2FMUstate);
typedef fmi2Status fmi2FreeFMUstateTYPE(fmi2Component, fmi2FMUstate *);
typedef fmi2Status fmi2SerializedFMUstateSizeTYPE(fmi2Component, fmi2FMUstate, size_t *);
typedef fmi2Status fmi2SerializeFMUstateTYPE(fmi2Component, fmi2FMUstate, char *, size_t);
typedef fmi2Status fmi2DeSerializeFMUstateTYPE(fmi2Component, const char *, size_t, fmi2FMUstate *);

#ifdef _WIN32
#include <windows.h>
static void *open_library(const char *path) { return (void *)LoadLibraryA(path); }
static void *symbol(void *lib, const char *name) { return (void *)GetProcAddress((HMODULE)lib, name); }
#else
#include <dlfcn.h>
static void *open_library(const char *path) { return dlopen(path, RTLD_NOW | RTLD_LOCAL); }
static void *symbol(void *lib, const char *name) { return dlsym(lib, name); }
#endif

/* `name` as a local function pointer looked up in `lib`; main returns 2 if it is missing. */
#define SYM(name) name##TYPE *name = (name##TYPE *)symbol(lib, #name); \
    if (!name) { fprintf(stderr, "missing %s\n", #name); return 2; }

#endif
