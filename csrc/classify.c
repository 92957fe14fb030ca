/* classify.c - how a projected polygon relates to a square, and winding numbers. */
#include <math.h>

#include "halftone.h"
#include "internal.h"

int ht__winding(const double *xy, int64_t begin, int64_t end, double px, double py)
{
    int winding = 0;
    double ax = xy[2 * (end - 1)], ay = xy[2 * (end - 1) + 1];
    for (int64_t i = begin; i < end; i++) {
        const double bx = xy[2 * i], by = xy[2 * i + 1];
        if (ay <= py) {
            if (by > py && (bx - ax) * (py - ay) - (by - ay) * (px - ax) > 0) winding++;
        } else {
            if (by <= py && (bx - ax) * (py - ay) - (by - ay) * (px - ax) < 0) winding--;
        }
        ax = bx;
        ay = by;
    }
    return winding;
}

void ht__bbox(const double *xy, int64_t begin, int64_t end, double *bbox)
{
    double x_min = xy[2 * begin], x_max = x_min;
    double y_min = xy[2 * begin + 1], y_max = y_min;
    for (int64_t i = begin + 1; i < end; i++) {
        const double x = xy[2 * i], y = xy[2 * i + 1];
        x_min = ht__fmin(x_min, x);
        x_max = ht__fmax(x_max, x);
        y_min = ht__fmin(y_min, y);
        y_max = ht__fmax(y_max, y);
    }
    bbox[0] = x_min;
    bbox[1] = y_min;
    bbox[2] = x_max;
    bbox[3] = y_max;
}

static int polygon_in_range(const ht_polygons *p, int64_t k)
{
    if (!p || !p->xy || !p->offsets || k < 0 || k >= p->n_polygons) return 0;
    const int64_t b = p->offsets[k], e = p->offsets[k + 1];
    return b >= 0 && e <= p->n_vertices && e >= 3 && b <= e - 3;  /* e - b could overflow */
}

int ht_classify(const ht_polygons *polygons, int64_t k, double x0, double y0, double size)
{
    if (!polygon_in_range(polygons, k) || !(size > 0)) return -1;
    const int64_t b = polygons->offsets[k], e = polygons->offsets[k + 1];
    double bbox[4];
    ht__bbox(polygons->xy, b, e, bbox);
    return ht__relation(polygons->xy, b, e, bbox, x0 + 0.5 * size, y0 + 0.5 * size, 0.5 * size);
}

int ht_winding(const ht_polygons *polygons, int64_t k, double x, double y)
{
    if (!polygon_in_range(polygons, k)) return 0;
    return ht__winding(polygons->xy, polygons->offsets[k], polygons->offsets[k + 1], x, y);
}
