/* aarwake native FMU: the wake table and the single-point model, no FMI in here.
 *
 * The second implementation of aarwake/runtime/table.py (interpolate_point: clamp rule, corner
 * order, trilinear weights) and aarwake/runtime/single_point.py (L_RT, G_R = L G_T L^T, the rate
 * signs), held to the Python one by tests/test_native_fmu.py. The table is read from the binary
 * form docs/table_format.md describes ("AARWAKET" files, written by aarwake export-table and by
 * the FMU build; a .npz is refused with the command that converts it). C99, libc and libm only.
 * Nothing here has global mutable state: a loaded aw_table is read-only
 * (aarwake_table_cache.c shares one among instances), and what a step changes (the search
 * hints) is the caller's, one per instance, so instances on different
 * threads share nothing they write.
 */
#ifndef AARWAKE_MODEL_H
#define AARWAKE_MODEL_H

#include <stddef.h>
#include <stdint.h>

/* the 12 values tabulated at each grid node: velocity / V_ref, then the gradient / V_ref row by
 * row (grad[i][j] = d(v_j / V_ref) / d x_i at 3 + 3 i + j), as the Python runtime's _values */
#define AW_NODE_VALUES 12

typedef struct {
    int n[3];          /* nx, ny, nz */
    double *axis[3];   /* grid coordinates, m, tanker axes, strictly increasing */
    /* n[0] * n[1] * n[2] * AW_NODE_VALUES values, kept in the file's precision (one of the two is
     * NULL): a float32 table stays float32 in memory, half the size, and each value is widened to
     * double when used, which is exact, as the Python runtime's float32 -> float64 */
    float *values32;
    double *values64;
    /* the velocity alone, 3 values a node in the same precision (vel32 or vel64): the loads model's
     * lookup of hundreds of points reads a quarter of the bytes */
    float *vel32;
    double *vel64;
    double V_ref_mps;  /* the table's airspeed */
    double span_m;     /* the tanker's span */
    double mach, CL;   /* the table's flight condition (meta), NaN when the table did not state it */
    double rho_kgpm3;  /* the table's air density (meta), NaN when the table did not state it */
    /* the wake landmarks (aarwake/runtime/landmarks.py), n_lm stations (0: the table has none,
     * no_landmarks_reason says why): at each, 4 + n_f points (y, z): the two tip-vortex centres,
     * the two kink points (0 without a kink), the n_f sheet crossings, as landmarks.py's packed row */
    int n_lm, n_f, has_kink;
    double *lm_x;      /* n_lm stations, m */
    double *lm_points; /* n_lm x (4 + n_f) x 2 */
    /* for each station interval k and sheet segment i, (n_lm - 1) x (n_f - 1) x 4: the box
     * y_min, y_max, z_min, z_max of the segment's ends at stations k and k + 1, which holds the
     * segment at every x between them; the boxes of groups of 8 consecutive segments; and the
     * largest |coordinate| of any landmark point, m. aw_landmark_distances skips with them the
     * segments that cannot be the nearest. Made by aw_table_load. */
    double *lm_boxes;
    double *lm_group_boxes;
    double lm_extent_m;
    char *no_landmarks_reason;
    /* the region rule (aarwake/runtime/trust_regions.py's RULE): n_rule planes, rule[4 n_rule]:
     * x_spans, tip_radius_spans, kink_radius_spans, sheet_half_thickness_spans */
    int n_rule;
    double *rule;
    double span_ratio_limit;
} aw_table;

/* the last cell used on each axis of the grid and the last landmark station interval: a
 * receiver moves centimetres per step, so the search is mostly skipped (the result never
 * depends on it) */
typedef struct { int cell[3]; int station; } aw_hint;

/* Header fields of a table file without reading its grid (instantiation checks the embedded
 * table with it). 0 on success; else the reason, prefixed by "wake table PATH: ", is in err. */
int aw_table_peek(const char *path, double *V_ref_mps, double *span_m, char *err, size_t err_size);

/* Read and validate a binary table file (.awt) into t (t is zeroed first). 0 on success; on failure nothing
 * stays allocated and err holds "wake table PATH: problem". */
int aw_table_load(const char *path, aw_table *t, char *err, size_t err_size);
/* aw_table_load's last step, once lm_points, n_lm and n_f are filled (aarwake_landmarks.c): the
 * kink's presence, the landmark extent and the pruning boxes; 0, or -1 out of memory. */
int aw_landmarks_prepare(aw_table *t);

void aw_table_free(aw_table *t);

/* little-endian file fields, whatever the host's byte order (the .awt and .awl readers') */
uint32_t aw_le_u32(const unsigned char *p);
uint64_t aw_le_u64(const unsigned char *p);
double aw_le_f64(const unsigned char *p);

/* table.py's one-axis cell rule: the cell [a[i], a[i+1]] of the n increasing coordinates a holding q
 * clamped to [a[0], a[n-1]], returned as i, the fraction in it in *t; *hint (the caller's) is
 * tried first and updated */
int aw_axis_cell(const double *a, int n, double q, int *hint, double *t);

/* frames.py's L_RT (the note's eq. (3)) of the Euler angles, rad */
void aw_dcm(double phi, double theta, double psi, double L[3][3]);

/* the number of Real outputs aw_single_point computes, in its order:
 * u_w v_w w_w (receiver axes), P1w P2w Q_w R1w R2w, u_wT v_wT w_wT (tanker axes) */
#define AW_POINT_REAL_OUTPUTS 11
/* those aw_landmark_distances computes: distance_tip_m distance_kink_m distance_sheet_m height_above_sheet_m */
#define AW_LANDMARK_REAL_OUTPUTS 4
#define AW_COMPUTED_REAL_OUTPUTS (AW_POINT_REAL_OUTPUTS + AW_LANDMARK_REAL_OUTPUTS)
/* distance_kink_m of a table without a kink (landmarks.py's NO_KINK_DISTANCE_M) */
#define AW_NO_KINK_DISTANCE_M 1.0e9

/* Etkin's single-point model at one position (m, tanker axes) and attitude (rad), velocities
 * scaled by V_mps / V_ref: the Python runtime's single_point_floats. Returns 1 if the position
 * lies inside the grid's box (else it was clamped to the box). Inputs must be finite. */
int aw_single_point(const aw_table *t, aw_hint *hint, double x, double y, double z,
                    double phi, double theta, double psi, double V_mps,
                    double out[AW_POINT_REAL_OUTPUTS]);

/* landmarks.py's distances_point: (tip, kink, sheet, height above the sheet), m, of the CG at
 * (x, y, z); the table must have landmarks (n_lm > 0); hint is the caller's. */
void aw_landmark_distances(const aw_table *t, aw_hint *hint, double x, double y, double z,
                           double out[AW_LANDMARK_REAL_OUTPUTS]);

/* landmarks.py's untrusted_reason, as a code and the numbers its message prints */
enum {
    AW_TRUSTED = 0, AW_OFF_GRID, AW_SPAN_RATIO, AW_OUTSIDE_MEASURED_X, AW_NEAR_TIP, AW_NEAR_KINK, AW_NEAR_SHEET,
    AW_NO_LANDMARKS
};
typedef struct { int code; double v[3]; } aw_reason;

/* the region rule at x with distances d (aw_landmark_distances), receiver span b_receiver_m */
aw_reason aw_untrusted_reason(const aw_table *t, double x, const double d[AW_LANDMARK_REAL_OUTPUTS],
                              double b_receiver_m, int in_table);

/* the reason's phrase: the facts landmarks.py's untrusted_reason states, its numbers by snprintf */
void aw_reason_text(const aw_table *t, aw_reason r, char *buf, size_t size);

#endif
