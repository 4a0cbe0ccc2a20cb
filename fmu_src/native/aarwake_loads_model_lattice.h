/* aarwake native loads FMU: the receiver's vortex lattice in the tabulated wake, no FMI in here.
 *
 * The second implementation of aarwake/runtime/loads.py (wake_increments), held to it by
 * tests/test_native_loads.py within the parity rule. The lattice is what the build precomputed
 * (aarwake/fmus/awl.py: the points, normals, the transposed inverse influence and bound-leg
 * influence, the force-and-moment matrix and the no-wake loads' quadratic form), read from the
 * ".awl" resource whose layout header aarwake_awl_layout.h is generated from that one
 * declaration. The table is aarwake_model.h's aw_table. C99, libc and libm only.
 *
 * A loaded aw_lattice is read-only (instances may share one); what a step changes (the kept
 * cells, the scratch) is the caller's aw_loads_work, one per instance, allocated once by
 * aw_loads_work_init: the step allocates nothing.
 */
#ifndef AARWAKE_LOADS_MODEL_LATTICE_H
#define AARWAKE_LOADS_MODEL_LATTICE_H

#include "aarwake_model.h"

#include <stddef.h>
#include <stdint.h>

typedef struct {
    int n, k;          /* panels; sample points: the n control points, then the distinct force points */
    double S_ref_m2, b_ref_m, c_ref_m, mach;
    /* the layout's arrays (aarwake/fmus/awl.py's BODY_ARRAYS), in one allocation */
    double *points_B_m;        /* 3 x k: x, y, z rows, body axes from the CG, m */
    double *normal_B;          /* 3 x n */
    /* the circulations (n) and the bound legs' induced velocity across each leg (2n) per unit normal onset,
     * in the mirror-symmetric and antisymmetric parts (aarwake/fmus/awl.py's mirror_split): the onsets
     * transformed (onset_index, onset_coef: two terms each), the product with the block-diagonal
     * response_T (n x 3n: its first n_plus rows drive the first n_plus + m_plus responses, the rest the
     * rest), the responses transformed back (response_index, response_coef); n_plus = n: no symmetry */
    int n_plus, m_plus;
    double *response_T;
    int32_t *onset_index, *response_index;
    double *onset_coef, *response_coef;
    double *loads_matrix;      /* 6 x 11n: force and moment per unit Gamma v of each (panel, leg, component),
                                * then per unit Gamma times each across-leg induced component */
    double *no_wake_form;      /* 9 x 6 x 6 */
    int32_t *force_index;      /* n x 3: point row of each on-surface leg's mid-point */
    int32_t *surface;          /* n: 0 wing, 1 tailplane, 2 fin, -1 another (in no rolling moment of a surface) */
    char *meta;                /* the JSON meta (receiver name, file, generator), NUL-terminated */
    void *block;
} aw_lattice;

/* Read and check a lattice file (.awl): header, size, CRC-32, finite values, force rows in [n, k).
 * 0 on success; on failure nothing stays allocated and err holds "receiver lattice PATH: problem". */
int aw_lattice_load(const char *path, aw_lattice *lat, char *err, size_t err_size);
void aw_lattice_free(aw_lattice *lat);

/* one instance's state of the step: the kept cells of the points and the scratch */
typedef struct {
    int k, n;
    double *q[3];         /* the points, tanker axes, m */
    double *t[3];         /* their fractions in their cells */
    double *edge[3];      /* the kept cells' lower edges, m (NaN: no cell kept) */
    double *inv_width[3]; /* and inverse widths, 1/m */
    double *f_lo[3], *f_hi[3]; /* the fractions a kept cell serves: [0, 1], unbounded outward at an end cell */
    double *miss;         /* k: on how many axes each point left its kept cell this step */
    double *corner;       /* 24 x k: the kept cells' corner velocities / V_ref, (corner, component) rows */
    double *onset[3];     /* the onset with the wake, body axes, m/s */
    double *response;     /* 3n: the n circulations, then the induced velocity across each bound leg (2n) */
    double *normal_onset; /* n */
    double *transformed;  /* 4n: the transformed normal onsets (n) and responses (3n) */
    double *weighted;     /* 11n: Gamma v of every on-surface leg, then Gamma times the induced across the bound legs */
    int *cell[3];         /* the kept cells */
    int *moved;           /* k: the points searched again this step */
    void *block;
    /* the table's cell search as a uniform bin map per axis (loads.py's VelocityLookup): bins no wider
     * than the axis's narrowest cell, each the cell of its start; NULL: the bisection (aw_axis_cell) */
    int *bins[3];
    double bin_lo[3], inv_bin[3], bin_last[3];
    double *inv_widths[3]; /* 1 / the width of each cell of the table's axes (with the bins) */
} aw_loads_work;

/* Allocate the step's state for a lattice (no cell kept). 0, or -1 if out of memory. */
int aw_loads_work_init(aw_loads_work *w, const aw_lattice *lat);
/* forget the kept cells (a table change, a reset) */
void aw_loads_work_forget(aw_loads_work *w);
/* forget the kept cells and make the bin maps of the table t the steps will use (initialization, not
 * the step, allocates them). 0, or -1 if out of memory (the bisection is then used). */
int aw_loads_work_table(aw_loads_work *w, const aw_table *t);
void aw_loads_work_free(aw_loads_work *w);

/* loads.py's LOADS_OUTPUTS: dF_x dF_y dF_z (N), dM_x dM_y dM_z (N m), dC_X dC_Y dC_Z dC_l dC_m dC_n,
 * dC_l_wing dC_l_tail dC_l_fin */
#define AW_LOADS_REAL_OUTPUTS 15

/* loads.py's wake_increments: the wake's load increments, body axes, about the CG, for the CG at
 * position_T_m (tanker axes), attitude phi, theta, psi (rad), body rates rate_B_radps (rad/s),
 * tanker speed V_mps and density rho_kgpm3. Returns 1 if every lattice point lies inside the
 * grid's box (else the outside ones were clamped to it). Inputs must be finite. */
int aw_loads_step(const aw_lattice *lat, const aw_table *t, aw_loads_work *w, const double position_T_m[3],
                  double phi, double theta, double psi, const double rate_B_radps[3], double V_mps,
                  double rho_kgpm3, double out[AW_LOADS_REAL_OUTPUTS]);

#ifdef AW_LOADS_PHASES
/* a benchmark build's (-DAW_LOADS_PHASES=7) seconds per phase of aw_loads_step, summed: the points and
 * their fractions in the kept cells, the cells searched again, their corners fetched, the lookup and
 * onsets, the circulation and induced velocity, the loads with the wake, without it */
extern double aw_loads_phase_seconds[AW_LOADS_PHASES];
#endif

#endif
