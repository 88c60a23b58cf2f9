/*
 * Every documented error path of the C ABI: each bad call must return its status, write
 * nothing, leave a message in dag_last_error(), and leave the handle as it was (checked by
 * stepping it afterwards and comparing with a handle that never saw a bad call).
 *
 * Run it from the repository root: the cell checks read cells/ur5_pair.toml and
 * cells/panda_pair.toml.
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

    g = (DagGuard *)&c;
    EXPECT(dag_guard_new_from_cell(NULL, &g), DAG_NULL_POINTER, "path");
    CHECK(g == NULL);
    EXPECT(dag_guard_new_from_cell("cells/ur5_pair.toml", NULL), DAG_NULL_POINTER, "out");
    g = (DagGuard *)&c;
    EXPECT(dag_guard_new_from_cell("cells/no_such_cell.toml", &g), DAG_INVALID_ARGUMENT,
           "cells/no_such_cell.toml");
    CHECK(g == NULL);
    EXPECT(dag_guard_new_from_cell("", &g), DAG_INVALID_ARGUMENT, "empty");
    CHECK(g == NULL);
    /* A cell file naming a URDF that does not exist: the loader's file, line and key. */
    EXPECT(dag_guard_new_from_cell("tests/data/cells/missing_urdf.toml", &g),
           DAG_INVALID_ARGUMENT, "missing_urdf.toml:4: arm[1].urdf");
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

/* The _n calls' bad calls on `g` (a PUMA guard: 6 joints per arm); none may change its state,
 * the torque arrays or `*out`. */
static void handle_errors_n(DagGuard *g)
{
    double bad[DAG_DOF], t1[DAG_MAX_DOF], t2[DAG_MAX_DOF], t1_untouched[DAG_MAX_DOF];
    DagCellOutput out, untouched;
    DagCellSeparation sep, sep_untouched;
    size_t n1 = 77, n2 = 77, count = 77, len = 77;
    char name[8];
    int i;

    for (i = 0; i < DAG_MAX_DOF; ++i) {
        t1[i] = t2[i] = t1_untouched[i] = -1.0;
    }
    memset(&out, 0xA5, sizeof out);
    memcpy(&untouched, &out, sizeof out);
    memset(&sep, 0x5A, sizeof sep);
    memcpy(&sep_untouched, &sep, sizeof sep);
    memset(name, 'x', sizeof name);

    EXPECT(dag_guard_dof(NULL, &n1, &n2), DAG_NULL_POINTER, "guard");
    EXPECT(dag_guard_dof(g, NULL, &n2), DAG_NULL_POINTER, "n1");
    EXPECT(dag_guard_dof(g, &n1, NULL), DAG_NULL_POINTER, "n2");
    CHECK(n1 == 77 && n2 == 77);

#define STEP_N(guard, dt, a, na, b, nb, c, nc, d, nd, cap1, cap2, o)                        \
    dag_guard_step_n((guard), (dt), (a), (na), (b), (nb), (c), (nc), (d), (nd), t1, (cap1), t2, \
                     (cap2), (o))
    EXPECT(STEP_N(NULL, 1e-3, Q1, 6, DQ1, 6, Q2, 6, DQ2, 6, 6, 6, &out), DAG_NULL_POINTER,
           "guard");
    EXPECT(STEP_N(g, 1e-3, NULL, 6, DQ1, 6, Q2, 6, DQ2, 6, 6, 6, &out), DAG_NULL_POINTER, "q1");
    EXPECT(STEP_N(g, 1e-3, Q1, 6, NULL, 6, Q2, 6, DQ2, 6, 6, 6, &out), DAG_NULL_POINTER, "dq1");
    EXPECT(STEP_N(g, 1e-3, Q1, 6, DQ1, 6, NULL, 6, DQ2, 6, 6, 6, &out), DAG_NULL_POINTER, "q2");
    EXPECT(STEP_N(g, 1e-3, Q1, 6, DQ1, 6, Q2, 6, NULL, 6, 6, 6, &out), DAG_NULL_POINTER, "dq2");
    EXPECT(dag_guard_step_n(g, 1e-3, Q1, 6, DQ1, 6, Q2, 6, DQ2, 6, NULL, 6, t2, 6, &out),
           DAG_NULL_POINTER, "dtau1");
    EXPECT(dag_guard_step_n(g, 1e-3, Q1, 6, DQ1, 6, Q2, 6, DQ2, 6, t1, 6, NULL, 6, &out),
           DAG_NULL_POINTER, "dtau2");
    EXPECT(STEP_N(g, 1e-3, Q1, 6, DQ1, 6, Q2, 6, DQ2, 6, 6, 6, NULL), DAG_NULL_POINTER, "out");
    /* A null pointer is reported before a wrong length. */
    EXPECT(STEP_N(g, 1e-3, Q1, 5, DQ1, 6, Q2, 6, DQ2, 6, 6, 6, NULL), DAG_NULL_POINTER, "out");
    EXPECT(STEP_N(g, 1e-3, Q1, 5, DQ1, 6, Q2, 6, DQ2, 6, 6, 6, &out), DAG_WRONG_LENGTH,
           "q1_len is 5; arm 1 has 6 joints");
    EXPECT(STEP_N(g, 1e-3, Q1, 6, DQ1, 0, Q2, 6, DQ2, 6, 6, 6, &out), DAG_WRONG_LENGTH,
           "dq1_len is 0");
    EXPECT(STEP_N(g, 1e-3, Q1, 6, DQ1, 6, Q2, 7, DQ2, 6, 7, 7, &out), DAG_WRONG_LENGTH,
           "q2_len is 7");
    EXPECT(STEP_N(g, 1e-3, Q1, 6, DQ1, 6, Q2, 6, DQ2, 1, 6, 6, &out), DAG_WRONG_LENGTH,
           "dq2_len is 1");
    EXPECT(STEP_N(g, 1e-3, Q1, 6, DQ1, 6, Q2, 6, DQ2, 6, 5, 6, &out), DAG_WRONG_LENGTH,
           "dtau1_cap is 5");
    EXPECT(STEP_N(g, 1e-3, Q1, 6, DQ1, 6, Q2, 6, DQ2, 6, 6, 0, &out), DAG_WRONG_LENGTH,
           "dtau2_cap is 0");
    memcpy(bad, DQ1, sizeof bad);
    bad[3] = NAN;
    /* A wrong length is reported before a non-finite value, which comes before a bad dt. */
    EXPECT(STEP_N(g, -1.0, Q1, 6, bad, 6, Q2, 6, DQ2, 5, 6, 6, &out), DAG_WRONG_LENGTH,
           "dq2_len is 5");
    EXPECT(STEP_N(g, -1.0, Q1, 6, bad, 6, Q2, 6, DQ2, 6, 6, 6, &out), DAG_NON_FINITE, "dq1[3]");
    EXPECT(STEP_N(g, 1e-3, Q1, 6, DQ1, 6, bad, 6, DQ2, 6, 6, 6, &out), DAG_NON_FINITE, "q2[3]");
    EXPECT(STEP_N(g, NAN, Q1, 6, DQ1, 6, Q2, 6, DQ2, 6, 6, 6, &out), DAG_NON_FINITE,
           "time step");
    EXPECT(STEP_N(g, 0.0, Q1, 6, DQ1, 6, Q2, 6, DQ2, 6, 6, 6, &out), DAG_INVALID_ARGUMENT,
           "time step");
#undef STEP_N
    CHECK(memcmp(&out, &untouched, sizeof out) == 0);
    CHECK(memcmp(t1, t1_untouched, sizeof t1) == 0 && memcmp(t2, t1_untouched, sizeof t2) == 0);

    EXPECT(dag_guard_distance_n(NULL, Q1, 6, Q2, 6, DAG_MODE_ALL_PAIRS, &sep), DAG_NULL_POINTER,
           "guard");
    EXPECT(dag_guard_distance_n(g, NULL, 6, Q2, 6, DAG_MODE_ALL_PAIRS, &sep), DAG_NULL_POINTER,
           "q1");
    EXPECT(dag_guard_distance_n(g, Q1, 6, NULL, 6, DAG_MODE_ALL_PAIRS, &sep), DAG_NULL_POINTER,
           "q2");
    EXPECT(dag_guard_distance_n(g, Q1, 6, Q2, 6, DAG_MODE_ALL_PAIRS, NULL), DAG_NULL_POINTER,
           "out");
    EXPECT(dag_guard_distance_n(g, Q1, 6, Q2, 3, DAG_MODE_ALL_PAIRS, &sep), DAG_WRONG_LENGTH,
           "q2_len is 3");
    memcpy(bad, Q1, sizeof bad);
    bad[1] = INFINITY;
    EXPECT(dag_guard_distance_n(g, bad, 6, Q2, 6, 9, &sep), DAG_NON_FINITE, "q1[1]");
    EXPECT(dag_guard_distance_n(g, Q1, 6, Q2, 6, 9, &sep), DAG_INVALID_ARGUMENT, "mode");
    CHECK(memcmp(&sep, &sep_untouched, sizeof sep) == 0);

    EXPECT(dag_guard_body_count(NULL, DAG_OWNER_ARM1, &count), DAG_NULL_POINTER, "guard");
    EXPECT(dag_guard_body_count(g, DAG_OWNER_ARM1, NULL), DAG_NULL_POINTER, "count");
    EXPECT(dag_guard_body_count(g, 3, &count), DAG_INVALID_ARGUMENT, "owner is 3");
    CHECK(count == 77);
    EXPECT(dag_guard_body_name(NULL, DAG_OWNER_ARM1, 0, name, 8, &len), DAG_NULL_POINTER,
           "guard");
    EXPECT(dag_guard_body_name(g, DAG_OWNER_ARM1, 0, NULL, 8, &len), DAG_NULL_POINTER, "buf");
    EXPECT(dag_guard_body_name(g, 4, 0, name, 8, &len), DAG_INVALID_ARGUMENT, "owner is 4");
    EXPECT(dag_guard_body_name(g, DAG_OWNER_ARM2, 4, name, 8, &len), DAG_INVALID_ARGUMENT,
           "index is 4, but there are 4 bodies on arm 2");
    EXPECT(dag_guard_body_name(g, DAG_OWNER_OBSTACLE, 0, name, 8, &len), DAG_INVALID_ARGUMENT,
           "there are 0 obstacles");
    /* "link2" needs 6 bytes with its NUL. */
    EXPECT(dag_guard_body_name(g, DAG_OWNER_ARM1, 0, name, 5, &len), DAG_WRONG_LENGTH,
           "needs 6 bytes");
    EXPECT(dag_guard_joint_name(g, DAG_OWNER_OBSTACLE, 0, name, 8, &len), DAG_INVALID_ARGUMENT,
           "obstacles have no joints");
    EXPECT(dag_guard_joint_name(g, DAG_OWNER_ARM1, 6, name, 8, &len), DAG_INVALID_ARGUMENT,
           "index is 6");
    EXPECT(dag_guard_warning_count(g, NULL), DAG_NULL_POINTER, "count");
    EXPECT(dag_guard_warning(g, 0, name, 8, &len), DAG_INVALID_ARGUMENT, "0 warnings");
    CHECK(len == 77);
    for (i = 0; i < 8; ++i) {
        CHECK(name[i] == 'x');
    }
}

/* The _n calls on the PUMA guard give what the 6-joint calls give. */
static void puma_n_calls(DagGuard *a, DagGuard *b)
{
    double t1[DAG_MAX_DOF], t2[DAG_MAX_DOF];
    DagOutput o;
    DagCellOutput c;
    DagSeparation s;
    DagCellSeparation cs;
    size_t n1 = 0, n2 = 0, count = 0, len = 0;
    char name[16];
    int i;

    CHECK(dag_guard_dof(a, &n1, &n2) == DAG_OK && n1 == 6 && n2 == 6);
    t1[6] = t2[6] = 42.0;
    CHECK(dag_guard_step(a, 1e-3, Q1, DQ1, Q2, DQ2, &o) == DAG_OK);
    CHECK(dag_guard_step_n(b, 1e-3, Q1, 6, DQ1, 6, Q2, 6, DQ2, 6, t1, DAG_MAX_DOF, t2,
                           DAG_MAX_DOF, &c) == DAG_OK);
    CHECK(memcmp(t1, o.dtau1, sizeof o.dtau1) == 0 && memcmp(t2, o.dtau2, sizeof o.dtau2) == 0);
    CHECK(t1[6] == 42.0 && t2[6] == 42.0);
    CHECK(c.distance == o.distance && c.distance_rate == o.distance_rate && c.force == o.force);
    CHECK(memcmp(c.p1, o.p1, sizeof o.p1) == 0 && memcmp(c.normal, o.normal, sizeof o.normal) == 0);
    CHECK(c.z == o.z && c.df == o.df && c.ddf == o.ddf && c.link1 == o.link1 && c.link2 == o.link2);
    CHECK(c.limit_bits1 == o.limit_mask1 && c.limit_bits2 == o.limit_mask2);
    CHECK(c.owner1 == DAG_OWNER_ARM1 && c.owner2 == DAG_OWNER_ARM2 && c.collision == o.collision);
    CHECK(c.gjk_calls == o.gjk_calls && c.blended_pairs == o.blended_pairs);

    CHECK(dag_guard_distance(a, Q1, Q2, DAG_MODE_ALL_PAIRS, &s) == DAG_OK);
    CHECK(dag_guard_distance_n(b, Q1, 6, Q2, 6, DAG_MODE_ALL_PAIRS, &cs) == DAG_OK);
    CHECK(cs.distance == s.distance && memcmp(cs.p2, s.p2, sizeof s.p2) == 0);
    CHECK(cs.link1 == s.link1 && cs.link2 == s.link2 && cs.gjk_calls == s.gjk_calls);

    /* The closest body's name, for a log line. */
    CHECK(dag_guard_body_name(b, c.owner1, c.body1, NULL, 0, &len) == DAG_OK && len == 5);
    CHECK(dag_guard_body_name(b, c.owner1, c.body1, name, sizeof name, &len) == DAG_OK);
    CHECK(name[0] == 'l' && name[4] - '0' == (int)c.link1 && name[5] == '\0');
    CHECK(dag_guard_body_count(b, DAG_OWNER_ARM2, &count) == DAG_OK && count == 4);
    CHECK(dag_guard_joint_name(b, DAG_OWNER_ARM2, 5, name, sizeof name, NULL) == DAG_OK);
    CHECK(strcmp(name, "joint6") == 0);
    CHECK(dag_guard_warning_count(b, &count) == DAG_OK && count == 0);
    for (i = 0; i < 4; ++i) {
        CHECK(dag_guard_body_name(a, DAG_OWNER_ARM1, (size_t)i, name, sizeof name, &len) ==
              DAG_OK);
        CHECK(len == 5 && strncmp(name, "link", 4) == 0);
    }
}

/* Guards from the shipped cell files. */
static void cells(void)
{
    static const double zero[7] = {0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0};
    static const double reach[7] = {0.0, -1.0, 1.0, 0.0, 0.0, 0.0, 0.0};
    DagGuard *ur5 = NULL, *panda = NULL;
    double t1[DAG_MAX_DOF], t2[DAG_MAX_DOF];
    DagOutput o;
    DagCellOutput c;
    size_t n1 = 0, n2 = 0, len = 0;
    char name[64];

    CHECK(dag_guard_new_from_cell("cells/ur5_pair.toml", &ur5) == DAG_OK && ur5 != NULL);
    CHECK(dag_guard_new_from_cell("cells/panda_pair.toml", &panda) == DAG_OK && panda != NULL);
    if (ur5 == NULL || panda == NULL) {
        dag_guard_free(ur5);
        dag_guard_free(panda);
        return;
    }
    CHECK(dag_guard_dof(ur5, &n1, &n2) == DAG_OK && n1 == 6 && n2 == 6);
    CHECK(dag_guard_body_name(ur5, DAG_OWNER_OBSTACLE, 0, name, sizeof name, &len) == DAG_OK);
    CHECK(strcmp(name, "table") == 0 && len == 5);
    CHECK(dag_guard_step_n(ur5, 1e-3, reach, 6, zero, 6, reach, 6, zero, 6, t1, 6, t2, 6, &c) ==
          DAG_OK);
    CHECK(c.distance >= 0.0 && c.owner1 != DAG_OWNER_ARM2 && c.owner2 != DAG_OWNER_ARM1);
    /* A 6-joint cell also takes the 6-joint call. */
    CHECK(dag_guard_step(ur5, 1e-3, reach, zero, reach, zero, &o) == DAG_OK);

    CHECK(dag_guard_dof(panda, &n1, &n2) == DAG_OK && n1 == 7 && n2 == 7);
    EXPECT(dag_guard_step(panda, 1e-3, reach, zero, reach, zero, &o), DAG_WRONG_LENGTH,
           "dag_guard_step_n");
    EXPECT(dag_guard_step_n(panda, 1e-3, reach, 6, zero, 7, reach, 7, zero, 7, t1, 7, t2, 7, &c),
           DAG_WRONG_LENGTH, "q1_len is 6; arm 1 has 7 joints");
    CHECK(dag_guard_step_n(panda, 1e-3, reach, 7, zero, 7, reach, 7, zero, 7, t1, 7, t2, 7, &c) ==
          DAG_OK);
    CHECK(dag_guard_body_name(panda, c.owner1, c.body1, name, sizeof name, &len) == DAG_OK);
    CHECK(strncmp(name, "panda_", 6) == 0 && strlen(name) == len);
    CHECK(dag_guard_joint_name(panda, DAG_OWNER_ARM1, 6, name, sizeof name, NULL) == DAG_OK);
    CHECK(strcmp(name, "panda_joint7") == 0);

    dag_guard_free(ur5);
    dag_guard_free(panda);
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
    handle_errors_n(abused);
    CHECK(dag_guard_step(clean, 2e-3, Q1B, DQ1, Q2, DQ2, &a2) == DAG_OK);
    CHECK(dag_guard_step(abused, 2e-3, Q1B, DQ1, Q2, DQ2, &b2) == DAG_OK);
    CHECK(same_output(&a1, &b1));
    CHECK(same_output(&a2, &b2));
    CHECK(a1.ddf == 0.0 && a2.ddf != 0.0);

    /* reset really clears the state: a reset handle repeats the first sample exactly. */
    CHECK(dag_guard_reset(abused) == DAG_OK);
    CHECK(dag_guard_step(abused, 1e-3, Q1, DQ1, Q2, DQ2, &b2) == DAG_OK);
    CHECK(same_output(&a1, &b2));

    CHECK(dag_guard_reset(clean) == DAG_OK && dag_guard_reset(abused) == DAG_OK);
    puma_n_calls(clean, abused);
    cells();

    dag_guard_free(clean);
    dag_guard_free(abused);
    dag_guard_free(NULL);

    printf("%d passed, %d failed\n", passed, failures);
    return failures == 0 ? 0 : 1;
}
