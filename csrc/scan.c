/* scan.c - the display file scanner: records in raster order into pixels. */
#include <math.h>
#include <string.h>

#include "halftone.h"

/* As the paper's scanner does, the display file is first sorted so that its
 * records are met in the order the raster sweeps the screen (top to bottom,
 * left to right), then swept: a record enters the list of current records at
 * its first row, gives its polygon to its run of every row it spans, and
 * leaves after its last row.  Because the records tile the image, the current
 * records of a row, in x order, are exactly that row's runs.
 *
 * A segment (the edge method's square split by a line) is kept in the list
 * with its line's x on the current row, updated by dx/dy as each row is
 * entered ("the intermediate values are attained by updating x0 with
 * dx/dy"); pixels whose centre is left of it get the left polygon. */

size_t ht_scan_scratch_size(int64_t n_records, int32_t width, int32_t height)
{
    if (n_records < 0 || n_records > INT32_MAX || width < 1 || height < 1) return 0;
    const size_t buckets = (size_t)(width > height ? width : height) + 1;
    return 2 * (size_t)width * sizeof(double)
         + (2 * (size_t)n_records + buckets + 4 * (size_t)width) * sizeof(int32_t);
}

/* A record's rectangle, whichever kind it is. */
typedef struct rect {
    int32_t x, y, w, h;
} rect;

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

int ht_scan(const ht_display_file *d, int32_t width, int32_t height,
            void *scratch, size_t scratch_size, int32_t *ids)
{
    if (!d || !ids || width < 1 || height < 1 || d->n_entries < 0 || d->n_segments < 0
        || (d->n_entries > 0 && !d->entries) || (d->n_segments > 0 && !d->segments)
        || d->n_entries + d->n_segments > INT32_MAX)
        return HT_ERR_ARGUMENT;
    const int64_t n64 = d->n_entries + d->n_segments;
    const size_t needed = ht_scan_scratch_size(n64, width, height);
    if (!scratch || scratch_size < needed) return HT_ERR_SCRATCH;
    const int32_t n = (int32_t)n64;

    /* Check each record lies in the image and that together they cover it */
    int64_t area = 0;
    for (int32_t i = 0; i < n; i++) {
        const rect r = record_rect(d, i);
        if (r.x < 0 || r.y < 0 || r.w < 1 || r.h < 1 || r.x > width - r.w || r.y > height - r.h)
            return HT_ERR_TILING;
        if (i >= d->n_entries && !(isfinite(d->segments[i - d->n_entries].x_first)
                                   && isfinite(d->segments[i - d->n_entries].dx_dy)))
            return HT_ERR_TILING;
        area += (int64_t)r.w * r.h;
    }
    if (area != (int64_t)width * height) return HT_ERR_TILING;

    double *line_x = (double *)scratch;       /* [w] a current segment's x     */
    double *line_x_next = line_x + width;     /* [w]                           */
    int32_t *by_x = (int32_t *)(line_x_next + width);  /* [n] sorted by x      */
    int32_t *order = by_x + n;                /* [n] ... then stably by y       */
    int32_t *count = order + n;               /* [max(w, h) + 1] bucket starts  */
    int32_t *current = count + (width > height ? width : height) + 1;  /* [w] */
    int32_t *next = current + width;          /* [w] */

    /* Sort into raster order: counting sort by x, then stably by y */
    memset(count, 0, ((size_t)width + 1) * sizeof *count);
    for (int32_t i = 0; i < n; i++) count[record_rect(d, i).x + 1]++;
    for (int32_t x = 0; x < width; x++) count[x + 1] += count[x];
    for (int32_t i = 0; i < n; i++) by_x[count[record_rect(d, i).x]++] = i;
    memset(count, 0, ((size_t)height + 1) * sizeof *count);
    for (int32_t i = 0; i < n; i++) count[record_rect(d, i).y + 1]++;
    for (int32_t y = 0; y < height; y++) count[y + 1] += count[y];
    for (int32_t i = 0; i < n; i++) {
        const int32_t r = by_x[i];
        order[count[record_rect(d, r).y]++] = r;
    }
    /* count[y] is now the end of row y's records in order[] */

    int32_t n_current = 0, first = 0;
    for (int32_t y = 0; y < height; y++) {
        /* Merge the records that start on this row into the current ones,
         * dropping those that ended on the row above; both are in x order. */
        const int32_t last = count[y];
        int32_t n_next = 0, a = 0, b = first;
        while (a < n_current || b < last) {
            int take_a = 0;
            if (a < n_current) {
                const rect ra = record_rect(d, current[a]);
                if (ra.y + ra.h <= y) {
                    a++;
                    continue;
                }
                take_a = b >= last || ra.x < record_rect(d, order[b]).x;
            }
            if (n_next >= width) return HT_ERR_TILING;
            if (take_a) {
                const int32_t i = current[a];
                if (i >= d->n_entries)  /* the paper's update: x += dx/dy */
                    line_x_next[n_next] = line_x[a] + d->segments[i - d->n_entries].dx_dy;
                next[n_next++] = current[a++];
            } else {
                const int32_t i = order[b++];
                if (i >= d->n_entries) line_x_next[n_next] = d->segments[i - d->n_entries].x_first;
                next[n_next++] = i;
            }
        }
        first = last;
        int32_t *swap = current;
        current = next;
        next = swap;
        double *swap_x = line_x;
        line_x = line_x_next;
        line_x_next = swap_x;
        n_current = n_next;

        /* Write the row's runs, left to right */
        int32_t *row = ids + (size_t)y * width;
        int32_t x = 0;
        for (int32_t i = 0; i < n_current; i++) {
            const int32_t r = current[i];
            const rect rr = record_rect(d, r);
            if (rr.x != x) return HT_ERR_TILING;  /* a gap or an overlap */
            if (r < d->n_entries) {
                const int32_t p = d->entries[r].polygon;
                for (int32_t j = 0; j < rr.w; j++) row[x + j] = p;
            } else {
                const ht_segment *g = &d->segments[r - d->n_entries];
                /* pixels with centre j + 0.5 < line x go left */
                double split = ceil(line_x[i] - 0.5);
                if (split < rr.x) split = rr.x;
                if (split > rr.x + rr.w) split = rr.x + rr.w;
                const int32_t s = (int32_t)split;
                for (int32_t j = rr.x; j < s; j++) row[j] = g->left;
                for (int32_t j = s; j < rr.x + rr.w; j++) row[j] = g->right;
            }
            x += rr.w;
        }
        if (x != width) return HT_ERR_TILING;
    }
    return HT_OK;
}
