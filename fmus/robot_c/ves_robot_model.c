/* Robot data files and the mounting stack; see ves_robot_model.h.  Field names, checks,
 * their order and their texts follow components/manipulator/model.py (_load_file, _body,
 * _check_inertia, _angle) and components/stewart/mounting.py (load_mounting). */
#include "ves_robot_model.h"

#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "ves_datafile.h"

#ifndef M_PI
#define M_PI 3.14159265358979323846
#endif

/* model._INERTIA_RTOL: symmetry and semi-definiteness against the largest element */
#define INERTIA_RTOL 1e-9

double ves_numpy_sum(const double *a, int n)
{
    if (n < 8) {
        double res = 0.0;
        for (int i = 0; i < n; ++i) res += a[i];
        return res;
    }
    if (n <= 128) {
        double r[8];
        int i;
        for (int j = 0; j < 8; ++j) r[j] = a[j];
        for (i = 8; i < n - (n % 8); i += 8)
            for (int j = 0; j < 8; ++j) r[j] += a[i + j];
        double res = ((r[0] + r[1]) + (r[2] + r[3])) + ((r[4] + r[5]) + (r[6] + r[7]));
        for (; i < n; ++i) res += a[i];
        return res;
    }
    int n2 = n / 2;
    n2 -= n2 % 8;
    return ves_numpy_sum(a, n2) + ves_numpy_sum(a + n2, n - n2);
}

/* frames.rotation_xyz: Rz(g) Ry(b) Rx(a), the rows of rotation_xyz_rows */
static void rotation_xyz(const double *ang, double R[3][3])
{
    const double ca = cos(ang[0]), sa = sin(ang[0]);
    const double cb = cos(ang[1]), sb = sin(ang[1]);
    const double cg = cos(ang[2]), sg = sin(ang[2]);
    R[0][0] = cg * cb; R[0][1] = cg * sb * sa - sg * ca; R[0][2] = cg * sb * ca + sg * sa;
    R[1][0] = sg * cb; R[1][1] = sg * sb * sa + cg * ca; R[1][2] = sg * sb * ca - cg * sa;
    R[2][0] = -sb;     R[2][1] = cb * sa;                R[2][2] = cb * ca;
}

/* Eigenvalues of a symmetric 3 x 3 matrix (cyclic Jacobi), ascending: for the checks only. */
static void eig_sym3(const double A[3][3], double w[3])
{
    double a[3][3];
    memcpy(a, A, sizeof a);
    for (int sweep = 0; sweep < 60; ++sweep) {
        double off = fabs(a[0][1]) + fabs(a[0][2]) + fabs(a[1][2]);
        if (off == 0.0) break;
        for (int p = 0; p < 2; ++p) {
            for (int q = p + 1; q < 3; ++q) {
                if (a[p][q] == 0.0) continue;
                double theta = (a[q][q] - a[p][p]) / (2.0 * a[p][q]);
                double t = (theta >= 0 ? 1.0 : -1.0) / (fabs(theta) + sqrt(theta * theta + 1.0));
                double c = 1.0 / sqrt(t * t + 1.0), s = t * c;
                for (int k = 0; k < 3; ++k) {
                    double akp = a[k][p], akq = a[k][q];
                    a[k][p] = c * akp - s * akq;
                    a[k][q] = s * akp + c * akq;
                }
                for (int k = 0; k < 3; ++k) {
                    double apk = a[p][k], aqk = a[q][k];
                    a[p][k] = c * apk - s * aqk;
                    a[q][k] = s * apk + c * aqk;
                }
            }
        }
    }
    w[0] = a[0][0];
    w[1] = a[1][1];
    w[2] = a[2][2];
    for (int i = 0; i < 3; ++i)
        for (int j = i + 1; j < 3; ++j)
            if (w[j] < w[i]) {
                double t = w[i];
                w[i] = w[j];
                w[j] = t;
            }
}

static void list_text(const double *v, int n, char *buf, size_t len)
{
    size_t k = (size_t)snprintf(buf, len, "[");
    for (int i = 0; i < n && k < len; ++i) {
        char b[40];
        k += (size_t)snprintf(buf + k, len - k, "%s%s", i ? ", " : "", ves_repr_double(v[i], b, sizeof b));
    }
    if (k < len) snprintf(buf + k, len - k, "]");
}

/* model._angle: stem_rad or stem_deg (exactly one), in rad; returns 1 with the value, 0
 * without (a problem recorded, or absent and not required: then *used_default = 1). */
static int angle(VesReader *rd, const VesToml *t, const char *stem, const char *where, int n, int required,
                 double *out, int *present_rad)
{
    char krad[64], kdeg[64], field[160];
    snprintf(krad, sizeof krad, "%s_rad", stem);
    snprintf(kdeg, sizeof kdeg, "%s_deg", stem);
    const int has_rad = ves_toml_get(t, krad) != NULL, has_deg = ves_toml_get(t, kdeg) != NULL;
    if (present_rad) *present_rad = has_rad;
    if (has_rad && has_deg) {
        snprintf(field, sizeof field, "%s.%s", where, krad);
        ves_reader_problem(rd, ves_line(ves_toml_get(t, krad)), field, "give %s or %s, not both", krad, kdeg);
        return 0;
    }
    if (!has_rad && !has_deg) {
        if (required) {
            snprintf(field, sizeof field, "%s.%s", where, krad);
            ves_reader_problem(rd, ves_line(t), field, "missing");
        }
        return 0;
    }
    const char *key = has_rad ? krad : kdeg;
    snprintf(field, sizeof field, "%s.%s", where, key);
    int ok;
    if (n == 0) ok = ves_reader_number(rd, t, key, field, VES_REQUIRED, 0.0, out);
    else ok = ves_reader_array(rd, t, key, field, VES_REQUIRED, n, 0, n, out, NULL) == 1;
    if (!ok) return 0;
    if (!has_rad) {
        /* math.radians and np.radians: x * (pi / 180) */
        for (int i = 0; i < (n ? n : 1); ++i) out[i] = out[i] * (M_PI / 180.0);
    }
    return 1;
}

/* model._check_inertia; returns 1 with the symmetrized tensor in I. */
static int check_inertia(VesReader *rd, double I[3][3], const char *field, int line, int accept)
{
    double scale = 0.0;
    for (int i = 0; i < 3; ++i)
        for (int j = 0; j < 3; ++j)
            if (fabs(I[i][j]) > scale) scale = fabs(I[i][j]);
    if (scale < 1e-300) scale = 1e-300;
    double asym = 0.0;
    for (int i = 0; i < 3; ++i)
        for (int j = 0; j < 3; ++j)
            if (fabs(I[i][j] - I[j][i]) > asym) asym = fabs(I[i][j] - I[j][i]);
    if (asym > INERTIA_RTOL * scale) {
        char a[200], b[200], c[200];
        list_text(I[0], 3, a, sizeof a);
        list_text(I[1], 3, b, sizeof b);
        list_text(I[2], 3, c, sizeof c);
        ves_reader_problem(rd, line, field, "must be symmetric, got [%s, %s, %s]", a, b, c);
        return 0;
    }
    double S[3][3];
    for (int i = 0; i < 3; ++i)
        for (int j = 0; j < 3; ++j) S[i][j] = 0.5 * (I[i][j] + I[j][i]);
    double w[3];
    eig_sym3(S, w);
    if (w[0] < -INERTIA_RTOL * scale) {
        ves_reader_problem(rd, line, field, "must be positive semi-definite, has principal moment %.6g kg m^2", w[0]);
        return 0;
    }
    const double sum = w[0] + w[1] + w[2];
    if (!accept && (sum - 2.0 * w[0] < -INERTIA_RTOL * scale || sum - 2.0 * w[1] < -INERTIA_RTOL * scale ||
                    sum - 2.0 * w[2] < -INERTIA_RTOL * scale)) {
        double r[3];
        for (int i = 0; i < 3; ++i) r[i] = round(w[i] * 1e12) / 1e12;
        char t[200];
        list_text(r, 3, t, sizeof t);
        ves_reader_problem(rd, line, field, "principal moments %s break the triangle inequality (no real body "
                           "has them); fix them or add accept_nonphysical_inertia = \"<reason>\"", t);
        return 0;
    }
    memcpy(I, S, sizeof S);
    return 1;
}

/* model._body; returns 1 with the body. */
static int body(VesReader *rd, const VesToml *t, const char *where, VesBody *b)
{
    static const char *const keys[] = {"name", "mass_kg", "com_m", "inertia_kgm2", "accept_nonphysical_inertia", NULL};
    char field[160];
    ves_reader_unknown_keys(rd, t, keys, where);
    const char *name;
    snprintf(field, sizeof field, "%s.name", where);
    int ok = ves_reader_string(rd, t, "name", field, 0, NULL, "", &name);
    double mass = 0.0, com[3];
    snprintf(field, sizeof field, "%s.mass_kg", where);
    ok &= ves_reader_number(rd, t, "mass_kg", field, VES_REQUIRED | VES_NONNEG, 0.0, &mass);
    snprintf(field, sizeof field, "%s.com_m", where);
    ok &= ves_reader_array(rd, t, "com_m", field, VES_REQUIRED, 3, 0, 3, com, NULL) == 1;
    const char *accept = NULL;
    snprintf(field, sizeof field, "%s.accept_nonphysical_inertia", where);
    ok &= ves_reader_string(rd, t, "accept_nonphysical_inertia", field, 0, NULL, NULL, &accept);
    snprintf(field, sizeof field, "%s.inertia_kgm2", where);
    const VesToml *raw = ves_toml_get(t, "inertia_kgm2");
    double I[3][3];
    int have_inertia = 0;
    if (!raw) {
        ves_reader_problem(rd, ves_line(t), field, "missing");
    } else {
        /* np.asarray(..., dtype=object).ndim == 2: a list of equally long lists */
        int two_d = raw->type == VES_TOML_ARRAY && raw->n > 0;
        for (int k = 0; two_d && k < raw->n; ++k)
            if (raw->items[k]->type != VES_TOML_ARRAY || raw->items[k]->n != raw->items[0]->n) two_d = 0;
        double v[9];
        if (two_d) {
            if (ves_reader_array(rd, t, "inertia_kgm2", field, VES_REQUIRED, 3, 3, 3, v, NULL) == 1) {
                for (int i = 0; i < 3; ++i)
                    for (int j = 0; j < 3; ++j) I[i][j] = v[3 * i + j];
                have_inertia = 1;
            }
        } else if (ves_reader_array(rd, t, "inertia_kgm2", field, VES_REQUIRED, 6, 0, 6, v, NULL) == 1) {
            /* model.inertia_from_vector: (Ixx, Iyy, Izz, Ixy, Ixz, Iyz) */
            I[0][0] = v[0]; I[0][1] = v[3]; I[0][2] = v[4];
            I[1][0] = v[3]; I[1][1] = v[1]; I[1][2] = v[5];
            I[2][0] = v[4]; I[2][1] = v[5]; I[2][2] = v[2];
            have_inertia = 1;
        }
        if (have_inertia) have_inertia = check_inertia(rd, I, field, raw->line, accept != NULL);
    }
    if (!ok || !have_inertia) return 0;
    if (mass == 0.0) {
        for (int i = 0; i < 3; ++i)
            for (int j = 0; j < 3; ++j)
                if (I[i][j] != 0.0) {
                    ves_reader_problem(rd, raw->line, field, "a massless body must have zero inertia");
                    return 0;
                }
    }
    (void)name;
    b->mass = mass;
    memcpy(b->com, com, sizeof com);
    memcpy(b->I, I, sizeof I);
    return 1;
}

/* model._table_list: an array of tables (or NULL, a problem recorded) */
static const VesToml *table_list(VesReader *rd, const VesToml *data, const char *key)
{
    const VesToml *v = ves_toml_get(data, key);
    if (!v) {
        ves_reader_problem(rd, 0, key, "missing (an array of tables [[%s]])", key);
        return NULL;
    }
    int ok = v->type == VES_TOML_ARRAY;
    for (int k = 0; ok && k < v->n; ++k)
        if (v->items[k]->type != VES_TOML_TABLE) ok = 0;
    if (!ok) {
        ves_reader_problem(rd, v->line, key, "must be an array of tables [[%s]]", key);
        return NULL;
    }
    return v;
}

/* model._combine: two bodies in one frame as one (mass, centre of mass, parallel axes) */
static void combine(const VesBody *a, const VesBody *b, VesBody *out)
{
    const double m = a->mass + b->mass;
    double com[3];
    for (int i = 0; i < 3; ++i) com[i] = m > 0 ? (a->mass * a->com[i] + b->mass * b->com[i]) / m : a->com[i];
    double I[3][3];
    for (int i = 0; i < 3; ++i)
        for (int j = 0; j < 3; ++j) I[i][j] = a->I[i][j] + b->I[i][j];
    const VesBody *parts[2] = {a, b};
    for (int k = 0; k < 2; ++k) {
        double r[3];
        for (int i = 0; i < 3; ++i) r[i] = parts[k]->com[i] - com[i];
        const double rr = r[0] * r[0] + r[1] * r[1] + r[2] * r[2];
        for (int i = 0; i < 3; ++i)
            for (int j = 0; j < 3; ++j)
                I[i][j] = I[i][j] + parts[k]->mass * ((i == j ? rr : 0.0) - r[i] * r[j]);
    }
    out->mass = m;
    memcpy(out->com, com, sizeof com);
    memcpy(out->I, I, sizeof I);
}

/* (xx, yy, zz, xy, xz, yz) of M (|P|^2 E - P P^T), model._mass_constants' shift */
static void shift_constants(double M, const double *P, double *out)
{
    const double pp = P[0] * P[0] + P[1] * P[1] + P[2] * P[2];
    double S[3][3];
    for (int i = 0; i < 3; ++i)
        for (int j = 0; j < 3; ++j) S[i][j] = M * ((i == j ? pp : 0.0) - P[i] * P[j]);
    out[0] = M * P[0]; out[1] = M * P[1]; out[2] = M * P[2];
    out[3] = S[0][0]; out[4] = S[1][1]; out[5] = S[2][2]; out[6] = S[0][1]; out[7] = S[0][2]; out[8] = S[1][2];
}

static void derive(VesRobotModel *m)
{
    const int n = m->n;
    for (int k = 0; k < n; ++k) {
        const VesJoint *j = &m->joints[k];
        m->ca[k] = cos(j->alpha);
        m->sa[k] = sin(j->alpha);
        /* Rx(alpha) (a, 0, 0) + Rx(alpha) Rz(theta) (0, 0, d) = (a, -sin(alpha) d, cos(alpha) d) */
        m->p_fixed[k][0] = j->a;
        m->p_fixed[k][1] = -m->sa[k] * j->d;
        m->p_fixed[k][2] = m->ca[k] * j->d;
    }
    for (int k = 0; k <= n; ++k) m->bodies[k] = m->links[k];
    if (m->has_payload) combine(&m->links[n], &m->payload, &m->bodies[n]);
    double masses[VES_ROBOT_READ_MAX_JOINTS + 1];
    for (int k = 0; k <= n; ++k) {
        const VesBody *b = &m->bodies[k];
        m->body_diagonal[k] = b->I[0][1] == 0.0 && b->I[0][2] == 0.0 && b->I[1][0] == 0.0 && b->I[1][2] == 0.0 &&
                              b->I[2][0] == 0.0 && b->I[2][1] == 0.0;
        masses[k] = b->mass;
        /* own: m c and K = I + m (|c|^2 E - c c^T) */
        const double *c = b->com;
        const double cc = c[0] * c[0] + c[1] * c[1] + c[2] * c[2];
        double K[3][3];
        for (int i = 0; i < 3; ++i)
            for (int j = 0; j < 3; ++j) K[i][j] = b->I[i][j] + b->mass * ((i == j ? cc : 0.0) - c[i] * c[j]);
        double *o = m->own[k];
        o[0] = b->mass * c[0]; o[1] = b->mass * c[1]; o[2] = b->mass * c[2];
        o[3] = K[0][0]; o[4] = K[1][1]; o[5] = K[2][2]; o[6] = K[0][1]; o[7] = K[0][2]; o[8] = K[1][2];
    }
    for (int k = 0; k < n; ++k) {
        /* sum(masses[k + 1:]) as Python's sum: 0 + m_{k+1} + ... left to right */
        double M = 0.0;
        for (int i = k + 1; i <= n; ++i) M += masses[i];
        shift_constants(M, m->p_fixed[k], m->joint_shift[k]);
    }
    double M = 0.0;
    for (int i = 0; i <= n; ++i) M += masses[i];
    shift_constants(M, m->base_origin, m->base_shift);
    m->base_identity = 1;
    for (int i = 0; i < 3; ++i)
        for (int j = 0; j < 3; ++j)
            if (m->base_R[i][j] != (i == j ? 1.0 : 0.0)) m->base_identity = 0;
    m->total_mass = ves_numpy_sum(masses, n + 1);
}

int ves_load_robot(const char *path, const char *value, const char *builtin_list, int max_joints,
                   VesRobotModel *m, char *msg, size_t msglen)
{
    static const char *const WHAT = "robot file";
    memset(m, 0, sizeof *m);
    snprintf(m->source, sizeof m->source, "%s", path);
    VesReader rd;
    /* a bare name that is neither a file nor a built-in robot: say which names exist */
    const char *base = strrchr(value, '/');
    base = base ? base + 1 : value;
    FILE *probe = fopen(path, "rb");
    const int missing = !probe && errno == ENOENT;
    if (probe) fclose(probe);
    if (missing && !strchr(value, '/') && !strchr(base, '.')) {
        /* model._load_file's text: no field, the file itself is the problem */
        snprintf(msg, msglen, "%s: invalid %s (1 problem(s)):\n  %s: file not found (built-in robots: %s)", path,
                 WHAT, path, builtin_list);
        return -1;
    }
    if (ves_reader_open(&rd, path, WHAT, msg, msglen) != 0) return -1;
    const VesToml *data = rd.root;
    static const char *const top_keys[] = {"name", "description", "base", "joints", "links", "payload", NULL};
    ves_reader_unknown_keys(&rd, data, top_keys, "");
    const char *name = NULL, *description = NULL;
    if (ves_reader_string(&rd, data, "name", "name", VES_REQUIRED, NULL, NULL, &name))
        snprintf(m->name, sizeof m->name, "%s", name);
    ves_reader_string(&rd, data, "description", "description", 0, NULL, "", &description);

    const VesToml *base_t = ves_reader_table(&rd, data, "base", "base", 1);
    static const char *const base_keys[] = {"origin_m", "rotation_xyz_rad", "rotation_xyz_deg", NULL};
    ves_reader_unknown_keys(&rd, base_t, base_keys, "base");
    ves_reader_array(&rd, base_t, "origin_m", "base.origin_m", VES_REQUIRED, 3, 0, 3, m->base_origin, NULL);
    double rot[3] = {0.0, 0.0, 0.0};
    if (base_t && !angle(&rd, base_t, "rotation_xyz", "base", 3, 0, rot, NULL))
        rot[0] = rot[1] = rot[2] = 0.0;
    rotation_xyz(rot, m->base_R);

    const VesToml *jt = table_list(&rd, data, "joints");
    if (jt && jt->n == 0) ves_reader_problem(&rd, jt->line, "joints", "needs at least one joint");
    int n_joints = jt ? jt->n : 0;
    int joints_ok = 1;
    for (int i = 0; jt && i < jt->n; ++i) {
        const VesToml *t = jt->items[i];
        char w[32], field[96];
        snprintf(w, sizeof w, "joints[%d]", i + 1);
        static const char *const jkeys[] = {"name", "type", "alpha_rad", "alpha_deg", "a_m", "d_m",
                                            "theta_offset_rad", "theta_offset_deg", "limits_rad", "limits_deg",
                                            NULL};
        ves_reader_unknown_keys(&rd, t, jkeys, w);
        VesJoint j;
        memset(&j, 0, sizeof j);
        const char *jname = NULL, *jtype = NULL;
        char defname[32];
        snprintf(defname, sizeof defname, "joint%d", i + 1);
        snprintf(field, sizeof field, "%s.name", w);
        int ok = ves_reader_string(&rd, t, "name", field, 0, NULL, defname, &jname);
        static const char *const types[] = {"revolute", NULL};
        snprintf(field, sizeof field, "%s.type", w);
        ok &= ves_reader_string(&rd, t, "type", field, VES_REQUIRED, types, NULL, &jtype);
        ok &= angle(&rd, t, "alpha", w, 0, 1, &j.alpha, NULL);
        snprintf(field, sizeof field, "%s.a_m", w);
        ok &= ves_reader_number(&rd, t, "a_m", field, VES_REQUIRED, 0.0, &j.a);
        snprintf(field, sizeof field, "%s.d_m", w);
        ok &= ves_reader_number(&rd, t, "d_m", field, VES_REQUIRED, 0.0, &j.d);
        const int has_off = ves_toml_get(t, "theta_offset_rad") || ves_toml_get(t, "theta_offset_deg");
        if (has_off) ok &= angle(&rd, t, "theta_offset", w, 0, 0, &j.theta_offset, NULL);
        else j.theta_offset = 0.0;
        double lim[2];
        int lim_rad = 0;
        if (angle(&rd, t, "limits", w, 2, 1, lim, &lim_rad)) {
            if (!(lim[0] < lim[1])) {
                const char *key = lim_rad ? "limits_rad" : "limits_deg";
                snprintf(field, sizeof field, "%s.%s", w, key);
                double given[2];
                VesReader quiet;
                memset(&quiet, 0, sizeof quiet);
                ves_reader_array(&quiet, t, key, field, VES_REQUIRED, 2, 0, 2, given, NULL);
                free(quiet.text);
                char txt[100];
                list_text(given, 2, txt, sizeof txt);
                ves_reader_problem(&rd, ves_line(ves_toml_get(t, key)), field,
                                   "must be [min, max] with min < max, got %s", txt);
                ok = 0;
            } else {
                j.q_min = lim[0];
                j.q_max = lim[1];
            }
        } else {
            ok = 0;
        }
        if (ok && i < VES_ROBOT_READ_MAX_JOINTS) {
            snprintf(j.name, sizeof j.name, "%s", jname);
            m->joints[i] = j;
        } else {
            joints_ok = 0;
        }
    }

    const VesToml *lt = table_list(&rd, data, "links");
    if (jt && lt && jt->n && lt->n && lt->n != jt->n + 1)
        ves_reader_problem(&rd, lt->line, "links", "needs n + 1 = %d links (link 0 first) for %d joints, got %d",
                           jt->n + 1, jt->n, lt->n);
    int links_ok = 1;
    for (int i = 0; lt && i < lt->n; ++i) {
        char w[32];
        snprintf(w, sizeof w, "links[%d]", i);
        VesBody b;
        if (body(&rd, lt->items[i], w, &b) && i <= VES_ROBOT_READ_MAX_JOINTS) m->links[i] = b;
        else links_ok = 0;
    }
    if (ves_toml_get(data, "payload")) {
        const VesToml *pt = ves_reader_table(&rd, data, "payload", "payload", 1);
        if (pt) {
            if (body(&rd, pt, "payload", &m->payload)) m->has_payload = 1;
        }
    }
    if (ves_reader_finish(&rd, msg, msglen) != 0) {
        ves_reader_free(&rd);
        return -1;
    }
    ves_reader_free(&rd);
    if (n_joints > max_joints || !joints_ok || !links_ok) {
        /* the Python adapter's refusal (Robot.parameters) */
        snprintf(msg, msglen, "robot '%s' has %d joints; this FMU is sized for %d", m->name, n_joints, max_joints);
        return -1;
    }
    m->n = n_joints;
    derive(m);
    return 0;
}

/* -- the mounting stack ----------------------------------------------------------------- */

/* model.payload_at / with_payload: a point mass on the last joint's axis added to the file's
 * payload (combined as _combine does), the derived constants made again */
int ves_robot_add_payload(VesRobotModel *m, double mass, double distance, char *msg, size_t msglen)
{
    if (!(isfinite(mass) && mass >= 0.0)) {
        snprintf(msg, msglen, "payload.mass must be finite and >= 0 kg, got %.17g", mass);
        return -1;
    }
    if (!isfinite(distance)) {
        snprintf(msg, msglen, "payload.distance must be finite, got %.17g", distance);
        return -1;
    }
    if (mass == 0.0) return 0;
    VesBody point;
    memset(&point, 0, sizeof point);
    point.mass = mass;
    point.com[2] = distance;
    if (m->has_payload) {
        VesBody merged;
        combine(&m->payload, &point, &merged);
        m->payload = merged;
    } else {
        m->payload = point;
        m->has_payload = 1;
    }
    derive(m);
    return 0;
}

int ves_load_mounting(const char *path, VesMounting *mt, char *msg, size_t msglen)
{
    static const char *const WHAT = "mounting file";
    memset(mt, 0, sizeof *mt);
    VesReader rd;
    if (ves_reader_open(&rd, path, WHAT, msg, msglen) != 0) return -1;
    const VesToml *data = rd.root;
    static const char *const top_keys[] = {"sensor", "top_plate", "adapter_plate", "flange", NULL};
    ves_reader_unknown_keys(&rd, data, top_keys, "");
    const VesToml *sensor = ves_reader_table(&rd, data, "sensor", "sensor", 1);
    ves_reader_array(&rd, sensor, "origin_m", "sensor.origin_m", VES_REQUIRED, 3, 0, 3, mt->sensor_origin_P, NULL);
    double angle_deg = 0.0;
    ves_reader_number(&rd, sensor, "rotation_x_deg", "sensor.rotation_x_deg", VES_REQUIRED, 0.0, &angle_deg);
    const char *names[2] = {"top_plate", "adapter_plate"};
    VesPlate *plates[2] = {&mt->top_plate, &mt->adapter_plate};
    for (int k = 0; k < 2; ++k) {
        const VesToml *t = ves_reader_table(&rd, data, names[k], names[k], 1);
        static const char *const keys[] = {"mass_kg", "size_m", "centre_m", NULL};
        ves_reader_unknown_keys(&rd, t, keys, names[k]);
        char field[64];
        double mass = 0.0, size[3], centre[3];
        snprintf(field, sizeof field, "%s.mass_kg", names[k]);
        int ok = ves_reader_number(&rd, t, "mass_kg", field, VES_REQUIRED | VES_NONNEG, 0.0, &mass);
        snprintf(field, sizeof field, "%s.size_m", names[k]);
        ok &= ves_reader_array(&rd, t, "size_m", field, VES_REQUIRED | VES_POSITIVE, 3, 0, 3, size, NULL) == 1;
        snprintf(field, sizeof field, "%s.centre_m", names[k]);
        ok &= ves_reader_array(&rd, t, "centre_m", field, VES_REQUIRED, 3, 0, 3, centre, NULL) == 1;
        if (ok) {
            /* mounting.box_inertia: mass / 12 diag(b^2 + c^2, a^2 + c^2, a^2 + b^2) */
            const double a = size[0], b = size[1], c = size[2], f = mass / 12.0;
            memset(plates[k]->inertia_P, 0, sizeof plates[k]->inertia_P);
            plates[k]->inertia_P[0][0] = f * (b * b + c * c);
            plates[k]->inertia_P[1][1] = f * (a * a + c * c);
            plates[k]->inertia_P[2][2] = f * (a * a + b * b);
            plates[k]->mass_kg = mass;
            memcpy(plates[k]->centre_P, centre, sizeof centre);
        }
    }
    const VesToml *flange = ves_reader_table(&rd, data, "flange", "flange", 1);
    ves_reader_array(&rd, flange, "origin_m", "flange.origin_m", VES_REQUIRED, 3, 0, 3, mt->flange_origin_P, NULL);
    int bad = ves_reader_finish(&rd, msg, msglen);
    ves_reader_free(&rd);
    if (bad) return -1;
    /* frames.rotation_x(np.radians(angle)) */
    const double a = angle_deg * (M_PI / 180.0);
    const double c = cos(a), s = sin(a);
    mt->R_PS[0][0] = 1.0; mt->R_PS[0][1] = 0.0; mt->R_PS[0][2] = 0.0;
    mt->R_PS[1][0] = 0.0; mt->R_PS[1][1] = c;   mt->R_PS[1][2] = -s;
    mt->R_PS[2][0] = 0.0; mt->R_PS[2][1] = s;   mt->R_PS[2][2] = c;
    return 0;
}
