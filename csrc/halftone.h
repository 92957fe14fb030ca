/* halftone.h - the one public header of halftone's C kernel (Warnock 1969).
 *
 * This file is the contract between C and Python: cffi's cdef() reads it
 * (with the preprocessor lines removed) and the compiled module #includes it,
 * so the two never drift.  Keep declarations plain C: no macros in them.
 *
 * Data layout
 * -----------
 * | what            | C type                 | shape / meaning                                  |
 * |-----------------|------------------------|--------------------------------------------------|
 * | screen point    | double x, y            | pixels; x to the right, y DOWN, origin top-left  |
 * | pixel (i, j)    |                        | covers [j, j+1) x [i, i+1); centre (j+.5, i+.5)   |
 * | xy              | double[n_vertices][2]  | all polygons' projected vertices, row-major      |
 * | offsets         | int64_t[n_polygons+1]  | polygon k owns xy[offsets[k] .. offsets[k+1])    |
 * | planes          | double[n_polygons][3]  | depth key d = A*x + B*y + C, SMALLER is NEARER   |
 * | ht_entry        | int32_t[5]             | display file record: x, y, w, h, polygon         |
 * | ids             | int32_t[height][width] | row-major, row 0 at the top                      |
 *
 * A polygon is a closed path (the last vertex joins the first); a point is
 * inside by the nonzero winding rule, so concave and self-crossing outlines
 * work.  The depth key must be linear in screen x, y (reciprocal depth in a
 * perspective view); the caller makes it so.
 *
 * Ties: where two polygons have the same key at a pixel centre, the lower
 * polygon number wins.  This rule is deterministic and applied everywhere.
 *
 * No function keeps global state, prints, or allocates: the caller passes
 * scratch memory of the size the matching *_size() function returns.
 */
#ifndef HALFTONE_H
#define HALFTONE_H

#include <stddef.h>
#include <stdint.h>

/* Status codes; ht_strerror() names each. */
typedef enum ht_status {
    HT_OK = 0,
    HT_ERR_ARGUMENT = 1,   /* a size, count or pointer is out of range        */
    HT_ERR_OFFSETS = 2,    /* offsets not increasing, or a polygon under 3 vertices */
    HT_ERR_NONFINITE = 3,  /* a coordinate or plane coefficient is NaN or infinite */
    HT_ERR_SCRATCH = 4,    /* scratch smaller than ht_*_scratch_size() asked   */
    HT_ERR_CAPACITY = 5,   /* display file longer than the output capacity     */
    HT_ERR_TILING = 6      /* display file entries do not tile the image       */
} ht_status;

/* How a polygon relates to a square (the paper's three conditions). */
typedef enum ht_relation {
    HT_DISJOINT = 0,       /* condition 3: the square is wholly outside        */
    HT_INTERSECTING = 1,   /* condition 2: an edge or vertex is in the square  */
    HT_SURROUNDING = 2     /* condition 1: the square is wholly inside         */
} ht_relation;

/* The polygons as the kernel sees them: already projected to the screen. */
typedef struct ht_polygons {
    int64_t n_polygons;
    int64_t n_vertices;
    const double *xy;        /* [n_vertices][2] */
    const int64_t *offsets;  /* [n_polygons + 1], offsets[0] == 0 */
    const double *planes;    /* [n_polygons][3] */
} ht_polygons;

/* Options of one subdivision; ht_default_options() fills the defaults. */
typedef struct ht_options {
    int32_t width;           /* image width in pixels, 1 .. 2^24 (no default)  */
    int32_t height;          /* image height in pixels, 1 .. 2^24 (no default) */
    int32_t shelve_hidden;   /* 1 (default): polygons hidden behind a front
                                surrounder are shelved for all sub-squares    */
} ht_options;

/* One display file record: a square the subdivision resolved, clipped to the
 * image, and the polygon seen in all of it (-1: background). */
typedef struct ht_entry {
    int32_t x;
    int32_t y;
    int32_t w;
    int32_t h;
    int32_t polygon;
} ht_entry;

/* What one subdivision did. Level 0 is the root square. */
typedef struct ht_stats {
    int32_t levels;                     /* levels of the root square: log2(size) + 1 */
    int64_t squares_per_level[32];      /* squares visited at each level            */
    int64_t classification_tests;       /* polygon-against-square classifications   */
    int64_t depth_tests;                /* polygon-against-front-surrounder tests   */
    int64_t polygons_shelved;           /* polygons shelved as hidden (all levels)  */
    int64_t entries;                    /* display file records written             */
} ht_stats;

void ht_default_options(ht_options *options);
const char *ht_strerror(int status);

/* Classify polygon k of `polygons` against the closed square
 * [x0, x0+size] x [y0, y0+size]; returns an ht_relation, or -1 when k is
 * out of range.  Touching the square counts as intersecting. */
int ht_classify(const ht_polygons *polygons, int64_t k,
                double x0, double y0, double size);

/* Nonzero winding number of polygon k around the point (x, y). */
int ht_winding(const ht_polygons *polygons, int64_t k, double x, double y);

/* Bytes of scratch ht_subdivide needs; 0 when the arguments are out of range. */
size_t ht_subdivide_scratch_size(int64_t n_polygons, const ht_options *options);

/* Warnock's subdivision of the smallest power-of-two square holding the image,
 * in prefix order.  Writes the display file to out[0 .. *out_count); a
 * capacity of width*height records always suffices.  stats may be NULL. */
int ht_subdivide(const ht_polygons *polygons, const ht_options *options,
                 void *scratch, size_t scratch_size,
                 ht_entry *out, int64_t out_capacity, int64_t *out_count,
                 ht_stats *stats);

/* Bytes of scratch ht_scan needs; 0 when the arguments are out of range. */
size_t ht_scan_scratch_size(int64_t n_entries, int32_t width, int32_t height);

/* Scan a display file in raster order (top to bottom, left to right) into
 * the visible-polygon map ids[height][width].  The entries must tile the
 * image exactly (HT_ERR_TILING otherwise). */
int ht_scan(const ht_entry *entries, int64_t n_entries,
            int32_t width, int32_t height,
            void *scratch, size_t scratch_size, int32_t *ids);

#endif
