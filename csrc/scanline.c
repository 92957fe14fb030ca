/* scanline.c - the third decision procedure: scan lines subdivided in halves. */
#include <math.h>
#include <pthread.h>
#include <stdlib.h>
#include <string.h>

#include "halftone.h"
#include "internal.h"

/* VARIATIONS ON THE THEME: "the edges of the polygons [are] entered and
 * deleted from a current edge list as they are germane to the computation of
 * successive scan lines ... The scan line is recursively divided in half if
 * its contents are too complicated to process."
 *
 * Edges are ordered by the row their top reaches (and by polygon within a
 * row).  An edge enters the current edge list, kept in polygon order, at
 * the first row whose centre line it crosses and leaves after the last
 * (half-open in y, as the winding rule counts crossings), carrying its
 * polygon, its x at its top and dx/dy; its x on a row is evaluated from these
 * directly rather than summed row by row, so that no error accumulates.  On
 * each row a polygon is then a sorted list of crossings, and the row is
 * subdivided as the squares are, with the same three-part list, the same
 * three relations (a crossing in the segment: intersecting; else the winding
 * number of the segment's centre) and the same front-surrounder test at the
 * segment's two ends, down to single pixels.
 *
 * With anti-aliasing a pixel is seen over its whole area, not at its centre,
 * and the centre line is blind to an edge that passes through a pixel above
 * or below it.  A row is then the band [row, row+1] (as the squares of the
 * other methods, narrowed to the outermost sub-pixel samples with --aa N),
 * and a segment the rectangle of the band over it.  Every edge meeting the
 * closed band is current, horizontal ones too, and covers an x-interval of
 * the band (its footprint: its x where it enters and leaves the band); a
 * polygon's footprints are merged into disjoint intervals.  A polygon is
 * intersecting where one of them reaches into the rectangle; elsewhere no
 * edge of it is in the rectangle, so its winding number is constant there,
 * that of the centre line.  The front surrounder must be nearest at the
 * rectangle's four corners (planes are linear, so then over all of it), and
 * a pixel still complex gets the polygon at its centre (found as without
 * anti-aliasing, so the visible-polygon map is the same) and the fragments
 * ht__antialias_pixel() finds among its surrounders and intersecting
 * polygons. */

typedef struct edge {
    double x_top, x_bottom, dx_dy, y_top, y_bottom;
    int32_t k;
    int32_t dir;   /* winding contribution: +1 downwards (y grows), -1 upwards, 0 horizontal */
} edge;

typedef struct crossing {
    double x;
    int32_t k;
    int32_t dir;
} crossing;

/* The x-interval an edge covers in the row's band (anti-aliasing). */
typedef struct footprint {
    double lo, hi;
    int32_t k;
} footprint;

/* A polygon on the current row: its crossings, sorted by x, and their
 * winding suffix sums, suffix[i] = sum of dir over crossings i..; with
 * anti-aliasing also its merged footprints, sorted by x. */
typedef struct row_polygon {
    int32_t k;
    int32_t first, count;
    int32_t f_first, f_count;
} row_polygon;

typedef struct line_item {
    double x_min, x_max;
    int32_t p;        /* index into the row's polygons */
    int32_t between;  /* without anti-aliasing, a polygon of two crossings (x_min and
                         x_max): the winding number between them; else NOT_TWO */
} line_item;

enum { NOT_TWO = INT32_MIN };

typedef struct scanline {
    const ht_polygons *polygons;
    int32_t width;
    int shelve_hidden, three_part_list;
    int aa;              /* ht_options.aa */
    double inset;        /* from a segment's ends (and the band's top and bottom)
                            to its outermost samples: 0.5 without anti-aliasing */
    const edge *edges;
    const int32_t *order;  /* the edges by the row they enter at (order_by_row_entered) */
    int64_t n_edges;
    int32_t *active, *active_next;
    crossing *cross;
    int32_t *suffix;
    footprint *fp;
    row_polygon *rows;
    line_item *list;
    int32_t *surround;
    int64_t surround_capacity;
    int32_t n_rows;
    double yc;           /* the row's centre line ... */
    double y_lo, y_hi;   /* ... and its samples' y-range (both yc without anti-aliasing) */
    ht__coverage cov;    /* anti-aliasing scratch of this band */
    ht_display_file *out;
    ht_stats *stats;
    int status;
    /* the run being built, merged with its neighbour when they agree */
    int32_t run_x, run_len, run_polygon, run_row;
} scanline;

/* A band of rows, run on its own with its records in a region of its own. */
struct band {
    int32_t row_first, row_end;
    int64_t offset, capacity, n_entries;
    int64_t fragment_offset, fragment_capacity, n_fragments;
    ht_stats stats;
    int status;
};

/* The first row whose samples' y-range an edge of top y_top reaches down
 * to (y_top <= row + 1 - inset, as advance_edges asks), 0 .. height. */
static int64_t entry_row(double y_top, double inset, int32_t height)
{
    double guess = ceil(y_top - 1.0 + inset);
    int64_t r = guess < 0 ? 0 : (guess > height ? height : (int64_t)guess);
    while (r > 0 && y_top <= (double)(int32_t)(r - 1) + 1.0 - inset) r--;
    while (r < height && !(y_top <= (double)(int32_t)r + 1.0 - inset)) r++;
    return r;
}

static int levels_for(int32_t width, int32_t *root)
{
    int32_t side = 1, levels = 1;
    while (side < width) {
        side <<= 1;
        levels++;
    }
    *root = side;
    return levels;
}

static int64_t surround_capacity(int64_t n, int levels)
{
    return n * (levels + 1) + 1;
}

/* Per band of rows, largest alignment first: crossings, footprints
 * (anti-aliasing), the row's list and polygons, current edges (two lists),
 * suffix sums, the surrounder stack; then the coverage scratch
 * (anti-aliasing).  See lay_out_band(). */
static size_t band_base(int64_t n, int64_t nv, int levels, int aa)
{
    const size_t footprints = aa != 0 ? (size_t)nv : 0;
    const size_t bytes = (size_t)nv * (sizeof(crossing) + 3 * sizeof(int32_t))
                       + footprints * sizeof(footprint)
                       + (size_t)n * (sizeof(row_polygon) + sizeof(line_item))
                       + (size_t)surround_capacity(n, levels) * sizeof(int32_t);
    return (bytes + 15) & ~(size_t)15;
}

static size_t band_scratch(int64_t n, int64_t nv, int levels, int aa)
{
    return band_base(n, nv, levels, aa) + ht__coverage_scratch_size(n, aa);
}

static void lay_out_band(scanline *s, char *scratch, int64_t n, int64_t nv, int levels)
{
    s->cross = (crossing *)scratch;
    s->fp = (footprint *)(s->cross + nv);
    s->list = (line_item *)(s->fp + (s->aa != 0 ? nv : 0));
    s->rows = (row_polygon *)(s->list + n);
    s->active = (int32_t *)(s->rows + n);
    s->active_next = s->active + nv;
    s->suffix = s->active_next + nv;
    s->surround = s->suffix + nv;
    s->surround_capacity = surround_capacity(n, levels);
    if (s->aa == 0) return;
    ht__coverage_lay_out(&s->cov, scratch + band_base(n, nv, levels, s->aa), n, s->aa);
    s->cov.xy = s->polygons->xy;
    s->cov.offsets = s->polygons->offsets;
    s->cov.planes = s->polygons->planes;
}

static int32_t band_threads(const ht_options *o)
{
    const int32_t t = o->threads < 1 ? 1 : (o->threads > 64 ? 64 : o->threads);
    return t < o->height ? t : (o->height > 0 ? o->height : 1);
}

/* The edges, their order and the rows' counts for it (ht__scanline). */
static size_t edges_scratch(int64_t n_vertices, int32_t height)
{
    const size_t bytes = (size_t)n_vertices * (sizeof(edge) + sizeof(int32_t))
                       + ((size_t)(height > 0 ? height : 0) + 2) * sizeof(int64_t);
    return (bytes + 15) & ~(size_t)15;
}

size_t ht__scanline_scratch_size(int64_t n_polygons, int64_t n_vertices, const ht_options *options)
{
    int32_t root;
    const int levels = levels_for(options->width, &root);
    const int32_t threads = band_threads(options);
    const size_t jobs = threads > 1 ? (size_t)(4 * threads) * sizeof(struct band) : 0;
    return edges_scratch(n_vertices, options->height) + jobs
         + (size_t)threads * band_scratch(n_polygons, n_vertices, levels, options->aa);
}

/* The edges (by index) in the order of the rows they enter at, and on each
 * row in the order given, which is by polygon: so a row's new edges come in
 * the order of the current ones, and merge into them (see advance_edges).
 * A counting sort by row (counts: height + 2 of them). */
static void order_by_row_entered(const edge *edges, int64_t n_edges, double inset, int32_t height,
                                 int64_t *counts, int32_t *order)
{
    memset(counts, 0, ((size_t)height + 2) * sizeof *counts);
    for (int64_t i = 0; i < n_edges; i++) counts[entry_row(edges[i].y_top, inset, height) + 1]++;
    for (int64_t r = 0; r <= height; r++) counts[r + 1] += counts[r];
    for (int64_t i = 0; i < n_edges; i++) order[counts[entry_row(edges[i].y_top, inset, height)]++] = (int32_t)i;
}

static int by_polygon_x(const void *a, const void *b)
{
    const crossing *p = a, *q = b;
    if (p->k != q->k) return p->k - q->k;
    if (p->x != q->x) return p->x < q->x ? -1 : 1;
    return p->dir - q->dir;
}

/* A polygon's crossings or footprints on a row, up to this many, sorted by
 * insertion; more (a polygon of many edges) by qsort. */
enum { SMALL_GROUP = 16 };

static int by_polygon_lo(const void *a, const void *b)
{
    const footprint *p = a, *q = b;
    if (p->k != q->k) return p->k - q->k;
    if (p->lo != q->lo) return p->lo < q->lo ? -1 : 1;
    return (p->hi > q->hi) - (p->hi < q->hi);
}

static void flush_run(scanline *s)
{
    if (s->run_len == 0) return;
    ht_display_file *out = s->out;
    if (out->n_entries >= out->entries_capacity) {
        s->status = HT_ERR_CAPACITY;
        return;
    }
    ht_entry *e = &out->entries[out->n_entries++];
    e->x = s->run_x;
    e->y = s->run_row;
    e->w = s->run_len;
    e->h = 1;
    e->polygon = s->run_polygon;
    s->run_len = 0;
}

static void emit_run(scanline *s, int32_t x, int32_t len, int32_t polygon)
{
    if (x >= s->width) return;
    if (x + len > s->width) len = s->width - x;
    if (s->run_len > 0 && s->run_polygon == polygon && s->run_x + s->run_len == x) {
        s->run_len += len;  /* the same polygon goes on: one longer run */
        return;
    }
    flush_run(s);
    s->run_x = x;
    s->run_len = len;
    s->run_polygon = polygon;
}

static inline double key_xy(const scanline *s, int32_t k, double x, double y)
{
    const double *p = s->polygons->planes + 3 * (size_t)k;
    return p[0] * x + p[1] * y + p[2];
}

/* The depth key of polygon k on the row's centre line. */
static inline double key_at(const scanline *s, int32_t k, double x)
{
    return key_xy(s, k, x, s->yc);
}

/* Winding number of row polygon rp at x: crossings to the right of x. */
static inline int winding_at(const scanline *s, const row_polygon *rp, double x)
{
    /* binary search for the first crossing with x_c > x */
    int32_t lo = rp->first, hi = rp->first + rp->count;
    while (lo < hi) {
        const int32_t mid = (lo + hi) / 2;
        if (s->cross[mid].x > x) hi = mid;
        else lo = mid + 1;
    }
    return lo < rp->first + rp->count ? s->suffix[lo] : 0;
}

/* The relation of row polygon rp to the samples [u, v] of a segment. */
static inline int relation_1d(const scanline *s, const row_polygon *rp, double u, double v)
{
    const double lo = u - HT_SQUARE_MARGIN, hi = v + HT_SQUARE_MARGIN;
    int32_t a = rp->first, b = rp->first + rp->count;
    while (a < b) {  /* first crossing at or after lo */
        const int32_t mid = (a + b) / 2;
        if (s->cross[mid].x >= lo) b = mid;
        else a = mid + 1;
    }
    if (a < rp->first + rp->count && s->cross[a].x <= hi) return HT_INTERSECTING;
    /* no crossing in the segment: the winding of all of it is that of u */
    const int w = a < rp->first + rp->count ? s->suffix[a] : 0;
    return w != 0 ? HT_SURROUNDING : HT_DISJOINT;
}

/* Anti-aliasing: the relation of row polygon rp to the rectangle [u, v] x
 * [y_lo, y_hi] of the band.  The centre line's crossings lie in the
 * footprints, so with none of them in reach of [u, v] no crossing is in it
 * either, and the winding number at u is that of all the rectangle. */
static inline int relation_band(const scanline *s, const row_polygon *rp, double u, double v)
{
    const double lo = u - HT_SQUARE_MARGIN, hi = v + HT_SQUARE_MARGIN;
    const int32_t end = rp->f_first + rp->f_count;
    /* Most polygons have one or two merged footprints on a row (a sliver,
     * a triangle): test them directly before searching.  (The same answer:
     * the footprints are disjoint and sorted.) */
    const footprint *f = s->fp + rp->f_first;
    if (rp->f_count <= 2 && ((f[0].hi >= lo && f[0].lo <= hi)
                             || (rp->f_count == 2 && f[1].hi >= lo && f[1].lo <= hi)))
        return HT_INTERSECTING;
    int32_t a = rp->f_first, b = end;
    while (a < b) {  /* first footprint ending at or after lo (they are disjoint and sorted) */
        const int32_t mid = (a + b) / 2;
        if (s->fp[mid].hi >= lo) b = mid;
        else a = mid + 1;
    }
    if (a < end && s->fp[a].lo <= hi) return HT_INTERSECTING;
    return winding_at(s, rp, u) != 0 ? HT_SURROUNDING : HT_DISJOINT;
}

/* The points where the front surrounder f must be nearest for a segment to
 * be simple, and f's keys there: the segment's two outermost samples on the
 * centre line, or with anti-aliasing the four corners of its rectangle of
 * the band (planes are linear: nearest at all four, nearest over all of it). */
typedef struct corners {
    double x[4], y[4], key[4];
    int n;
    int32_t f;
} corners;

static void front_corners(const scanline *s, int32_t f, double u, double v, corners *c)
{
    c->n = s->aa != 0 ? 4 : 2;
    c->f = f;
    for (int i = 0; i < c->n; i++) {
        c->x[i] = (i & 1) ? v : u;
        c->y[i] = (i & 2) ? s->y_hi : s->y_lo;
        c->key[i] = key_xy(s, f, c->x[i], c->y[i]);
    }
}

/* Is polygon q behind the front one at every corner (equal keys: the lower
 * polygon number is in front)? */
static inline int hidden(const scanline *s, const corners *c, int32_t q)
{
    for (int i = 0; i < c->n; i++) {
        const double key = key_xy(s, q, c->x[i], c->y[i]);
        if (!(key - c->key[i] > 0 || (key == c->key[i] && c->f < q))) return 0;
    }
    return 1;
}

/* The polygon nearest at (c, yc) on the centre line of the surrounders
 * surround[s_lo .. top) and the list items [p_lo, p_end) whose crossings put
 * c inside; -1 if none.  Ties go to the lower number. */
static int32_t nearest_at_centre(const scanline *s, int64_t s_lo, int64_t top,
                                 int64_t p_lo, int64_t p_end, double c)
{
    int32_t best = -1;
    double best_key = INFINITY;
    for (int64_t i = s_lo; i < top; i++) {
        const int32_t k = s->rows[s->surround[i]].k;
        const double key = key_at(s, k, c);
        if (best < 0 || key < best_key || (key == best_key && k < best)) {
            best = k;
            best_key = key;
        }
    }
    for (int64_t i = p_lo; i < p_end; i++) {
        const row_polygon *rp = &s->rows[s->list[i].p];
        const double key = key_at(s, rp->k, c);
        if (best >= 0 && (key > best_key || (key == best_key && rp->k > best))) continue;
        if (winding_at(s, rp, c) != 0) {
            best = rp->k;
            best_key = key;
        }
    }
    return best;
}

/* A pixel still complex with anti-aliasing: the polygon at its centre (for
 * the map) and the fragments of what is seen over its area, among its
 * surrounders and the intersecting polygons not hidden. */
static void antialias_pixel(scanline *s, int32_t x, int64_t s_lo, int64_t top,
                            int64_t p_lo, int64_t p_seen)
{
    ht__coverage *c = &s->cov;
    int n = 0;
    for (int64_t i = s_lo; i < top; i++) {
        c->cand[n] = s->rows[s->surround[i]].k;
        c->cand_surrounds[n++] = 1;
    }
    for (int64_t i = p_lo; i < p_seen; i++) {
        c->cand[n] = s->rows[s->list[i].p].k;
        c->cand_surrounds[n++] = 0;
    }
    emit_run(s, x, 1, nearest_at_centre(s, s_lo, top, p_lo, p_seen, x + 0.5));
    /* Classified already: the pixel's rectangle of the band is the square
     * its samples span (all of the pixel for exact areas), as a pixel's
     * square is in the other methods.  The footprints make the relation
     * coarser (an edge's x-interval may reach the rectangle where the edge
     * does not), never wrong: a surrounder surrounds, a polygon left out
     * is disjoint, and one called intersecting is tested below. */
    const int status = ht__antialias_pixel(c, x, s->run_row, n, 1, s->out, s->stats);
    if (status != HT_OK) s->status = status;
}

static void visit_1d(scanline *s, int level, int32_t x0, int32_t size,
                     int64_t s_lo, int64_t s_hi, int64_t p_lo, int64_t p_hi)
{
    if (s->status != HT_OK) return;
    ht_stats *stats = s->stats;
    stats->squares_per_level[level]++;
    stats->polygons_per_level[level] += (s_hi - s_lo) + (p_hi - p_lo);
    stats->saved_by_three_part_list += s->n_rows - (p_hi - p_lo);
    line_item *list = s->list;
    int32_t *surround = s->surround;
    /* the segment's outermost samples, and its centre */
    const double u = x0 + s->inset, v = x0 + size - s->inset, c = x0 + 0.5 * size;

    /* Classify the parent's intersecting polygons against the segment */
    int64_t p_end = p_hi, top = s_hi;
    stats->classification_tests += p_hi - p_lo;
    for (int64_t i = p_lo; i < p_end;) {
        const line_item it = list[i];
        int r;
        if (it.x_max < u - HT_SQUARE_MARGIN || it.x_min > v + HT_SQUARE_MARGIN) {
            /* beyond the polygon's crossings (footprints) on the row: a row's
             * crossings sum to zero, so the winding number there is zero */
            r = HT_DISJOINT;
        } else if (s->aa != 0) {
            r = relation_band(s, &s->rows[it.p], u, v);
        } else if (it.between != NOT_TWO && it.x_min < u - HT_SQUARE_MARGIN && it.x_max > v + HT_SQUARE_MARGIN) {
            /* two crossings, one each side: relation_1d's answer, from the item */
            r = it.between != 0 ? HT_SURROUNDING : HT_DISJOINT;
        } else if (it.between != NOT_TWO && (it.x_min >= u - HT_SQUARE_MARGIN || it.x_max <= v + HT_SQUARE_MARGIN)) {
            r = HT_INTERSECTING;  /* (one of the two within reach: neither is beyond it) */
        } else {
            r = relation_1d(s, &s->rows[it.p], u, v);
        }
        stats->edge_tests++;
        if (r == HT_INTERSECTING) {
            i++;
            continue;
        }
        if (r == HT_SURROUNDING) surround[top++] = it.p;
        list[i] = list[--p_end];
        list[p_end] = it;
    }

    if (top == s_lo && p_end == p_lo) {
        emit_run(s, x0, size, -1);
        return;
    }
    if (top == s_lo + 1 && p_end == p_lo) {  /* one surrounder, nothing else: it */
        emit_run(s, x0, size, s->rows[surround[s_lo]].k);
        return;
    }

    /* A pixel sampled at its centre only: the polygon nearest there */
    if (size == 1 && s->aa == 0) {
        emit_run(s, x0, 1, nearest_at_centre(s, s_lo, top, p_lo, p_end, c));
        return;
    }

    int64_t p_seen = p_end;  /* part 2 not hidden: [p_lo, p_seen) */
    if (top > s_lo) {
        /* the front surrounder: nearest at the centre; in front at the corners? */
        int32_t front = surround[s_lo];
        double front_key = key_at(s, s->rows[front].k, c);
        for (int64_t i = s_lo + 1; i < top; i++) {
            const double key = key_at(s, s->rows[surround[i]].k, c);
            const int32_t k = s->rows[surround[i]].k;
            if (key < front_key || (key == front_key && k < s->rows[front].k)) {
                front = surround[i];
                front_key = key;
            }
        }
        const int32_t fk = s->rows[front].k;
        corners at;
        front_corners(s, fk, u, v, &at);
        for (int64_t i = p_lo; i < p_seen;) {
            const line_item it = list[i];
            stats->depth_tests++;
            if (hidden(s, &at, s->rows[it.p].k)) {
                list[i] = list[--p_seen];
                list[p_seen] = it;
            } else {
                i++;
            }
        }
        int64_t visible = 0;
        for (int64_t i = s_lo; i < top; i++) {
            if (surround[i] == front) continue;
            stats->depth_tests++;
            if (!hidden(s, &at, s->rows[surround[i]].k)) visible++;
        }
        if (p_seen == p_lo && visible == 0) {
            emit_run(s, x0, size, fk);
            return;
        }
        if (s->shelve_hidden && s->three_part_list) {
            stats->polygons_shelved += (p_end - p_seen) + (top - s_lo - 1 - visible);
            p_end = p_seen;
            if (visible + 1 < top - s_lo) {
                const int64_t base = top;
                if (base + visible + 1 > s->surround_capacity) {
                    s->status = HT_ERR_SCRATCH;
                    return;
                }
                int64_t n = base;
                for (int64_t i = s_lo; i < top; i++)
                    if (surround[i] == front || !hidden(s, &at, s->rows[surround[i]].k))
                        surround[n++] = surround[i];
                s_lo = base;
                top = n;
            }
        }
    }

    /* Anti-aliasing: a pixel still complex gets the share of its area each
     * polygon is seen in */
    if (size == 1) {
        antialias_pixel(s, x0, s_lo, top, p_lo, p_seen);
        return;
    }

    const int32_t half = size / 2;
    for (int q = 0; q < 2; q++) {
        const int32_t x = x0 + q * half;
        if (x >= s->width) continue;
        if (s->three_part_list)
            visit_1d(s, level + 1, x, half, s_lo, top, p_lo, p_end);
        else
            visit_1d(s, level + 1, x, half, top, top, 0, s->n_rows);
    }
}

/* --- A row's edges, crossings and footprints -------------------------------- */

/* Does edge g, whose top the row has reached, still reach its samples?  The
 * centre line counts crossings half-open in y, as the winding rule does; the
 * band of anti-aliasing is closed: touching it counts. */
static inline int reaches_row(const scanline *s, const edge *g)
{
    return s->aa != 0 ? g->y_bottom >= s->y_lo : g->y_bottom > s->yc;
}

/* Edges i and j of the current list in its order: by polygon, then by
 * index (a polygon's edges in the order they were made). */
static inline int before(const edge *edges, int32_t i, int32_t j)
{
    return edges[i].k < edges[j].k || (edges[i].k == edges[j].k && i < j);
}

static int by_value(const void *a, const void *b)
{
    const uint64_t p = *(const uint64_t *)a, q = *(const uint64_t *)b;
    return (p > q) - (p < q);
}

/* Enter the edges whose top the row has reached; drop the finished.  The
 * list stays in the order of `before`: the edges kept are, and a row's new
 * ones come in it, so the two are merged.  On a band's first row the edges
 * of all the rows above enter at once, and are sorted. */
static void advance_edges(scanline *s, int64_t *next_edge, int64_t *n_active, int first_row)
{
    const edge *edges = s->edges;
    int64_t kept = 0, entering = 0;
    int32_t *fresh = s->suffix;  /* (free until centre_crossings) */
    for (int64_t i = 0; i < *n_active; i++)
        if (reaches_row(s, &edges[s->active[i]])) s->active_next[kept++] = s->active[i];
    while (*next_edge < s->n_edges && edges[s->order[*next_edge]].y_top <= s->y_hi) {
        if (reaches_row(s, &edges[s->order[*next_edge]])) fresh[entering++] = s->order[*next_edge];
        ++*next_edge;
    }
    int64_t a = 0, b = 0, out = 0;
    int32_t *merged = s->active;
    while (a < kept && b < entering)
        merged[out++] = before(edges, fresh[b], s->active_next[a]) ? fresh[b++] : s->active_next[a++];
    while (a < kept) merged[out++] = s->active_next[a++];
    while (b < entering) merged[out++] = fresh[b++];
    if (first_row) {  /* by polygon and index, as keys where the crossings go next */
        uint64_t *key = (uint64_t *)(void *)s->cross;
        for (int64_t i = 0; i < out; i++) key[i] = (uint64_t)(uint32_t)edges[merged[i]].k << 32 | (uint32_t)merged[i];
        qsort(key, (size_t)out, sizeof *key, by_value);
        for (int64_t i = 0; i < out; i++) merged[i] = (int32_t)(key[i] & 0xFFFFFFFFu);
    }
    *n_active = out;
}

/* Crossings of the row's centre line, grouped by polygon, sorted by x, with
 * their suffix sums; returns their number.  (With anti-aliasing the current
 * edges are those of the band: only those crossing the centre line count.) */
static int64_t centre_crossings(scanline *s, int64_t n_active)
{
    const double yc = s->yc;
    int64_t m = 0;
    for (int64_t i = 0; i < n_active; i++) {
        const edge *g = &s->edges[s->active[i]];
        if (!(g->y_top <= yc && yc < g->y_bottom)) continue;
        s->cross[m].x = g->x_top + (yc - g->y_top) * g->dx_dy;
        s->cross[m].k = g->k;
        s->cross[m].dir = g->dir;
        m++;
    }
    /* (in the current edges' order, so by polygon: each polygon's few sorted) */
    for (int64_t i = 0, j; i < m; i = j) {
        for (j = i + 1; j < m && s->cross[j].k == s->cross[i].k; j++) {}
        if (j - i > SMALL_GROUP) {
            qsort(s->cross + i, (size_t)(j - i), sizeof(crossing), by_polygon_x);
            continue;
        }
        for (int64_t a = i + 1; a < j; a++) {
            const crossing c = s->cross[a];
            int64_t at = a;
            for (; at > i && by_polygon_x(&s->cross[at - 1], &c) > 0; at--) s->cross[at] = s->cross[at - 1];
            s->cross[at] = c;
        }
    }
    for (int64_t i = m - 1; i >= 0; i--) {
        const int same = i + 1 < m && s->cross[i + 1].k == s->cross[i].k;
        s->suffix[i] = s->cross[i].dir + (same ? s->suffix[i + 1] : 0);
    }
    return m;
}

/* Polygon k onto the row's polygons and its list, spanning [x_min, x_max]. */
static row_polygon *add_row_polygon(scanline *s, int32_t k, double x_min, double x_max)
{
    const int32_t p = s->n_rows++;
    row_polygon *rp = &s->rows[p];
    rp->k = k;
    rp->f_first = rp->f_count = 0;
    s->list[p].x_min = x_min;
    s->list[p].x_max = x_max;
    s->list[p].p = p;
    s->list[p].between = NOT_TWO;
    return rp;
}

/* The row's polygons: those crossing the centre line. */
static void rows_from_crossings(scanline *s, int64_t n_cross)
{
    for (int64_t i = 0; i < n_cross;) {
        int64_t j = i;
        while (j < n_cross && s->cross[j].k == s->cross[i].k) j++;
        row_polygon *rp = add_row_polygon(s, s->cross[i].k, s->cross[i].x, s->cross[j - 1].x);
        rp->first = (int32_t)i;
        rp->count = (int32_t)(j - i);
        if (j - i == 2 && !isnan(s->cross[i].x) && !isnan(s->cross[i + 1].x))
            s->list[s->n_rows - 1].between = s->suffix[i + 1];
        i = j;
    }
}

/* The x-interval edge g covers in the band [y_lo, y_hi] it meets: between its
 * x where it enters and where it leaves the band (its own ends inside). */
static void band_footprint(const edge *g, double y_lo, double y_hi, footprint *f)
{
    double xa = g->x_top, xb = g->x_bottom;
    if (isfinite(g->dx_dy)) {  /* else so nearly horizontal that all of it is taken */
        if (g->y_top < y_lo) xa = g->x_top + (y_lo - g->y_top) * g->dx_dy;
        if (g->y_bottom > y_hi) xb = g->x_top + (y_hi - g->y_top) * g->dx_dy;
    }
    f->lo = ht__fmin(xa, xb);
    f->hi = ht__fmax(xa, xb);
    f->k = g->k;
}

/* Anti-aliasing: the row's polygons are those meeting the band, each with
 * its footprints merged into disjoint intervals sorted by x, and its
 * crossings of the centre line (which is in the band, so they are a subset). */
static void rows_from_footprints(scanline *s, int64_t n_cross, int64_t n_active)
{
    footprint *fp = s->fp;
    for (int64_t i = 0; i < n_active; i++)
        band_footprint(&s->edges[s->active[i]], s->y_lo, s->y_hi, &fp[i]);
    /* (in the current edges' order, so by polygon: each polygon's few sorted) */
    for (int64_t i = 0, j; i < n_active; i = j) {
        for (j = i + 1; j < n_active && fp[j].k == fp[i].k; j++) {}
        if (j - i > SMALL_GROUP) {
            qsort(fp + i, (size_t)(j - i), sizeof(footprint), by_polygon_lo);
            continue;
        }
        for (int64_t a = i + 1; a < j; a++) {
            const footprint f = fp[a];
            int64_t at = a;
            for (; at > i && by_polygon_lo(&fp[at - 1], &f) > 0; at--) fp[at] = fp[at - 1];
            fp[at] = f;
        }
    }
    int64_t merged = 0, c = 0;
    for (int64_t i = 0; i < n_active;) {
        const int32_t k = fp[i].k;
        const int64_t f_first = merged;
        fp[merged] = fp[i++];
        for (; i < n_active && fp[i].k == k; i++) {
            if (fp[i].lo <= fp[merged].hi) fp[merged].hi = ht__fmax(fp[merged].hi, fp[i].hi);
            else fp[++merged] = fp[i];
        }
        merged++;
        const int64_t first = c;
        while (c < n_cross && s->cross[c].k == k) c++;
        row_polygon *rp = add_row_polygon(s, k, fp[f_first].lo, fp[merged - 1].hi);
        rp->first = (int32_t)first;
        rp->count = (int32_t)(c - first);
        rp->f_first = (int32_t)f_first;
        rp->f_count = (int32_t)(merged - f_first);
    }
}

/* The rows [row_first, row_end) with their own scratch; records to `out`. */
static void run_band(const ht_polygons *polygons, const ht_options *options,
                     const edge *edges, const int32_t *order, int64_t n_edges, char *scratch,
                     int32_t row_first, int32_t row_end, ht_display_file *out, ht_stats *stats,
                     int *status)
{
    const int64_t n = polygons->n_polygons;
    const int64_t nv = n > 0 ? polygons->offsets[n] : 0;
    int32_t root;
    const int levels = levels_for(options->width, &root);
    scanline s;
    memset(&s, 0, sizeof s);
    s.polygons = polygons;
    s.width = options->width;
    s.shelve_hidden = options->shelve_hidden != 0;
    s.three_part_list = options->three_part_list != 0;
    s.aa = options->aa;
    /* samples at pixel centres, at the centres of 2^aa x 2^aa sub-squares, or
     * (exact) everywhere: how far in from a pixel's sides they lie */
    s.inset = ht__sample_inset(s.aa);
    s.edges = edges;
    s.order = order;
    s.n_edges = n_edges;
    lay_out_band(&s, scratch, n, nv, levels);
    s.out = out;
    s.stats = stats;
    s.status = HT_OK;

    int64_t next_edge = 0, n_active = 0;
    for (int32_t row = row_first; row < row_end && s.status == HT_OK; row++) {
        s.yc = row + 0.5;
        s.y_lo = row + s.inset;
        s.y_hi = row + 1.0 - s.inset;
        advance_edges(&s, &next_edge, &n_active, row == row_first);
        const int64_t n_cross = centre_crossings(&s, n_active);
        s.n_rows = 0;
        if (s.aa != 0) rows_from_footprints(&s, n_cross, n_active);
        else rows_from_crossings(&s, n_cross);
        s.run_len = 0;
        s.run_row = row;
        visit_1d(&s, 0, 0, root, 0, 0, 0, s.n_rows);
        flush_run(&s);
    }
    *status = s.status;
}

typedef struct band_work {
    const ht_polygons *polygons;
    const ht_options *options;
    const edge *edges;
    const int32_t *order;
    int64_t n_edges;
    struct band *bands;
    int n_bands;
    ht_display_file *out;
    char *scratch;
    size_t per_thread;
    int next;
    pthread_mutex_t lock;
} band_work;

typedef struct band_worker {
    band_work *w;
    char *scratch;
} band_worker;

static void *band_thread(void *arg)
{
    band_worker *me = arg;
    band_work *w = me->w;
    for (;;) {
        pthread_mutex_lock(&w->lock);
        const int i = w->next++;
        pthread_mutex_unlock(&w->lock);
        if (i >= w->n_bands) return NULL;
        struct band *b = &w->bands[i];
        ht_display_file region;
        memset(&region, 0, sizeof region);
        region.entries = w->out->entries + b->offset;
        region.entries_capacity = b->capacity;
        region.fragments = w->out->fragments ? w->out->fragments + b->fragment_offset : NULL;
        region.fragments_capacity = b->fragment_capacity;
        memset(&b->stats, 0, sizeof b->stats);
        run_band(w->polygons, w->options, w->edges, w->order, w->n_edges, me->scratch,
                 b->row_first, b->row_end, &region, &b->stats, &b->status);
        b->n_entries = region.n_entries;
        b->n_fragments = region.n_fragments;
    }
}

int ht__scanline(const ht_polygons *polygons, const ht_options *options, void *scratch,
                 ht_display_file *out, ht_stats *stats)
{
    const int64_t n = polygons->n_polygons;
    const int64_t nv = n > 0 ? polygons->offsets[n] : 0;
    int32_t root;
    const int levels = levels_for(options->width, &root);
    stats->levels = levels;
    const int32_t threads = band_threads(options);

    /* The edges, in the polygons' order, then ordered by the row they enter
     * at (their indices: order_by_row_entered).  Horizontal ones never cross
     * a row's centre line; the band of anti-aliasing needs them. */
    edge *edges = (edge *)scratch;
    int64_t n_edges = 0;
    const double *xy = polygons->xy;
    for (int64_t k = 0; k < n; k++) {
        const int64_t b = polygons->offsets[k], e = polygons->offsets[k + 1];
        if (options->aa == 0) {  /* seen at no pixel centre: no edges at all */
            double bb[4];
            ht__bbox(xy, b, e, bb);
            if (!ht__holds_a_pixel_centre(bb, options->width, options->height)) {
                stats->between_pixel_centres++;
                continue;
            }
        }
        for (int64_t i = b; i < e; i++) {
            const int64_t j = i + 1 < e ? i + 1 : b;
            const double ax = xy[2 * i], ay = xy[2 * i + 1], bx = xy[2 * j], by = xy[2 * j + 1];
            const int horizontal = ay == by;
            if (horizontal && options->aa == 0) continue;
            edge *g = &edges[n_edges++];
            const int down = by > ay;
            g->y_top = down ? ay : by;
            g->y_bottom = down ? by : ay;
            g->x_top = down ? ax : bx;
            g->x_bottom = down ? bx : ax;
            g->dx_dy = horizontal ? 0.0 : (bx - ax) / (by - ay);
            g->k = (int32_t)k;
            g->dir = horizontal ? 0 : (down ? 1 : -1);
        }
    }
    int64_t *counts = (int64_t *)(void *)(edges + nv);
    int32_t *order = (int32_t *)(counts + (size_t)options->height + 2);
    order_by_row_entered(edges, n_edges, ht__sample_inset(options->aa), options->height, counts, order);
    char *rest = (char *)scratch + edges_scratch(nv, options->height);
    const size_t per = band_scratch(n, nv, levels, options->aa);

    if (threads == 1) {
        int status;
        run_band(polygons, options, edges, order, n_edges, rest, 0, options->height, out, stats, &status);
        return status;
    }

    /* Bands of rows on threads, each row's records as the single thread's */
    band_work w;
    memset(&w, 0, sizeof w);
    w.polygons = polygons;
    w.options = options;
    w.edges = edges;
    w.order = order;
    w.n_edges = n_edges;
    w.bands = (struct band *)rest;
    w.scratch = rest + (size_t)(4 * threads) * sizeof(struct band);
    w.per_thread = per;
    w.out = out;
    const int32_t height = options->height;
    int n_bands = 4 * threads < height ? 4 * threads : height;
    const int64_t pixels = (int64_t)height * options->width;
    int64_t offset = 0, fragment_offset = 0;
    for (int i = 0; i < n_bands; i++) {
        struct band *b = &w.bands[i];
        b->row_first = (int32_t)((int64_t)height * i / n_bands);
        b->row_end = (int32_t)((int64_t)height * (i + 1) / n_bands);
        b->offset = offset;
        b->capacity = (int64_t)(b->row_end - b->row_first) * options->width;
        offset += b->capacity;
        /* fragments: each band a share of the room as large as its share of
         * pixels (the product taken apart, so that it cannot overflow) */
        b->fragment_offset = fragment_offset;
        b->fragment_capacity = out->fragments ? out->fragments_capacity / pixels * b->capacity
                                                + out->fragments_capacity % pixels * b->capacity / pixels
                                              : 0;
        fragment_offset += b->fragment_capacity;
    }
    if (offset > out->entries_capacity) return HT_ERR_CAPACITY;
    w.n_bands = n_bands;
    if (pthread_mutex_init(&w.lock, NULL) != 0) return HT_ERR_ARGUMENT;
    band_worker workers[64];
    for (int i = 0; i < threads; i++) {
        workers[i].w = &w;
        workers[i].scratch = w.scratch + (size_t)i * per;
    }
    ht__run_threads(threads, band_thread, workers, sizeof workers[0]);
    pthread_mutex_destroy(&w.lock);

    /* The bands' records in row order, as one thread writes them */
    int64_t written = 0, written_fragments = 0;
    for (int i = 0; i < n_bands; i++) {
        struct band *b = &w.bands[i];
        if (b->status != HT_OK) return b->status;
        memmove(out->entries + written, out->entries + b->offset,
                (size_t)b->n_entries * sizeof(ht_entry));
        written += b->n_entries;
        if (b->n_fragments) {
            memmove(out->fragments + written_fragments, out->fragments + b->fragment_offset,
                    (size_t)b->n_fragments * sizeof(ht_fragment));
            written_fragments += b->n_fragments;
        }
        ht__add_stats(stats, &b->stats);
    }
    out->n_entries = written;
    out->n_fragments = written_fragments;
    return HT_OK;
}
