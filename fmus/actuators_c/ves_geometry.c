/* The Stewart geometry file; see ves_geometry.h.  Sections, fields, kinds, checks, their
 * order and texts follow components/stewart/geometry.py (load_geometry, _check_home). */
#include "ves_geometry.h"

#include <math.h>
#include <stdio.h>
#include <string.h>

#include "ves_actuators_generated.h"
#include "ves_datafile.h"

#ifndef M_PI
#define M_PI 3.14159265358979323846
#endif

enum { K_NUM, K_POS, K_INT, K_VEC3, K_JOINTS };

typedef struct {
    const char *key;
    int kind;
} Field;

static const Field DESIGN[] = {{"base_radius_m", K_POS}, {"platform_radius_m", K_POS}, {"pair_centres_deg", K_VEC3},
                               {"base_half_separation_deg", K_NUM}, {"platform_half_separation_deg", K_NUM},
                               {"platform_rotation_deg", K_NUM}, {"home_height_m", K_POS}, {NULL, 0}};
static const Field EXPLICIT[] = {{"base_joints_m", K_JOINTS}, {"platform_joints_m", K_JOINTS},
                                 {"home_position_m", K_VEC3}, {"home_angles_deg", K_VEC3}, {NULL, 0}};
static const Field LIMITS[] = {{"leg_min_m", K_POS}, {"leg_max_m", K_POS}, {"leg_offset_m", K_NUM},
                               {"workspace_translation_m", K_POS}, {"workspace_rotation_deg", K_POS},
                               {"universal_joint_max_deg", K_POS}, {"spherical_joint_max_deg", K_POS},
                               {"leg_diameter_m", K_POS}, {NULL, 0}};
static const Field TRANSDUCER[] = {{"counts_per_inch", K_POS}, {"counter_bits", K_INT}, {NULL, 0}};

static const char *const SECTION_NAMES[] = {"design", "explicit", "limits", "transducer", NULL};
static const Field *const SECTION_FIELDS[] = {DESIGN, EXPLICIT, LIMITS, TRANSDUCER};
static const int SECTION_OPTIONAL[] = {1, 1, 0, 0};

/* _Reader.get: one field of a section by kind; 1 with the value(s) in out */
static int get(VesReader *rd, const char *section, const char *key, int kind, int required, double *out)
{
    char field[128];
    snprintf(field, sizeof field, "%s.%s", section, key);
    const VesToml *sec = ves_toml_get(rd->root, section);
    if (sec && sec->type != VES_TOML_TABLE) sec = NULL;
    unsigned flags = required ? VES_REQUIRED : 0;
    if (!sec) {
        /* a missing (or malformed) section reads as an empty table */
        if (required) ves_reader_problem(rd, 0, field, "missing");
        return 0;
    }
    if (!ves_toml_get(sec, key) && !required) return 0;
    switch (kind) {
    case K_NUM: return ves_reader_number(rd, sec, key, field, flags, 0.0, out);
    case K_POS: return ves_reader_number(rd, sec, key, field, flags | VES_POSITIVE, 0.0, out);
    case K_INT: {
        long long v = 0;
        if (!ves_reader_integer(rd, sec, key, field, flags, 1, 1, 0, &v)) return 0;
        *out = (double)v;
        return 1;
    }
    case K_VEC3: return ves_reader_array(rd, sec, key, field, flags, 3, 0, 3, out, NULL) == 1;
    case K_JOINTS: return ves_reader_array(rd, sec, key, field, flags, 6, 3, 6, out, NULL) == 1;
    }
    return 0;
}

static int has(const VesToml *root, const char *section, const char *key)
{
    const VesToml *sec = ves_toml_get(root, section);
    return sec && sec->type == VES_TOML_TABLE && ves_toml_get(sec, key) != NULL;
}

static void round_list(const double *v, int n, double digits, char *buf, size_t len)
{
    size_t k = (size_t)snprintf(buf, len, "[");
    for (int i = 0; i < n && k < len; ++i) {
        char b[40];
        k += (size_t)snprintf(buf + k, len - k, "%s%s", i ? ", " : "",
                              ves_repr_double(round(v[i] * digits) / digits, b, sizeof b));
    }
    if (k < len) snprintf(buf + k, len - k, "]");
}

int ves_load_geometry(const char *path, VesStewartGeometry *geom, char *msg, size_t msglen)
{
    static const char *const WHAT = "Stewart geometry";
    memset(geom, 0, sizeof *geom);
    VesReader rd;
    if (ves_reader_open(&rd, path, WHAT, msg, msglen) != 0) return -1;
    const VesToml *data = rd.root;
    /* _Reader.check_unknown */
    for (int k = 0; k < data->n; ++k) {
        int s = -1;
        for (int i = 0; SECTION_NAMES[i]; ++i)
            if (strcmp(data->keys[k], SECTION_NAMES[i]) == 0) s = i;
        if (s < 0) {
            ves_reader_problem(&rd, data->items[k]->line, data->keys[k],
                               "unknown section; expected one of design, explicit, limits, transducer");
        } else if (data->items[k]->type != VES_TOML_TABLE) {
            ves_reader_problem(&rd, data->items[k]->line, data->keys[k], "must be a table");
        } else {
            const char *allowed[16];
            int n = 0;
            for (const Field *f = SECTION_FIELDS[s]; f->key; ++f) allowed[n++] = f->key;
            allowed[n] = NULL;
            ves_reader_unknown_keys(&rd, data->items[k], allowed, data->keys[k]);
        }
    }
    for (int i = 0; SECTION_NAMES[i]; ++i)
        if (!SECTION_OPTIONAL[i] && !ves_toml_get(data, SECTION_NAMES[i]))
            ves_reader_problem(&rd, 0, SECTION_NAMES[i], "missing section");

    /* explicit coordinates override the design parameters item by item */
    double base[18], plat[18], home_pos[3], home_ang[3];
    int have_base = get(&rd, "explicit", "base_joints_m", K_JOINTS, 0, base);
    int have_plat = get(&rd, "explicit", "platform_joints_m", K_JOINTS, 0, plat);
    int have_pos = get(&rd, "explicit", "home_position_m", K_VEC3, 0, home_pos);
    int have_ang = get(&rd, "explicit", "home_angles_deg", K_VEC3, 0, home_ang);
    const int need_joints = !has(data, "explicit", "base_joints_m") || !has(data, "explicit", "platform_joints_m");
    const int need_height = !has(data, "explicit", "home_position_m");
    double d[7][3];
    int dok[7];
    for (int i = 0; DESIGN[i].key; ++i)
        dok[i] = get(&rd, "design", DESIGN[i].key, DESIGN[i].kind, i == 6 ? need_height : need_joints, d[i]);
    for (int i = 3; i <= 4; ++i) {
        if (dok[i] && !(0.0 <= d[i][0] && d[i][0] < 60.0)) {
            char field[64], b[40];
            snprintf(field, sizeof field, "design.%s", DESIGN[i].key);
            ves_reader_problem(&rd, ves_line(ves_toml_get(ves_toml_get(data, "design"), DESIGN[i].key)), field,
                               "must be in [0, 60) deg, got %s", ves_repr_double(d[i][0], b, sizeof b));
            dok[i] = 0;
        }
    }
    if (need_joints && dok[0] && dok[1] && dok[2] && dok[3] && dok[4] && dok[5]) {
        /* geometry.joints_from_design */
        const double deg = M_PI / 180.0;
        const double rb = d[0][0], rp = d[1][0], sb = d[3][0] * deg, sp = d[4][0] * deg, rot = d[5][0] * deg;
        for (int k = 0; k < 3; ++k) {
            const double c = d[2][k] * deg;
            const double ba[2] = {c - sb, c + sb};
            const double pa[2] = {c - rot + sp, c + rot - sp};
            for (int j = 0; j < 2; ++j) {
                const int row = 2 * k + j;
                if (!has(data, "explicit", "base_joints_m")) {
                    base[3 * row] = rb * cos(ba[j]);
                    base[3 * row + 1] = rb * sin(ba[j]);
                    base[3 * row + 2] = 0.0;
                }
                if (!has(data, "explicit", "platform_joints_m")) {
                    plat[3 * row] = rp * cos(pa[j]);
                    plat[3 * row + 1] = rp * sin(pa[j]);
                    plat[3 * row + 2] = 0.0;
                }
            }
        }
        if (!has(data, "explicit", "base_joints_m")) have_base = 1;
        if (!has(data, "explicit", "platform_joints_m")) have_plat = 1;
    }
    double lim[8];
    int lok[8];
    for (int i = 0; LIMITS[i].key; ++i) lok[i] = get(&rd, "limits", LIMITS[i].key, LIMITS[i].kind, 1, &lim[i]);
    double cpi = 0.0, bits = 0.0;
    const int cpi_ok = get(&rd, "transducer", "counts_per_inch", K_POS, 1, &cpi);
    const int bits_ok = get(&rd, "transducer", "counter_bits", K_INT, 1, &bits);
    if (!have_pos && need_height && dok[6]) {
        home_pos[0] = 0.0;
        home_pos[1] = 0.0;
        home_pos[2] = d[6][0];
        have_pos = 1;
    }
    if (!have_ang && !has(data, "explicit", "home_angles_deg")) {
        home_ang[0] = home_ang[1] = home_ang[2] = 0.0;
        have_ang = 1;
    }
    const VesToml *limits_t = ves_toml_get(data, "limits");
    char b1[40], b2[40];
    if (lok[0] && lok[1] && lim[0] >= lim[1])
        ves_reader_problem(&rd, ves_line(ves_toml_get(limits_t, "leg_min_m")), "limits.leg_min_m",
                           "must be less than limits.leg_max_m (%s >= %s)", ves_repr_double(lim[0], b1, sizeof b1),
                           ves_repr_double(lim[1], b2, sizeof b2));
    for (int i = 4; i <= 6; ++i) {
        if (lok[i] && lim[i] >= 90.0) {
            char field[64];
            snprintf(field, sizeof field, "limits.%s", LIMITS[i].key);
            ves_reader_problem(&rd, ves_line(ves_toml_get(limits_t, LIMITS[i].key)), field,
                               "must be below 90 deg, got %s", ves_repr_double(lim[i], b1, sizeof b1));
        }
    }
    if (have_ang && (fabs(home_ang[0]) >= 90.0 || fabs(home_ang[1]) >= 90.0 || fabs(home_ang[2]) >= 90.0))
        ves_reader_problem(&rd, ves_line(ves_toml_get(ves_toml_get(data, "explicit"), "home_angles_deg")),
                           "explicit.home_angles_deg", "every angle must be within +-90 deg");
    if (lok[0] && lok[1] && lok[2] && cpi_ok && bits_ok && lim[0] < lim[1]) {
        /* the counter must represent every length between the end stops (report C.13) */
        const double scale = VES_INCH_M / cpi;
        const double c_min = (lim[0] - lim[2]) / scale, c_max = (lim[1] - lim[2]) / scale;
        const double c_top = ldexp(1.0, (int)(bits < 1100 ? bits : 1100)) - 1.0;
        if (c_min < 0)
            ves_reader_problem(&rd, ves_line(ves_toml_get(limits_t, "leg_offset_m")), "limits.leg_offset_m",
                               "must not exceed limits.leg_min_m (count at leg_min would be %.1f < 0)", c_min);
        if (c_max > c_top)
            ves_reader_problem(&rd, ves_line(ves_toml_get(limits_t, "leg_max_m")), "limits.leg_max_m",
                               "count at leg_max (%.1f) exceeds the %d-bit counter (%.0f); reduce the stroke or "
                               "raise limits.leg_offset_m", c_max, (int)bits, c_top);
    }
    if (ves_reader_problems(&rd) || !have_base || !have_plat || !have_pos || !have_ang) {
        if (!ves_reader_problems(&rd)) ves_reader_problem(&rd, 0, "design", "the joints or the home pose are missing");
        ves_reader_finish(&rd, msg, msglen);
        ves_reader_free(&rd);
        return -1;
    }
    const double deg = M_PI / 180.0;
    for (int i = 0; i < 6; ++i)
        for (int j = 0; j < 3; ++j) {
            geom->g.base[i][j] = base[3 * i + j];
            geom->g.plat[i][j] = plat[3 * i + j];
        }
    for (int j = 0; j < 3; ++j) {
        geom->g.home[j] = home_pos[j];
        geom->g.home[3 + j] = home_ang[j] * deg;
    }
    geom->leg_min_m = lim[0];
    geom->leg_max_m = lim[1];
    geom->leg_offset_m = lim[2];
    geom->workspace_translation_m = lim[3];
    geom->workspace_rotation_rad = lim[4] * deg;
    geom->universal_joint_max_rad = lim[5] * deg;
    geom->spherical_joint_max_rad = lim[6] * deg;
    geom->leg_diameter_m = lim[7];
    geom->counts_per_inch = cpi;
    geom->counter_bits = (int)bits;

    /* _check_home: the home pose itself passes every geometric safety limit */
    double L[6], uj[6], sj[6], dist[6];
    ves_inverse_kinematics(&geom->g, geom->g.home, L);
    int out = 0;
    for (int i = 0; i < 6; ++i)
        if (L[i] < geom->leg_min_m || L[i] > geom->leg_max_m) out = 1;
    if (out) {
        char t[300];
        round_list(L, 6, 1e4, t, sizeof t);
        ves_reader_problem(&rd, 0, "limits.leg_min_m/leg_max_m", "home leg lengths %s m outside [%s, %s] m", t,
                           ves_repr_double(geom->leg_min_m, b1, sizeof b1), ves_repr_double(geom->leg_max_m, b2, sizeof b2));
    }
    ves_joint_angles(&geom->g, geom->g.home, uj, sj);
    double umax = uj[0], smax = sj[0];
    for (int i = 1; i < 6; ++i) {
        if (uj[i] > umax || isnan(uj[i])) umax = uj[i];
        if (sj[i] > smax || isnan(sj[i])) smax = sj[i];
    }
    if (umax > geom->universal_joint_max_rad)
        ves_reader_problem(&rd, 0, "limits.universal_joint_max_deg", "home pose exceeds it (%.2f deg)",
                           umax * (180.0 / M_PI));
    if (smax > geom->spherical_joint_max_rad)
        ves_reader_problem(&rd, 0, "limits.spherical_joint_max_deg", "home pose exceeds it (%.2f deg)",
                           smax * (180.0 / M_PI));
    ves_adjacent_leg_distances(&geom->g, geom->g.home, dist);
    double dmin = dist[0];
    for (int i = 1; i < 6; ++i)
        if (dist[i] < dmin || isnan(dist[i])) dmin = dist[i];
    if (dmin < geom->leg_diameter_m)
        ves_reader_problem(&rd, 0, "limits.leg_diameter_m", "adjacent legs collide at home (distance %.4f m < %s m)",
                           dmin, ves_repr_double(geom->leg_diameter_m, b1, sizeof b1));
    int bad = ves_reader_finish(&rd, msg, msglen);
    ves_reader_free(&rd);
    return bad ? -1 : 0;
}
