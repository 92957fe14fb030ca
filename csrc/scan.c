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

/* A record's rectangle, whichever kind it is. */
typedef struct rect {
    int32_t x, y, w, h;
} rect;

/* A current record, with all the sweep needs of it by value, so that a row
 * reads its current records in order rather than chasing indices into the
 * display file: its run, the row it ends before, and its line (a segment)
 * or its polygon (left == right, a square). */
typedef struct current_record {
    double line_x, dx_dy;
    int32_t x, w, y_end;
    int32_t left, right;
    int32_t is_segment;
} current_record;

size_t ht_scan_scratch_size(int64_t n_records, int32_t width, int32_t height)
{
    if (n_records < 0 || n_records > INT32_MAX || width < 1 || height < 1) return 0;
    const size_t buckets = (size_t)(width > height ? width : height) + 1;
    return 2 * (size_t)width * sizeof(current_record)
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
    c.y_end = r.y + r.h;
    if (i < d->n_entries) {
        c.left = c.right = d->entries[i].polygon;
        c.line_x = c.dx_dy = 0;
        c.is_segment = 0;
    } else {
        const ht_segment *g = &d->segments[i - d->n_entries];
        c.left = g->left;
        c.right = g->right;
        c.line_x = g->x_first;
        c.dx_dy = g->dx_dy;
        c.is_segment = 1;
    }
    return c;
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

    current_record *current = (current_record *)scratch;  /* [w] this row's */
    current_record *next = current + width;                /* [w] the next's */
    rect *rects = (rect *)(next + width);                  /* [n]            */
    int32_t *by_x = (int32_t *)(rects + n);                /* [n] sorted by x */
    int32_t *order = by_x + n;                             /* [n] ... then stably by y */
    int32_t *count = order + n;                            /* [max(w, h) + 1] bucket starts */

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

    int32_t n_current = 0, first = 0;
    for (int32_t y = 0; y < height; y++) {
        /* Merge the records that start on this row into the current ones,
         * dropping those that ended on the row above; both are in x order. */
        const int32_t last = count[y];
        int32_t n_next = 0, a = 0, b = first;
        while (a < n_current || b < last) {
            if (a < n_current && current[a].y_end <= y) {
                a++;
                continue;
            }
            if (n_next >= width) return HT_ERR_TILING;
            if (a < n_current && (b >= last || current[a].x < rects[order[b]].x)) {
                current_record c = current[a++];
                c.line_x += c.dx_dy;  /* the paper's update: x += dx/dy */
                next[n_next++] = c;
            } else {
                next[n_next++] = enter(d, rects, order[b++]);
            }
        }
        first = last;
        current_record *swap = current;
        current = next;
        next = swap;
        n_current = n_next;

        /* Write the row's runs, left to right */
        int32_t *row = ids + (size_t)y * width;
        int32_t x = 0;
        for (int32_t i = 0; i < n_current; i++) {
            const current_record *c = &current[i];
            if (c->x != x) return HT_ERR_TILING;  /* a gap or an overlap */
            const int32_t end = c->x + c->w;
            int32_t split = end;
            if (c->is_segment) {
                /* pixels with centre j + 0.5 < line x go left */
                double at = ceil(c->line_x - 0.5);
                if (at < c->x) at = c->x;
                if (at > end) at = end;
                split = (int32_t)at;
            }
            for (int32_t j = c->x; j < split; j++) row[j] = c->left;
            for (int32_t j = split; j < end; j++) row[j] = c->right;
            x = end;
        }
        if (x != width) return HT_ERR_TILING;
    }
    return HT_OK;
}
