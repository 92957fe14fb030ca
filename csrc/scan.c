/* scan.c - the display file scanner: records in raster order into pixels. */
#include <math.h>
#include <string.h>

#include "halftone.h"
#include "internal.h"

/* As the paper's scanner does, the display file is first sorted so that its
 * records are met in the order the raster sweeps the screen (top to bottom,
 * left to right), then swept: a record enters the list of current records at
 * its first row, gives its polygon to its run of every row it spans, and
 * leaves after its last row.  Because the records tile the image, the current
 * records of a row, in x order, are exactly that row's runs.
 *
 * A segment (the edge method's square split by a line) is kept in the list
 * with its line; pixels whose centre is left of the line's x on the row get
 * the left polygon.  The paper attains that x "by updating x0 with dx/dy"
 * row by row; here it is x_first + (row - first row) * dx/dy, the record's
 * own definition, so that no rounding accumulates down a tall square and a
 * band of rows can start anywhere: bands of rows run on threads, each from
 * the records current at its first row, and give the same pixels for any
 * number of them. */

/* A record's rectangle, whichever kind it is. */
typedef struct rect {
    int32_t x, y, w, h;
} rect;

/* A current record, with all the sweep needs of it by value, so that a row
 * reads its current records in order rather than chasing indices into the
 * display file: its run, its rows, and its line (a segment) or its polygon
 * (left == right, a square). */
typedef struct current_record {
    double x_first, dx_dy;
    int32_t x, w, y, y_end;
    int32_t left, right;
    int32_t is_segment, unused;
} current_record;

static int32_t scan_threads(int32_t threads, int32_t height)
{
    const int32_t t = threads < 1 ? 1 : (threads > 64 ? 64 : threads);
    return t < height ? t : height;
}

size_t ht_scan_scratch_size(int64_t n_records, int32_t width, int32_t height, int32_t threads)
{
    if (n_records < 0 || n_records > INT32_MAX || width < 1 || height < 1) return 0;
    const size_t buckets = (size_t)(width > height ? width : height) + 1;
    const size_t per_band = 2 * (size_t)width * sizeof(current_record) + (size_t)width * sizeof(int32_t);
    return (size_t)scan_threads(threads, height) * ((per_band + 15) & ~(size_t)15)
         + (size_t)n_records * sizeof(rect)
         + (2 * (size_t)n_records + buckets) * sizeof(int32_t);
}

static inline rect record_rect(const ht_display_file *d, int32_t i)
{
    rect r;
    if (i < d->n_entries) {
        const ht_entry *e = &d->entries[i];
        r.x = e->x; r.y = e->y; r.w = e->w; r.h = e->h;
    } else {
        const ht_segment *g = &d->segments[i - d->n_entries];
        r.x = g->x; r.y = g->y; r.w = g->w; r.h = g->h;
    }
    return r;
}

static current_record enter(const ht_display_file *d, const rect *rects, int32_t i)
{
    current_record c;
    const rect r = rects[i];
    c.x = r.x;
    c.w = r.w;
    c.y = r.y;
    c.y_end = r.y + r.h;
    c.unused = 0;
    if (i < d->n_entries) {
        c.left = c.right = d->entries[i].polygon;
        c.x_first = c.dx_dy = 0;
        c.is_segment = 0;
    } else {
        const ht_segment *g = &d->segments[i - d->n_entries];
        c.left = g->left;
        c.right = g->right;
        c.x_first = g->x_first;
        c.dx_dy = g->dx_dy;
        c.is_segment = 1;
    }
    return c;
}

/* The rows [row_first, row_end) of the sweep, from the records in raster
 * order (order[], with count[y] the end of row y's), with scratch of its own. */
typedef struct band {
    const ht_display_file *d;
    const rect *rects;
    const int32_t *order, *count;
    int32_t width, row_first, row_end;
    current_record *current, *next;
    int32_t *slot;
    int32_t *ids;
    int status;
} band;

static void *sweep(void *arg)
{
    band *b = arg;
    const ht_display_file *d = b->d;
    const rect *rects = b->rects;
    const int32_t *order = b->order, *count = b->count;
    const int32_t width = b->width;
    current_record *current = b->current, *next = b->next;
    b->status = HT_ERR_TILING;

    /* The records begun above the band that reach into it, in x order */
    int32_t n_current = 0, first = 0;
    if (b->row_first > 0) {
        const int32_t r0 = b->row_first;
        for (int32_t x = 0; x < width; x++) b->slot[x] = -1;
        first = count[r0 - 1];
        for (int32_t i = 0; i < first; i++) {
            const rect r = rects[order[i]];
            if (r.y + r.h <= r0) continue;
            if (b->slot[r.x] >= 0) return NULL;  /* two records overlap */
            b->slot[r.x] = order[i];
        }
        for (int32_t x = 0; x < width; x++)
            if (b->slot[x] >= 0) current[n_current++] = enter(d, rects, b->slot[x]);
    }

    for (int32_t y = b->row_first; y < b->row_end; y++) {
        /* Merge the records that start on this row into the current ones,
         * dropping those that ended on the row above; both are in x order. */
        const int32_t last = count[y];
        int32_t n_next = 0, a = 0, k = first;
        while (a < n_current || k < last) {
            if (a < n_current && current[a].y_end <= y) {
                a++;
                continue;
            }
            if (n_next >= width) return NULL;
            if (a < n_current && (k >= last || current[a].x < rects[order[k]].x))
                next[n_next++] = current[a++];
            else
                next[n_next++] = enter(d, rects, order[k++]);
        }
        first = last;
        current_record *swap = current;
        current = next;
        next = swap;
        n_current = n_next;

        /* Write the row's runs, left to right */
        int32_t *row = b->ids + (size_t)y * width;
        int32_t x = 0;
        for (int32_t i = 0; i < n_current; i++) {
            const current_record *c = &current[i];
            if (c->x != x) return NULL;  /* a gap or an overlap */
            const int32_t end = c->x + c->w;
            int32_t split = end;
            if (c->is_segment) {
                /* pixels with centre j + 0.5 < the line's x go left */
                double at = ceil(c->x_first + (y - c->y) * c->dx_dy - 0.5);
                if (at < c->x) at = c->x;
                if (at > end) at = end;
                split = (int32_t)at;
            }
            for (int32_t j = c->x; j < split; j++) row[j] = c->left;
            for (int32_t j = split; j < end; j++) row[j] = c->right;
            x = end;
        }
        if (x != width) return NULL;
    }
    b->status = HT_OK;
    return NULL;
}

/* Are the records runs of one row each, already in raster order, each
 * beginning where the last ended (the scan-line method's display file)? */
static int runs_in_raster_order(const ht_display_file *d, int32_t width, int32_t height)
{
    if (d->n_segments != 0) return 0;
    int32_t x = 0, y = 0;  /* where the next run must begin */
    for (int64_t i = 0; i < d->n_entries; i++) {
        const ht_entry *e = &d->entries[i];
        if (e->h != 1 || e->y != y || e->x != x || e->w < 1 || e->w > width - x) return 0;
        x += e->w;
        if (x == width) {
            x = 0;
            y++;
        }
    }
    return x == 0 && y == height;
}

int ht_scan(const ht_display_file *d, int32_t width, int32_t height, int32_t threads,
            void *scratch, size_t scratch_size, int32_t *ids)
{
    if (!d || !ids || width < 1 || height < 1 || d->n_entries < 0 || d->n_segments < 0
        || (d->n_entries > 0 && !d->entries) || (d->n_segments > 0 && !d->segments)
        || d->n_entries + d->n_segments > INT32_MAX)
        return HT_ERR_ARGUMENT;
    const int64_t n64 = d->n_entries + d->n_segments;
    const size_t needed = ht_scan_scratch_size(n64, width, height, threads);
    if (!scratch || scratch_size < needed) return HT_ERR_SCRATCH;
    if (runs_in_raster_order(d, width, height)) {
        /* Sorted, and each row's current records are its own runs: the
         * sweep would write each run where it lies, so write them there. */
        int32_t *at = ids;
        for (int64_t i = 0; i < d->n_entries; i++) {
            /* (by value: ids might alias the records, for all C knows) */
            const int32_t w = d->entries[i].w, polygon = d->entries[i].polygon;
            for (int32_t j = 0; j < w; j++) at[j] = polygon;
            at += w;
        }
        return HT_OK;
    }
    const int32_t n = (int32_t)n64;
    const int32_t n_bands = scan_threads(threads, height);

    char *at = scratch;
    const size_t per_band = (2 * (size_t)width * sizeof(current_record) + (size_t)width * sizeof(int32_t)
                             + 15) & ~(size_t)15;
    char *bands_scratch = at;
    at += (size_t)n_bands * per_band;
    rect *rects = (rect *)at;                    /* [n]                             */
    int32_t *by_x = (int32_t *)(rects + n);      /* [n] sorted by x                 */
    int32_t *order = by_x + n;                   /* [n] ... then stably by y        */
    int32_t *count = order + n;                  /* [max(w, h) + 1] bucket starts   */

    /* Check each record lies in the image and that together they cover it */
    int64_t area = 0;
    for (int32_t i = 0; i < n; i++) {
        const rect r = record_rect(d, i);
        if (r.x < 0 || r.y < 0 || r.w < 1 || r.h < 1 || r.x > width - r.w || r.y > height - r.h)
            return HT_ERR_TILING;
        if (i >= d->n_entries && !(isfinite(d->segments[i - d->n_entries].x_first)
                                   && isfinite(d->segments[i - d->n_entries].dx_dy)))
            return HT_ERR_TILING;
        rects[i] = r;
        area += (int64_t)r.w * r.h;
    }
    if (area != (int64_t)width * height) return HT_ERR_TILING;

    /* Sort into raster order: counting sort by x, then stably by y */
    memset(count, 0, ((size_t)width + 1) * sizeof *count);
    for (int32_t i = 0; i < n; i++) count[rects[i].x + 1]++;
    for (int32_t x = 0; x < width; x++) count[x + 1] += count[x];
    for (int32_t i = 0; i < n; i++) by_x[count[rects[i].x]++] = i;
    memset(count, 0, ((size_t)height + 1) * sizeof *count);
    for (int32_t i = 0; i < n; i++) count[rects[i].y + 1]++;
    for (int32_t y = 0; y < height; y++) count[y + 1] += count[y];
    for (int32_t i = 0; i < n; i++) {
        const int32_t r = by_x[i];
        order[count[rects[r].y]++] = r;
    }
    /* count[y] is now the end of row y's records in order[] */

    band bands[64];
    for (int32_t i = 0; i < n_bands; i++) {
        band *b = &bands[i];
        char *mine = bands_scratch + (size_t)i * per_band;
        b->d = d;
        b->rects = rects;
        b->order = order;
        b->count = count;
        b->width = width;
        b->row_first = (int32_t)((int64_t)height * i / n_bands);
        b->row_end = (int32_t)((int64_t)height * (i + 1) / n_bands);
        b->current = (current_record *)mine;
        b->next = b->current + width;
        b->slot = (int32_t *)(b->next + width);
        b->ids = ids;
        b->status = HT_ERR_TILING;
    }
    ht__run_threads(n_bands, sweep, bands, sizeof bands[0]);
    for (int32_t i = 0; i < n_bands; i++)
        if (bands[i].status != HT_OK) return bands[i].status;
    return HT_OK;
}
