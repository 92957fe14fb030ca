/* classify.c - how a projected polygon relates to a square, and winding numbers. */
#include <math.h>

#include "halftone.h"
#include "internal.h"

/* Squares are tested as if grown by this margin (pixels) on every side, so
 * that rounding in the edge tests never calls a polygon that touches the
 * square surrounding or disjoint; calling one that only grazes the margin
 * intersecting costs a subdivision, never a wrong pixel. */
#define HT_SQUARE_MARGIN 1e-6

int ht__relation(const double *xy, int64_t begin, int64_t end,
                 const double *bbox, double cx, double cy, double half)
{
    const double h = half + HT_SQUARE_MARGIN;  /* half side, grown */
    const double lo_x = cx - h, hi_x = cx + h, lo_y = cy - h, hi_y = cy + h;

    /* Bounding boxes first: most disjoint polygons leave here. */
    if (bbox[2] < lo_x || bbox[0] > hi_x || bbox[3] < lo_y || bbox[1] > hi_y)
        return HT_DISJOINT;
    /* A polygon wholly inside the square has its edges in it. */
    if (bbox[0] >= lo_x && bbox[2] <= hi_x && bbox[1] >= lo_y && bbox[3] <= hi_y)
        return HT_INTERSECTING;

    /* Edges against the square, and the winding number of its centre with
     * a horizontal ray, in one pass over the edges. */
    int winding = 0;
    double ax = xy[2 * (end - 1)], ay = xy[2 * (end - 1) + 1];
    for (int64_t i = begin; i < end; i++) {
        const double bx = xy[2 * i], by = xy[2 * i + 1];
        const double ex = bx - ax, ey = by - ay;
        const double side = ex * (cy - ay) - ey * (cx - ax);  /* > 0: centre left of a->b */
        /* The segment meets the square iff their boxes overlap and the
         * square's corners are not all strictly on one side of the line. */
        if (fabs(side) <= h * (fabs(ex) + fabs(ey))
            && fmin(ax, bx) <= hi_x && fmax(ax, bx) >= lo_x
            && fmin(ay, by) <= hi_y && fmax(ay, by) >= lo_y)
            return HT_INTERSECTING;
        if (ay <= cy) {
            if (by > cy && side > 0) winding++;
        } else {
            if (by <= cy && side < 0) winding--;
        }
        ax = bx;
        ay = by;
    }
    /* No edge comes near the square: it is wholly inside or wholly outside. */
    return winding != 0 ? HT_SURROUNDING : HT_DISJOINT;
}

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
        x_min = fmin(x_min, x);
        x_max = fmax(x_max, x);
        y_min = fmin(y_min, y);
        y_max = fmax(y_max, y);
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
    return b >= 0 && e <= p->n_vertices && e - b >= 3;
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
