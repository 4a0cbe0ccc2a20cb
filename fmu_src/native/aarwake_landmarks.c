/* aarwake native FMU: the receiver CG's distances to the wake's landmarks and the region rule of
 * single_point_trusted, read off the table's landmark record (see aarwake_model.h).
 *
 * The rules are aarwake/runtime/landmark_distances.py's and trust_rule.py's, held to them within
 * the parity rule (4 ulp or 1e-12 of the span), not bit for bit (docs/native_build.md).
 */
#include "aarwake_model.h"
#include "aarwake_native_variables.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

/* the sheet's segments in groups of AW_GROUP consecutive ones, each with the box of its
 * segments (aw_landmark_distances looks into a group only if its box may hold the nearest) */
#define AW_GROUP 8
#define AW_GROUPS(n_f) (((size_t)(n_f) - 1 + AW_GROUP - 1) / AW_GROUP)

/* after lm_points, n_lm and n_f are filled: the kink is present only if all its points are finite
 * (landmarks.py's nan_to_num sets them 0 otherwise), and the boxes aw_landmark_distances prunes
 * with. 0, or -1 out of memory (aw_table_free frees what was made). */
int aw_landmarks_prepare(aw_table *t) {
    size_t n = (size_t)t->n_lm, nf = (size_t)t->n_f;
    t->has_kink = 1;
    for (size_t k = 0; k < n; k++)
        for (int c = 0; c < 4; c++)
            if (!isfinite(t->lm_points[2 * (4 + nf) * k + 4 + c])) t->has_kink = 0;
    if (!t->has_kink) /* landmarks.py's nan_to_num: the kink's points are 0 and not used */
        for (size_t k = 0; k < n; k++) for (int c = 0; c < 4; c++) t->lm_points[2 * (4 + nf) * k + 4 + c] = 0.0;
    t->lm_extent_m = 0.0;
    for (size_t c = 0; c < 2 * (4 + nf) * n; c++)
        if (fabs(t->lm_points[c]) > t->lm_extent_m) t->lm_extent_m = fabs(t->lm_points[c]);
    t->lm_boxes = malloc(sizeof(double) * 4 * (n - 1) * (nf - 1));
    t->lm_group_boxes = malloc(sizeof(double) * 4 * (n - 1) * AW_GROUPS(nf));
    if (t->lm_boxes == NULL || t->lm_group_boxes == NULL) return -1; /* aw_table_free frees what was made */
    for (size_t k = 0; k + 1 < n; k++) {
        const double *sa = t->lm_points + 2 * (4 + nf) * k + 8, *sb = sa + 2 * (4 + nf);
        double *box = t->lm_boxes + 4 * (nf - 1) * k, *group = t->lm_group_boxes + 4 * AW_GROUPS(nf) * k;
        for (size_t i = 0; i + 1 < nf; i++, box += 4) {
            for (int c = 0; c < 2; c++) { /* y, then z */
                const double q[4] = {sa[2 * i + c], sa[2 * i + 2 + c], sb[2 * i + c], sb[2 * i + 2 + c]};
                double lo = q[0], hi = q[0];
                for (int j = 1; j < 4; j++) {
                    lo = q[j] < lo ? q[j] : lo;
                    hi = q[j] > hi ? q[j] : hi;
                }
                box[2 * c] = lo;
                box[2 * c + 1] = hi;
            }
            double *g = group + 4 * (i / AW_GROUP);
            for (int c = 0; c < 4; c += 2) {
                g[c] = i % AW_GROUP == 0 || box[c] < g[c] ? box[c] : g[c];
                g[c + 1] = i % AW_GROUP == 0 || box[c + 1] > g[c + 1] ? box[c + 1] : g[c + 1];
            }
        }
    }
    return 0;
}

/* ------------------------------------------------------------------ landmarks.py, line by line */

/* _polyline_distance's residual ap - t ab of the CG (y, z) to the segment from a[0..1] to a[2..3],
 * as numpy forms it; returns its squared length */
static double sheet_residual(const double *a, double y, double z, double *rr, double *ri) {
    double abr = a[2] - a[0], abi = a[3] - a[1], apr = y - a[0], api = z - a[1];
    double num = apr * abr + api * abi, den = abr * abr + abi * abi;
    den = den > 1e-300 ? den : 1e-300;
    /* the projection parameter clamped to [0, 1]; the division only where the clamp does not
     * decide it (the rounded quotient is <= 0 exactly when num <= 0 and >= 1 when num >= den) */
    double s = num <= 0.0 ? 0.0 : num >= den ? 1.0 : num / den;
    s = s < 1.0 ? s : 1.0;
    *rr = apr - s * abr;
    *ri = api - s * abi;
    return *rr * *rr + *ri * *ri;
}

/* the distance of the nearer of two points, (dy0, dz0) and (dy1, dz1) away: the squares choose it
 * (where they tie within rounding the two distances agree within rounding too), one hypot is taken */
static double nearer(double dy0, double dz0, double dy1, double dz1) {
    double q0 = dy0 * dy0 + dz0 * dz0, q1 = dy1 * dy1 + dz1 * dz1;
    return q1 < q0 ? hypot(dy1, dz1) : hypot(dy0, dz0);
}

/* the squared distance of (y, z) from the box b (y_min, y_max, z_min, z_max), each axis's
 * distance less eps first: a lower bound of the squared residual of any segment in the box */
static double box_bound(const double *b, double y, double z, double eps) {
    double dy = b[0] - y > y - b[1] ? b[0] - y : y - b[1];
    double dz = b[2] - z > z - b[3] ? b[2] - z : z - b[3];
    dy = dy - eps > 0.0 ? dy - eps : 0.0;
    dz = dz - eps > 0.0 ? dz - eps : 0.0;
    return dy * dy + dz * dz;
}

/* may a segment or group whose bound is lb hold a residual below the least found so far? (1e-9:
 * the bound's own rounding, far beyond it) */
static int may_matter(double lb, double least) { return !(lb * (1.0 - 1e-9) > least); }

/* Landmarks._at_packed's point value i at the fraction w between the stations' rows a and b */
static double at_packed(const double *a, const double *b, double u, double w, int i) { return u * a[i] + w * b[i]; }

/* sheet segment i (from sheet point i to i + 1) at that x: its residual (r[1], r[2]) and, as
 * the result and r[0], its squared length */
static double form_segment(const double *a, const double *b, double u, double w, int i, double y, double z,
                           double r[3]) {
    double q[4];
    for (int c = 0; c < 4; c++) q[c] = at_packed(a, b, u, w, 8 + 2 * i + c);
    return r[0] = sheet_residual(q, y, z, &r[1], &r[2]);
}

void aw_landmark_distances(const aw_table *t, aw_hint *hint, double x, double y, double z,
                           double out[AW_LANDMARK_REAL_OUTPUTS]) {
    /* landmarks.py's _station is the table's one-point cell rule: x between stations k and
     * k + 1 at fraction w, clamped to [0, 1] outside */
    double w;
    int k = aw_axis_cell(t->lm_x, t->n_lm, x, &hint->station, &w);
    int n = t->n_f, m = 4 + n;
    /* Landmarks._at_packed: a point (1 - w) P_k + w P_{k+1}, y and z alike, formed only for the
     * points used (the same expression, so the same number, as forming all of them) */
    const double *a = t->lm_points + 2 * (size_t)m * k, *b = a + 2 * m, u = 1.0 - w;
#define AW_AT(i) at_packed(a, b, u, w, i)
    out[0] = nearer(y - AW_AT(0), z - AW_AT(1), y - AW_AT(2), z - AW_AT(3));
    out[1] = t->has_kink ? nearer(y - AW_AT(4), z - AW_AT(5), y - AW_AT(6), z - AW_AT(7)) : AW_NO_KINK_DISTANCE_M;

    /* _polyline_distance over the whole sheet, leaving out the segment between the two centre
     * line vortices of an even n_f: the length (hypot) of the least of the segments' residuals
     * ap - t ab. The least is found without forming every segment's: a segment lies in its box
     * (lm_boxes) at every x of the interval, so the box's distance, less eps for the rounding
     * of the interpolated ends and the residual (eps is thousands of times that rounding),
     * bounds its residual from below, and a group's box (lm_group_boxes) bounds its segments';
     * a segment or a group whose bound fails may_matter against the least found so far cannot
     * be the least. The group of the least bound is looked into first, and in each group the
     * segment of the least bound first, so that the least found so far is soon near the least. */
    int ng = (int)AW_GROUPS(n), skip = n % 2 == 0 ? n / 2 - 1 : -1;
    const double *boxes = t->lm_boxes + 4 * (size_t)(n - 1) * k, *groups = t->lm_group_boxes + 4 * (size_t)ng * k;
    double mag = fabs(y) > fabs(z) ? fabs(y) : fabs(z);
    double eps = 1e-12 * (mag > t->lm_extent_m ? mag : t->lm_extent_m), least = INFINITY;
    double best[3] = {INFINITY, 0.0, 0.0}; /* (squared residual, rr, ri) of the least so far */
    int g_first = 0;
    double g_least = INFINITY;
    for (int g = 0; g < ng; g++) {
        double lb = box_bound(groups + 4 * g, y, z, eps);
        if (lb < g_least) {
            g_least = lb;
            g_first = g;
        }
    }
    for (int j = -1; j < ng; j++) {
        int g = j < 0 ? g_first : j; /* g_first, then every other group */
        if (j == g_first || (j >= 0 && !may_matter(box_bound(groups + 4 * g, y, z, eps), least))) continue;
        int lo = AW_GROUP * g, hi = lo + AW_GROUP < n - 1 ? lo + AW_GROUP : n - 1, first = -1;
        double lb[AW_GROUP];
        for (int i = lo; i < hi; i++) {
            lb[i - lo] = box_bound(boxes + 4 * i, y, z, eps);
            if (i != skip && (first < 0 || lb[i - lo] < lb[first - lo])) first = i;
        }
        for (int q = lo - 1; q < hi; q++) {
            int i = q < lo ? first : q; /* first, then every other segment of the group */
            if (i < 0 || i == skip || q == first || !may_matter(lb[i - lo], least)) continue;
            double r[3];
            if (form_segment(a, b, u, w, i, y, z, r) < least) {
                least = r[0];
                memcpy(best, r, sizeof best);
            }
        }
    }
    double d_sheet = INFINITY;
    if (least < INFINITY) {
        d_sheet = hypot(best[1], best[2]);
    } else {
        /* squares beyond the double range (|y| or |z| above 1e154 m): the least hypot of every
         * segment, the centre one too (landmarks.py's rule then has no least square to skip it by) */
        for (int i = 0; i < n - 1; i++) {
            double r[3];
            form_segment(a, b, u, w, i, y, z, r);
            double d = hypot(r[1], r[2]);
            if (d < d_sheet) d_sheet = d;
        }
    }
    out[2] = d_sheet;
    /* _sheet_height on the CG's half, from the centre outward */
    int start = y >= 0.0 ? n / 2 : n - n / 2 - 1, step = y >= 0.0 ? 1 : -1, end = y >= 0.0 ? n : -1;
    double py = fabs(y), ay = fabs(AW_AT(8 + 2 * start)), az = AW_AT(9 + 2 * start), height = az - z;
    if (py > ay) {
        int found = 0;
        for (int i = start + step; i != end && !found; i += step) {
            double by = fabs(AW_AT(8 + 2 * i)), bz = AW_AT(9 + 2 * i);
            if (by <= ay) break; /* the sheet turns inward: it rolls into the tip; the height stops here */
            if (py <= by) {
                height = az + (bz - az) * (py - ay) / (by - ay) - z;
                found = 1;
            } else {
                ay = by;
                az = bz;
            }
        }
        if (!found) height = az - z;
    }
#undef AW_AT
    out[3] = height;
}

aw_reason aw_untrusted_reason(const aw_table *t, double x, const double d[AW_LANDMARK_REAL_OUTPUTS],
                              double b_receiver_m, int in_table) {
    aw_reason r = {AW_TRUSTED, {0.0, 0.0, 0.0}};
    if (t->n_lm == 0) { r.code = AW_NO_LANDMARKS; return r; }
    if (!in_table) { r.code = AW_OFF_GRID; return r; }
    double ratio = b_receiver_m / t->span_m;
    if (!(ratio <= t->span_ratio_limit)) {
        r.code = AW_SPAN_RATIO;
        r.v[0] = ratio;
        r.v[1] = t->span_ratio_limit;
        return r;
    }
    double x_spans = -x / t->span_m, sizes[3];
    const double *xs = t->rule;
    int n = t->n_rule;
    if (!(xs[0] <= x_spans && x_spans <= xs[n - 1])) {
        r.code = AW_OUTSIDE_MEASURED_X;
        r.v[0] = x_spans;
        r.v[1] = xs[0];
        r.v[2] = xs[n - 1];
        return r;
    }
    if (n == 1) {
        for (int j = 0; j < 3; j++) sizes[j] = xs[n * (j + 1)];
    } else {
        double w;
        int hint = 0;
        int k = aw_axis_cell(xs, n, x_spans, &hint, &w);
        for (int j = 0; j < 3; j++) sizes[j] = (1.0 - w) * xs[n * (j + 1) + k] + w * xs[n * (j + 1) + k + 1];
    }
    for (int j = 0; j < 3; j++) {
        if (d[j] < sizes[j] * b_receiver_m) {
            r.code = AW_NEAR_TIP + j;
            r.v[0] = d[j];
            r.v[1] = sizes[j];
            r.v[2] = sizes[j] * b_receiver_m;
            return r;
        }
    }
    return r;
}

void aw_reason_text(const aw_table *t, aw_reason r, char *buf, size_t size) {
    static const char *const what[3] = {"a tip-vortex centre", "the kink's line vortex", "the vortex sheet"};
    (void)t;
    switch (r.code) {
    case AW_TRUSTED: snprintf(buf, size, "trusted"); break;
    case AW_NO_LANDMARKS: snprintf(buf, size, "the table has no wake landmarks"); break;
    case AW_OFF_GRID: snprintf(buf, size, "off the table's grid"); break;
    case AW_SPAN_RATIO:
        snprintf(buf, size, "span ratio b_receiver / b_tanker %.3g above the measured limit %.3g", r.v[0], r.v[1]);
        break;
    case AW_OUTSIDE_MEASURED_X:
        snprintf(buf, size, "%.3g tanker spans behind, outside the measured %g to %g spans", r.v[0], r.v[1], r.v[2]);
        break;
    default:
        snprintf(buf, size, "%.3g m from %s, within %.3g b_receiver = %.3g m", r.v[0], what[r.code - AW_NEAR_TIP],
                 r.v[1], r.v[2]);
    }
}
