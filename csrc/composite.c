/* composite.c - anti-aliased pixels: the weighted sums of their fragments. */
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

int ht_composite(const ht_composite_input *in, double *image)
{
    if (!in || !image || in->width < 1 || in->height < 1 || in->channels < 1 || in->channels > 4
        || in->n_fragments < 0 || (in->n_fragments > 0 && !in->fragments)
        || (!in->values == !in->table) || (in->table && in->table_rows < 1))
        return HT_ERR_ARGUMENT;
    const int64_t n = in->n_fragments, c = in->channels;
    for (int64_t i = 0; i < n; i++) {  /* all checked before a pixel is written */
        const ht_fragment *f = &in->fragments[i];
        if (f->x < 0 || f->x >= in->width || f->y < 0 || f->y >= in->height || !value_of(in, i))
            return HT_ERR_ARGUMENT;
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
    /* Into [0, 1] (a NaN stays one, as numpy's clip leaves it) */
    for (int64_t i = 0; i < n; i++) {
        const ht_fragment *f = &in->fragments[i];
        double *pixel = image + ((int64_t)f->y * in->width + f->x) * c;
        for (int64_t k = 0; k < c; k++) pixel[k] = pixel[k] < 0 ? 0 : (pixel[k] > 1 ? 1 : pixel[k]);
    }
    return HT_OK;
}
