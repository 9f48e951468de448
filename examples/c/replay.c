/*
 * A minimal simulator host: links the coham core through its C ABI, replays the golden
 * Rocket Man and COHAM cases (testdata/golden/cue_pulls_*.csv) and compares every sample with
 * the independent numpy/scipy reference, checks every output field bit for bit against the committed
 * snapshots (testdata/golden/snapshots.csv). Also exercises the ABI's error paths.
 *
 * Build and run: `make c-example` (compiled with -fsanitize=address,undefined).
 * Usage: replay GOLDEN_DIR        exit status 0 when every check passes.
 */
#include <math.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "coham.h"

#define MAX_COLS 32
#define MAX_ROWS 20000
#define RAD2DEG (180.0 / 3.14159265358979323846)

typedef struct {
    char names[MAX_COLS][64];
    int ncols;
    int nrows;
    double *data; /* row-major nrows x ncols */
} Csv;

static int csv_read(const char *path, Csv *csv) {
    FILE *f = fopen(path, "r");
    if (!f) {
        fprintf(stderr, "cannot open %s\n", path);
        return -1;
    }
    char line[8192];
    if (!fgets(line, sizeof line, f)) {
        fclose(f);
        return -1;
    }
    csv->ncols = 0;
    for (char *tok = strtok(line, ",\r\n"); tok && csv->ncols < MAX_COLS; tok = strtok(NULL, ",\r\n")) {
        snprintf(csv->names[csv->ncols++], 64, "%s", tok);
    }
    csv->data = malloc(sizeof(double) * MAX_ROWS * MAX_COLS);
    csv->nrows = 0;
    while (csv->nrows < MAX_ROWS && fgets(line, sizeof line, f)) {
        char *p = line;
        for (int j = 0; j < csv->ncols; j++) {
            char *end;
            csv->data[csv->nrows * csv->ncols + j] = strtod(p, &end);
            p = (*end == ',') ? end + 1 : end;
        }
        csv->nrows++;
    }
    fclose(f);
    return 0;
}

static int csv_col(const Csv *csv, const char *name) {
    for (int j = 0; j < csv->ncols; j++)
        if (strcmp(csv->names[j], name) == 0) return j;
    fprintf(stderr, "no column %s\n", name);
    exit(2);
}

static int failures = 0;

/* The number `key = value` at the top level of a golden TOML file (before any [section]); the
 * tolerances live there. A missing key is an error: the test must not run on a made-up value. */
static double toml_number(const char *dir, const char *file, const char *key) {
    char path[1024], line[512];
    snprintf(path, sizeof path, "%s/%s", dir, file);
    FILE *f = fopen(path, "r");
    if (!f) {
        fprintf(stderr, "cannot open %s\n", path);
        exit(2);
    }
    size_t n = strlen(key);
    while (fgets(line, sizeof line, f)) {
        if (line[0] == '[') break;
        if (strncmp(line, key, n) == 0 && (line[n] == ' ' || line[n] == '=')) {
            char *eq = strchr(line, '=');
            char *end;
            double v = eq ? strtod(eq + 1, &end) : NAN;
            fclose(f);
            if (!eq || end == eq + 1 || !isfinite(v)) {
                fprintf(stderr, "%s: %s is not a number\n", path, key);
                exit(2);
            }
            return v;
        }
    }
    fclose(f);
    fprintf(stderr, "%s: no top-level key %s\n", path, key);
    exit(2);
}

static void check(int ok, const char *what) {
    if (!ok) {
        fprintf(stderr, "FAIL: %s\n", what);
        failures++;
    }
}

/* Replay one golden case; tolerances (deg, deg/s) as in testdata/golden/cue_pulls*.toml. */
/* `caz_deg` > 0: the case's CAZ (its TOML's [caz], at every G); 0: the preset's. */
static void replay(const char *dir, const char *file, const char *filter, const char *platform, double tol_deg,
                   double tol_deg_s, double caz_deg) {
    char path[1024];
    snprintf(path, sizeof path, "%s/%s", dir, file);
    Csv csv;
    if (csv_read(path, &csv) != 0) {
        failures++;
        return;
    }
    int c_nz = csv_col(&csv, "nz_g"), c_st = csv_col(&csv, "stick_pitch_lbf");
    int c_th = csv_col(&csv, "theta_cabin_deg"), c_mm = csv_col(&csv, "mismatch_deg");
    int c_rt = csv_col(&csv, "cabin_rate_deg_s"), c_co = csv_col(&csv, "coriolis_deg_s2");
    int c_om = csv_col(&csv, "omega_centrifuge_rad_s");

    static CohamConfig cfg; /* static: the opaque storage is a few kB */
    check(coham_config_default(&cfg, sizeof cfg, platform, filter) == COHAM_OK, "config default");
    if (caz_deg > 0) {
        const double g[2] = {1.0, 3.0}, w[2] = {caz_deg, caz_deg};
        check(coham_config_set_table(&cfg, "caz", g, w, 2) == COHAM_OK, "the case's CAZ");
    }
    double dt = csv.data[1 * csv.ncols + 0] - csv.data[0];
    static CohamCue cue;
    char err[256] = "";
    CohamResult r = coham_cue_init(&cue, sizeof cue, &cfg, dt, csv.data[c_nz], csv.data[c_st], err, sizeof err);
    check(r == COHAM_OK, "init");
    double worst_th = 0, worst_mm = 0, worst_rt = 0, worst_co = 0, worst_om = 0;
    for (int i = 0; i < csv.nrows; i++) {
        const double *row = &csv.data[i * csv.ncols];
        CohamOutput o;
        if (coham_cue_step(&cue, row[c_nz], row[c_st], &o) != COHAM_OK) {
            failures++;
            break;
        }
        worst_th = fmax(worst_th, fabs(o.theta_cabin_rad * RAD2DEG - row[c_th]));
        worst_mm = fmax(worst_mm, fabs(o.mismatch_rad * RAD2DEG - row[c_mm]));
        worst_rt = fmax(worst_rt, fabs(o.cabin_rate_rad_s * RAD2DEG - row[c_rt]));
        worst_co = fmax(worst_co, fabs(o.coriolis_rad_s2 * RAD2DEG - row[c_co]));
        worst_om = fmax(worst_om, fabs(o.omega_centrifuge_rad_s - row[c_om]));
    }
    printf("replay %-12s on %-9s %5d samples: max |error| theta %.1e deg, mismatch %.1e deg, "
           "rate %.1e deg/s, coriolis %.1e deg/s^2, omega %.1e rad/s\n",
           filter, platform, csv.nrows, worst_th, worst_mm, worst_rt, worst_co, worst_om);
    check(worst_th <= tol_deg && worst_mm <= tol_deg, "angles within tolerance of the reference");
    check(worst_rt <= tol_deg_s && worst_co <= tol_deg_s, "rates within tolerance of the reference");
    check(worst_om <= 1e-12, "omega within 1e-12 rad/s of the reference");
    free(csv.data);
}

/* ---- Bit-exact snapshots (testdata/golden/snapshots.csv, written by `make snapshots` from the
 * core): the FNV-1a 64 hash of every output field's little-endian bytes per case and filter,
 * through the C ABI. The table of fields comes from the header's X-macro (generated from the
 * core's one declaration of the columns), so it lists every field of CohamOutput. ---- */

#define COHAM_FIELD_ENTRY(name) {#name, offsetof(CohamOutput, name)},
static const struct {
    const char *name;
    size_t offset;
} FIELDS[] = {COHAM_OUTPUT_FIELDS(COHAM_FIELD_ENTRY)};
#undef COHAM_FIELD_ENTRY

static uint64_t fnv1a(uint64_t h, const unsigned char *p, size_t n) {
    for (size_t i = 0; i < n; i++) {
        h ^= p[i];
        h *= 0x100000001b3ULL;
    }
    return h;
}

/* The little-endian bytes of a double (the host's order may be either). */
static void le_bytes(double v, unsigned char out[8]) {
    uint64_t u;
    memcpy(&u, &v, sizeof u);
    for (int i = 0; i < 8; i++) out[i] = (unsigned char)(u >> (8 * i));
}

static uint64_t field_hash(const CohamOutput *out, int n, const char *field) {
    uint64_t h = 0xcbf29ce484222325ULL;
    if (strcmp(field, "flags") == 0) {
        for (int i = 0; i < n; i++) {
            unsigned char b[4];
            for (int k = 0; k < 4; k++) b[k] = (unsigned char)(out[i].flags >> (8 * k));
            h = fnv1a(h, b, 4);
        }
        return h;
    }
    for (size_t j = 0; j < sizeof FIELDS / sizeof FIELDS[0]; j++) {
        if (strcmp(FIELDS[j].name, field) != 0) continue;
        for (int i = 0; i < n; i++) {
            double v;
            memcpy(&v, (const char *)&out[i] + FIELDS[j].offset, sizeof v);
            unsigned char b[8];
            le_bytes(v, b);
            h = fnv1a(h, b, 8);
        }
        return h;
    }
    fprintf(stderr, "snapshots: no field %s in replay.c's table\n", field);
    failures++;
    return 0;
}

static void snapshots(const char *dir) {
    char path[1024];
    snprintf(path, sizeof path, "%s/%s", dir, "cue_pulls_rocketman.csv");
    Csv csv;
    if (csv_read(path, &csv) != 0) {
        failures++;
        return;
    }
    int c_nz = csv_col(&csv, "nz_g"), c_st = csv_col(&csv, "stick_pitch_lbf");
    snprintf(path, sizeof path, "%s/%s", dir, "snapshots.csv");
    FILE *f = fopen(path, "r");
    if (!f) {
        fprintf(stderr, "cannot open %s (make snapshots writes it)\n", path);
        failures++;
        free(csv.data);
        return;
    }
    CohamOutput *out = malloc(sizeof(CohamOutput) * (size_t)csv.nrows);
    char line[512], group[128] = "";
    int rows = 0, differ = 0;
    while (fgets(line, sizeof line, f)) {
        if (line[0] == '#' || strncmp(line, "case,", 5) == 0) continue;
        char cas[64], filter[32], column[64], field[64], si[32], edge[32];
        int samples;
        if (sscanf(line, "%63[^,],%31[^,],%63[^,],%63[^,],%d,%31[^,],%31s", cas, filter, column, field, &samples,
                   si, edge) != 7) {
            fprintf(stderr, "snapshots.csv: cannot read %s", line);
            failures++;
            break;
        }
        char key[128];
        snprintf(key, sizeof key, "%s %s", cas, filter);
        if (strcmp(key, group) != 0) { /* a new case and filter: cue it */
            snprintf(group, sizeof group, "%s", key);
            const char *platform = cas + strlen("cue_pulls_");
            static CohamConfig cfg;
            static CohamCue cue;
            char err[256] = "";
            check(coham_config_default(&cfg, sizeof cfg, platform, filter) == COHAM_OK, "snapshot config");
            check(coham_cue_init(&cue, sizeof cue, &cfg, 0.02, csv.data[c_nz], csv.data[c_st], err, sizeof err) ==
                      COHAM_OK,
                  "snapshot init");
            for (int i = 0; i < csv.nrows; i++) {
                const double *row = &csv.data[i * csv.ncols];
                check(coham_cue_step(&cue, row[c_nz], row[c_st], &out[i]) == COHAM_OK, "snapshot step");
            }
        }
        check(samples == csv.nrows, "snapshot sample count");
        char got[32];
        snprintf(got, sizeof got, "%016llx", (unsigned long long)field_hash(out, csv.nrows, field));
        if (strcmp(got, si) != 0) {
            fprintf(stderr, "snapshot: %s %s %s: %s, committed %s\n", cas, filter, column, got, si);
            differ++;
        }
        rows++;
    }
    fclose(f);
    free(out);
    free(csv.data);
    printf("snapshots: %d columns of the golden cases through the C ABI, %d differ\n", rows, differ);
    check(rows > 100 && differ == 0, "bit-identical to testdata/golden/snapshots.csv");
}

static void error_paths(void) {
    static CohamConfig cfg;
    static CohamCue cue;
    CohamOutput o;
    char err[256] = "";
    double value = 0.0;
    check(coham_config_default(&cfg, sizeof cfg, NULL, "coham") == COHAM_NULL_POINTER, "NULL platform");
    check(coham_config_default(&cfg, sizeof cfg, "nope", "coham") == COHAM_INVALID_ARGUMENT, "unknown preset");
    check(coham_config_default(&cfg, sizeof cfg, "desdemona", "washout") == COHAM_INVALID_ARGUMENT,
          "unknown filter");
    check(coham_config_default(&cfg, 16, "desdemona", "coham") == COHAM_INVALID_ARGUMENT, "config too small");
    check(coham_config_default(&cfg, sizeof cfg, "desdemona", "coham") == COHAM_OK, "desdemona preset");
    check(coham_config_get(&cfg, "platform.tilt_acc_max_deg_s2", &value) == COHAM_OK && value == 90.0,
          "read a field by name");
    check(coham_config_set(&cfg, "platform.tilt_acc_maxx_deg_s2", 1.0) == COHAM_INVALID_ARGUMENT,
          "unknown field refused");
    {
        char why[256];
        size_t n = coham_last_error(why, sizeof why);
        check(n == strlen(why) && strstr(why, "unknown config field `platform.tilt_acc_maxx_deg_s2`") != NULL &&
                  strstr(why, "did you mean `platform.tilt_acc_max_deg_s2`") != NULL,
              "coham_last_error names the mistyped field");
    }
    check(coham_config_set(&cfg, "platform.\xff", 1.0) == COHAM_INVALID_ARGUMENT,
          "a name that is not UTF-8 refused");
    check(coham_config_set_choice(&cfg, "filter", "coham-smooth") == COHAM_OK, "choose a filter by name");
    check(coham_config_set_choice(&cfg, "platform.tilt_axis", "yaw") == COHAM_INVALID_ARGUMENT, "bad option");

    memset(&cue, 0, sizeof cue);
    memset(&o, 0x5a, sizeof o);
    CohamOutput untouched = o;
    check(coham_cue_step(&cue, 1.0, 0.0, &o) == COHAM_NOT_INITIALISED, "step before init");
    check(memcmp(&o, &untouched, sizeof o) == 0, "output untouched on failure");
    check(coham_cue_step(NULL, 1.0, 0.0, &o) == COHAM_NULL_POINTER, "NULL cue");
    check(coham_cue_init(&cue, 64, &cfg, 0.01, 1.0, 0.0, err, sizeof err) == COHAM_INVALID_ARGUMENT,
          "cue storage too small");

    check(coham_config_set(&cfg, "platform.arm_radius_m", -4.0) == COHAM_OK, "set a field by name");
    check(coham_cue_init(&cue, sizeof cue, &cfg, 0.01, 1.0, 0.0, err, sizeof err) == COHAM_INVALID_CONFIG,
          "bad radius");
    check(strstr(err, "platform.arm_radius_m") != NULL, "error names the field");
    printf("invalid config message: %s\n", err);
    check(coham_config_set(&cfg, "platform.arm_radius_m", 4.0) == COHAM_OK, "radius back");
    const double x[2] = {1.0, 3.0}, y_bad[2] = {5.0, -1.0}, y[2] = {4.0, 5.0};
    check(coham_config_set_table(&cfg, "caz", x, y_bad, 2) == COHAM_OK, "set a table");
    check(coham_cue_init(&cue, sizeof cue, &cfg, 0.01, 1.0, 0.0, err, sizeof err) == COHAM_INVALID_CONFIG,
          "bad CAZ table");
    check(strstr(err, "caz") != NULL, "table error names the field");
    check(coham_config_set_table(&cfg, "caz", x, x, 1) == COHAM_INVALID_ARGUMENT, "one-point table refused");
    check(coham_config_set_table(&cfg, "caz", x, y, 2) == COHAM_OK, "G-dependent CAZ");

    check(coham_cue_init(&cue, sizeof cue, &cfg, 0.01, 1.0, 0.0, NULL, 0) == COHAM_OK, "init desdemona");
    check(coham_cue_step(&cue, NAN, 0.0, &o) == COHAM_OK, "NaN sample is not an error");
    check((o.flags & 1u) != 0, "NaN sample flagged as input fault");
    check(isfinite(o.theta_cabin_rad) && isfinite(o.omega_centrifuge_rad_s), "finite output on NaN");
    check(coham_cue_reset(&cue, 1.0, 0.0) == COHAM_OK, "reset");
    check(strcmp(coham_result_str(99u), "unknown result code") == 0, "unknown result code has a string");
    printf("coham %s, %s\n", coham_version(), coham_result_str(COHAM_NOT_INITIALISED));
}

int main(int argc, char **argv) {
    const char *dir = argc > 1 ? argv[1] : "testdata/golden";
    /* Tolerances (deg, deg/s) from the cases' own TOML files, as the Rust and Python tests. */
    const char *paper = "cue_pulls.toml", *newer = "cue_pulls_new_filters.toml";
    double tol = toml_number(dir, paper, "tolerance_deg"), tol_s = toml_number(dir, paper, "tolerance_deg_s");
    double sm = toml_number(dir, newer, "smooth_tolerance_deg");
    double sm_s = toml_number(dir, newer, "smooth_tolerance_deg_s");
    double pr = toml_number(dir, newer, "predictive_tolerance_deg");
    double pr_s = toml_number(dir, newer, "predictive_tolerance_deg_s");
    /* The new filters' cases run on a 3 deg CAZ (cue_pulls_new_filters.toml's [caz]). */
    double caz = 3.0;
    replay(dir, "cue_pulls_rocketman.csv", "rocketman", "ideal", tol, tol_s, 0);
    replay(dir, "cue_pulls_coham.csv", "coham", "ideal", tol, tol_s, 0);
    replay(dir, "cue_pulls_desdemona_rocketman.csv", "rocketman", "desdemona", tol, tol_s, 0);
    replay(dir, "cue_pulls_desdemona_coham.csv", "coham", "desdemona", tol, tol_s, 0);
    replay(dir, "cue_pulls_coham-smooth.csv", "coham-smooth", "ideal", sm, sm_s, caz);
    replay(dir, "cue_pulls_desdemona_coham-smooth.csv", "coham-smooth", "desdemona", sm, sm_s, caz);
    /* predictive: two different solvers for its horizon problems. */
    replay(dir, "cue_pulls_desdemona_predictive.csv", "predictive", "desdemona", pr, pr_s, caz);
    snapshots(dir);
    error_paths();
    if (failures) {
        fprintf(stderr, "%d check(s) failed\n", failures);
        return 1;
    }
    printf("C example: all checks passed\n");
    return 0;
}
