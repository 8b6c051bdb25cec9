/*
 * fuzz_common.h -- shared part of the FMI call-sequence fuzzers
 * (fuzz_fmi2.c, fuzz_fmi3.c) for the reference FMUs.
 *
 * An input is a byte string read as a script: each call takes an opcode
 * byte and the arguments it needs from the following bytes (value
 * references, doubles from a table of hostile values -- NaN, +-inf, huge,
 * denormal, -0 -- or raw bit patterns, step sizes, buffer corruptions).
 * Reading past the end yields zeros, so every byte string is a valid script.
 *
 * The harness keeps its own model of the FMI state machine and checks the
 * FMU against it (oracles):
 *   - a call that the state machine forbids returns Error and logs a message;
 *   - every status other than OK comes with a new log message;
 *   - SetReal accepts exactly the finite, in-range values of settable
 *     variables, GetReal(time) is the time the master has stepped to, and
 *     x, v are finite after a successful step;
 *   - FMI 2: every byte the FMU allocates through the callbacks is freed by
 *     the time the instance is freed (also with FMU states still held).
 * The sanitizers (-fsanitize=address,undefined,float-cast-overflow;
 * LeakSanitizer at exit) catch memory errors, undefined behaviour and leaks;
 * a broken oracle prints FUZZ FAILURE and aborts.  On any abort the current
 * input is written to $FUZZ_ARTIFACT (default ./fuzz-crash.bin) so that it
 * can be replayed: `fuzz_X fuzz-crash.bin`.
 *
 * Why this rather than libFuzzer: gcc (the project's compiler) has no
 * libFuzzer, and the test must not depend on packages the project does not
 * install.  The built-in driver replays a corpus and then runs seeded random
 * and mutated inputs for a fixed time, reproducibly (same seed, same
 * inputs).  With clang the same file is a libFuzzer target for
 * coverage-guided runs:
 *   clang -fsanitize=fuzzer,address,undefined -DFUZZ_NO_MAIN ...
 *
 * Usage: fuzz_X [-seconds=S] [-seed=N] [-max_len=L] [-quiet] [FILE|DIR ...]
 */
#ifndef FUZZ_COMMON_H
#define FUZZ_COMMON_H

#include <dirent.h>
#include <float.h>
#include <math.h>
#include <signal.h>
#include <stdarg.h>
#include <stdbool.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <time.h>
#include <unistd.h>
#if defined(__has_feature)
#if __has_feature(address_sanitizer)
#define FUZZ_ASAN 1
#endif
#endif
#if defined(__SANITIZE_ADDRESS__)
#define FUZZ_ASAN 1
#endif
#if defined(FUZZ_ASAN)
#include <sanitizer/common_interface_defs.h>
#define HAVE_SANITIZER_CALLBACK 1
#endif

#include "fmu_model.h"

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size);

/* ------------------------------------------------------------ the script */

typedef struct {
    const uint8_t *p;
    size_t n, i;
} Reader;

static Reader R;

static clock_t inputStart;

static uint8_t u8(void) { return R.i < R.n ? R.p[R.i++] : 0; }
/* Script left, and within the input's CPU budget: a doStep may
   legitimately take up to ~1 s under the sanitizers (stiff parameters, long
   step), so an input stops after 2 s; a single call that does not return
   within the 20 s alarm is reported as a hang. */
static bool more(void) {
    return R.i < R.n && (double)(clock() - inputStart) < 2.0 * CLOCKS_PER_SEC;
}
static uint32_t u32(void) {
    uint32_t v = 0;
    int k;
    for (k = 0; k < 4; k++) v = (v << 8) | u8();
    return v;
}
static double rawDouble(void) {
    uint64_t b = 0;
    double d;
    int k;
    for (k = 0; k < 8; k++) b = (b << 8) | u8();
    memcpy(&d, &b, sizeof(d));
    return d;
}

/* hostile and ordinary values */
static const double SPECIAL[] = {
    0.0, -0.0, 1.0, -1.0, 0.5, 2.0, 1e-3, -1e-3, 1e-2, -1e-2, 10.0, 1e3, 1e6, -1e6,
    NAN, -NAN, INFINITY, -INFINITY, DBL_MAX, -DBL_MAX, DBL_MIN, -DBL_MIN,
    4.9406564584124654e-324 /* smallest denormal */, -4.9406564584124654e-324,
    1e-300, 1e300, -1e300, 1e-12, 1e12, 1e154, 1.7e308, 3.0};
#define NSPECIAL (sizeof(SPECIAL) / sizeof(SPECIAL[0]))

static double value(void) {
    const uint8_t sel = u8();
    if (sel < 160) return SPECIAL[sel % NSPECIAL];
    if (sel < 224) {   /* physical range: mantissa * 10^(-8..7) */
        const int8_t m = (int8_t)u8();
        return (double)m * pow(10.0, (double)(u8() % 16) - 8.0);
    }
    return rawDouble();
}

/* communication step sizes, incl. refused ones */
static const double STEPS[] = {
    1e-5, 1e-5, 1e-4, 1e-4, 1e-3, 5e-5, 2e-3, 1e-2, 0.1, 1.0, 0.0, -0.0, -1e-5, -1.0,
    NAN, INFINITY, -INFINITY, 1e300, DBL_MAX, 4.9406564584124654e-324, 1e-300, 1e-15,
    37.0, 1e6};
#define NSTEPS (sizeof(STEPS) / sizeof(STEPS[0]))

static double stepSize(void) {
    const uint8_t sel = u8();
    if (sel < 232) return STEPS[sel % NSTEPS];
    return rawDouble();
}

/* value references: mostly valid, some just out of range, some wild */
static unsigned int valueReference(void) {
    const uint8_t sel = u8();
    if (sel < 200) return (unsigned int)(sel % nModelVariables);
    switch (sel % 6) {
    case 0: return (unsigned int)nModelVariables;
    case 1: return (unsigned int)nModelVariables + 1u;
    case 2: return 0xFFFFFFFFu;
    case 3: return 0x80000000u;
    case 4: return 999u;
    default: return u32();
    }
}

static const VariableInfo *variable(unsigned int vr) {
    size_t i;
    for (i = 0; i < nModelVariables; i++)
        if (modelVariables[i].vr == vr) return &modelVariables[i];
    return NULL;
}

static int variableIndex(const char *name) {
    size_t i;
    for (i = 0; i < nModelVariables; i++)
        if (strcmp(modelVariables[i].name, name) == 0) return (int)modelVariables[i].vr;
    return -1;
}

/* Would the FMU accept value x for variable vr in machine state `state`
   (the range and causality rules of the model description)? */
static bool settable(unsigned int vr, double x, int state) {
    const VariableInfo *v = variable(vr);
    if (!v || !isfinite(x)) return false;
    if (v->kind == VarParameter) {
        if (!(state & (Instantiated | InitializationMode))) return false;
    } else if (v->kind != VarInput) {
        return false;
    }
    if (v->minExclusive ? !(x > v->min) : !(x >= v->min)) return false;
    if (v->maxExclusive ? !(x < v->max) : !(x <= v->max)) return false;
    return true;
}

/* ------------------------------------------------------------ log oracle */

static long nLogged = 0;
static char lastMessage[2048];
static const char *targetName = "fuzz";

static void dumpInput(void);

static void fail(const char *file, int line, const char *fmt, ...) {
    va_list args;
    fprintf(stderr, "FUZZ FAILURE %s (%s:%d, script byte %zu): ", targetName, file, line, R.i);
    va_start(args, fmt);
    vfprintf(stderr, fmt, args);
    va_end(args);
    fprintf(stderr, " (last log: %s)\n", lastMessage);
    abort();   /* onAbort / the death callback keep the input */
}
#define FAIL(...) fail(__FILE__, __LINE__, __VA_ARGS__)
#define CHECK(cond) do { if (!(cond)) FAIL("%s", #cond); } while (0)

static void noteMessage(const char *category, const char *message) {
    size_t n;
    if (!category || !message) FAIL("logger called with a NULL category or message");
    n = strlen(message);   /* ASan: a terminated string */
    if (n == 0) FAIL("empty log message (category %s)", category);
    snprintf(lastMessage, sizeof(lastMessage), "%s", message);
    nLogged++;
}

/* A status with its explanation: anything but OK must have logged. */
static void explained(const char *function, int status, long before) {
    if (status < 0 || status > 4) FAIL("%s returned an illegal status %d", function, status);
    if (status != 0 && nLogged == before)
        FAIL("%s returned status %d without a log message", function, status);
}

/* A call the state machine forbids: Error and a message that names it. */
static void refused(const char *function, int status, long before) {
    if (status != 3) FAIL("%s out of order returned %d, expected Error (3)", function, status);
    if (nLogged == before) FAIL("%s out of order returned Error without a log message", function);
}

/* ---------------------------------------------------------- the driver */

static const uint8_t *curData;
static size_t curSize;

static void dumpInput(void) {
    const char *path = getenv("FUZZ_ARTIFACT");
    FILE *f;
    if (!curData) return;
    if (!path || !*path) path = "fuzz-crash.bin";
    f = fopen(path, "wb");
    if (!f) return;
    fwrite(curData, 1, curSize, f);
    fclose(f);
    fprintf(stderr, "fuzz: input of %zu bytes written to %s\n", curSize, path);
    curData = NULL;   /* once */
}

static void onAlarm(int sig) {
    (void)sig;
    fprintf(stderr, "FUZZ FAILURE %s: one input ran longer than the per-input limit (hang)\n",
            targetName);
    dumpInput();
    _exit(97);
}

/* sanitizers run with abort_on_error=1: keep the input, then die as asked */
static void onAbort(int sig) {
    dumpInput();
    signal(sig, SIG_DFL);
    raise(sig);
}

static int runOne(const uint8_t *data, size_t size) {
    curData = data;
    curSize = size;
    alarm(20);
    LLVMFuzzerTestOneInput(data, size);
    alarm(0);
    curData = NULL;
    return 0;
}

#ifndef FUZZ_NO_MAIN
static uint64_t rng = 0x9E3779B97F4A7C15ull;
static uint64_t next64(void) {   /* xorshift64* */
    rng ^= rng >> 12; rng ^= rng << 25; rng ^= rng >> 27;
    return rng * 2685821657736338717ull;
}

typedef struct { uint8_t *data; size_t size; } Entry;
static Entry corpus[4096];
static size_t nCorpus = 0;

static void addFile(const char *path) {
    FILE *f = fopen(path, "rb");
    long n;
    uint8_t *buf;
    if (!f) { fprintf(stderr, "fuzz: cannot open %s\n", path); exit(2); }
    fseek(f, 0, SEEK_END);
    n = ftell(f);
    fseek(f, 0, SEEK_SET);
    buf = (uint8_t *)malloc(n > 0 ? (size_t)n : 1);
    if (n > 0 && fread(buf, 1, (size_t)n, f) != (size_t)n) { fclose(f); exit(2); }
    fclose(f);
    if (nCorpus < sizeof(corpus) / sizeof(corpus[0])) {
        corpus[nCorpus].data = buf;
        corpus[nCorpus].size = (size_t)(n > 0 ? n : 0);
        nCorpus++;
    } else {
        free(buf);
    }
}

static void addPath(const char *path) {
    struct stat st;
    if (stat(path, &st) != 0) { fprintf(stderr, "fuzz: no such file or folder %s\n", path); exit(2); }
    if (S_ISDIR(st.st_mode)) {
        struct dirent **names;
        int i, n = scandir(path, &names, NULL, alphasort);   /* sorted: reproducible */
        for (i = 0; i < n; i++) {
            char full[4096];
            if (names[i]->d_name[0] != '.') {
                snprintf(full, sizeof(full), "%s/%s", path, names[i]->d_name);
                addFile(full);
            }
            free(names[i]);
        }
        free(names);
    } else {
        addFile(path);
    }
}

/* a random input, or a mutation / splice of a corpus entry */
static size_t makeInput(uint8_t *buf, size_t maxLen) {
    size_t n, i, k;
    if (nCorpus == 0 || next64() % 3 == 0) {
        n = 1 + next64() % maxLen;
        for (i = 0; i < n; i++) buf[i] = (uint8_t)next64();
        return n;
    }
    {
        const Entry *e = &corpus[next64() % nCorpus];
        n = e->size < maxLen ? e->size : maxLen;
        memcpy(buf, e->data, n);
    }
    for (k = 1 + next64() % 8; k > 0; k--) {
        switch (next64() % 5) {
        case 0: if (n) buf[next64() % n] ^= (uint8_t)(1u << (next64() % 8)); break;
        case 1: if (n) buf[next64() % n] = (uint8_t)next64(); break;
        case 2: if (n < maxLen) {                                  /* insert */
                    const size_t at = next64() % (n + 1);
                    memmove(buf + at + 1, buf + at, n - at);
                    buf[at] = (uint8_t)next64();
                    n++;
                } break;
        case 3: if (n > 1) {                                       /* erase */
                    const size_t at = next64() % n;
                    memmove(buf + at, buf + at + 1, n - at - 1);
                    n--;
                } break;
        default: {                                                 /* splice */
                    const Entry *o = &corpus[next64() % nCorpus];
                    if (o->size) {
                        const size_t from = next64() % o->size;
                        size_t len = 1 + next64() % (o->size - from);
                        const size_t at = n ? next64() % n : 0;
                        if (at + len > maxLen) len = maxLen - at;
                        memcpy(buf + at, o->data + from, len);
                        if (at + len > n) n = at + len;
                    }
                }
        }
    }
    return n;
}

static void regressions(void);

int main(int argc, char **argv) {
    double seconds = 0.0;
    size_t maxLen = 2048, i;
    unsigned long long seed = 1;
    long nRandom = 0;
    bool quiet = false;
    int a;
    uint8_t *buf;
    clock_t start;

    targetName = argv[0];
    signal(SIGALRM, onAlarm);
    signal(SIGABRT, onAbort);
    for (a = 1; a < argc; a++) {
        if (strncmp(argv[a], "-seconds=", 9) == 0) seconds = atof(argv[a] + 9);
        else if (strncmp(argv[a], "-seed=", 6) == 0) seed = strtoull(argv[a] + 6, NULL, 10);
        else if (strncmp(argv[a], "-max_len=", 9) == 0) maxLen = (size_t)atol(argv[a] + 9);
        else if (strcmp(argv[a], "-quiet") == 0) quiet = true;
        else if (argv[a][0] == '-') { fprintf(stderr, "fuzz: unknown option %s\n", argv[a]); return 2; }
        else addPath(argv[a]);
    }
    if (maxLen < 1) maxLen = 1;
    rng ^= seed * 0xD1B54A32D192ED03ull;
    if (!rng) rng = 1;

    regressions();
    printf("fuzz: regression cases passed\n");
    for (i = 0; i < nCorpus; i++) runOne(corpus[i].data, corpus[i].size);
    printf("fuzz: %zu corpus inputs replayed\n", nCorpus);
    fflush(stdout);

    buf = (uint8_t *)malloc(maxLen);
    start = clock();
    while ((double)(clock() - start) / CLOCKS_PER_SEC < seconds) {
        const size_t n = makeInput(buf, maxLen);
        runOne(buf, n);
        nRandom++;
        if (!quiet && nRandom % 20000 == 0) {
            printf("fuzz: %ld random inputs\n", nRandom);
            fflush(stdout);
        }
    }
    free(buf);
    for (i = 0; i < nCorpus; i++) free(corpus[i].data);
    printf("fuzz: %ld random inputs (seed %llu, max_len %zu), all oracles held\n", nRandom,
           seed, maxLen);
    return 0;
}
#endif

#ifdef HAVE_SANITIZER_CALLBACK
/* on a sanitizer report, keep the input that caused it */
__attribute__((constructor)) static void installDeathCallback(void) {
    __sanitizer_set_death_callback(dumpInput);
}
#endif

#endif
