/* aarwake native loads FMU: the step of aarwake/runtime/loads.py (the lattice's reader: aarwake_loads_model_read.c).
 *
 * See aarwake_loads_model_lattice.h. A step, as loads.py's wake_increments:
 *
 * 1. the points in tanker axes, q = position + L_RT^T r;
 * 2. the wake velocity there, trilinear in the table's velocity (table.py's clamp rule and
 *    corner weights) with each point's cell kept from the last step: a point that stayed in its
 *    cell costs its weights and 24 multiply-adds on the kept corners, one that left it (or lies
 *    outside the grid, clamped) is searched again, axis by axis over the list of such points, in
 *    the table's uniform bin map (or aw_axis_cell), and its corners fetched; where most points
 *    moved (a jump), every point is searched in a loop without branches;
 * 3. the onset with the wake, body axes: L_RT (-V x_T + v_w) - omega x r;
 * 4. the circulation and the lattice's velocity across the bound legs (response_T: one product,
 *    contiguous multiply-adds y += A[:, j] x_j over the transposed matrix, vectorised without
 *    reordering a sum), then the loads (loads_matrix, in partial sums);
 * 5. the loads without the wake are the quadratic form of aarwake/fmus/awl.py's no_wake_form in
 *    s = (L_RT (-V, 0, 0), omega), the same numbers within rounding; the increments are the
 *    difference.
 *
 * Not bit for bit loads.py's (numpy's products sum in another order): within the parity rule.
 */
#ifdef AW_LOADS_PHASES
#define _POSIX_C_SOURCE 199309L /* clock_gettime, in the benchmark's build only */
#endif
#include "aarwake_loads_model_lattice.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

/* ------------------------------------------------------------------ the step's state */

int aw_loads_work_init(aw_loads_work *w, const aw_lattice *lat) {
    size_t k = (size_t)lat->k, n = (size_t)lat->n;
    size_t doubles = 3 * 7 * k + 25 * k + 3 * n + n + 4 * n + 11 * n;
    memset(w, 0, sizeof *w);
    w->block = malloc(doubles * sizeof(double) + 4 * k * sizeof(int));
    if (w->block == NULL) return -1;
    w->k = (int)k;
    w->n = (int)n;
    double *d = w->block;
    for (int c = 0; c < 3; c++) {
        w->q[c] = d, d += k;
        w->t[c] = d, d += k;
        w->edge[c] = d, d += k;
        w->inv_width[c] = d, d += k;
        w->onset[c] = d, d += k;
        w->f_lo[c] = d, d += k;
        w->f_hi[c] = d, d += k;
    }
    w->corner = d, d += 24 * k;
    w->miss = d, d += k;
    w->response = d, d += 3 * n;
    w->normal_onset = d, d += n;
    w->transformed = d, d += 4 * n;
    w->weighted = d, d += 11 * n;
    int *cells = (int *)(void *)d;
    for (int c = 0; c < 3; c++) w->cell[c] = cells + c * k;
    w->moved = cells + 3 * k;
    aw_loads_work_forget(w);
    return 0;
}

void aw_loads_work_forget(aw_loads_work *w) {
    for (int c = 0; c < 3; c++)
        for (int i = 0; i < w->k; i++) {
            w->edge[c][i] = NAN; /* its fraction is NaN: searched at the next step */
            w->inv_width[c][i] = 0.0;
            w->f_lo[c][i] = 0.0;
            w->f_hi[c][i] = 1.0;
            w->cell[c][i] = 0;
        }
}

/* the most bins an axis's map may have (a grid whose narrowest cell is very narrow uses the bisection) */
#define AW_MAX_BINS (1 << 20)

int aw_loads_work_table(aw_loads_work *w, const aw_table *t) {
    int status = 0;
    aw_loads_work_forget(w);
    for (int c = 0; c < 3; c++) {
        const double *a = t->axis[c];
        int n = t->n[c], hint = 0;
        double narrowest = INFINITY, frac;
        for (int i = 0; i + 1 < n; i++) narrowest = a[i + 1] - a[i] < narrowest ? a[i + 1] - a[i] : narrowest;
        free(w->bins[c]);
        free(w->inv_widths[c]);
        w->bins[c] = NULL;
        w->inv_widths[c] = NULL;
        double count = floor((a[n - 1] - a[0]) / narrowest) + 1.0;
        if (!(count <= AW_MAX_BINS)) continue;
        w->bins[c] = malloc(sizeof(int) * (size_t)count);
        w->inv_widths[c] = malloc(sizeof(double) * (size_t)(n - 1));
        if (w->bins[c] == NULL || w->inv_widths[c] == NULL) {
            free(w->bins[c]);
            free(w->inv_widths[c]);
            w->bins[c] = NULL;
            w->inv_widths[c] = NULL;
            status = -1;
            continue;
        }
        for (int i = 0; i + 1 < n; i++) w->inv_widths[c][i] = 1.0 / (a[i + 1] - a[i]);
        w->bin_lo[c] = a[0];
        w->inv_bin[c] = 1.0 / narrowest;
        w->bin_last[c] = count - 1.0;
        for (int b = 0; b < (int)count; b++) w->bins[c][b] = aw_axis_cell(a, n, a[0] + b * narrowest, &hint, &frac);
    }
    return status;
}

void aw_loads_work_free(aw_loads_work *w) {
    for (int c = 0; c < 3; c++) {
        free(w->bins[c]);
        free(w->inv_widths[c]);
    }
    free(w->block);
    memset(w, 0, sizeof *w);
}

/* ------------------------------------------------------------------ the step */

#ifdef AW_LOADS_PHASES
/* Where a step's time goes, for benchmarks/bench_native_loads.py only (a build with
 * -DAW_LOADS_PHASES; an FMU has none of it): seconds spent in each phase, summed over steps. */
#include <time.h>
double aw_loads_phase_seconds[AW_LOADS_PHASES];
static double phase_clock(void) {
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}
#define AW_PHASE_START double aw_phase_t = phase_clock(), aw_phase_now
#define AW_PHASE(k) (aw_phase_now = phase_clock(), aw_loads_phase_seconds[k] += aw_phase_now - aw_phase_t, aw_phase_t = aw_phase_now)
#else
#define AW_PHASE_START
#define AW_PHASE(k) ((void)0)
#endif

/* Where GCC can, the loops below get a second version for processors with AVX2, chosen at load
 * time (target_clones); the same operations in the same order either way (ISO C99 forbids
 * contracting them into fused multiply-adds). */
#if defined(__GNUC__) && !defined(__clang__) && defined(__x86_64__) && defined(__linux__)
#define AW_VECTOR_CLONES __attribute__((target_clones("avx2", "default")))
#else
#define AW_VECTOR_CLONES
#endif

/* y[0..len) = sum over j of A[j][0..len) x[j], in the order of j: the step's long matrix products.
 * Eight (then four) rows of A at a time, each y[i] still summed in the order of j (((y + a0 x0) + a1 x1)
 * ...), so that y is loaded and stored once per eight rows instead of once per row: the product then
 * runs at about the speed the matrix (1-2 x 10^5 bytes, in the level-2 cache) is read. */
AW_VECTOR_CLONES
static void columns_product(const double *restrict A, size_t stride, int rows, int len, const double *restrict x,
                            double *restrict y) {
    for (int i = 0; i < len; i++) y[i] = 0.0;
    int j = 0;
    for (; j + 8 <= rows; j += 8) {
        const double *a0 = A + (size_t)j * stride, *a1 = a0 + stride, *a2 = a1 + stride, *a3 = a2 + stride;
        const double *a4 = a3 + stride, *a5 = a4 + stride, *a6 = a5 + stride, *a7 = a6 + stride;
        double x0 = x[j], x1 = x[j + 1], x2 = x[j + 2], x3 = x[j + 3];
        double x4 = x[j + 4], x5 = x[j + 5], x6 = x[j + 6], x7 = x[j + 7];
        for (int i = 0; i < len; i++)
            y[i] = (((((((y[i] + a0[i] * x0) + a1[i] * x1) + a2[i] * x2) + a3[i] * x3) + a4[i] * x4) + a5[i] * x5)
                    + a6[i] * x6) + a7[i] * x7;
    }
    for (; j + 4 <= rows; j += 4) {
        const double *a0 = A + (size_t)j * stride, *a1 = a0 + stride, *a2 = a1 + stride, *a3 = a2 + stride;
        double x0 = x[j], x1 = x[j + 1], x2 = x[j + 2], x3 = x[j + 3];
        for (int i = 0; i < len; i++) y[i] = (((y[i] + a0[i] * x0) + a1[i] * x1) + a2[i] * x2) + a3[i] * x3;
    }
    for (; j < rows; j++) {
        const double *a = A + (size_t)j * stride;
        double xj = x[j];
        for (int i = 0; i < len; i++) y[i] += a[i] * xj;
    }
}

/* y[r] = c[r][0] x[i[r][0]] + c[r][1] x[i[r][1]] for r < rows: the mirror transforms (two terms a row) */
static void two_term_rows(int rows, const int32_t *restrict index, const double *restrict coef,
                          const double *restrict x, double *restrict y) {
    for (int r = 0; r < rows; r++) y[r] = coef[2 * r] * x[index[2 * r]] + coef[2 * r + 1] * x[index[2 * r + 1]];
}

/* y[r] = sum over j of A[r][j] x[j] for the rows r < rows of A (rows x len), each sum in eight
 * interleaved partial sums (a short, wide product: the nine loads over the 9n leg terms) */
AW_VECTOR_CLONES
static void rows_product(const double *restrict A, int rows, int len, const double *restrict x, double *restrict y) {
    for (int r = 0; r < rows; r++) {
        const double *a = A + (size_t)r * len;
        double part[8] = {0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0};
        int j = 0;
        for (; j + 8 <= len; j += 8)
            for (int l = 0; l < 8; l++) part[l] += a[j + l] * x[j + l];
        double total = ((part[0] + part[4]) + (part[1] + part[5])) + ((part[2] + part[6]) + (part[3] + part[7]));
        for (; j < len; j++) total += a[j] * x[j];
        y[r] = total;
    }
}

/* the onset with the wake at the k points, body axes (loads.py's freestream - omega x r plus
 * L_RT v_w, v_w the trilinear velocity of the kept corners, table.py's weights (s_x s_y) s_z
 * over the corners in order, times V) */
AW_VECTOR_CLONES
static void onsets(int k, const double *restrict tx, const double *restrict ty, const double *restrict tz,
                   const double *restrict C, const double *restrict rx, const double *restrict ry,
                   const double *restrict rz, const double L[3][3], const double fs[3], const double om[3],
                   double V_mps, double *restrict o0, double *restrict o1, double *restrict o2) {
    const double l00 = L[0][0], l01 = L[0][1], l02 = L[0][2], l10 = L[1][0], l11 = L[1][1], l12 = L[1][2];
    const double l20 = L[2][0], l21 = L[2][1], l22 = L[2][2], om0 = om[0], om1 = om[1], om2 = om[2];
    const double f0 = fs[0], f1 = fs[1], f2 = fs[2];
    const size_t K = (size_t)k;
    for (int i = 0; i < k; i++) {
        double sx = 1.0 - tx[i], sy = 1.0 - ty[i], sz = 1.0 - tz[i];
        double a = sx * sy, b = sx * ty[i], c = tx[i] * sy, d = tx[i] * ty[i];
        double w0 = a * sz, w1 = a * tz[i], w2 = b * sz, w3 = b * tz[i];
        double w4 = c * sz, w5 = c * tz[i], w6 = d * sz, w7 = d * tz[i];
#define AW_COMPONENT(m)                                                                                     \
    ((((((((w0 * C[(0 + m) * K + i] + w1 * C[(3 + m) * K + i]) + w2 * C[(6 + m) * K + i])                    \
          + w3 * C[(9 + m) * K + i]) + w4 * C[(12 + m) * K + i]) + w5 * C[(15 + m) * K + i])                 \
        + w6 * C[(18 + m) * K + i]) + w7 * C[(21 + m) * K + i]) * V_mps)
        double v0 = AW_COMPONENT(0), v1 = AW_COMPONENT(1), v2 = AW_COMPONENT(2);
#undef AW_COMPONENT
        o0[i] = (f0 - (om1 * rz[i] - om2 * ry[i])) + ((v0 * l00 + v1 * l01) + v2 * l02);
        o1[i] = (f1 - (om2 * rx[i] - om0 * rz[i])) + ((v0 * l10 + v1 * l11) + v2 * l12);
        o2[i] = (f2 - (om0 * ry[i] - om1 * rx[i])) + ((v0 * l20 + v1 * l21) + v2 * l22);
    }
}

/* the points in tanker axes (loads.py's points_B_m @ L_RT, plus the CG) on axis c and their fractions
 * in the kept cells; miss[i] counts the axes on which point i left its kept cell (its fraction outside
 * [0, 1], or beyond an end cell's inner face) or has none (NaN); returns 1 if any did, and sets
 * *outside if a point lies outside the grid's box */
AW_VECTOR_CLONES
static int place_points(int k, int c, const double *restrict rx, const double *restrict ry,
                        const double *restrict rz, double l0, double l1, double l2, double p, double lo, double hi,
                        double *restrict q, const double *restrict edge, const double *restrict inv_width,
                        const double *restrict f_lo, const double *restrict f_hi, double *restrict f,
                        double *restrict miss, int *outside) {
    int bad = 0, off = 0;
    for (int i = 0; i < k; i++) {
        double qi = (rx[i] * l0 + ry[i] * l1 + rz[i] * l2) + p;
        double fi = (qi - edge[i]) * inv_width[i];
        int left = !((fi >= f_lo[i]) & (fi <= f_hi[i]));
        q[i] = qi;
        off |= (qi < lo) | (qi > hi);
        bad |= left;
        miss[i] = (c == 0 ? 0.0 : miss[i]) + (double)left;
        fi = fi > 0.0 ? fi : 0.0;
        f[i] = fi < 1.0 ? fi : 1.0;
    }
    *outside |= off;
    return bad;
}

/* the cells of the listed points on axis c searched again (table.py's cell: a[at] <= q < a[at + 1],
 * clamped to the end cells), with their kept cell's edge, inverse width, served fractions and fraction */
static void search_axis(const aw_table *t, aw_loads_work *w, int c, const int *restrict list, int m) {
    const double *restrict a = t->axis[c], *restrict q = w->q[c];
    const int last = t->n[c] - 2;
    int *restrict cell = w->cell[c];
    double *restrict edge = w->edge[c], *restrict inv_width = w->inv_width[c], *restrict f_lo = w->f_lo[c];
    double *restrict f_hi = w->f_hi[c], *restrict frac = w->t[c];
    const int *restrict bins = w->bins[c];
    const double *restrict inv_widths = w->inv_widths[c];
    const double bin_lo = w->bin_lo[c], inv_bin = w->inv_bin[c], bin_last = w->bin_last[c];
    for (int j = 0; j < m; j++) {
        const int i = list[j];
        const double qi = q[i];
        int at;
        if (bins != NULL) {
            /* the bin's cell, then the step its edge needs, branch-free (a random point takes it about
             * half the time: a branch would be mispredicted as often); the loops after it only run where
             * rounding put the point a bin off (almost never) */
            double u = (qi - bin_lo) * inv_bin;
            u = u > 0.0 ? u : 0.0;
            u = u < bin_last ? u : bin_last;
            at = bins[(int)u];
            at += (at < last) & (qi >= a[at + 1]);
            at -= (at > 0) & (qi < a[at]);
            while (at < last && qi >= a[at + 1]) at++;
            while (at > 0 && qi < a[at]) at--;
        } else {
            /* the point's own last cell, or the previous point's where this one lies within a cell of it
             * (a lattice's points come in strips: after a jump, the neighbour's cell is the nearer) */
            int hint = cell[i];
            double unused;
            if (i > 0) {
                int h = cell[i - 1];
                if (a[h > 0 ? h - 1 : 0] <= qi && qi < a[h < last ? h + 2 : last + 1]) hint = h;
            }
            at = aw_axis_cell(a, t->n[c], qi, &hint, &unused);
        }
        const double iw = inv_widths != NULL ? inv_widths[at] : 1.0 / (a[at + 1] - a[at]);
        cell[i] = at;
        edge[i] = a[at];
        inv_width[i] = iw;
        /* an end cell serves the points beyond its outer face too (clamped to the box) */
        f_lo[i] = at == 0 ? -INFINITY : 0.0;
        f_hi[i] = at == last ? INFINITY : 1.0;
        double f = (qi - a[at]) * iw;
        frac[i] = f < 0.0 ? 0.0 : f > 1.0 ? 1.0 : f;
    }
}

/* the served fractions and the fractions of the points in their new cells (no lookups: vectorises) */
AW_VECTOR_CLONES
static void search_axis_finish(int k, int last, const double *restrict q, const int *restrict cell,
                               const double *restrict edge, const double *restrict inv_width, double *restrict f_lo,
                               double *restrict f_hi, double *restrict frac) {
    for (int i = 0; i < k; i++) {
        f_lo[i] = cell[i] == 0 ? -INFINITY : 0.0;
        f_hi[i] = cell[i] == last ? INFINITY : 1.0;
        double f = (q[i] - edge[i]) * inv_width[i];
        f = f > 0.0 ? f : 0.0;
        frac[i] = f < 1.0 ? f : 1.0;
    }
}

/* search_axis over every point (most moved: a random jump), for the bin map: the same cells, the bin's
 * cell and the one step its edge may need without branches (a random point takes the step about half
 * the time). The lookups stay in a scalar loop of their own: vectorised, they need gathers, which GCC
 * emulates for this processor at a cost above the loop's (measured); the rest is vectorised. Returns 1
 * if a point needs another step (rounding put it a bin off: the loops of search_axis, run over all
 * points then) */
static int search_axis_all(int k, int last, const double *restrict a, const int *restrict bins,
                           const double *restrict inv_widths, double bin_lo, double inv_bin, double bin_last,
                           const double *restrict q, int *restrict cell, double *restrict edge,
                           double *restrict inv_width, double *restrict f_lo, double *restrict f_hi,
                           double *restrict frac) {
    int again = 0;
    for (int i = 0; i < k; i++) {
        const double qi = q[i];
        double u = (qi - bin_lo) * inv_bin;
        u = u > 0.0 ? u : 0.0;
        u = u < bin_last ? u : bin_last;
        const int b = bins[(int)u];
        const int at = b + ((b < last) & (qi >= a[b + 1]));
        const double lo = a[at], hi = a[at + 1];
        again |= ((at < last) & (qi >= hi)) | ((at > 0) & (qi < lo));
        cell[i] = at;
        edge[i] = lo;
        inv_width[i] = inv_widths[at];
    }
    search_axis_finish(k, last, q, cell, edge, inv_width, f_lo, f_hi, frac);
    return again;
}

/* the 8 corner velocities of the listed points' kept cells, in table.py's _CORNERS order (z fastest,
 * then y, then x): 4 pairs of nodes adjacent in z, each pair 6 contiguous values */
#define AW_FETCH_CORNERS(vel)                                                                              \
    for (int j = 0; j < m; j++) {                                                                          \
        const size_t i = (size_t)list[j];                                                                  \
        const size_t base = ((size_t)cx[i] * ny + (size_t)cy[i]) * nz + (size_t)cz[i];                     \
        for (int d = 0; d < 4; d++) {                                                                      \
            const size_t node = base + (size_t)(d >> 1) * ny * nz + (size_t)(d & 1) * nz;                  \
            for (int v = 0; v < 6; v++) corner[(size_t)(6 * d + v) * k + i] = (double)vel[3 * node + (size_t)v]; \
        }                                                                                                  \
    }
static void fetch_corners(const aw_table *t, aw_loads_work *w, const int *restrict list, int m) {
    const size_t ny = (size_t)t->n[1], nz = (size_t)t->n[2], k = (size_t)w->k;
    const int *restrict cx = w->cell[0], *restrict cy = w->cell[1], *restrict cz = w->cell[2];
    double *restrict corner = w->corner;
    if (t->vel32 != NULL) {
        const float *restrict vel = t->vel32;
        AW_FETCH_CORNERS(vel)
    } else {
        const double *restrict vel = t->vel64;
        AW_FETCH_CORNERS(vel)
    }
}
#undef AW_FETCH_CORNERS

int aw_loads_step(const aw_lattice *lat, const aw_table *t, aw_loads_work *w, const double position_T_m[3],
                  double phi, double theta, double psi, const double rate_B_radps[3], double V_mps,
                  double rho_kgpm3, double out[AW_LOADS_REAL_OUTPUTS]) {
    const int k = lat->k, n = lat->n;
    const double *rx = lat->points_B_m, *ry = rx + k, *rz = ry + k;
    AW_PHASE_START;
    double L[3][3];
    aw_dcm(phi, theta, psi, L);

    /* 1. the points in tanker axes, their fractions in the kept cells */
    int outside = 0, again = 0;
    for (int c = 0; c < 3; c++)
        again |= place_points(k, c, rx, ry, rz, L[0][c], L[1][c], L[2][c], position_T_m[c], t->axis[c][0],
                              t->axis[c][t->n[c] - 1], w->q[c], w->edge[c], w->inv_width[c], w->f_lo[c], w->f_hi[c],
                              w->t[c], w->miss, &outside);
    AW_PHASE(0); /* the points and their fractions in the kept cells */
    /* 2. the points that left their cells are searched again, then their corners fetched */
    if (again) {
        int m = 0;
        for (int i = 0; i < k; i++) {
            w->moved[m] = i;
            m += w->miss[i] != 0.0;
        }
        /* most moved: all are searched (a point whose cell the search changes must have its corners fetched) */
        const int dense = 4 * m > 3 * k;
        for (int i = 0; dense && i < k; i++) w->moved[i] = i;
        m = dense ? k : m;
        for (int c = 0; c < 3; c++)
            if (dense && w->bins[c] != NULL) {
                if (search_axis_all(k, t->n[c] - 2, t->axis[c], w->bins[c], w->inv_widths[c], w->bin_lo[c], w->inv_bin[c],
                                    w->bin_last[c], w->q[c], w->cell[c], w->edge[c], w->inv_width[c], w->f_lo[c],
                                    w->f_hi[c], w->t[c]))
                    search_axis(t, w, c, w->moved, m);
            } else {
                search_axis(t, w, c, w->moved, m);
            }
        AW_PHASE(1); /* the cells searched */
        fetch_corners(t, w, w->moved, m);
    }
    /* the onset: the wake velocity at the points plus the air seen without it */
    const double om[3] = {rate_B_radps[0], rate_B_radps[1], rate_B_radps[2]};
    const double om0 = om[0], om1 = om[1], om2 = om[2];
    const double fs[3] = {-V_mps * L[0][0], -V_mps * L[1][0], -V_mps * L[2][0]};
    AW_PHASE(2); /* the corners fetched */
    onsets(k, w->t[0], w->t[1], w->t[2], w->corner, rx, ry, rz, (const double(*)[3])L, fs, om, V_mps, w->onset[0],
           w->onset[1], w->onset[2]);

    /* 3. the circulation and the induced velocity across the bound legs: one product with the
     * normal onsets at the control points */
    const double *nx = lat->normal_B, *ny = nx + n, *nz = ny + n;
    for (int i = 0; i < n; i++)
        w->normal_onset[i] = nx[i] * w->onset[0][i] + ny[i] * w->onset[1][i] + nz[i] * w->onset[2][i];
    AW_PHASE(3); /* the velocity lookup and the onsets */
    {
        /* in the mirror-symmetric and antisymmetric parts, where the response is block-diagonal: half the
         * matrix is read (aarwake/fmus/awl.py's mirror_split) */
        double *b = w->transformed, *y = w->transformed + n;
        int np = lat->n_plus, mp = lat->m_plus;
        size_t stride = 3 * (size_t)n;
        two_term_rows(n, lat->onset_index, lat->onset_coef, w->normal_onset, b);
        columns_product(lat->response_T, stride, np, np + mp, b, y);
        columns_product(lat->response_T + (size_t)np * stride + (size_t)(np + mp), stride, n - np, 3 * n - np - mp,
                        b + np, y + np + mp);
        two_term_rows(3 * n, lat->response_index, lat->response_coef, y, w->response);
    }
    AW_PHASE(4); /* the circulation and the induced velocity */
    /* 4. Gamma v on every on-surface leg (the onset at its mid-point), then Gamma times the induced
     * velocity across the bound leg; the loads (loads.py's Kutta-Joukowski sum) */
    const double *gamma = w->response, *induced = w->response + n;
    for (int p = 0; p < n; p++) {
        double g = gamma[p];
        for (int leg = 0; leg < 3; leg++) {
            int at = lat->force_index[3 * p + leg];
            for (int c = 0; c < 3; c++) w->weighted[9 * p + 3 * leg + c] = w->onset[c][at] * g;
        }
    }
    for (int i = 0; i < 2 * n; i++) w->weighted[9 * n + i] = induced[i] * gamma[i / 2];
    double with_wake[9] = {0.0};
    rows_product(lat->loads_matrix, 6, 11 * n, w->weighted, with_wake);
    /* the rolling moment of each surface: its panels' terms of the rolling moment's row */
    const double *roll = lat->loads_matrix + 3 * (size_t)11 * n, *u = w->weighted;
    for (int p = 0; p < n; p++) {
        int sfc = lat->surface[p];
        if (sfc < 0) continue;
        double m = 0.0;
        for (int j = 9 * p; j < 9 * p + 9; j++) m += roll[j] * u[j];
        m += roll[9 * n + 2 * p] * u[9 * n + 2 * p] + roll[9 * n + 2 * p + 1] * u[9 * n + 2 * p + 1];
        with_wake[6 + sfc] += m;
    }
    AW_PHASE(5); /* the loads */

    /* 5. without the wake: s^T Q_r s, s = (freestream, omega) */
    const double s[6] = {fs[0], fs[1], fs[2], om0, om1, om2};
    double d[9];
    for (int r = 0; r < 9; r++) {
        const double *Q = lat->no_wake_form + 36 * r;
        double total = 0.0;
        for (int a = 0; a < 6; a++) {
            double row = 0.0;
            for (int b = 0; b < 6; b++) row += Q[6 * a + b] * s[b];
            total += s[a] * row;
        }
        d[r] = with_wake[r] * rho_kgpm3 - total * rho_kgpm3;
    }
    double qS = 0.5 * rho_kgpm3 * V_mps * V_mps * lat->S_ref_m2, qSb = qS * lat->b_ref_m, qSc = qS * lat->c_ref_m;
    for (int r = 0; r < 6; r++) out[r] = d[r];
    out[6] = d[0] / qS;
    out[7] = d[1] / qS;
    out[8] = d[2] / qS;
    out[9] = d[3] / qSb;
    out[10] = d[4] / qSc;
    out[11] = d[5] / qSb;
    out[12] = d[6] / qSb;
    out[13] = d[7] / qSb;
    out[14] = d[8] / qSb;
    AW_PHASE(6); /* the loads without the wake, the increments */
    return !outside;
}
