/* internal.h - declarations shared by the kernel's C files, not exported. */
#ifndef HALFTONE_INTERNAL_H
#define HALFTONE_INTERNAL_H

#include <math.h>
#include <pthread.h>
#include <stdint.h>
#include <string.h>

#include "halftone.h"

/* fmin and fmax as glibc's (x86-64) are, but inline: without
 * -ffinite-math-only the compiler calls libm's, a call per vertex in every
 * bounding box.  The same result to the bit for any two numbers (on a tie
 * of 0 and -0, the second), or one NaN and a number (the number), or two
 * NaNs (the first); only a signalling NaN is not quietened, and the kernel
 * is given none (its inputs are checked finite).  The fuzzer compares the
 * two on every input it draws. */
static inline double ht__fmin(double x, double y)
{
    return (x < y || y != y) ? x : y;
}

static inline double ht__fmax(double x, double y)
{
    return (x > y || y != y) ? x : y;
}

/* Whether every value is finite: its exponent bits not all ones.  Tested
 * on the bits without a branch, so that the compiler vectorizes the loop
 * over a mesh's million coordinates (a test and an exit for each took 6%
 * of the projection). */
static inline int ht__all_finite(const double *values, int64_t n)
{
    const uint64_t exponent = 0x7FF0000000000000ull;
    uint64_t nonfinite = 0;
    for (int64_t i = 0; i < n; i++) {
        uint64_t u;
        memcpy(&u, &values[i], sizeof u);
        nonfinite |= (uint64_t)((u & exponent) == exponent);
    }
    return nonfinite == 0;
}

/* Squares are tested as if grown by this margin (pixels) on every side, so
 * that rounding in the edge tests never calls a polygon that touches the
 * square surrounding or disjoint; calling one that only grazes the margin
 * intersecting costs a subdivision, never a wrong pixel. */
#define HT_SQUARE_MARGIN 1e-6

/* Relation (ht_relation) of the polygon xy[begin..end) with box bbox
 * (x_min, y_min, x_max, y_max) to the closed square of centre (cx, cy) and
 * half side `half` (0: a point).  Inline: it is the kernel's innermost call. */
/* The winding number's change from the edge a -> b for a horizontal ray
 * to the right of (cx, cy), given side = the edge's orientation at the
 * point (> 0: the point is left of a -> b): half-open in y, so that a point
 * on an edge shared by two polygons is inside exactly one of them.  The
 * classification loops count with it; ht__winding (classify.c) applies the
 * same rule but computes the side only for edges the ray crosses. */
static inline int ht__crossing(double ay, double by, double cy, double side)
{
    if (ay <= cy) return by > cy && side > 0;
    return -(by <= cy && side < 0);
}

static inline int ht__relation(const double *xy, int64_t begin, int64_t end,
                               const double *bbox, double cx, double cy, double half)
{
    const double h = half + HT_SQUARE_MARGIN;  /* half side, grown */
    const double lo_x = cx - h, hi_x = cx + h, lo_y = cy - h, hi_y = cy + h;

    /* Bounding boxes first: most disjoint polygons leave here. */
    if (bbox[2] < lo_x || bbox[0] > hi_x || bbox[3] < lo_y || bbox[1] > hi_y)
        return HT_DISJOINT;
    /* A polygon wholly inside the square has its edges in it. */
    if (bbox[0] >= lo_x && bbox[2] <= hi_x && bbox[1] >= lo_y && bbox[3] <= hi_y)
        return HT_INTERSECTING;

    /* Edges against the square, and the winding number of its centre with
     * a horizontal ray, in one pass over the edges. */
    int winding = 0;
    double ax = xy[2 * (end - 1)], ay = xy[2 * (end - 1) + 1];
    for (int64_t i = begin; i < end; i++) {
        const double bx = xy[2 * i], by = xy[2 * i + 1];
        const double ex = bx - ax, ey = by - ay;
        const double side = ex * (cy - ay) - ey * (cx - ax);  /* > 0: centre left of a->b */
        /* The segment meets the square iff their boxes overlap and the
         * square's corners are not all strictly on one side of the line. */
        if (fabs(side) <= h * (fabs(ex) + fabs(ey))
            && fmin(ax, bx) <= hi_x && fmax(ax, bx) >= lo_x
            && fmin(ay, by) <= hi_y && fmax(ay, by) >= lo_y)
            return HT_INTERSECTING;
        winding += ht__crossing(ay, by, cy, side);
        ax = bx;
        ay = by;
    }
    /* No edge comes near the square: it is wholly inside or wholly outside. */
    return winding != 0 ? HT_SURROUNDING : HT_DISJOINT;
}



/* Nonzero-rule winding number of the polygon xy[begin..end) around (px, py),
 * with a horizontal ray and half-open crossings, so that a point on an edge
 * shared by two polygons is inside exactly one of them. */
int ht__winding(const double *xy, int64_t begin, int64_t end, double px, double py);

/* Bounding box (x_min, y_min, x_max, y_max) of xy[begin..end). */
void ht__bbox(const double *xy, int64_t begin, int64_t end, double *bbox);

/* Whether the closed box bb (x_min, y_min, x_max, y_max) holds the centre
 * (j + 0.5, i + 0.5) of a pixel of the image.  Sampled at pixel centres
 * alone (no anti-aliasing), a polygon whose box holds none is seen at no
 * pixel, and the subdivision would only prove it, square by square, down
 * to pixel size: a mesh of more triangles than the picture has pixels is
 * mostly such triangles (mesh_100k at 160x120: 56% of those facing the
 * eye).  x - 0.5 is exact for any x a pixel centre is near. */
static inline int ht__holds_a_pixel_centre(const double *bb, int32_t width, int32_t height)
{
    const double x_lo = fmax(ceil(bb[0] - 0.5), 0.0), x_hi = fmin(floor(bb[2] - 0.5), width - 1.0);
    const double y_lo = fmax(ceil(bb[1] - 0.5), 0.0), y_hi = fmin(floor(bb[3] - 0.5), height - 1.0);
    return x_lo <= x_hi && y_lo <= y_hi;
}

/* Start a thread of the kernel's with a stack of its own size (memory.c):
 * the exact areas keep some 80 KB on the stack below the subdivision's
 * recursion, more than some systems give a thread by default (musl: 128
 * KiB).  0 on success, as pthread_create. */
int ht__start_thread(pthread_t *id, void *(*run)(void *), void *arg);

/* The most threads any kernel function is given (its checks refuse more). */
#define HT_MAX_THREADS 64

/* run(args + t * arg_size) for t = 0 .. threads - 1: the first here, the
 * others each on a thread of its own, and back when all are done.  The
 * threads are the kernel's, kept between calls (memory.c); a call while
 * another has them starts threads of its own.  One that gets no thread
 * runs here after the first, so the work is done either way, only later. */
void ht__run_threads(int32_t threads, void *(*run)(void *), void *args, size_t arg_size);

/* Anti-aliasing of one complex pixel (coverage.c). */
#define HT_AA_EXACT_FALLBACK 4       /* 16 x 16 samples where exact has no room */
#define HT_AA_MAX_LINES 128
#define HT_AA_MAX_EVENTS (HT_AA_MAX_LINES * HT_AA_MAX_LINES / 2 + 4 * HT_AA_MAX_LINES)
#define HT_AA_MAX_EXACT_CANDIDATES 48

typedef struct ht__line {       /* y = a x + b over x in [x_lo, x_hi] */
    double a, b, x_lo, x_hi;
    int32_t owner;              /* the candidate whose edge it is, or -1     */
    int32_t step;               /* its winding number's change upwards (+y)  */
} ht__line;

typedef struct ht__coverage {
    const double *xy;
    const int64_t *offsets;
    const double *planes;
    int64_t n_polygons;
    int aa;                      /* levels below pixel size, or HT_AA_EXACT */
    int32_t *cand;               /* [n] a pixel's candidates ...                   */
    uint8_t *cand_surrounds;     /* [n] ... and whether each surrounds it          */
    int32_t *stack;              /* [(levels + 1) * n] candidates of sub-squares   */
    uint8_t *stack_surrounds;    /* [(levels + 1) * n]                             */
    int8_t *turns;               /* [n] each polygon's convex_turn, once found (exact) */
    int32_t *acc_polygon;        /* [n + 1] the pixel's polygons ...               */
    double *acc_area;            /* [n + 1] ... and the area each is seen in       */
    int n_acc;
    ht__line *lines;             /* [HT_AA_MAX_LINES]                              */
    int max_lines;
    double *events;              /* [HT_AA_MAX_EVENTS + 2]                          */
    int max_events;
    double *ys;                  /* [HT_AA_MAX_LINES]                              */
    int max_exact_candidates;
    int64_t tests;
    int64_t fallbacks;           /* sub-squares exact had to sample (this pixel) */
    int64_t edge_to_edge;        /* squares whose faces met edge to edge (this pixel) */
} ht__coverage;

/* Bytes of scratch a coverage context needs (0 without anti-aliasing). */
size_t ht__coverage_scratch_size(int64_t n_polygons, int aa);

/* Point a coverage context's arrays into scratch. */
void ht__coverage_lay_out(ht__coverage *c, char *scratch, int64_t n_polygons, int aa);

/* Fill c->acc_* with the area each polygon (-1: background) is seen in,
 * within the pixel (px, py), among candidates cand[0 .. n) (surrounds[i]:
 * cand[i] covers the whole pixel).  `classified`: they were classified
 * against the pixel's own square already (the quadtree's last level), those
 * found disjoint left out and surrounds[] set for those found surrounding;
 * else they are classified against it first.  Returns 0 if exact fell back
 * to samples. */
int ht__pixel_coverage(ht__coverage *c, int32_t px, int32_t py,
                       const int32_t *cand, const uint8_t *surrounds, int n, int classified);

/* Anti-alias the pixel (px, py) among the candidates c->cand[0 .. n) (and
 * c->cand_surrounds; `classified` as for ht__pixel_coverage): a fragment
 * onto `out` for each polygon seen in some of it, and the aa_* counts into
 * stats.  HT_OK, or HT_ERR_CAPACITY when `out` has no room for the
 * fragments. */
int ht__antialias_pixel(ht__coverage *c, int32_t px, int32_t py, int n, int classified,
                        ht_display_file *out, ht_stats *stats);

/* Append one fragment to `out`: HT_OK, or HT_ERR_CAPACITY when it is full. */
int ht__push_fragment(ht_display_file *out, int32_t x, int32_t y, int32_t polygon, double weight);

/* Samples at pixel centres, at the centres of 2^aa x 2^aa sub-squares, or
 * (exact) everywhere: how far in from a pixel's or square's sides they lie
 * (the subdivision's and the scan lines' alike). */
static inline double ht__sample_inset(int aa)
{
    return aa == 0 ? 0.5 : (aa == HT_AA_EXACT ? 0.0 : ldexp(0.5, -aa));
}

/* A key whose unsigned order is the doubles' order: -0.0 with 0.0, every
 * NaN after everything (for ht__radix_order). */
static inline uint64_t ht__sort_key(double v)
{
    if (isnan(v)) return UINT64_MAX;
    if (v == 0) v = 0;
    uint64_t u;
    memcpy(&u, &v, sizeof u);
    return u >> 63 ? ~u : u | (1ull << 63);
}

/* order[] := 0 .. n-1 sorted by key[], ties in index order (stable): a
 * radix sort (sort.c).  key[] is overwritten; key_tmp[] and order_tmp[]
 * (n each) are scratch. */
void ht__radix_order(uint64_t *key, int32_t *order, uint64_t *key_tmp, int32_t *order_tmp, int64_t n);

/* Add the counts of `from` to `into` (the records of threads, put together). */
void ht__add_stats(ht_stats *into, const ht_stats *from);

/* HT_OK, or why the polygon arrays cannot be trusted (subdivide.c), the
 * checks shared among `threads` for a big scene. */
int ht__check_polygons(const ht_polygons *polygons, int32_t threads);

/* The third decision procedure, scan lines subdivided in halves (scanline.c). */
size_t ht__scanline_scratch_size(int64_t n_polygons, int64_t n_vertices, const ht_options *options);
int ht__scanline(const ht_polygons *polygons, const ht_options *options, void *scratch,
                 ht_display_file *out, ht_stats *stats);

#endif
