/* The sensor data file and parameters; see ves_sensor_model.h.  Tables, fields, their order,
 * checks and texts follow components/sensor/core.py (_TABLES, load_sensor_params,
 * SensorParams.__post_init__). */
#include "ves_sensor_model.h"

#include <math.h>
#include <stdio.h>
#include <string.h>

#include "ves_datafile.h"
#include "ves_linalg.h"

double ves_cond6(const double a[VES_CH][VES_CH])
{
    /* singular values: square roots of the eigenvalues of a^T a */
    double ata[VES_CH * VES_CH], w[VES_CH], V[VES_CH * VES_CH];
    for (int i = 0; i < VES_CH; ++i)
        for (int j = 0; j < VES_CH; ++j) {
            double s = 0.0;
            for (int k = 0; k < VES_CH; ++k) s += a[k][i] * a[k][j];
            ata[i * VES_CH + j] = s;
        }
    if (ves_eig_sym(VES_CH, ata, w, V) != 0) return INFINITY;
    double lo = w[0], hi = w[0];
    for (int i = 1; i < VES_CH; ++i) {
        if (w[i] < lo) lo = w[i];
        if (w[i] > hi) hi = w[i];
    }
    if (!(lo > 0.0)) return INFINITY;
    return sqrt(hi / lo);
}

int ves_load_sensor(const char *path, VesSensorParams *p, char *msg, size_t msglen)
{
    static const char *const WHAT = "sensor data file";
    memset(p, 0, sizeof *p);
    VesReader rd;
    if (ves_reader_open(&rd, path, WHAT, msg, msglen) != 0) return -1;
    const VesToml *data = rd.root;
    /* _TABLES, in their order; _OPTIONAL_TABLES may be absent */
    static const char *const names[] = {"bridge", "amplifier", "filter", "adc", "bias", "noise", "excitation_noise",
                                        "drift", NULL};
    static const char *const k_bridge[] = {"excitation_V", "capacity", "sensitivity_uV_per_V", NULL};
    static const char *const k_amp[] = {"gain", NULL};
    static const char *const k_filter[] = {"order", "cutoff_hz", NULL};
    static const char *const k_adc[] = {"full_scale_V", "bits", "quantize", "saturate", NULL};
    static const char *const k_bias[] = {"wrench", NULL};
    static const char *const k_noise[] = {"enabled", "density", "discretization", "seed", NULL};
    static const char *const k_exc[] = {"enabled", "density", NULL};
    static const char *const k_drift[] = {"enabled", "period_s", "amplitude", "phase_rad", NULL};
    static const char *const *const keys[] = {k_bridge, k_amp, k_filter, k_adc, k_bias, k_noise, k_exc, k_drift};
    static const int optional[] = {0, 0, 0, 0, 1, 0, 1, 1};
    ves_reader_unknown_keys(&rd, data, names, "");
    const VesToml *t[8];
    for (int i = 0; names[i]; ++i) {
        t[i] = ves_reader_table(&rd, data, names[i], names[i], !optional[i]);
        ves_reader_unknown_keys(&rd, t[i], keys[i], names[i]);
    }
    const VesToml *b = t[0], *a = t[3], *n = t[5], *e = t[6], *d = t[7];
    ves_reader_number(&rd, b, "excitation_V", "bridge.excitation_V", VES_REQUIRED | VES_POSITIVE, 0.0, &p->excitation_V);
    ves_reader_array(&rd, b, "capacity", "bridge.capacity", VES_REQUIRED | VES_POSITIVE, 6, 0, 6, p->capacity, NULL);
    double s_uv[36];
    if (ves_reader_array(&rd, b, "sensitivity_uV_per_V", "bridge.sensitivity_uV_per_V", VES_REQUIRED, 6, 6, 6, s_uv,
                         NULL) == 1) {
        int diag_ok = 1;
        for (int i = 0; i < 6; ++i)
            if (!(s_uv[7 * i] > 0)) diag_ok = 0;
        double m[VES_CH][VES_CH];
        for (int i = 0; i < 6; ++i)
            for (int j = 0; j < 6; ++j) m[i][j] = s_uv[6 * i + j];
        const int line = ves_line(ves_toml_get(b, "sensitivity_uV_per_V"));
        if (!diag_ok)
            ves_reader_problem(&rd, line, "bridge.sensitivity_uV_per_V", "diagonal must be positive");
        else if (ves_cond6(m) > 1e8)
            ves_reader_problem(&rd, line, "bridge.sensitivity_uV_per_V",
                               "matrix is singular (C_proc = S_proc^-1 needs it invertible)");
        /* bridge_sensitivity = s_uv * 1e-6 */
        for (int i = 0; i < 6; ++i)
            for (int j = 0; j < 6; ++j) p->bridge_sensitivity[i][j] = m[i][j] * 1e-6;
    }
    ves_reader_array(&rd, t[1], "gain", "amplifier.gain", VES_REQUIRED | VES_POSITIVE, 6, 0, 6, p->amplifier_gain, NULL);
    long long order = 0, bits = 0;
    ves_reader_integer(&rd, t[2], "order", "filter.order", VES_REQUIRED, 1, 1, 0, &order);
    ves_reader_number(&rd, t[2], "cutoff_hz", "filter.cutoff_hz", VES_REQUIRED | VES_POSITIVE, 0.0,
                      &p->filter_cutoff_hz);
    ves_reader_number(&rd, a, "full_scale_V", "adc.full_scale_V", VES_REQUIRED | VES_POSITIVE, 0.0,
                      &p->adc_full_scale_V);
    ves_reader_integer(&rd, a, "bits", "adc.bits", VES_REQUIRED, 1, 2, 0, &bits);
    ves_reader_boolean(&rd, a, "quantize", "adc.quantize", 0, 1, &p->quantize);
    ves_reader_boolean(&rd, a, "saturate", "adc.saturate", 0, 1, &p->saturate);
    if (ves_reader_array(&rd, t[4], "wrench", "bias.wrench", 0, 6, 0, 6, p->bias, NULL) != 1)
        memset(p->bias, 0, sizeof p->bias);
    ves_reader_boolean(&rd, n, "enabled", "noise.enabled", VES_REQUIRED, 0, &p->noise_enabled);
    ves_reader_array(&rd, n, "density", "noise.density", VES_REQUIRED | VES_NONNEG, 6, 0, 6, p->noise_density, NULL);
    static const char *const discretizations[] = {"exact", "held", NULL};
    const char *disc = "exact";
    if (ves_reader_string(&rd, n, "discretization", "noise.discretization", 0, discretizations, "exact", &disc))
        p->noise_held = strcmp(disc, "held") == 0;
    ves_reader_integer(&rd, n, "seed", "noise.seed", VES_REQUIRED, 1, 0, 0, &p->seed);
    ves_reader_boolean(&rd, e, "enabled", "excitation_noise.enabled", 0, 0, &p->excitation_noise_enabled);
    if (ves_reader_array(&rd, e, "density", "excitation_noise.density", VES_NONNEG, 6, 0, 6,
                         p->excitation_noise_density, NULL) != 1)
        memset(p->excitation_noise_density, 0, sizeof p->excitation_noise_density);
    ves_reader_boolean(&rd, d, "enabled", "drift.enabled", 0, 0, &p->drift_enabled);
    ves_reader_number(&rd, d, "period_s", "drift.period_s", VES_POSITIVE, 86400.0, &p->drift_period_s);
    if (ves_reader_array(&rd, d, "amplitude", "drift.amplitude", 0, 6, 0, 6, p->drift_amplitude, NULL) != 1)
        memset(p->drift_amplitude, 0, sizeof p->drift_amplitude);
    if (ves_reader_array(&rd, d, "phase_rad", "drift.phase_rad", 0, 6, 0, 6, p->drift_phase_rad, NULL) != 1)
        memset(p->drift_phase_rad, 0, sizeof p->drift_phase_rad);
    p->filter_order = (int)(order < 1000000 ? order : 1000000);
    p->adc_bits = (int)(bits < 1100 ? bits : 1100);
    int bad = ves_reader_finish(&rd, msg, msglen);
    ves_reader_free(&rd);
    return bad ? -1 : 0;
}

static int finite6(const double *v)
{
    for (int i = 0; i < 6; ++i)
        if (!isfinite(v[i])) return 0;
    return 1;
}

int ves_sensor_finish_params(VesSensorParams *p, char *msg, size_t msglen)
{
    /* SensorParams.__post_init__'s checks (the file's values passed them already; the FMU's
     * overrides, bias and seed, may not) */
    if (!finite6(p->bias)) {
        snprintf(msg, msglen, "SensorParams.bias must be finite");
        return -1;
    }
    if (p->seed < 0) {
        snprintf(msg, msglen, "SensorParams.seed must be an integer >= 0, got %lld", p->seed);
        return -1;
    }
    if (p->filter_order > VES_MAX_FILTER_ORDER) {
        snprintf(msg, msglen, "filter.order: the native sensor FMU supports Butterworth orders up to %d, got %d",
                 VES_MAX_FILTER_ORDER, p->filter_order);
        return -1;
    }
    for (int i = 0; i < 6; ++i)
        for (int j = 0; j < 6; ++j) p->S[i][j] = p->bridge_sensitivity[i][j] * p->excitation_V;
    for (int i = 0; i < 6; ++i) {
        for (int j = 0; j < 6; ++j) p->AS[i][j] = p->amplifier_gain[i] * p->S[i][j];
        p->Adiag[i] = p->amplifier_gain[i] * p->S[i][i];
        p->Abias[i] = p->Adiag[i] * p->bias[i];
        const double q = p->Adiag[i] * p->noise_density[i];
        p->sqrt_qg[i] = sqrt(0.5 * (q * q));
    }
    p->K_ad = p->adc_full_scale_V / ldexp(1.0, p->adc_bits - 1);
    p->max_counts = ldexp(1.0, p->adc_bits - 1) - 1.0;
    return 0;
}
