/*
 * Every documented error path of the C ABI: each bad call must return its status, write
 * nothing, leave a message in dag_last_error(), and leave the handle as it was (checked by
 * stepping it afterwards and comparing with a handle that never saw a bad call).
 *
 * Prints one line per failed check and "N passed, M failed" at the end; exits non-zero if any
 * check failed.
 */
#include "dual_arm_guard.h"

#include <math.h>
#include <stdio.h>
#include <string.h>

#define PI 3.14159265358979323846
#define DEG (PI / 180.0)

static int passed = 0;
static int failures = 0;

static void check(int ok, const char *what, int line)
{
    if (ok) {
        ++passed;
    } else {
        ++failures;
        printf("FAIL line %d: %s (last error: \"%s\")\n", line, what, dag_last_error());
    }
}

#define CHECK(cond) check((cond), #cond, __LINE__)

/* `call` must return `status` and leave a message naming `needle`. */
#define EXPECT(call, status, needle)                                                     \
    do {                                                                                 \
        DagStatus got_ = (call);                                                         \
        check(got_ == (status), #call " returns " #status, __LINE__);                    \
        check(strstr(dag_last_error(), (needle)) != NULL, #call " names " needle, __LINE__); \
    } while (0)

static const double Q1[DAG_DOF] = {22.5 * DEG, 0.0, -180.0 * DEG, 0.0, 0.0, 0.0};
static const double DQ1[DAG_DOF] = {15.0 * DEG, 0.0, 0.0, 0.0, 0.0, 0.0};
static const double Q1B[DAG_DOF] = {23.0 * DEG, 0.0, -180.0 * DEG, 0.0, 0.0, 0.0};
static const double Q2[DAG_DOF] = {-15.0 * DEG, 50.0 * DEG, -170.0 * DEG, 0.0, 0.0, 0.0};
static const double DQ2[DAG_DOF] = {0.0, 0.0, 0.0, 0.0, 0.0, 0.0};

/* Field by field: the structs' padding bytes are unspecified. */
static int same_output(const DagOutput *a, const DagOutput *b)
{
    return memcmp(a->dtau1, b->dtau1, sizeof a->dtau1) == 0 &&
           memcmp(a->dtau2, b->dtau2, sizeof a->dtau2) == 0 && a->distance == b->distance &&
           a->distance_rate == b->distance_rate && memcmp(a->p1, b->p1, sizeof a->p1) == 0 &&
           memcmp(a->p2, b->p2, sizeof a->p2) == 0 &&
           memcmp(a->normal, b->normal, sizeof a->normal) == 0 && a->force == b->force &&
           a->z == b->z && a->f == b->f && a->df == b->df && a->ddf == b->ddf &&
           a->link1 == b->link1 && a->link2 == b->link2 && a->collision == b->collision &&
           a->limit_warning == b->limit_warning && a->limit_mask1 == b->limit_mask1 &&
           a->limit_mask2 == b->limit_mask2 && a->gjk_calls == b->gjk_calls &&
           a->gjk_iterations == b->gjk_iterations;
}

/* A unit cube with its lower corner at (x, 0, 0). */
static void cube(double x, double v[24])
{
    int i;
    for (i = 0; i < 8; ++i) {
        v[3 * i] = x + (double)(i & 1);
        v[3 * i + 1] = (double)((i >> 1) & 1);
        v[3 * i + 2] = (double)((i >> 2) & 1);
    }
}

static void config_errors(void)
{
    DagConfig c;
    DagGuard *g = (DagGuard *)&c; /* not NULL, so the test sees it being cleared */

    EXPECT(dag_config_default(NULL), DAG_NULL_POINTER, "out");
    EXPECT(dag_guard_new(NULL, &g), DAG_NULL_POINTER, "config");
    CHECK(g == NULL);
    CHECK(dag_config_default(&c) == DAG_OK);
    EXPECT(dag_guard_new(&c, NULL), DAG_NULL_POINTER, "out");

    c.d0 = NAN;
    EXPECT(dag_guard_new(&c, &g), DAG_NON_FINITE, "config.d0");
    CHECK(g == NULL);
    dag_config_default(&c);
    c.k1 = INFINITY;
    EXPECT(dag_guard_new(&c, &g), DAG_NON_FINITE, "config.k1");
    dag_config_default(&c);
    c.base2_position[1] = -INFINITY;
    EXPECT(dag_guard_new(&c, &g), DAG_NON_FINITE, "config.base2_position[1]");
    dag_config_default(&c);
    c.d0 = -0.2;
    EXPECT(dag_guard_new(&c, &g), DAG_INVALID_ARGUMENT, "d0");
    dag_config_default(&c);
    c.force_cap = 0.0;
    EXPECT(dag_guard_new(&c, &g), DAG_INVALID_ARGUMENT, "force_cap");
    dag_config_default(&c);
    c.mode = 7;
    EXPECT(dag_guard_new(&c, &g), DAG_INVALID_ARGUMENT, "config.mode");
    CHECK(g == NULL);
}

/* Every bad call on `g`; none may change its state or `*out`. */
static void handle_errors(DagGuard *g)
{
    double bad[DAG_DOF];
    DagOutput out, untouched;
    DagSeparation sep, sep_untouched;

    memset(&out, 0xA5, sizeof out);
    memcpy(&untouched, &out, sizeof out);
    memset(&sep, 0x5A, sizeof sep);
    memcpy(&sep_untouched, &sep, sizeof sep);

    EXPECT(dag_guard_step(NULL, 1e-3, Q1, DQ1, Q2, DQ2, &out), DAG_NULL_POINTER, "guard");
    EXPECT(dag_guard_step(g, 1e-3, NULL, DQ1, Q2, DQ2, &out), DAG_NULL_POINTER, "q1");
    EXPECT(dag_guard_step(g, 1e-3, Q1, NULL, Q2, DQ2, &out), DAG_NULL_POINTER, "dq1");
    EXPECT(dag_guard_step(g, 1e-3, Q1, DQ1, NULL, DQ2, &out), DAG_NULL_POINTER, "q2");
    EXPECT(dag_guard_step(g, 1e-3, Q1, DQ1, Q2, NULL, &out), DAG_NULL_POINTER, "dq2");
    EXPECT(dag_guard_step(g, 1e-3, Q1, DQ1, Q2, DQ2, NULL), DAG_NULL_POINTER, "out");

    memcpy(bad, Q1, sizeof bad);
    bad[2] = NAN;
    EXPECT(dag_guard_step(g, 1e-3, bad, DQ1, Q2, DQ2, &out), DAG_NON_FINITE, "q1[2]");
    bad[2] = INFINITY;
    EXPECT(dag_guard_step(g, 1e-3, Q1, DQ1, bad, DQ2, &out), DAG_NON_FINITE, "q2[2]");
    memcpy(bad, DQ2, sizeof bad);
    bad[5] = -INFINITY;
    EXPECT(dag_guard_step(g, 1e-3, Q1, DQ1, Q2, bad, &out), DAG_NON_FINITE, "dq2[5]");
    EXPECT(dag_guard_step(g, 1e-3, Q1, bad, Q2, DQ2, &out), DAG_NON_FINITE, "dq1[5]");
    EXPECT(dag_guard_step(g, NAN, Q1, DQ1, Q2, DQ2, &out), DAG_NON_FINITE, "time step");
    EXPECT(dag_guard_step(g, INFINITY, Q1, DQ1, Q2, DQ2, &out), DAG_NON_FINITE, "time step");
    EXPECT(dag_guard_step(g, -1e-3, Q1, DQ1, Q2, DQ2, &out), DAG_INVALID_ARGUMENT, "time step");
    EXPECT(dag_guard_step(g, 0.0, Q1, DQ1, Q2, DQ2, &out), DAG_INVALID_ARGUMENT, "time step");
    CHECK(memcmp(&out, &untouched, sizeof out) == 0);

    EXPECT(dag_guard_distance(NULL, Q1, Q2, DAG_MODE_ALL_PAIRS, &sep), DAG_NULL_POINTER, "guard");
    EXPECT(dag_guard_distance(g, NULL, Q2, DAG_MODE_ALL_PAIRS, &sep), DAG_NULL_POINTER, "q1");
    EXPECT(dag_guard_distance(g, Q1, NULL, DAG_MODE_ALL_PAIRS, &sep), DAG_NULL_POINTER, "q2");
    EXPECT(dag_guard_distance(g, Q1, Q2, DAG_MODE_ALL_PAIRS, NULL), DAG_NULL_POINTER, "out");
    memcpy(bad, Q2, sizeof bad);
    bad[0] = NAN;
    EXPECT(dag_guard_distance(g, Q1, bad, DAG_MODE_HIERARCHICAL, &sep), DAG_NON_FINITE, "q2[0]");
    EXPECT(dag_guard_distance(g, Q1, Q2, 2, &sep), DAG_INVALID_ARGUMENT, "mode");
    CHECK(memcmp(&sep, &sep_untouched, sizeof sep) == 0);

    EXPECT(dag_guard_reset(NULL), DAG_NULL_POINTER, "guard");
}

static void polytope_errors(void)
{
    double a[24], b[24];
    DagProximity p, untouched;

    cube(0.0, a);
    cube(2.0, b);
    memset(&p, 0xA5, sizeof p);
    memcpy(&untouched, &p, sizeof p);

    EXPECT(dag_polytope_distance(NULL, 24, b, 24, &p), DAG_NULL_POINTER, "a");
    EXPECT(dag_polytope_distance(a, 24, NULL, 24, &p), DAG_NULL_POINTER, "b");
    EXPECT(dag_polytope_distance(a, 24, b, 24, NULL), DAG_NULL_POINTER, "out");
    EXPECT(dag_polytope_distance(a, 0, b, 24, &p), DAG_WRONG_LENGTH, "a has 0");
    EXPECT(dag_polytope_distance(a, 24, b, 0, &p), DAG_WRONG_LENGTH, "b has 0");
    EXPECT(dag_polytope_distance(a, 7, b, 24, &p), DAG_WRONG_LENGTH, "multiple of 3");
    EXPECT(dag_polytope_distance(a, 24, b, 23, &p), DAG_WRONG_LENGTH, "multiple of 3");
    a[4] = NAN;
    EXPECT(dag_polytope_distance(a, 24, b, 24, &p), DAG_NON_FINITE, "a[4]");
    a[4] = 0.0;
    b[23] = INFINITY;
    EXPECT(dag_polytope_distance(a, 24, b, 24, &p), DAG_NON_FINITE, "b[23]");
    CHECK(memcmp(&p, &untouched, sizeof p) == 0);

    cube(2.0, b);
    CHECK(dag_polytope_distance(a, 24, b, 24, &p) == DAG_OK);
    CHECK(fabs(p.distance - 1.0) < 1e-9 && !p.collision && p.status == DAG_GJK_CONVERGED);
    CHECK(fabs(p.p1[0] - 1.0) < 1e-9 && fabs(p.p2[0] - 2.0) < 1e-9);
    /* One vertex is a valid polytope, and an overlap is a collision, not an error. */
    CHECK(dag_polytope_distance(a, 3, a, 24, &p) == DAG_OK && p.collision && p.distance == 0.0);
}

static void messages(void)
{
    int s, t;
    CHECK(strcmp(dag_status_message(99), "unknown status") == 0);
    CHECK(strcmp(dag_status_message(-1), "unknown status") == 0);
    for (s = DAG_OK; s <= DAG_INTERNAL_ERROR; ++s) {
        CHECK(strcmp(dag_status_message(s), "unknown status") != 0);
        for (t = DAG_OK; t < s; ++t) {
            CHECK(strcmp(dag_status_message(s), dag_status_message(t)) != 0);
        }
    }
    CHECK(strlen(dag_version()) > 0);
}

int main(void)
{
    DagConfig c;
    DagGuard *clean = NULL, *abused = NULL;
    DagOutput a1, a2, b1, b2;

    messages();
    config_errors();
    polytope_errors();

    CHECK(dag_config_default(&c) == DAG_OK);
    CHECK(dag_guard_new(&c, &clean) == DAG_OK && clean != NULL);
    CHECK(dag_guard_new(&c, &abused) == DAG_OK && abused != NULL);
    if (clean == NULL || abused == NULL) {
        printf("%d passed, %d failed\n", passed, failures);
        return 1;
    }
    /* Two samples on each handle, with every bad call in between on one of them: the second
     * sample depends on the first through the f'' filter, so a bad call that touched the
     * state would show. */
    CHECK(dag_guard_step(clean, 1e-3, Q1, DQ1, Q2, DQ2, &a1) == DAG_OK);
    CHECK(dag_guard_step(abused, 1e-3, Q1, DQ1, Q2, DQ2, &b1) == DAG_OK);
    handle_errors(abused);
    CHECK(dag_guard_step(clean, 2e-3, Q1B, DQ1, Q2, DQ2, &a2) == DAG_OK);
    CHECK(dag_guard_step(abused, 2e-3, Q1B, DQ1, Q2, DQ2, &b2) == DAG_OK);
    CHECK(same_output(&a1, &b1));
    CHECK(same_output(&a2, &b2));
    CHECK(a1.ddf == 0.0 && a2.ddf != 0.0);

    /* reset really clears the state: a reset handle repeats the first sample exactly. */
    CHECK(dag_guard_reset(abused) == DAG_OK);
    CHECK(dag_guard_step(abused, 1e-3, Q1, DQ1, Q2, DQ2, &b2) == DAG_OK);
    CHECK(same_output(&a1, &b2));

    dag_guard_free(clean);
    dag_guard_free(abused);
    dag_guard_free(NULL);

    printf("%d passed, %d failed\n", passed, failures);
    return failures == 0 ? 0 : 1;
}
