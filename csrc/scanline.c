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
 * Edges are sorted by their top y.  An edge enters the current edge list at
 * the first row whose centre line it crosses and leaves after the last
 * (half-open in y, as the winding rule counts crossings), carrying its
 * polygon, its x at its top and dx/dy; its x on a row is evaluated from these
 * directly rather than summed row by row, so that no error accumulates.  On
 * each row a polygon is then a sorted list of crossings, and the row is
 * subdivided as the squares are, with the same three-part list, the same
 * three relations (a crossing in the segment: intersecting; else the winding
 * number of the segment's centre) and the same front-surrounder test at the
 * segment's two ends, down to single pixels. */

typedef struct edge {
    double x_top, dx_dy, y_top, y_bottom;
    int32_t k;
    int32_t dir;   /* winding contribution: +1 downwards (y grows), -1 upwards */
} edge;

typedef struct crossing {
    double x;
    int32_t k;
    int32_t dir;
} crossing;

/* A polygon on the current row: its crossings, sorted by x, and their
 * winding suffix sums, suffix[i] = sum of dir over crossings i.. */
typedef struct row_polygon {
    int32_t k;
    int32_t first, count;
    double x_min, x_max;
} row_polygon;

typedef struct line_item {
    double x_min, x_max;
    int32_t p;  /* index into the row's polygons */
} line_item;

typedef struct scanline {
    const ht_polygons *polygons;
    int32_t width;
    int shelve_hidden, three_part_list;
    edge *edges;
    int32_t *active, *active_next;
    crossing *cross;
    int32_t *suffix;
    row_polygon *rows;
    line_item *list;
    int32_t *surround;
    int64_t surround_capacity;
    int32_t n_rows;
    double yc;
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
    ht_stats stats;
    int status;
};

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

/* Per band of rows: crossings, current edges (two lists), suffix sums,
 * the row's polygons and list, the surrounder stack. */
static size_t band_scratch(int64_t n, int64_t nv, int levels)
{
    const size_t bytes = (size_t)nv * (sizeof(crossing) + 3 * sizeof(int32_t))
                       + (size_t)n * (sizeof(row_polygon) + sizeof(line_item))
                       + ((size_t)n * (size_t)(levels + 1) + 1) * sizeof(int32_t);
    return (bytes + 15) & ~(size_t)15;
}

static int32_t band_threads(const ht_options *o)
{
    const int32_t t = o->threads < 1 ? 1 : (o->threads > 64 ? 64 : o->threads);
    return t < o->height ? t : (o->height > 0 ? o->height : 1);
}

size_t ht__scanline_scratch_size(int64_t n_polygons, int64_t n_vertices, const ht_options *options)
{
    int32_t root;
    const int levels = levels_for(options->width, &root);
    const int32_t threads = band_threads(options);
    const size_t edges = ((size_t)n_vertices * sizeof(edge) + 15) & ~(size_t)15;
    const size_t jobs = threads > 1 ? (size_t)(4 * threads) * sizeof(struct band) : 0;
    return edges + jobs + (size_t)threads * band_scratch(n_polygons, n_vertices, levels);
}

static int by_top(const void *a, const void *b)
{
    const edge *p = a, *q = b;
    if (p->y_top != q->y_top) return p->y_top < q->y_top ? -1 : 1;
    return p->k - q->k;
}

static int by_polygon_x(const void *a, const void *b)
{
    const crossing *p = a, *q = b;
    if (p->k != q->k) return p->k - q->k;
    if (p->x != q->x) return p->x < q->x ? -1 : 1;
    return p->dir - q->dir;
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

static inline double key_at(const scanline *s, int32_t k, double x)
{
    const double *p = s->polygons->planes + 3 * (size_t)k;
    return p[0] * x + p[1] * s->yc + p[2];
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
    const double u = x0 + 0.5, v = x0 + size - 0.5, c = x0 + 0.5 * size;

    /* Classify the parent's intersecting polygons against the segment */
    int64_t p_end = p_hi, top = s_hi;
    stats->classification_tests += p_hi - p_lo;
    for (int64_t i = p_lo; i < p_end;) {
        const line_item it = list[i];
        int r;
        if (it.x_max < u - HT_SQUARE_MARGIN || it.x_min > v + HT_SQUARE_MARGIN) {
            /* beyond the polygon's crossings on the row: a row's crossings
             * sum to zero, so the winding number there is zero */
            r = HT_DISJOINT;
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

    if (size == 1) {
        int32_t best = -1;
        double best_key = INFINITY;
        for (int64_t i = s_lo; i < top; i++) {
            const int32_t k = s->rows[surround[i]].k;
            const double key = key_at(s, k, c);
            if (best < 0 || key < best_key || (key == best_key && k < best)) {
                best = k;
                best_key = key;
            }
        }
        for (int64_t i = p_lo; i < p_end; i++) {
            const row_polygon *rp = &s->rows[list[i].p];
            const double key = key_at(s, rp->k, c);
            if (best >= 0 && (key > best_key || (key == best_key && rp->k > best))) continue;
            if (winding_at(s, rp, c) != 0) {
                best = rp->k;
                best_key = key;
            }
        }
        emit_run(s, x0, 1, best);
        return;
    }

    if (top > s_lo) {
        /* the front surrounder: nearest at the centre; in front at both ends? */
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
        const double fu = key_at(s, fk, u), fv = key_at(s, fk, v);
#define HIDDEN(q) ((key_at(s, q, u) - fu > 0 || (key_at(s, q, u) == fu && fk < (q))) \
                && (key_at(s, q, v) - fv > 0 || (key_at(s, q, v) == fv && fk < (q))))
        int64_t p_seen = p_end;
        for (int64_t i = p_lo; i < p_seen;) {
            const line_item it = list[i];
            stats->depth_tests++;
            if (HIDDEN(s->rows[it.p].k)) {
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
            if (!HIDDEN(s->rows[surround[i]].k)) visible++;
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
                    if (surround[i] == front || !HIDDEN(s->rows[surround[i]].k))
                        surround[n++] = surround[i];
                s_lo = base;
                top = n;
            }
        }
#undef HIDDEN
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

/* The rows [row_first, row_end) with their own scratch; records to `out`. */
static void run_band(const ht_polygons *polygons, const ht_options *options,
                     const edge *edges, int64_t n_edges, char *scratch,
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
    s.edges = (edge *)edges;
    s.cross = (crossing *)scratch;
    s.rows = (row_polygon *)(s.cross + nv);
    s.list = (line_item *)(s.rows + n);
    s.active = (int32_t *)(s.list + n);
    s.active_next = s.active + nv;
    s.suffix = s.active_next + nv;
    s.surround = s.suffix + nv;
    s.surround_capacity = (int64_t)n * (levels + 1) + 1;
    s.out = out;
    s.stats = stats;
    s.status = HT_OK;

    /* The edges already entered by the band's first row */
    int64_t next_edge = 0, n_active = 0;
    const double y_start = row_first + 0.5;
    while (next_edge < n_edges && edges[next_edge].y_top <= y_start) {
        if (edges[next_edge].y_bottom > y_start) s.active[n_active++] = (int32_t)next_edge;
        next_edge++;
    }
    for (int32_t row = row_first; row < row_end && s.status == HT_OK; row++) {
        const double yc = row + 0.5;
        s.yc = yc;
        /* Enter the edges whose top the row has reached; drop the finished. */
        int64_t kept = 0;
        for (int64_t i = 0; i < n_active; i++)
            if (edges[s.active[i]].y_bottom > yc) s.active_next[kept++] = s.active[i];
        while (next_edge < n_edges && edges[next_edge].y_top <= yc) {
            if (edges[next_edge].y_bottom > yc) s.active_next[kept++] = (int32_t)next_edge;
            next_edge++;
        }
        int32_t *swap = s.active;
        s.active = s.active_next;
        s.active_next = swap;
        n_active = kept;

        /* Crossings of the row's centre line, grouped by polygon, sorted by x */
        for (int64_t i = 0; i < n_active; i++) {
            const edge *g = &edges[s.active[i]];
            s.cross[i].x = g->x_top + (yc - g->y_top) * g->dx_dy;
            s.cross[i].k = g->k;
            s.cross[i].dir = g->dir;
        }
        qsort(s.cross, (size_t)n_active, sizeof(crossing), by_polygon_x);
        int32_t n_rows = 0;
        for (int64_t i = 0; i < n_active;) {
            int64_t j = i;
            while (j < n_active && s.cross[j].k == s.cross[i].k) j++;
            int32_t sum = 0;
            for (int64_t m = j - 1; m >= i; m--) {
                sum += s.cross[m].dir;
                s.suffix[m] = sum;
            }
            row_polygon *rp = &s.rows[n_rows];
            rp->k = s.cross[i].k;
            rp->first = (int32_t)i;
            rp->count = (int32_t)(j - i);
            rp->x_min = s.cross[i].x;
            rp->x_max = s.cross[j - 1].x;
            s.list[n_rows].x_min = rp->x_min;
            s.list[n_rows].x_max = rp->x_max;
            s.list[n_rows].p = n_rows;
            n_rows++;
            i = j;
        }
        s.n_rows = n_rows;
        s.run_len = 0;
        s.run_row = row;
        visit_1d(&s, 0, 0, root, 0, 0, 0, n_rows);
        flush_run(&s);
    }
    *status = s.status;
}

typedef struct band_work {
    const ht_polygons *polygons;
    const ht_options *options;
    const edge *edges;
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
        memset(&b->stats, 0, sizeof b->stats);
        run_band(w->polygons, w->options, w->edges, w->n_edges, me->scratch,
                 b->row_first, b->row_end, &region, &b->stats, &b->status);
        b->n_entries = region.n_entries;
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

    /* The edges, sorted by top y; horizontal ones never cross a row's centre. */
    edge *edges = (edge *)scratch;
    int64_t n_edges = 0;
    const double *xy = polygons->xy;
    for (int64_t k = 0; k < n; k++) {
        const int64_t b = polygons->offsets[k], e = polygons->offsets[k + 1];
        for (int64_t i = b; i < e; i++) {
            const int64_t j = i + 1 < e ? i + 1 : b;
            const double ax = xy[2 * i], ay = xy[2 * i + 1], bx = xy[2 * j], by = xy[2 * j + 1];
            if (ay == by) continue;
            edge *g = &edges[n_edges++];
            const int down = by > ay;
            g->y_top = down ? ay : by;
            g->y_bottom = down ? by : ay;
            g->x_top = down ? ax : bx;
            g->dx_dy = (bx - ax) / (by - ay);
            g->k = (int32_t)k;
            g->dir = down ? 1 : -1;
        }
    }
    qsort(edges, (size_t)n_edges, sizeof(edge), by_top);
    char *rest = (char *)scratch + (((size_t)nv * sizeof(edge) + 15) & ~(size_t)15);
    const size_t per = band_scratch(n, nv, levels);

    if (threads == 1) {
        int status;
        run_band(polygons, options, edges, n_edges, rest, 0, options->height, out, stats, &status);
        return status;
    }

    /* Bands of rows on threads, each row's records as the single thread's */
    band_work w;
    memset(&w, 0, sizeof w);
    w.polygons = polygons;
    w.options = options;
    w.edges = edges;
    w.n_edges = n_edges;
    w.bands = (struct band *)rest;
    w.scratch = rest + (size_t)(4 * threads) * sizeof(struct band);
    w.per_thread = per;
    w.out = out;
    const int32_t height = options->height;
    int n_bands = 4 * threads < height ? 4 * threads : height;
    int64_t offset = 0;
    for (int i = 0; i < n_bands; i++) {
        struct band *b = &w.bands[i];
        b->row_first = (int32_t)((int64_t)height * i / n_bands);
        b->row_end = (int32_t)((int64_t)height * (i + 1) / n_bands);
        b->offset = offset;
        b->capacity = (int64_t)(b->row_end - b->row_first) * options->width;
        offset += b->capacity;
    }
    if (offset > out->entries_capacity) return HT_ERR_CAPACITY;
    w.n_bands = n_bands;
    if (pthread_mutex_init(&w.lock, NULL) != 0) return HT_ERR_ARGUMENT;
    pthread_t ids[64];
    band_worker workers[64];
    int started = 0;
    for (int i = 0; i < threads; i++) {
        workers[i].w = &w;
        workers[i].scratch = w.scratch + (size_t)i * per;
        if (i > 0 && pthread_create(&ids[i], NULL, band_thread, &workers[i]) == 0) started++;
        else if (i > 0) break;
    }
    band_thread(&workers[0]);
    for (int i = 1; i <= started; i++) pthread_join(ids[i], NULL);
    pthread_mutex_destroy(&w.lock);

    int64_t written = 0;
    for (int i = 0; i < n_bands; i++) {
        struct band *b = &w.bands[i];
        if (b->status != HT_OK) return b->status;
        memmove(out->entries + written, out->entries + b->offset,
                (size_t)b->n_entries * sizeof(ht_entry));
        written += b->n_entries;
        for (int l = 0; l < 32; l++) {
            stats->squares_per_level[l] += b->stats.squares_per_level[l];
            stats->polygons_per_level[l] += b->stats.polygons_per_level[l];
        }
        stats->classification_tests += b->stats.classification_tests;
        stats->edge_tests += b->stats.edge_tests;
        stats->depth_tests += b->stats.depth_tests;
        stats->polygons_shelved += b->stats.polygons_shelved;
        stats->saved_by_three_part_list += b->stats.saved_by_three_part_list;
    }
    out->n_entries = written;
    return HT_OK;
}
