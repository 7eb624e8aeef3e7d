/* The native robot FMU's model (ves_robot_c): the C twin of the pythonfmu "robot" FMU
 * (components/robot/fmu.py over components/robot/core.py).
 *
 * The same variables (the generated header ves_robot_generated.h, written from
 * Robot.VARIABLES by ves_cosim/builders/native.py), the same parameters and the same
 * timing: initialization evaluates the robot at t = 0 on the initial base motion; a step
 * from t to t + h samples the platform motion at t and outputs the robot at t + h.  The
 * robot, the mounting stack and the joint motions are read at initialization from the
 * parameter values: robot = "puma560", "doss" or "none" (the data files shipped in the
 * FMU's resources/robots/), or the path of a robot file; mounting.file empty (the shipped
 * resources/mounting.toml) or a path.  A malformed file is refused with one error naming
 * the file and every bad field with its line.
 */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "ves_fmu.h"
#define VES_GENERATED_TABLES
#include "ves_robot_generated.h"
#include "ves_robot_core.h"

typedef struct {
    VesRobotParams p;
    VesRobotOutputs out;
} Robot;

static const char *const BUILTIN_ROBOTS[] = VES_BUILTIN_ROBOTS;

static void publish(VesInstance *c, const VesRobotOutputs *o, int n)
{
    double *x = c->x;
    for (int i = 0; i < 6; ++i) {
        x[VR_WRENCH_SENSOR + i] = o->wrench_sensor[i];
        x[VR_WRENCH_BASE + i] = o->wrench_base[i];
        x[VR_WRENCH_STATIC + i] = o->wrench_static[i];
        x[VR_INERTIA + i] = o->inertia[i];
    }
    /* a robot with fewer joints than the FMU's slots: the rest are zero (CoreAdapter) */
    for (int i = 0; i < VES_MAX_JOINTS; ++i) {
        x[VR_Q + i] = i < n ? o->q[i] : 0.0;
        x[VR_QD + i] = i < n ? o->qd[i] : 0.0;
        x[VR_QDD + i] = i < n ? o->qdd[i] : 0.0;
        x[VR_TAU + i] = i < n ? o->tau[i] : 0.0;
    }
    x[VR_MASS] = o->mass;
    for (int i = 0; i < 3; ++i) x[VR_COM + i] = o->com[i];
}

/* trajectory.motions_from_table: one motion per joint from the joint.* parameters. */
static int motions_from_table(VesInstance *c, int n, VesJointMotion *motions)
{
    const char *kinds = c->str[VR_JOINT_MOTION] ? c->str[VR_JOINT_MOTION] : "";
    char names[VES_ROBOT_READ_MAX_JOINTS + 1][32];
    int count = 0;
    const char *p = kinds;
    for (;;) {
        const char *e = strchr(p, ',');
        size_t len = e ? (size_t)(e - p) : strlen(p);
        /* str.strip(): whitespace at both ends */
        while (len && (*p == ' ' || *p == '\t' || *p == '\n' || *p == '\r' || *p == '\f' || *p == '\v')) {
            ++p;
            --len;
        }
        while (len && (p[len - 1] == ' ' || p[len - 1] == '\t' || p[len - 1] == '\n' || p[len - 1] == '\r' ||
                       p[len - 1] == '\f' || p[len - 1] == '\v'))
            --len;
        if (count <= VES_ROBOT_READ_MAX_JOINTS) {
            snprintf(names[count], sizeof names[count], "%.*s", (int)(len < 31 ? len : 31), p);
        }
        ++count;
        if (!e) break;
        p = e + 1;
    }
    if (count == 1) {
        for (int i = 1; i < n; ++i) memcpy(names[i], names[0], sizeof names[0]);
        count = n;
    }
    if (count != n) return ves_fail(c, "joint.motion names %d motions for a robot with %d joints", count, n);
    const double *x = c->x;
    char unused[256] = "";
    int any_unused = 0;
    for (int i = n; i < VES_MAX_JOINTS; ++i) {
        if (x[VR_JOINT_INITIAL + i] != 0.0 || x[VR_JOINT_FINAL + i] != 0.0 || x[VR_JOINT_AMPLITUDE + i] != 0.0) {
            size_t k = strlen(unused);
            snprintf(unused + k, sizeof unused - k, "%s%d", any_unused ? ", " : "", i + 1);
            any_unused = 1;
        }
    }
    if (any_unused)
        return ves_fail(c, "the robot has %d joints but joint parameters are set for joint(s) [%s]", n, unused);
    for (int i = 0; i < n; ++i) {
        VesJointMotion *m = &motions[i];
        memset(m, 0, sizeof *m);
        const double q0 = x[VR_JOINT_INITIAL + i], q1 = x[VR_JOINT_FINAL + i], t0 = x[VR_JOINT_START + i],
                     T = x[VR_JOINT_DURATION + i], A = x[VR_JOINT_AMPLITUDE + i], f = x[VR_JOINT_FREQUENCY + i];
        m->duration_s = 1.0;   /* JointMotion's defaults */
        if (strcmp(names[i], "hold") == 0) {
            m->kind = VES_MOTION_HOLD;
            m->q0 = m->q1 = q0;
        } else if (strcmp(names[i], "quintic") == 0 || strcmp(names[i], "ramp") == 0) {
            m->kind = names[i][0] == 'q' ? VES_MOTION_QUINTIC : VES_MOTION_RAMP;
            m->q0 = q0;
            m->q1 = q1;
            m->start_s = t0;
            m->duration_s = T;
        } else if (strcmp(names[i], "sine") == 0) {
            m->kind = VES_MOTION_SINE;
            m->q0 = m->q1 = q0;
            m->start_s = t0;
            m->amplitude = A;
            m->frequency_hz = f;
        } else {
            return ves_fail(c, "joint %d: unknown motion '%s'; choose from %s", i + 1, names[i], VES_MOTION_KINDS);
        }
    }
    return 0;
}

static int initialize(VesInstance *c)
{
    Robot *r = (Robot *)c->model;
    memset(r, 0, sizeof *r);
    /* Robot.parameters: the robot file, its size, the mounting file, the motions */
    char *path = ves_data_path(c, c->str[VR_ROBOT], BUILTIN_ROBOTS, "robots/", NULL);
    if (!path) return -1;
    int bad = ves_load_robot(path, c->str[VR_ROBOT] ? c->str[VR_ROBOT] : "", VES_BUILTIN_ROBOTS_TEXT,
                             VES_MAX_JOINTS, &r->p.model, c->msg, sizeof c->msg);
    free(path);
    if (bad) return -1;
    if (ves_robot_add_payload(&r->p.model, c->x[VR_PAYLOAD_MASS], c->x[VR_PAYLOAD_DISTANCE], c->msg,
                              sizeof c->msg) != 0)
        return -1;
    path = ves_data_path(c, c->str[VR_MOUNTING_FILE], NULL, NULL, VES_DEFAULT_MOUNTING_RESOURCE);
    if (!path) return -1;
    VesMounting mt;
    bad = ves_load_mounting(path, &mt, c->msg, sizeof c->msg);
    free(path);
    if (bad) return -1;
    VesJointMotion motions[VES_ROBOT_READ_MAX_JOINTS];
    if (motions_from_table(c, r->p.model.n, motions) != 0) return -1;
    if (ves_make_trajectory(&r->p.model, motions, &r->p.traj, c->msg, sizeof c->msg) != 0) return -1;
    if (ves_robot_plates(&r->p, &mt, c->x[VR_TOP_PLATE_MASS], c->x[VR_ADAPTER_PLATE_MASS], c->msg,
                         sizeof c->msg) != 0)
        return -1;
    r->p.gravity = c->x[VR_GRAVITY] != 0.0;
    /* CoreAdapter.initialize: the outputs at t = 0 on the initial inputs */
    ves_robot_outputs(&r->p, 0.0, c->x + VR_BASE_POSE, c->x + VR_BASE_VELOCITY, c->x + VR_BASE_ACCELERATION,
                      &r->out);
    publish(c, &r->out, r->p.model.n);
    ves_debug(c, "robot '%s' (%d joints, %.6g kg) from %s; plates %.6g kg; gravity %s", r->p.model.name,
              r->p.model.n, r->p.model.total_mass, r->p.model.source, r->p.plate_mass, r->p.gravity ? "on" : "off");
    return 0;
}

static int do_step(VesInstance *c, double t, double h)
{
    Robot *r = (Robot *)c->model;
    /* core.step: the robot at t + h (computed once) on the base motion sampled at t */
    ves_robot_outputs(&r->p, t + h, c->x + VR_BASE_POSE, c->x + VR_BASE_VELOCITY, c->x + VR_BASE_ACCELERATION,
                      &r->out);
    publish(c, &r->out, r->p.model.n);
    return 0;
}

static void release(VesInstance *c) { (void)c; }

const VesModelSpec VES_MODEL = {
    VES_MODEL_IDENTIFIER, VES_GUID, VES_N_VARS, VES_VARS, NULL, initialize, do_step, release, sizeof(Robot),
};
