/* Evaluates libm functions the estimator uses at 100000 pseudo-random arguments and writes
 * the raw results; built with gcc (glibc) and mingw (msvcrt/mingwex, run under wine), the
 * two files show where the platforms' math libraries round differently. See libm_compare.sh. */
#include <math.h>
#include <stdint.h>
#include <stdio.h>

static uint64_t state = 88172645463325252ULL;
static double uniform(void) {
    state ^= state << 13;
    state ^= state >> 7;
    state ^= state << 17;
    return (double)(state >> 11) / 9007199254740992.0;
}

int main(int argc, char **argv) {
    FILE *f = fopen(argc > 1 ? argv[1] : "libm.f64", "wb");
    if (!f) return 2;
    for (int i = 0; i < 100000; i++) {
        double x = (uniform() - 0.5) * 8, y = uniform() * 4 + 0.01;
        double r[10] = {sin(x), cos(x), tan(x), atan(x), exp(x), log(y), pow(y, x), hypot(x, y), exp2(x), log2(y)};
        fwrite(r, sizeof r[0], 10, f);
    }
    return fclose(f) == 0 ? 0 : 2;
}
