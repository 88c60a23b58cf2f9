/*
 * A guard for a robot cell read from a cell file: arm 1 sweeps its first joint across the
 * shared workspace at 15 deg/s while arm 2 holds still, at 1 kHz, and every 0.5 s the program
 * logs the distance, the repulsion and the two closest bodies by name.
 *
 * Usage: cell_sweep [CELL.toml]   (default cells/ur5_pair.toml; run from the repository root,
 *                                  or pass the cell file's path)
 */
#include "dual_arm_guard.h"

#include <stdio.h>

#define PI 3.14159265358979323846
#define DEG (PI / 180.0)

/* "arm1:<link>" or "obstacle:<name>" of one side of the closest pair, into `out`. */
static void side_name(const DagGuard *g, DagOwner owner, uint32_t body, char *out, size_t cap)
{
    static const char *const who[] = {"arm1", "arm2", "obstacle"};
    char name[128];
    DagStatus s = dag_guard_body_name(g, owner, body, name, sizeof name, NULL);
    /* A name longer than the buffer is refused (DAG_WRONG_LENGTH), never cut silently. */
    snprintf(out, cap, "%s:%s", owner <= DAG_OWNER_OBSTACLE ? who[owner] : "?",
             s == DAG_OK ? name : "(name too long)");
}

int main(int argc, char **argv)
{
    const char *path = argc > 1 ? argv[1] : "cells/ur5_pair.toml";
    const double rate = 15.0 * DEG, dt = 1e-3;
    double q1[DAG_MAX_DOF] = {0}, dq1[DAG_MAX_DOF] = {0};
    double q2[DAG_MAX_DOF] = {0}, dq2[DAG_MAX_DOF] = {0};
    double dtau1[DAG_MAX_DOF], dtau2[DAG_MAX_DOF];
    DagGuard *g = NULL;
    DagCellOutput out;
    size_t n1 = 0, n2 = 0, warnings = 0, i;
    char a[160], b[160], text[512];
    int k;

    if (dag_guard_new_from_cell(path, &g) != DAG_OK) {
        fprintf(stderr, "%s\n", dag_last_error());
        return 1;
    }
    if (dag_guard_dof(g, &n1, &n2) != DAG_OK || dag_guard_warning_count(g, &warnings) != DAG_OK) {
        fprintf(stderr, "%s\n", dag_last_error());
        dag_guard_free(g);
        return 1;
    }
    printf("%s: arm 1 has %zu joints, arm 2 has %zu\n", path, n1, n2);
    for (i = 0; i < warnings; ++i) {
        if (dag_guard_warning(g, i, text, sizeof text, NULL) == DAG_OK) {
            printf("warning: %s\n", text);
        }
    }
    /* Arm 1's second and third joints bent so that it reaches into the shared space; arm 2's
     * second joint turned a quarter turn, out of arm 1's plane. */
    if (n1 > 2) {
        q1[1] = -0.8;
        q1[2] = 1.2;
    }
    if (n2 > 1) {
        q2[1] = -PI / 2.0;
    }
    dq1[0] = rate;
    for (k = 0; k <= 12000; ++k) {
        double t = k * dt;
        q1[0] = -90.0 * DEG + rate * t;
        if (dag_guard_step_n(g, dt, q1, n1, dq1, n1, q2, n2, dq2, n2, dtau1, DAG_MAX_DOF, dtau2,
                             DAG_MAX_DOF, &out) != DAG_OK) {
            fprintf(stderr, "t = %.3f s: %s\n", t, dag_last_error());
            dag_guard_free(g);
            return 1;
        }
        if (k % 500 == 0) {
            side_name(g, out.owner1, out.body1, a, sizeof a);
            side_name(g, out.owner2, out.body2, b, sizeof b);
            printf("t = %4.1f s  d = %.4f m  F = %6.1f N  dtau1[0] = %8.3f N*m  %s <-> %s%s\n", t,
                   out.distance, out.force, dtau1[0], a, b, out.collision ? "  (contact)" : "");
        }
    }
    dag_guard_free(g);
    return 0;
}
