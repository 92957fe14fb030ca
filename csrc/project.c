/* project.c - world polygons to screen polygons with linear depth keys.
 *
 * halftone/camera.py gives the conventions and the reasons; this is the
 * arithmetic, one polygon at a time, so a scene costs one call instead of
 * some hundred numpy calls (most of a small scene's render) and a mesh's
 * vertices are read once.  Every quantity is computed in the order
 * tests/projection_reference.py (the numpy reading the tests compare with
 * bit for bit) writes it: sums run over a polygon's vertices in order from
 * the first, and no product is fused with a sum (-ffp-contract=off), so the
 * same scene gives the same bits everywhere.
 *
 * For each polygon not hidden: its vertices to view space; left out if
 * wholly behind the near plane, cut there if it crosses it
 * (Sutherland-Hodgman); its plane by Newell's method (the longest fan cross
 * product where Newell's nearly cancels); dropped if it has no area or is
 * seen edge-on; projected; left out if wholly off the image; its depth key
 * coefficients; dropped if they overflow.  What is kept is written in
 * scene order. */
#include <math.h>
#include <stdint.h>
#include <string.h>

#include "halftone.h"
#include "internal.h"

/* The constants camera.project_polygons's docstring gives the reasons for. */
static const double DEGENERATE_AREA = 1e-12;
static const double FAN_CHECK_AREA = 1e-2;
static const double EDGE_ON_SINE = 1e-12;
/* Sums of squares in this range were summed without overflow and without
 * squares losing digits to underflow (vectors.py). */
#define SQUARES_LOW 0x1p-960
#define SQUARES_HIGH 0x1p960

/* vectors.vector_lengths: sqrt(x*x + y*y + z*z), scaled by a power of two
 * out of range, which changes no bit but the exponent. */
static double vector_length(double x, double y, double z)
{
    const double squares = x * x + y * y + z * z;
    if (squares >= SQUARES_LOW && squares <= SQUARES_HIGH)
        return sqrt(squares);
    const double largest = ht__fmax(ht__fmax(fabs(x), fabs(y)), fabs(z));
    int e;
    frexp(largest, &e);  /* 0 for 0 */
    const double sx = ldexp(x, -e), sy = ldexp(y, -e), sz = ldexp(z, -e);
    return ldexp(sqrt(sx * sx + sy * sy + sz * sz), e);
}

/* Where a-b crosses zv = near, interpolated from the
 * end nearer the plane (the lexicographically smaller at a tie), so that an
 * edge shared by two polygons is cut at one point for both. */
static void near_crossing(const double *a, const double *b, double near, double *point)
{
    const double da = fabs(a[2] - near), db = fabs(b[2] - near);
    int swap = db < da;
    if (db == da) {
        for (int i = 0; i < 3; i++)
            if (b[i] != a[i]) {
                swap = b[i] < a[i];
                break;
            }
    }
    if (swap) {
        const double *t = a;
        a = b;
        b = t;
    }
    const double t = (near - a[2]) / (b[2] - a[2]);
    for (int i = 0; i < 3; i++) point[i] = a[i] + t * (b[i] - a[i]);
    point[2] = near;  /* exactly on the plane, whatever the rounding */
}

/* The part of poly (m points) with zv >= near, into out;
 * returns its number of points (at most 3m/2 + 1). */
static int64_t clip_near(const double *poly, int64_t m, double near, double *out)
{
    int64_t n = 0;
    const double *prev = poly + 3 * (m - 1);
    int prev_in = prev[2] >= near;
    for (int64_t j = 0; j < m; j++) {
        const double *cur = poly + 3 * j;
        const int cur_in = cur[2] >= near;
        if (cur_in != prev_in) near_crossing(prev, cur, near, out + 3 * n++);
        if (cur_in) {
            memcpy(out + 3 * n, cur, 3 * sizeof *cur);
            n++;
        }
        prev = cur;
        prev_in = cur_in;
    }
    return n;
}

/* The longest cross product of the fan from
 * poly's first point (the first of equal lengths), and its length. */
static double longest_fan_cross(const double *p, int64_t m, double *best)
{
    double best_length = 0;
    for (int64_t i = 1; i + 1 < m; i++) {
        const double *b = p + 3 * i, *c = p + 3 * (i + 1);
        const double u0 = b[0] - p[0], u1 = b[1] - p[1], u2 = b[2] - p[2];
        const double v0 = c[0] - p[0], v1 = c[1] - p[1], v2 = c[2] - p[2];
        const double w0 = u1 * v2 - u2 * v1, w1 = u2 * v0 - u0 * v2, w2 = u0 * v1 - u1 * v0;
        const double length = vector_length(w0, w1, w2);
        if (i == 1 || length > best_length) {  /* the first of the longest */
            best[0] = w0, best[1] = w1, best[2] = w2;
            best_length = length;
        }
    }
    return best_length;
}

/* A polygon's plane in view space: unit normal, offset h
 * (unit . X = h) and the point the edge-on test measures from; 0 when it
 * has no area. */
static int plane_of(const double *p, int64_t m, double *unit, double *h, double *near_point)
{
    double n0 = 0, n1 = 0, n2 = 0, edges2 = 0, c0 = 0, c1 = 0, c2 = 0;
    double d2_min = 0;
    int64_t nearest = 0;
    for (int64_t j = 0; j < m; j++) {
        const double *a = p + 3 * j, *b = p + 3 * (j + 1 < m ? j + 1 : 0);
        const double dx = a[0] - b[0], dy = a[1] - b[1], dz = a[2] - b[2];
        const double t0 = dy * (a[2] + b[2]), t1 = dz * (a[0] + b[0]), t2 = dx * (a[1] + b[1]);
        const double e2 = dx * dx + dy * dy + dz * dz;
        const double d2 = a[0] * a[0] + a[1] * a[1] + a[2] * a[2];
        if (j == 0) {  /* sums start from the first term, not from 0 (-0 stays -0) */
            n0 = t0, n1 = t1, n2 = t2, edges2 = e2;
            c0 = a[0], c1 = a[1], c2 = a[2];
            d2_min = d2;
        } else {
            n0 += t0, n1 += t1, n2 += t2, edges2 += e2;
            c0 += a[0], c1 += a[1], c2 += a[2];
            if (d2 < d2_min) {  /* the first of equally near vertices */
                d2_min = d2;
                nearest = j;
            }
        }
    }
    double length = vector_length(n0, n1, n2);
    /* Newell's normal cancels for outlines that cross themselves: where it
     * is short and the longest fan cross product is longer, take that. */
    if (length <= FAN_CHECK_AREA * edges2 && edges2 > 0 && m > 3) {
        double best[3] = {0, 0, 0};
        const double best_length = longest_fan_cross(p, m, best);
        if (best_length > length) {
            n0 = best[0], n1 = best[1], n2 = best[2];
            length = best_length;
        }
    }
    if (length <= DEGENERATE_AREA * edges2) return 0;
    unit[0] = n0 / length;
    unit[1] = n1 / length;
    unit[2] = n2 / length;
    const double count = (double)m;
    c0 /= count, c1 /= count, c2 /= count;
    const double *q = p + 3 * nearest;
    *h = unit[0] * q[0] + unit[1] * q[1] + unit[2] * q[2];
    /* The nearer of the centroid and that vertex. */
    if (c0 * c0 + c1 * c1 + c2 * c2 < d2_min) {
        near_point[0] = c0, near_point[1] = c1, near_point[2] = c2;
    } else {
        memcpy(near_point, q, 3 * sizeof *q);
    }
    return 1;
}

/* The most points a polygon has, or -1 when offsets do not start at 0,
 * run past n_vertices, or give a polygon under 3 points. */
static int64_t longest_polygon(const int64_t *offsets, int64_t n_polygons, int64_t n_vertices)
{
    if (n_polygons < 0 || n_vertices < 0 || n_vertices > INT64_MAX / 8 || !offsets || offsets[0] != 0)
        return -1;
    int64_t longest = 3;
    for (int64_t k = 0; k < n_polygons; k++) {
        /* offsets[k] is in 0 .. n_vertices here, so the difference cannot overflow */
        if (offsets[k + 1] < offsets[k] || offsets[k + 1] > n_vertices) return -1;
        const int64_t m = offsets[k + 1] - offsets[k];
        if (m < 3 || m > INT32_MAX) return -1;
        if (m > longest) longest = m;
    }
    return offsets[n_polygons] == n_vertices ? longest : -1;
}

/* The polygon in view space, and cut at the near plane (3m/2 + 1 points). */
static size_t scratch_bytes(int64_t longest)
{
    return (size_t)(longest + longest + longest / 2 + 2) * 3 * sizeof(double);
}

size_t ht_project_scratch_size(const int64_t *offsets, int64_t n_polygons, int64_t n_vertices)
{
    const int64_t longest = longest_polygon(offsets, n_polygons, n_vertices);
    return longest < 0 ? 0 : scratch_bytes(longest);
}

int ht_project(const double *points, int64_t n_vertices, const int64_t *offsets, int64_t n_polygons,
               const uint8_t *hidden, const ht_view *view,
               void *scratch, size_t scratch_size, ht_projection *out)
{
    if (!view || !out || n_polygons < 0 || (n_vertices > 0 && !points))
        return HT_ERR_ARGUMENT;
    const int64_t longest = longest_polygon(offsets, n_polygons, n_vertices);
    if (longest < 0) return HT_ERR_OFFSETS;
    if (!scratch || scratch_size < scratch_bytes(longest))
        return HT_ERR_SCRATCH;
    if (!out->offsets || (n_polygons > 0 && !(out->planes && out->normals && out->h && out->source))
        || out->xy_capacity < 0 || (out->xy_capacity > 0 && !out->xy))
        return HT_ERR_ARGUMENT;
    if (!ht__all_finite(points, 3 * n_vertices)) return HT_ERR_NONFINITE;

    double *in_view = scratch;                 /* [longest][3]           */
    double *cut = in_view + 3 * longest;       /* [3 longest / 2 + 2][3] */

    const double *e = view->eye, *r = view->basis, *u = view->basis + 3, *f = view->basis + 6;
    const double near = view->near, W = view->width, H = view->height;
    int64_t n = 0, nv = 0;
    out->dropped = out->culled_behind = out->culled_outside = out->culled_hidden = 0;
    out->offsets[0] = 0;
    for (int64_t k = 0; k < n_polygons; k++) {
        if (hidden && hidden[k]) {
            out->culled_hidden++;
            continue;
        }
        int64_t m = offsets[k + 1] - offsets[k];
        const double *world = points + 3 * offsets[k];
        double *p = in_view;
        double z_min = INFINITY, z_max = -INFINITY;
        for (int64_t j = 0; j < m; j++) {
            const double *w = world + 3 * j;
            double *v = p + 3 * j;
            const double dx = w[0] - e[0], dy = w[1] - e[1], dz = w[2] - e[2];
            v[0] = dx * r[0] + dy * r[1] + dz * r[2];
            v[1] = dx * u[0] + dy * u[1] + dz * u[2];
            v[2] = dx * f[0] + dy * f[1] + dz * f[2];
            z_min = ht__fmin(z_min, v[2]);
            z_max = ht__fmax(z_max, v[2]);
        }
        if (z_max <= near) {  /* seen only where zv > near */
            out->culled_behind++;
            continue;
        }
        if (z_min < near) {
            m = clip_near(p, m, near, cut);
            p = cut;
            if (m < 3) {
                out->culled_behind++;
                continue;
            }
        }

        double unit[3], h, near_point[3];
        int flat = !plane_of(p, m, unit, &h, near_point);
        if (!flat)
            flat = view->perspective
                ? fabs(h) <= EDGE_ON_SINE * sqrt(near_point[0] * near_point[0] + near_point[1] * near_point[1]
                                                 + near_point[2] * near_point[2])
                : fabs(unit[2]) <= EDGE_ON_SINE;
        if (flat) {
            out->dropped++;
            continue;
        }

        if (nv + m > out->xy_capacity) return HT_ERR_CAPACITY;
        double *xy = out->xy + 2 * nv;
        double x_min = INFINITY, x_max = -INFINITY, y_min = INFINITY, y_max = -INFINITY;
        for (int64_t j = 0; j < m; j++) {
            const double *v = p + 3 * j;
            const double pp = view->perspective ? v[0] / v[2] : v[0];
            const double qq = view->perspective ? v[1] / v[2] : v[1];
            const double sx = (pp - view->bx) / view->ax, sy = (qq - view->by) / view->ay;
            xy[2 * j] = sx;
            xy[2 * j + 1] = sy;
            x_min = ht__fmin(x_min, sx), x_max = ht__fmax(x_max, sx);
            y_min = ht__fmin(y_min, sy), y_max = ht__fmax(y_max, sy);
        }
        if (x_max < 0 || x_min > W || y_max < 0 || y_min > H) {  /* never seen */
            out->culled_outside++;
            continue;
        }

        /* Depth key coefficients, key = A sx + B sy + C. */
        double k0, kp, kq;
        if (view->perspective) {  /* n . (p zv, q zv, zv) = h => -1/zv = -(nx p + ny q + nz) / h */
            k0 = -unit[2] / h, kp = -unit[0] / h, kq = -unit[1] / h;
        } else {                  /* zv = (h - nx p - ny q) / nz */
            k0 = h / unit[2], kp = -unit[0] / unit[2], kq = -unit[1] / unit[2];
        }
        double *plane = out->planes + 3 * n;
        plane[0] = kp * view->ax;
        plane[1] = kq * view->ay;
        plane[2] = k0 + kp * view->bx + kq * view->by;
        if (!(isfinite(plane[0]) && isfinite(plane[1]) && isfinite(plane[2]))) {
            out->dropped++;  /* so nearly edge-on that its key overflowed */
            continue;
        }
        memcpy(out->normals + 3 * n, unit, sizeof unit);
        out->h[n] = h;
        out->source[n] = k;
        nv += m;
        out->offsets[++n] = nv;
    }
    out->n_polygons = n;
    out->n_vertices = nv;
    return HT_OK;
}
