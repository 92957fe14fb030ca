/* composite.c - anti-aliased pixels: the weighted sums of their fragments. */
#include <stdint.h>
#include <stdlib.h>

#include "halftone.h"

static inline double clamped(double v)
{
    return v < 0 ? 0 : (v > 1 ? 1 : v);  /* (a NaN stays one, as numpy's clip leaves it) */
}

/* The value fragment i is weighted by: its own row of `values`, or its
 * polygon's row of `table` (the last row for the background, -1), which
 * ht_composite has checked it has. */
static inline const double *value_of(const ht_composite_input *in, int64_t i)
{
    if (in->values) return in->values + (size_t)i * (size_t)in->channels;
    const int32_t polygon = in->fragments[i].polygon;
    const int64_t row = polygon < 0 ? in->table_rows - 1 : polygon;
    return in->table + (size_t)row * (size_t)in->channels;
}

/* One pixel's run of fragments [i, end) summed in registers, C channels
 * (a constant where inlined, so the loop over them unrolls). */
static inline void sum_run(const ht_composite_input *in, int64_t i, int64_t end, int64_t c,
                           double *pixel)
{
    double sum[4] = {0, 0, 0, 0};
    for (; i < end; i++) {
        const double w = in->fragments[i].weight, *v = value_of(in, i);
        for (int64_t k = 0; k < c; k++) sum[k] += w * v[k];
    }
    for (int64_t k = 0; k < c; k++) pixel[k] = clamped(sum[k]);
}

/* Each pixel summed in registers and written once, where its fragments
 * are one run of the list (as the kernel writes them): the same operations
 * in the same order as the passes of ht_composite, so the same bits, in one
 * pass over the fragments instead of three. */
static void sum_runs(const ht_composite_input *in, double *image)
{
    const int64_t n = in->n_fragments, c = in->channels;
    for (int64_t i = 0, end; i < n; i = end) {
        const int32_t x = in->fragments[i].x, y = in->fragments[i].y;
        for (end = i + 1; end < n && in->fragments[end].x == x && in->fragments[end].y == y; end++) {}
        double *pixel = image + ((int64_t)y * in->width + x) * c;
        switch (c) {  /* (gray and colour, the modes' two) */
        case 1: sum_run(in, i, end, 1, pixel); break;
        case 3: sum_run(in, i, end, 3, pixel); break;
        default: sum_run(in, i, end, c, pixel); break;
        }
    }
}

/* Is each pixel's fragments one run of the list?  Runs whose pixels rise
 * in raster order are (the scan-line method and single squares write them
 * so); else a map of the pixels whose run has begun tells. */
static int one_run_each(const ht_composite_input *in, int runs_rise)
{
    if (runs_rise) return 1;
    uint8_t *begun = calloc(((size_t)in->width * (size_t)in->height + 7) / 8, 1);
    if (!begun) return 0;
    int one = 1;
    for (int64_t i = 0; i < in->n_fragments && one; i++) {
        const ht_fragment *f = &in->fragments[i];
        if (i > 0 && f->x == f[-1].x && f->y == f[-1].y) continue;
        const size_t at = (size_t)f->y * (size_t)in->width + (size_t)f->x;
        one = !(begun[at / 8] >> (at % 8) & 1);
        begun[at / 8] |= (uint8_t)(1u << (at % 8));
    }
    free(begun);
    return one;
}

int ht_composite(const ht_composite_input *in, double *image)
{
    if (!in || !image || in->width < 1 || in->height < 1 || in->channels < 1 || in->channels > 4
        || in->n_fragments < 0 || (in->n_fragments > 0 && !in->fragments)
        || (!in->values == !in->table) || (in->table && in->table_rows < 1))
        return HT_ERR_ARGUMENT;
    const int64_t n = in->n_fragments, c = in->channels;
    /* All checked before a pixel is written */
    const uint32_t width = (uint32_t)in->width, height = (uint32_t)in->height;
    const uint64_t polygons = in->table ? (uint64_t)(in->table_rows - 1) : 0;
    int64_t last_pixel = -1;
    int runs_rise = 1;
    for (int64_t i = 0; i < n; i++) {
        const ht_fragment *f = &in->fragments[i];
        /* (-1 .. table_rows - 2 for a table: polygon + 1 below table_rows) */
        if ((uint32_t)f->x >= width || (uint32_t)f->y >= height
            || (in->table && (uint64_t)((int64_t)f->polygon + 1) > polygons))
            return HT_ERR_ARGUMENT;
        const int64_t pixel = (int64_t)f->y * in->width + f->x;
        if (pixel != last_pixel) {
            runs_rise &= pixel > last_pixel;
            last_pixel = pixel;
        }
    }
    if (one_run_each(in, runs_rise)) {
        sum_runs(in, image);
        return HT_OK;
    }
    /* Each fragment's pixel cleared: the sum is over its fragments alone,
     * wherever they are in the list. */
    for (int64_t i = 0; i < n; i++) {
        const ht_fragment *f = &in->fragments[i];
        double *pixel = image + ((int64_t)f->y * in->width + f->x) * c;
        for (int64_t k = 0; k < c; k++) pixel[k] = 0;
    }
    /* In the list's order, so the same bits on every run. */
    for (int64_t i = 0; i < n; i++) {
        const ht_fragment *f = &in->fragments[i];
        const double *v = value_of(in, i);
        double *pixel = image + ((int64_t)f->y * in->width + f->x) * c;
        for (int64_t k = 0; k < c; k++) pixel[k] += f->weight * v[k];
    }
    /* Into [0, 1] */
    for (int64_t i = 0; i < n; i++) {
        const ht_fragment *f = &in->fragments[i];
        double *pixel = image + ((int64_t)f->y * in->width + f->x) * c;
        for (int64_t k = 0; k < c; k++) pixel[k] = clamped(pixel[k]);
    }
    return HT_OK;
}
