/* Robot data files and the mounting stack, read at run time (C twin of
 * components/manipulator/model.py and components/stewart/mounting.py).
 *
 * The robot file format is model.py's (Craig's modified DH joints, links 0..n with mass,
 * centre of mass and inertia, an optional payload; angles as *_rad or *_deg), checked
 * field by field with the same rules and texts: a malformed file is refused with one
 * message naming the file and every bad field with its line.  The constants the dynamics
 * use every tick are precomputed here once, with the operations of RobotModel.__post_init__
 * and model._mass_constants, so the twin's numbers are the Python core's.
 */
#ifndef VES_ROBOT_MODEL_H
#define VES_ROBOT_MODEL_H

#include <stddef.h>

/* More joints than the FMU has slots are refused after reading (the FMU is sized for
 * VES_MAX_JOINTS of the generated header); the reader stores at most this many. */
#define VES_ROBOT_READ_MAX_JOINTS 64

typedef struct {
    char name[64];
    double alpha, a, d, theta_offset, q_min, q_max;
} VesJoint;

typedef struct {
    double mass;
    double com[3];
    double I[3][3];
} VesBody;

typedef struct {
    char name[128];
    char source[1024];
    int n;                                           /* joints */
    double base_origin[3];
    double base_R[3][3];                             /* frame 0 -> {F} */
    VesJoint joints[VES_ROBOT_READ_MAX_JOINTS];
    VesBody links[VES_ROBOT_READ_MAX_JOINTS + 1];
    int has_payload;
    VesBody payload;
    /* derived (RobotModel.__post_init__) */
    VesBody bodies[VES_ROBOT_READ_MAX_JOINTS + 1];   /* links, the payload merged into link n */
    int body_diagonal[VES_ROBOT_READ_MAX_JOINTS + 1];
    double ca[VES_ROBOT_READ_MAX_JOINTS], sa[VES_ROBOT_READ_MAX_JOINTS];
    double p_fixed[VES_ROBOT_READ_MAX_JOINTS][3];    /* origin i in frame i-1 */
    /* model._mass_constants */
    double own[VES_ROBOT_READ_MAX_JOINTS + 1][9];    /* m c, then (xx, yy, zz, xy, xz, yz) about the origin */
    double joint_shift[VES_ROBOT_READ_MAX_JOINTS][9]; /* M_k P_k, then M_k (|P|^2 E - P P^T) */
    double base_shift[9];
    int base_identity;
    double total_mass;
} VesRobotModel;

/* Read a robot file (path already resolved from the parameter value); 0, or -1 with the
 * DataFileError text in msg.  builtin_list is the text of the built-in names for the "file
 * not found" hint; a robot with more than max_joints joints is refused (the FMU's slots). */
int ves_load_robot(const char *path, const char *value, const char *builtin_list, int max_joints,
                   VesRobotModel *m, char *msg, size_t msglen);

/* Add a point mass on the last joint's axis, distance from frame n's origin, to the model's
 * payload (model.payload_at); 0, or -1 with the message in msg.  mass 0 leaves the model. */
int ves_robot_add_payload(VesRobotModel *m, double mass, double distance, char *msg, size_t msglen);

typedef struct {
    double mass_kg;
    double centre_P[3];
    double inertia_P[3][3];
} VesPlate;

typedef struct {
    double sensor_origin_P[3];
    double R_PS[3][3];
    VesPlate top_plate, adapter_plate;
    double flange_origin_P[3];
} VesMounting;

/* Read a mounting file; 0, or -1 with the DataFileError text in msg. */
int ves_load_mounting(const char *path, VesMounting *mt, char *msg, size_t msglen);

/* numpy's pairwise summation of n doubles (numpy/_core/src/umath/loops_utils.h.src), as
 * ndarray.sum() adds a short contiguous array: the robot's total mass is such a sum. */
double ves_numpy_sum(const double *a, int n);

#endif
