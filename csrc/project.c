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
    /* (rounded up to whole cache lines, and two: each thread writes its
     * own all the time, and a line two threads wrote in turn would pass
     * from one core to the other at every polygon) */
    const size_t bytes = (size_t)(longest + longest + longest / 2 + 2) * 3 * sizeof(double);
    return (bytes + 127) & ~(size_t)127;
}

size_t ht_project_scratch_size(const int64_t *offsets, int64_t n_polygons, int64_t n_vertices,
                               int32_t threads)
{
    if (threads < 1 || threads > HT_MAX_THREADS) return 0;
    const int64_t longest = longest_polygon(offsets, n_polygons, n_vertices);
    return longest < 0 ? 0 : (size_t)threads * scratch_bytes(longest);
}

/* slack x part / whole, rounded down (0 <= part <= whole, slack >= 0), in
 * floating point: the product can pass 2^63.  It grows with part, so the
 * regions it starts follow one another. */
static int64_t share_of(int64_t slack, int64_t part, int64_t whole)
{
    if (whole == 0) return 0;
    const double share = floor((double)slack * ((double)part / (double)whole));
    return share < (double)slack ? (int64_t)share : slack;
}

/* One thread's share of ht_project: polygons k_begin .. k_end - 1, the
 * ones kept written from polygon slot k_begin and point xy_begin on, each
 * one's offset (its end) counted from xy_begin. */
typedef struct project_share {
    const double *points;
    const int64_t *offsets;
    const uint8_t *hidden;
    const ht_view *view;
    double *scratch;           /* scratch_bytes(longest) of its own */
    int64_t longest;
    ht_projection *out;
    int64_t k_begin, k_end, xy_begin, xy_end;
    int64_t n, nv;             /* kept: polygons and points */
    int64_t dropped, culled_behind, culled_outside, culled_hidden;
    int status;
} project_share;

static void *project_run(void *arg)
{
    project_share *ps = arg;
    const ht_view *view = ps->view;
    ht_projection *out = ps->out;
    double *in_view = ps->scratch;                 /* [longest][3]           */
    double *cut = in_view + 3 * ps->longest;       /* [3 longest / 2 + 2][3] */

    const double *e = view->eye, *r = view->basis, *u = view->basis + 3, *f = view->basis + 6;
    const double near = view->near, W = view->width, H = view->height;
    const int64_t room = ps->xy_end - ps->xy_begin;
    int64_t n = ps->k_begin, nv = 0;  /* the next slot, the points so far */
    const int64_t first = ps->offsets[ps->k_begin], end = ps->offsets[ps->k_end];
    /* Its polygons' points (all of a polygon's, hidden or not) checked
     * before any is used: the threads check every point once between them. */
    if (!ht__all_finite(ps->points + 3 * first, 3 * (end - first))) {
        ps->status = HT_ERR_NONFINITE;
        return NULL;
    }
    ps->status = HT_OK;
    for (int64_t k = ps->k_begin; k < ps->k_end; k++) {
        if (ps->hidden && ps->hidden[k]) {
            ps->culled_hidden++;
            continue;
        }
        int64_t m = ps->offsets[k + 1] - ps->offsets[k];
        const double *world = ps->points + 3 * ps->offsets[k];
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
            ps->culled_behind++;
            continue;
        }
        if (z_min < near) {
            m = clip_near(p, m, near, cut);
            p = cut;
            if (m < 3) {
                ps->culled_behind++;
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
            ps->dropped++;
            continue;
        }

        if (nv + m > room) {
            ps->status = HT_ERR_CAPACITY;
            return NULL;
        }
        double *xy = out->xy + 2 * (ps->xy_begin + nv);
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
            ps->culled_outside++;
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
            ps->dropped++;  /* so nearly edge-on that its key overflowed */
            continue;
        }
        memcpy(out->normals + 3 * n, unit, sizeof unit);
        out->h[n] = h;
        out->source[n] = k;
        nv += m;
        out->offsets[++n] = nv;
    }
    ps->n = n - ps->k_begin;
    ps->nv = nv;
    return NULL;
}

int ht_project(const double *points, int64_t n_vertices, const int64_t *offsets, int64_t n_polygons,
               const uint8_t *hidden, const ht_view *view, int32_t threads,
               void *scratch, size_t scratch_size, ht_projection *out)
{
    if (!view || !out || n_polygons < 0 || (n_vertices > 0 && !points) || threads < 1
        || threads > HT_MAX_THREADS)
        return HT_ERR_ARGUMENT;
    const int64_t longest = longest_polygon(offsets, n_polygons, n_vertices);
    if (longest < 0) return HT_ERR_OFFSETS;
    if (!scratch || scratch_size < (size_t)threads * scratch_bytes(longest))
        return HT_ERR_SCRATCH;
    if (!out->offsets || (n_polygons > 0 && !(out->planes && out->normals && out->h && out->source))
        || out->xy_capacity < 0 || (out->xy_capacity > 0 && !out->xy))
        return HT_ERR_ARGUMENT;
    /* The polygons are shared among the threads in runs holding equal
     * counts of polygons not hidden (a closed surface's back faces, skipped
     * at once, come in runs of their own).  Each thread's points go to a
     * region of xy of its own: its polygons' points and a share of the room
     * beyond them in proportion, so that with room for twice the points (the
     * caller's second try) each has room for its polygons cut at the near
     * plane.  With less room than points, one thread, which has all of it. */
    const int64_t slack = out->xy_capacity - n_vertices;
    if (slack < 0) threads = 1;
    int64_t to_do = n_polygons;
    if (hidden && threads > 1) {
        to_do = 0;
        for (int64_t k = 0; k < n_polygons; k++) to_do += !hidden[k];
    }
    project_share shares[HT_MAX_THREADS];
    int64_t k = 0, done = 0;  /* the next polygon; those not hidden before it */
    for (int32_t t = 0; t < threads; t++) {
        project_share *ps = &shares[t];
        memset(ps, 0, sizeof *ps);
        ps->points = points;
        ps->offsets = offsets;
        ps->hidden = hidden;
        ps->view = view;
        ps->scratch = (double *)((char *)scratch + (size_t)t * scratch_bytes(longest));
        ps->longest = longest;
        ps->out = out;
        ps->k_begin = k;
        /* (to_do * (t + 1) / threads without overflow) */
        const int64_t until = to_do / threads * (t + 1) + to_do % threads * (t + 1) / threads;
        if (t + 1 == threads) k = n_polygons;
        for (; k < n_polygons && done < until; k++) done += !(hidden && hidden[k]);
        ps->k_end = k;
        ps->xy_begin = t == 0 ? 0 : offsets[ps->k_begin] + share_of(slack, offsets[ps->k_begin], n_vertices);
    }
    for (int32_t t = 0; t < threads; t++)
        shares[t].xy_end = t + 1 < threads ? shares[t + 1].xy_begin : out->xy_capacity;
    out->offsets[0] = 0;
    ht__run_threads(threads, project_run, shares, sizeof shares[0]);

    /* The threads' polygons moved up behind the first's, in order, and their
     * offsets counted from the start. */
    int64_t n = 0, nv = 0;
    out->dropped = out->culled_behind = out->culled_outside = out->culled_hidden = 0;
    for (int32_t t = 0; t < threads; t++)  /* (a point not finite, first: as on one thread) */
        if (shares[t].status == HT_ERR_NONFINITE) return HT_ERR_NONFINITE;
    for (int32_t t = 0; t < threads; t++) {
        const project_share *ps = &shares[t];
        if (ps->status != HT_OK) return ps->status;
        if (t > 0 && ps->n > 0) {
            const size_t moved = (size_t)ps->n;
            memmove(out->planes + 3 * n, out->planes + 3 * ps->k_begin, 3 * moved * sizeof(double));
            memmove(out->normals + 3 * n, out->normals + 3 * ps->k_begin, 3 * moved * sizeof(double));
            memmove(out->h + n, out->h + ps->k_begin, moved * sizeof(double));
            memmove(out->source + n, out->source + ps->k_begin, moved * sizeof(int64_t));
            memmove(out->xy + 2 * nv, out->xy + 2 * ps->xy_begin, 2 * (size_t)ps->nv * sizeof(double));
            for (int64_t i = 1; i <= ps->n; i++) out->offsets[n + i] = nv + out->offsets[ps->k_begin + i];
        }
        n += ps->n;
        nv += ps->nv;
        out->dropped += ps->dropped;
        out->culled_behind += ps->culled_behind;
        out->culled_outside += ps->culled_outside;
        out->culled_hidden += ps->culled_hidden;
    }
    out->n_polygons = n;
    out->n_vertices = nv;
    return HT_OK;
}

int ht_outline_length(const double *xy, int64_t n_vertices, const int64_t *offsets, int64_t n_polygons,
                      int32_t width, int32_t height, double *length)
{
    if (!offsets || !length || n_polygons < 0 || n_vertices < 0 || offsets[0] != 0
        || offsets[n_polygons] != n_vertices || width < 1 || height < 1 || (n_vertices > 0 && !xy))
        return HT_ERR_ARGUMENT;
    for (int64_t k = 0; k < n_polygons; k++)
        if (offsets[k + 1] < offsets[k]) return HT_ERR_ARGUMENT;
    const double w = width, h = height;
    double sum = 0;
    for (int64_t k = 0; k < n_polygons; k++) {
        const int64_t b = offsets[k], e = offsets[k + 1];
        for (int64_t i = b; i < e; i++) {
            const int64_t j = i + 1 < e ? i + 1 : b;
            /* held to the image: what lies outside shortens to its border */
            const double x0 = ht__fmin(ht__fmax(xy[2 * i], 0.0), w), y0 = ht__fmin(ht__fmax(xy[2 * i + 1], 0.0), h);
            const double x1 = ht__fmin(ht__fmax(xy[2 * j], 0.0), w), y1 = ht__fmin(ht__fmax(xy[2 * j + 1], 0.0), h);
            sum += hypot(x1 - x0, y1 - y0);
        }
    }
    *length = sum;
    return HT_OK;
}
