/* composite.c - anti-aliased pixels: the weighted sums of their fragments. */
#include <stdint.h>
#include <stdlib.h>

#include "halftone.h"

/* The value fragment i is weighted by: its own row of `values`, or its
 * polygon's row of `table` (the last row for the background, -1); NULL if
 * the polygon is out of the table. */
static const double *value_of(const ht_composite_input *in, int64_t i)
{
    if (in->values) return in->values + (size_t)i * (size_t)in->channels;
    const int32_t polygon = in->fragments[i].polygon;
    int64_t row;
    if (polygon == -1) row = in->table_rows - 1;
    else if (polygon >= 0 && polygon < in->table_rows - 1) row = polygon;
    else return NULL;
    return in->table + (size_t)row * (size_t)in->channels;
}

static inline double clamped(double v)
{
    return v < 0 ? 0 : (v > 1 ? 1 : v);  /* (a NaN stays one, as numpy's clip leaves it) */
}

/* Each pixel summed in registers and written once, where its fragments
 * are one run of the list (as the kernel writes them): the same operations
 * in the same order as the passes of ht_composite, so the same bits, in one
 * pass over the fragments instead of three. */
static void sum_runs(const ht_composite_input *in, double *image)
{
    const int64_t n = in->n_fragments, c = in->channels;
    for (int64_t i = 0; i < n;) {
        const int32_t x = in->fragments[i].x, y = in->fragments[i].y;
        double sum[4] = {0, 0, 0, 0};
        for (; i < n && in->fragments[i].x == x && in->fragments[i].y == y; i++) {
            const double w = in->fragments[i].weight, *v = value_of(in, i);
            for (int64_t k = 0; k < c; k++) sum[k] += w * v[k];
        }
        double *pixel = image + ((int64_t)y * in->width + x) * c;
        for (int64_t k = 0; k < c; k++) pixel[k] = clamped(sum[k]);
    }
}

int ht_composite(const ht_composite_input *in, double *image)
{
    if (!in || !image || in->width < 1 || in->height < 1 || in->channels < 1 || in->channels > 4
        || in->n_fragments < 0 || (in->n_fragments > 0 && !in->fragments)
        || (!in->values == !in->table) || (in->table && in->table_rows < 1))
        return HT_ERR_ARGUMENT;
    const int64_t n = in->n_fragments, c = in->channels;
    /* All checked before a pixel is written; and is each pixel's one run?
     * (a map of the pixels whose run has begun) */
    uint8_t *begun = calloc(((size_t)in->width * (size_t)in->height + 7) / 8, 1);
    int one_run_each = begun != NULL;
    for (int64_t i = 0; i < n; i++) {
        const ht_fragment *f = &in->fragments[i];
        if (f->x < 0 || f->x >= in->width || f->y < 0 || f->y >= in->height || !value_of(in, i)) {
            free(begun);
            return HT_ERR_ARGUMENT;
        }
        if (one_run_each && (i == 0 || f->x != f[-1].x || f->y != f[-1].y)) {
            const size_t at = (size_t)f->y * (size_t)in->width + (size_t)f->x;
            one_run_each = !(begun[at / 8] >> (at % 8) & 1);
            begun[at / 8] |= (uint8_t)(1u << (at % 8));
        }
    }
    free(begun);
    if (one_run_each) {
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
