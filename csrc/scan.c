/* scan.c - the display file scanner: records in raster order into pixels. */
#include <string.h>

#include "halftone.h"

/* As the paper's scanner does, the display file is first sorted so that its
 * records are met in the order the raster sweeps the screen (top to bottom,
 * left to right), then swept: a record enters the list of current records at
 * its first row, gives its polygon to its run of every row it spans, and
 * leaves after its last row.  Because the records tile the image, the current
 * records of a row, in x order, are exactly that row's runs. */

size_t ht_scan_scratch_size(int64_t n_entries, int32_t width, int32_t height)
{
    if (n_entries < 0 || n_entries > INT32_MAX || width < 1 || height < 1) return 0;
    const size_t buckets = (size_t)(width > height ? width : height) + 1;
    return (2 * (size_t)n_entries + buckets + 2 * (size_t)width) * sizeof(int32_t);
}

int ht_scan(const ht_entry *entries, int64_t n_entries, int32_t width, int32_t height,
            void *scratch, size_t scratch_size, int32_t *ids)
{
    if (!ids || width < 1 || height < 1 || n_entries < 0 || n_entries > INT32_MAX
        || (n_entries > 0 && !entries))
        return HT_ERR_ARGUMENT;
    const size_t needed = ht_scan_scratch_size(n_entries, width, height);
    if (!scratch || scratch_size < needed) return HT_ERR_SCRATCH;
    const int32_t n = (int32_t)n_entries;

    /* Check each record lies in the image and that together they cover it */
    int64_t area = 0;
    for (int32_t i = 0; i < n; i++) {
        const ht_entry *e = &entries[i];
        if (e->x < 0 || e->y < 0 || e->w < 1 || e->h < 1
            || e->x > width - e->w || e->y > height - e->h)
            return HT_ERR_TILING;
        area += (int64_t)e->w * e->h;
    }
    if (area != (int64_t)width * height) return HT_ERR_TILING;

    int32_t *by_x = (int32_t *)scratch;      /* [n] records sorted by x       */
    int32_t *order = by_x + n;               /* [n] ... then stably by y       */
    int32_t *count = order + n;              /* [max(w, h) + 1] bucket starts  */
    int32_t *current = count + (width > height ? width : height) + 1;  /* [w] */
    int32_t *next = current + width;         /* [w] */

    /* Sort into raster order: counting sort by x, then stably by y */
    memset(count, 0, ((size_t)width + 1) * sizeof *count);
    for (int32_t i = 0; i < n; i++) count[entries[i].x + 1]++;
    for (int32_t x = 0; x < width; x++) count[x + 1] += count[x];
    for (int32_t i = 0; i < n; i++) by_x[count[entries[i].x]++] = i;
    memset(count, 0, ((size_t)height + 1) * sizeof *count);
    for (int32_t i = 0; i < n; i++) count[entries[i].y + 1]++;
    for (int32_t y = 0; y < height; y++) count[y + 1] += count[y];
    for (int32_t i = 0; i < n; i++) {
        const int32_t r = by_x[i];
        order[count[entries[r].y]++] = r;
    }
    /* count[y] is now the end of row y's records in order[] */

    /* Sweep the rows */
    int32_t n_current = 0, first = 0;
    for (int32_t y = 0; y < height; y++) {
        /* Merge the records that start on this row into the current ones,
         * dropping those that ended on the row above; both lists are in x order. */
        const int32_t last = count[y];
        int32_t n_next = 0, a = 0, b = first;
        while (a < n_current || b < last) {
            if (a < n_current) {
                const ht_entry *ea = &entries[current[a]];
                if (ea->y + ea->h <= y) {
                    a++;
                    continue;
                }
                if (b >= last || ea->x < entries[order[b]].x) {
                    if (n_next >= width) return HT_ERR_TILING;
                    next[n_next++] = current[a++];
                    continue;
                }
            }
            if (n_next >= width) return HT_ERR_TILING;
            next[n_next++] = order[b++];
        }
        first = last;
        int32_t *swap = current;
        current = next;
        next = swap;
        n_current = n_next;

        /* Write the row's runs, left to right */
        int32_t *row = ids + (size_t)y * width;
        int32_t x = 0;
        for (int32_t i = 0; i < n_current; i++) {
            const ht_entry *e = &entries[current[i]];
            if (e->x != x) return HT_ERR_TILING;  /* a gap or an overlap */
            for (int32_t j = 0; j < e->w; j++) row[x + j] = e->polygon;
            x += e->w;
        }
        if (x != width) return HT_ERR_TILING;
    }
    return HT_OK;
}
