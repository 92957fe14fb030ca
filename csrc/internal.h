/* internal.h - declarations shared by the kernel's C files, not exported. */
#ifndef HALFTONE_INTERNAL_H
#define HALFTONE_INTERNAL_H

#include <stdint.h>

/* Relation (ht_relation) of the polygon xy[begin..end) with box bbox
 * (x_min, y_min, x_max, y_max) to the closed square of centre (cx, cy) and
 * half side `half` (0: a point). */
int ht__relation(const double *xy, int64_t begin, int64_t end,
                 const double *bbox, double cx, double cy, double half);

/* Nonzero-rule winding number of the polygon xy[begin..end) around (px, py),
 * with a horizontal ray and half-open crossings, so that a point on an edge
 * shared by two polygons is inside exactly one of them. */
int ht__winding(const double *xy, int64_t begin, int64_t end, double px, double py);

/* Bounding box (x_min, y_min, x_max, y_max) of xy[begin..end). */
void ht__bbox(const double *xy, int64_t begin, int64_t end, double *bbox);

#endif
