/*
 * fuzz_common.h -- shared part of the FMI call-sequence fuzzers
 * (fuzz_fmi2.c, fuzz_fmi3.c) for the reference FMUs: the script reader,
 * the oracles, the harness's model of instances and FMU states with the
 * operations both FMI versions have in common, and the driver.  The
 * version files hold only what differs between FMI 2.0 and FMI 3.0
 * (instantiation, callbacks, doStep, get/set, Model Exchange and event
 * calls, the remaining entry points, the regression cases).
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
 *   - the travel limit (x_limit): a step that stops there reports it (FMI 2:
 *     Discard with fmi2Terminated = true and lastSuccessfulTime inside the
 *     step; FMI 3: terminateSimulation with lastSuccessfulTime inside the
 *     step), and every later doStep is refused with Error;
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

/* value references: mostly valid, some just out of range, some wild.  The
   travel-limit variables (x_limit and its two margins, the last three value
   references) come from a wild selector of their own, so that the mostly
   valid ones map the script bytes to the same variables as before they
   were added (the same fuzz workload). */
static int VR_XLIMIT;   /* first travel-limit value reference (findVariables) */
static unsigned int valueReference(void) {
    const uint8_t sel = u8();
    const unsigned int nBase = VR_XLIMIT > 0 ? (unsigned int)VR_XLIMIT
                                             : (unsigned int)nModelVariables;
    if (sel < 200) return (unsigned int)(sel % nBase);
    switch (sel % 6) {
    case 0: return (unsigned int)nModelVariables;
    case 1: return (unsigned int)nModelVariables + 1u;
    case 2: return 0xFFFFFFFFu;
    case 3: return 0x80000000u;
    case 4: return sel < 230 ? nBase + (unsigned int)(sel / 6) % 3u : 999u;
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

/* ------------------------------------------------------ harness model */
/* What the FMI 2 and FMI 3 harnesses share: the instance and FMU-state
   slots, the call oracle CALL, and the operations that are the same in
   both versions apart from the names of the functions (FMU states, the
   end of an input).  The including file first defines its version's names:
     FMI_INSTANCE, FMI_STATE, FMI_BYTE                       the types,
     FMI_FREE_INSTANCE, FMI_GET_STATE, FMI_SET_STATE, FMI_FREE_STATE,
     FMI_STATE_SIZE, FMI_SERIALIZE, FMI_DESERIALIZE          the functions,
     FMI_GET_REAL and FMI_GET_REALS(c, vr, n, y)             GetReal / GetFloat64,
   FUZZ_COUNTS_BLOCKS when it counts the blocks the FMU allocates
   (liveBlocks), and then defines oneOp() and regressions(). */
#if !defined(FMI_INSTANCE) || !defined(FMI_DESERIALIZE) || !defined(FMI_GET_REALS) || \
    !defined(FMI_GET_REAL)
#error "fuzz_common.h: define the FMI_* names of the version first (see fuzz_fmi2.c)"
#endif

#define NAME_(f) #f
#define NAME(f) NAME_(f)   /* the name of the version's function, for messages */

#define NINST   2
#define NSTATES 4
#define NSTALE  8
/* The harness's own model of the state machine, written from the standard
   (independent of the FMU's MASK_ tables): sets of ModelState bits. */
#define ANY (Instantiated | InitializationMode | EventMode | ContinuousTimeMode | \
             StepMode | Terminated | ErrorState)
#define POST_INIT (EventMode | ContinuousTimeMode | StepMode | Terminated | ErrorState)
#define WRITABLE (Instantiated | InitializationMode | EventMode | ContinuousTimeMode | StepMode)

typedef struct {
    FMI_INSTANCE c;
    bool cs;          /* Co-Simulation, else Model Exchange */
    bool eventMode;   /* FMI 3 CS: eventModeUsed */
    bool early;       /* FMI 3 CS: earlyReturnAllowed */
    bool logs;        /* has a logger: refusals must be explained */
    bool known;       /* state and time below are what the FMU has */
    int state;        /* ModelState */
    double time;
    double start;     /* FMI 2: fmi2SetupExperiment's startTime, to which
                         EnterInitializationMode resets the time */
    bool inStep;      /* FMI 3: inside fmi3DoStep (intermediate update) */
    bool limit;       /* a step stopped at the travel limit: doStep refused */
    double stepFrom, stepTo;
    long updates;
} Inst;

typedef struct {
    FMI_STATE p;
    int owner;        /* instance slot that made it */
    bool known;
    int state;
    double time, start;
    bool limit;
} State;

static Inst inst[NINST];
static State states[NSTATES];
static FMI_STATE stale[NSTALE];
static int nStale;
static FMI_BYTE ser[4096];
static size_t serSize;
static bool serKnown;
static int serState;
static double serTime, serStart;
static bool serLimit;
static int VR_TIME, VR_X, VR_V, VR_FC;
#ifdef FUZZ_COUNTS_BLOCKS
static long liveBlocks = 0;   /* blocks the FMU allocated and did not free */
#endif

static void findVariables(void) {
    VR_TIME = variableIndex("time"); VR_X = variableIndex("x");
    VR_V = variableIndex("v"); VR_FC = variableIndex("F_c");
    VR_XLIMIT = variableIndex("x_limit");
}

static void makeStale(FMI_STATE p) {
    if (p) stale[nStale++ % NSTALE] = p;
}

static FMI_STATE anyStale(void) {
    return nStale ? stale[u8() % (nStale < NSTALE ? nStale : NSTALE)] : NULL;
}

/* the instance slot the script names (its instance may be NULL) */
static Inst *pick(void) { return &inst[u8() % NINST]; }

/* Check a call against the model: forbidden -> refused, else explained.
   needCs: 1 Co-Simulation only, 0 Model Exchange only, 2 both. */
static bool allowed(const Inst *I, int mask, int needCs) {
    if (!I->known) return true;  /* unknown after a corrupt state: no order oracle */
    if (!(I->state & mask)) return false;
    if (needCs == 1 && !I->cs) return false;
    if (needCs == 0 && I->cs) return false;
    return true;
}

#define CALL(I, name, mask, needCs, expr)                                   \
    do {                                                                    \
        const long before_ = nLogged;                                       \
        const bool ok_ = allowed(I, mask, needCs);                          \
        status = (int)(expr);                                               \
        if (I->logs) {                                                      \
            if (!ok_ && I->known) refused(name, status, before_);           \
            else explained(name, status, before_);                          \
        } else if (!ok_ && I->known && status != Error) {                   \
            FAIL("%s out of order returned %d", name, status);              \
        }                                                                   \
        permitted = ok_;                                                    \
    } while (0)

/* a refusal the regression cases expect: Error, and a message with needle */
#define REFUSES(call, needle)                                                   \
    do {                                                                        \
        const long before_ = nLogged;                                           \
        const int st_ = (int)(call);                                            \
        if (st_ != Error || nLogged == before_ || !strstr(lastMessage, needle)) \
            FAIL("%s: status %d, expected Error with a message containing '%s'", \
                 #call, st_, needle);                                           \
    } while (0)

static void dropInstance(Inst *I) {
    int s;
    const int slot = (int)(I - inst);
    if (!I->c) return;
    /* states still held by the master: the FMU must free them itself */
    for (s = 0; s < NSTATES; s++)
        if (states[s].p && states[s].owner == slot) {
            makeStale(states[s].p);
            states[s].p = NULL;
        }
    FMI_FREE_INSTANCE(I->c);
    memset(I, 0, sizeof(*I));
}

static void checkFinite(Inst *I) {
    const unsigned int vr[2] = {(unsigned int)VR_X, (unsigned int)VR_V};
    double y[2];
    if ((int)FMI_GET_REALS(I->c, vr, 2, y) != OK)
        FAIL("%s(x, v) after a good step", NAME(FMI_GET_REAL));
    if (!isfinite(y[0]) || !isfinite(y[1]))
        FAIL("x = %g, v = %g after a step that returned OK", y[0], y[1]);
}

static double communicationPoint(const Inst *I) {
    switch (u8() % 8) {
    case 0: return I->time + 1.0;
    case 1: return I->time - 1e-3;
    case 2: return value();
    case 3: return I->time + 1e-12 * fmax(1.0, fabs(I->time));   /* within rounding */
    default: return I->time;
    }
}

/* FMU states: get, set, free, serialize, deserialize -- with stale and
   foreign pointers, wrong sizes and corrupted buffers */
static void opState(Inst *I) {
    State *S = &states[u8() % NSTATES];
    const int slot = (int)(I - inst);
    int status;
    bool permitted;
    switch (u8() % 5) {
    case 0: {   /* get: into a new or the slot's existing state */
        FMI_STATE p = S->p && S->owner == slot ? S->p : NULL;
        if (S->p && S->owner != slot) { makeStale(S->p); S->p = NULL; }  /* keep it, don't reuse */
        CALL(I, NAME(FMI_GET_STATE), ANY, 2, FMI_GET_STATE(I->c, &p));
        if (status == OK) {
            S->p = p; S->owner = slot; S->known = I->known; S->state = I->state; S->time = I->time;
            S->start = I->start; S->limit = I->limit;
        }
        break;
    }
    case 1: {   /* set: from a state of ours, another instance's, NULL or a freed one */
        const uint8_t which = u8() % 8;
        FMI_STATE p = which == 0 ? NULL : which == 1 ? anyStale() : S->p;
        CALL(I, NAME(FMI_SET_STATE), ANY, 2, FMI_SET_STATE(I->c, p));
        if (status == OK && permitted) {
            if (p == S->p && p && S->owner == slot && S->known) {
                I->state = S->state; I->time = S->time; I->start = S->start; I->known = true;
                I->limit = S->limit;
            } else {
                I->known = false;
            }
        }
        break;
    }
    case 2: {   /* free: ours, or a pointer freed before (must not double free) */
        if (u8() % 6 == 0) {
            FMI_STATE p = anyStale();
            CALL(I, NAME(FMI_FREE_STATE), ANY, 2, FMI_FREE_STATE(I->c, &p));
        } else if (S->p && S->owner == slot) {
            FMI_STATE p = S->p;
            CALL(I, NAME(FMI_FREE_STATE), ANY, 2, FMI_FREE_STATE(I->c, &p));
            if (status == OK) {
                if (p != NULL) FAIL("%s left the pointer set", NAME(FMI_FREE_STATE));
                makeStale(S->p);
                S->p = NULL;
            }
        } else {
            FMI_STATE p = NULL;
            CALL(I, NAME(FMI_FREE_STATE), ANY, 2, FMI_FREE_STATE(I->c, &p));
        }
        break;
    }
    case 3: {   /* serialize with an exact, short, long or zero size */
        size_t need = 0, size;
        FMI_STATE p = S->p && S->owner == slot ? S->p : u8() % 4 == 0 ? anyStale() : NULL;
        CALL(I, NAME(FMI_STATE_SIZE), ANY, 2, FMI_STATE_SIZE(I->c, p, &need));
        if (status != OK || need > sizeof(ser) - 64) break;
        switch (u8() % 6) {
        case 0: size = need - 1; break;
        case 1: size = 0; break;
        case 2: size = need + 17; break;
        default: size = need;
        }
        CALL(I, NAME(FMI_SERIALIZE), ANY, 2,
             FMI_SERIALIZE(I->c, p, u8() % 16 ? ser : NULL, size));
        if (status == OK) {
            serSize = need;
            serKnown = p == S->p && S->known;
            serState = S->state;
            serTime = S->time;
            serStart = S->start;
            serLimit = S->limit;
        }
        break;
    }
    default: {  /* deserialize a good, corrupted, truncated or foreign buffer */
        size_t size = serSize, k;
        FMI_BYTE buf[4096 + 64];
        bool intact = serKnown;
        FMI_STATE p = S->p && S->owner == slot ? S->p : NULL;
        memcpy(buf, ser, sizeof(ser));
        switch (u8() % 12) {
        case 0: if (size) buf[u32() % size] ^= (FMI_BYTE)(1u << (u8() % 8)); intact = false; break;
        case 1: for (k = u8() % 16; k > 0 && size; k--) buf[u32() % size] = (FMI_BYTE)u8();
                intact = false; break;
        case 2: size = size ? u32() % size : 0; intact = false; break;         /* truncated */
        case 3: size += 1 + u8() % 32; intact = false; break;                  /* too long */
        case 4: if (size >= 8) {                                              /* a double */
                    const double d = value();
                    const size_t at = 8 * (u32() % (size / 8));
                    memcpy(buf + at, &d, sizeof(d));
                    intact = false;
                } break;
        case 5: if (size >= 4) {                                              /* an int */
                    const uint32_t w = u8() % 2 ? u32() : (uint32_t)(u8() % 260);
                    const size_t at = 4 * (u32() % (size / 4));
                    memcpy(buf + at, &w, sizeof(w));
                    intact = false;
                } break;
        case 6: for (k = 56; k < size; k++) buf[k] = (FMI_BYTE)u8();          /* body only */
                intact = false; break;
        case 7: for (k = 0; k < size; k++) buf[k] = (FMI_BYTE)u8();
                intact = false; break;
        case 8: if (u8() % 2) p = anyStale(); break;                          /* stale target */
        default: break;
        }
        {
            const FMI_STATE given = p;
            const bool targetStale = p && !(S->p == p && S->owner == slot);
            const bool nullBuf = u8() % 32 == 0;
            CALL(I, NAME(FMI_DESERIALIZE), ANY, 2,
                 FMI_DESERIALIZE(I->c, nullBuf ? NULL : buf, size, &p));
            if (status == OK && !targetStale) {
                if (given && given != p) FAIL("%s replaced a given state", NAME(FMI_DESERIALIZE));
                /* a state of the other instance in this slot is left to its
                   owner's FreeInstance */
                S->p = p; S->owner = slot;
                S->known = intact; S->state = serState; S->time = serTime; S->start = serStart;
                S->limit = serLimit;
            }
        }
        break;
    }
    }
}

static void oneOp(void);   /* the version's script step */

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size) {
    int k;
    R.p = data; R.n = size; R.i = 0;
    inputStart = clock();
    memset(inst, 0, sizeof(inst));
    memset(states, 0, sizeof(states));
    nStale = 0; serSize = 0; serKnown = false;
    findVariables();
    while (more()) oneOp();
    /* the end: sometimes free the states first, sometimes leave them to
       FreeInstance, which must free them */
    if (size && data[0] & 1)
        for (k = 0; k < NSTATES; k++)
            if (states[k].p && inst[states[k].owner].c) {
                FMI_FREE_STATE(inst[states[k].owner].c, &states[k].p);
                states[k].p = NULL;
            }
    for (k = 0; k < NINST; k++) dropInstance(&inst[k]);
#ifdef FUZZ_COUNTS_BLOCKS
    if (liveBlocks != 0)
        FAIL("%ld blocks allocated by the FMU are still live after %s", liveBlocks,
             NAME(FMI_FREE_INSTANCE));
#endif
    return 0;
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
