/* coverage.c - anti-aliasing: what share of an edge pixel each polygon is seen in. */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "halftone.h"
#include "internal.h"

/* Two ways, both for a pixel the subdivision found still complex at pixel
 * size, given the polygons that may be seen in it (its surrounders and the
 * polygons intersecting it):
 *
 * - samples: the subdivision goes on below pixel size, `levels` more levels,
 *   to squares of 1/2^levels pixel, each classified against the square its
 *   sample centres span and emitted whole when simple; a square of one
 *   sample takes the polygon nearest at its centre.  Each square adds its
 *   area to what it shows.
 * - exact: where the pixel's faces are convex and no two cut through each
 *   other in it, Catmull's (1978) clipping of faces against each other in
 *   depth order (areas_that_add); else the pixel is cut into vertical slabs
 *   at every x where something changes (a vertex, two edges crossing, an
 *   edge meeting the line where two polygons interpenetrate, any of these
 *   meeting the pixel's top or bottom); within a slab no two lines cross, so
 *   between two neighbouring lines one polygon is seen, and that trapezoid's
 *   area is its width times its height at the slab's middle.  Both give the
 *   exact visible area of each polygon in the pixel, to rounding. */

enum { TURN_NOT_KNOWN = 2 };  /* in ht__coverage.turns, beside convex_turn's -1, 0, 1 */

static int max_levels(int aa)
{
    return aa == HT_AA_EXACT ? HT_AA_EXACT_FALLBACK : aa;
}

size_t ht__coverage_scratch_size(int64_t n_polygons, int aa)
{
    if (aa == 0) return 0;
    const size_t n = (size_t)n_polygons, levels = (size_t)max_levels(aa);
    return (HT_AA_MAX_LINES * sizeof(ht__line)
            + (HT_AA_MAX_EVENTS + 2 + HT_AA_MAX_LINES) * sizeof(double)
            + (n + 1) * (sizeof(double) + sizeof(int32_t))
            + (levels + 2) * n * (sizeof(int32_t) + sizeof(uint8_t)) + n * sizeof(int8_t)
            + 64 + 15) & ~(size_t)15;
}

void ht__coverage_lay_out(ht__coverage *c, char *scratch, int64_t n_polygons, int aa)
{
    const size_t n = (size_t)n_polygons, levels = (size_t)max_levels(aa);
    c->n_polygons = n_polygons;
    c->aa = aa;
    c->lines = (ht__line *)scratch;
    c->max_lines = HT_AA_MAX_LINES;
    c->events = (double *)(c->lines + HT_AA_MAX_LINES);
    c->max_events = HT_AA_MAX_EVENTS;
    c->ys = c->events + HT_AA_MAX_EVENTS + 2;
    c->acc_area = c->ys + HT_AA_MAX_LINES;
    c->acc_polygon = (int32_t *)(c->acc_area + n + 1);
    c->cand = c->acc_polygon + n + 1;
    c->stack = c->cand + n;
    c->cand_surrounds = (uint8_t *)(c->stack + (levels + 1) * n);
    c->stack_surrounds = c->cand_surrounds + n;
    c->turns = (int8_t *)(c->stack_surrounds + (levels + 1) * n);
    if (aa == HT_AA_EXACT) memset(c->turns, TURN_NOT_KNOWN, n);  /* (the scratch may be another render's) */
    c->max_exact_candidates = HT_AA_MAX_EXACT_CANDIDATES;
    c->n_acc = 0;
    c->tests = 0;
    c->fallbacks = 0;
    c->edge_to_edge = 0;
}

static inline double key_at(const ht__coverage *c, int32_t k, double x, double y)
{
    const double *p = c->planes + 3 * (size_t)k;
    return p[0] * x + p[1] * y + p[2];
}

static void add(ht__coverage *c, int32_t polygon, double area)
{
    for (int i = 0; i < c->n_acc; i++) {
        if (c->acc_polygon[i] == polygon) {
            c->acc_area[i] += area;
            return;
        }
    }
    c->acc_polygon[c->n_acc] = polygon;
    c->acc_area[c->n_acc++] = area;
}

/* The polygon seen at (x, y) among the candidates (-1: none); `inside` says
 * which are known to cover the point (surrounders), the rest are tested. */
static int32_t seen_at(const ht__coverage *c, const int32_t *cand, const uint8_t *surrounds,
                       int n, double x, double y, const double *boxes)
{
    int32_t best = -1;
    double best_key = INFINITY;
    for (int i = 0; i < n; i++) {
        const int32_t k = cand[i];
        if (boxes && !surrounds[i]) {  /* outside its box: not inside it */
            const double *bb = boxes + 4 * i;
            if (x < bb[0] || x > bb[2] || y < bb[1] || y > bb[3]) continue;
        }
        const double key = key_at(c, k, x, y);
        if (best >= 0 && (key > best_key || (key == best_key && k > best))) continue;
        if (surrounds[i] || ht__winding(c->xy, c->offsets[k], c->offsets[k + 1], x, y) != 0) {
            best = k;
            best_key = key;
        }
    }
    return best;
}

/* The winding numbers of polygon xy[begin..end) around the four points
 * (px[q & 1], py[q >> 1]) whose bit q is set in `which`, in one pass over
 * its edges: each as ht__winding gives it (the same products, in the same
 * order; the rows' halves of them taken once a row). */
static void windings_at(const double *xy, int64_t begin, int64_t end, const double *px,
                        const double *py, unsigned which, int *winding)
{
    for (int q = 0; q < 4; q++) winding[q] = 0;
    double ax = xy[2 * (end - 1)], ay = xy[2 * (end - 1) + 1];
    for (int64_t i = begin; i < end; i++) {
        const double bx = xy[2 * i], by = xy[2 * i + 1];
        for (int row = 0; row < 2; row++) {
            const double y = py[row];
            const int up = ay <= y;
            if (up ? !(by > y) : !(by <= y)) continue;  /* the ray of this row does not cross it */
            const double t = (bx - ax) * (y - ay);
            for (int col = 0; col < 2; col++) {
                const int q = 2 * row + col;
                if (!(which >> q & 1)) continue;
                const double side = t - (by - ay) * (px[col] - ax);
                if (up) winding[q] += side > 0;
                else winding[q] -= side < 0;
            }
        }
        ax = bx;
        ay = by;
    }
}

/* The square's four quarters, each one sample at its centre: what seen_at
 * finds at each, the candidates walked once for all four (and each
 * polygon's edges once for the samples it is tested at). */
static void seen_at_quarters(const ht__coverage *c, const int32_t *cand, const uint8_t *surrounds,
                             int n, double x0, double y0, double half, int32_t *best)
{
    double px[4], py[4], best_key[4];
    for (int q = 0; q < 4; q++) {
        /* (as the quarter's own square would give its centre) */
        px[q] = (x0 + (q & 1) * half) + 0.5 * half;
        py[q] = (y0 + (q >> 1) * half) + 0.5 * half;
        best[q] = -1;
        best_key[q] = INFINITY;
    }
    const double cols[2] = {px[0], px[1]}, rows[2] = {py[0], py[2]};
    for (int i = 0; i < n; i++) {
        const int32_t k = cand[i];
        double key[4];
        unsigned test = 0;
        for (int q = 0; q < 4; q++) {
            key[q] = key_at(c, k, px[q], py[q]);
            if (best[q] >= 0 && (key[q] > best_key[q] || (key[q] == best_key[q] && k > best[q]))) continue;
            test |= 1u << q;
        }
        if (!test) continue;
        int winding[4] = {1, 1, 1, 1};
        if (!surrounds[i]) windings_at(c->xy, c->offsets[k], c->offsets[k + 1], cols, rows, test, winding);
        for (int q = 0; q < 4; q++) {
            if (!(test >> q & 1) || winding[q] == 0) continue;
            best[q] = k;
            best_key[q] = key[q];
        }
    }
}

/* --- Samples ------------------------------------------------------------- */

static int exact_square(ht__coverage *c, double x0, double y0, double size,
                        const int32_t *cand, const uint8_t *surrounds, int n);
static int areas_that_add(ht__coverage *c, double x0, double y0, double size,
                          const int32_t *cand, const uint8_t *surrounds, int n);

/* `classified`: cand[] and surrounds[] are the classification of the
 * candidates against this very square (a pixel the subdivision above
 * found complex), which then is not done again. */
static void sample_square(ht__coverage *c, double x0, double y0, double size, double sample,
                          const int32_t *cand, const uint8_t *surrounds, int n, int depth,
                          int classified)
{
    const double cx = x0 + 0.5 * size, cy = y0 + 0.5 * size;
    const int exact = c->aa == HT_AA_EXACT;
    if (!exact && size <= sample) {
        /* One sample: what classifying against its point and testing the
         * front surrounder would end in, directly (the nearest polygon
         * whose winding number there is not zero, ties to the lower
         * number), without a box and a relation per candidate first. */
        c->tests += n;
        add(c, seen_at(c, cand, surrounds, n, cx, cy, NULL), size * size);
        return;
    }
    /* the square its samples span; exact areas: all of it */
    const double h = exact ? 0.5 * size : 0.5 * size - 0.5 * sample;
    const int32_t *sub = cand;
    const uint8_t *sub_s = surrounds;
    int m = n;
    if (!classified) {
        int32_t *into = c->stack + (size_t)depth * c->n_polygons;
        uint8_t *into_s = c->stack_surrounds + (size_t)depth * c->n_polygons;
        m = 0;
        for (int i = 0; i < n; i++) {
            const int32_t k = cand[i];
            int r = HT_SURROUNDING;
            if (!surrounds[i]) {
                double bb[4];
                ht__bbox(c->xy, c->offsets[k], c->offsets[k + 1], bb);
                r = ht__relation(c->xy, c->offsets[k], c->offsets[k + 1], bb, cx, cy, h);
            }
            if (r == HT_DISJOINT) continue;
            into[m] = k;
            into_s[m++] = r == HT_SURROUNDING;
        }
        if (depth > 0) c->tests += n;  /* (aa_tests: those below pixel size) */
        sub = into;
        sub_s = into_s;
    }
    if (m == 0) {
        add(c, -1, size * size);
        return;
    }
    /* one surrounder in front of all the rest at the corners: it fills the square */
    int32_t front = -1;
    double front_key = INFINITY;
    for (int i = 0; i < m; i++) {
        if (!sub_s[i]) continue;
        const double key = key_at(c, sub[i], cx, cy);
        if (front < 0 || key < front_key || (key == front_key && sub[i] < front)) {
            front = sub[i];
            front_key = key;
        }
    }
    if (front >= 0) {
        int hides_all = 1;
        const double *pf = c->planes + 3 * (size_t)front;
        for (int i = 0; i < m && hides_all; i++) {
            const int32_t q = sub[i];
            if (q == front) continue;
            const double *pq = c->planes + 3 * (size_t)q;
            const double lowest = key_at(c, q, cx, cy) - key_at(c, front, cx, cy)
                                - h * (fabs(pq[0] - pf[0]) + fabs(pq[1] - pf[1]));
            hides_all = lowest > 0 || (lowest == 0 && front < q);
        }
        if (hides_all) {
            add(c, front, size * size);
            return;
        }
    }
    /* Exact: areas that simply add, or else the slabs, once few polygons
     * or a small square are left (so that few lines cross it); a square too
     * full for them is split again, and at the smallest size sampled at its
     * centre (counted). */
    if (exact && areas_that_add(c, x0, y0, size, sub, sub_s, m)) return;
    if (exact && (m <= 4 || size <= 0.25) && exact_square(c, x0, y0, size, sub, sub_s, m))
        return;
    if (size <= sample) {
        if (exact) c->fallbacks++;
        add(c, seen_at(c, sub, sub_s, m, cx, cy, NULL), size * size);
        return;
    }
    const double half = 0.5 * size;
    if (!exact && half <= sample) {  /* the quarters are one sample each */
        int32_t seen[4];
        seen_at_quarters(c, sub, sub_s, m, x0, y0, half, seen);
        c->tests += 4 * m;
        for (int q = 0; q < 4; q++) add(c, seen[q], half * half);
        return;
    }
    for (int q = 0; q < 4; q++)
        sample_square(c, x0 + (q & 1) * half, y0 + (q >> 1) * half, half, sample,
                      sub, sub_s, m, depth + 1, 0);
}

/* --- Exact --------------------------------------------------------------- */


static int cmp_double(const void *p, const void *q)
{
    const double a = *(const double *)p, b = *(const double *)q;
    return (a > b) - (a < b);
}

/* Ascending; insertion for the few a small square has, else qsort. */
static void sort_doubles(double *v, int n)
{
    if (n > 48) {
        qsort(v, (size_t)n, sizeof(double), cmp_double);
        return;
    }
    for (int i = 1; i < n; i++) {
        const double x = v[i];
        int j = i;
        while (j > 0 && v[j - 1] > x) {
            v[j] = v[j - 1];
            j--;
        }
        v[j] = x;
    }
}

/* Returns 0 when the pixel holds more lines than the scratch has room for. */
static int exact_square(ht__coverage *c, double x0, double y0, double size,
                        const int32_t *cand, const uint8_t *surrounds, int n)
{
    if (n > c->max_exact_candidates) return 0;
    double boxes[4 * HT_AA_MAX_EXACT_CANDIDATES];
    for (int i = 0; i < n; i++)
        if (!surrounds[i]) ht__bbox(c->xy, c->offsets[cand[i]], c->offsets[cand[i] + 1], boxes + 4 * i);
    const double x1 = x0 + size, y1 = y0 + size, half = 0.5 * size;
    ht__line *lines = c->lines;
    double *events = c->events;
    int n_lines = 0, n_events = 0;
    const double cx = x0 + half, cy = y0 + half;

    /* The pixel's top and bottom */
    lines[n_lines++] = (ht__line){0, y0, x0, x1, -1, 0};
    lines[n_lines++] = (ht__line){0, y1, x0, x1, -1, 0};
    /* The candidates' edges that meet the pixel */
    for (int i = 0; i < n; i++) {
        if (surrounds[i]) continue;
        const int32_t k = cand[i];
        const int64_t b = c->offsets[k], e = c->offsets[k + 1];
        double ax = c->xy[2 * (e - 1)], ay = c->xy[2 * (e - 1) + 1];
        for (int64_t v = b; v < e; v++) {
            const double bx = c->xy[2 * v], by = c->xy[2 * v + 1];
            const double xl = ht__fmin(ax, bx), xh = ht__fmax(ax, bx);
            const double yl = ht__fmin(ay, by), yh = ht__fmax(ay, by);
            if (xh >= x0 && xl <= x1 && yh >= y0 && yl <= y1) {
                const double ex = bx - ax, ey = by - ay;
                /* the pixel's corners are not all on one side of the edge */
                if (fabs(ex * (cy - ay) - ey * (cx - ax)) <= (half + HT_SQUARE_MARGIN) * (fabs(ex) + fabs(ey))) {
                    if (xl > x0 && xl < x1 && n_events < c->max_events) events[n_events++] = xl;
                    if (xh > x0 && xh < x1 && n_events < c->max_events) events[n_events++] = xh;
                    if (ex != 0) {  /* a vertical edge only bounds slabs */
                        if (n_lines >= c->max_lines) return 0;
                        const double slope = ey / ex;
                        lines[n_lines++] = (ht__line){slope, ay - slope * ax, xl, xh, i, ex > 0 ? 1 : -1};
                    } else if (ax > x0 && ax < x1 && n_events < c->max_events) {
                        events[n_events++] = ax;
                    }
                }
            }
            ax = bx;
            ay = by;
        }
    }
    /* Lines where two candidates' planes cross where both may be: within
     * their boxes' overlap in the square (a surrounder's box is the square),
     * and only over that overlap's x-range, whose ends then bound slabs. */
    for (int i = 0; i < n; i++) {
        for (int j = i + 1; j < n; j++) {
            double lo_x = x0, hi_x = x1, lo_y = y0, hi_y = y1;
            for (int q = 0; q < 2; q++) {
                const int at = q ? j : i;
                if (surrounds[at]) continue;
                const double *bb = boxes + 4 * at;
                lo_x = ht__fmax(lo_x, bb[0]);
                lo_y = ht__fmax(lo_y, bb[1]);
                hi_x = ht__fmin(hi_x, bb[2]);
                hi_y = ht__fmin(hi_y, bb[3]);
            }
            if (!(lo_x <= hi_x && lo_y <= hi_y)) continue;
            const double *pi = c->planes + 3 * (size_t)cand[i], *pj = c->planes + 3 * (size_t)cand[j];
            const double da = pj[0] - pi[0], db = pj[1] - pi[1], dc = pj[2] - pi[2];
            const double mx = 0.5 * (lo_x + hi_x), my = 0.5 * (lo_y + hi_y);
            const double mid = da * mx + db * my + dc;
            const double reach = 0.5 * (hi_x - lo_x) * fabs(da) + 0.5 * (hi_y - lo_y) * fabs(db);
            if (!(fabs(mid) <= reach) || (da == 0 && db == 0)) continue;
            if (db != 0) {
                if (n_lines >= c->max_lines) return 0;
                lines[n_lines++] = (ht__line){-da / db, -dc / db, lo_x, hi_x, -1, 0};
                if (lo_x > x0 && n_events < c->max_events) events[n_events++] = lo_x;
                if (hi_x < x1 && n_events < c->max_events) events[n_events++] = hi_x;
            } else {
                const double x = -dc / da;
                if (x > x0 && x < x1 && n_events < c->max_events) events[n_events++] = x;
            }
        }
    }
    /* Every crossing of two lines inside the square, where both exist (an
     * edge only over its own x-range; the top, bottom and lines of
     * intersection everywhere): that keeps the slabs few when many small
     * polygons' edges share the square. */
    for (int i = 0; i < n_lines; i++) {
        for (int j = i + 1; j < n_lines; j++) {
            const double da = lines[i].a - lines[j].a;
            if (da == 0) continue;
            const double x = (lines[j].b - lines[i].b) / da;
            if (x > x0 && x < x1 && x >= lines[i].x_lo && x <= lines[i].x_hi
                && x >= lines[j].x_lo && x <= lines[j].x_hi) {
                if (n_events >= c->max_events) return 0;
                events[n_events++] = x;
            }
        }
    }
    events[n_events++] = x0;
    events[n_events++] = x1;
    sort_doubles(events, n_events);

    /* Each slab, bottom up (+y): the winding number of every candidate at its
     * lowest trapezoid, then, line by line, the change an edge's crossing
     * makes (sign(ex), as ht__winding counts); in each trapezoid the nearest
     * candidate wound around it is seen.  So a trapezoid costs depth
     * comparisons, not a point-in-polygon test of every candidate. */
    double *ys = c->ys;                       /* the slab's lines' y, ascending ... */
    int32_t line_of[HT_AA_MAX_LINES];         /* ... and which line each is         */
    uint8_t listed[HT_AA_MAX_LINES];          /* line i is among them               */
    int winding[HT_AA_MAX_EXACT_CANDIDATES];
    int32_t wound[HT_AA_MAX_EXACT_CANDIDATES];  /* the candidates wound round ...     */
    int wound_at[HT_AA_MAX_EXACT_CANDIDATES];   /* ... and where each is in wound[]   */
    double seen[HT_AA_MAX_EXACT_CANDIDATES + 1];  /* area of each (last: background)  */
    memset(listed, 0, (size_t)n_lines);
    memset(seen, 0, (size_t)(n + 1) * sizeof seen[0]);
    int n_ys = 0;
    for (int e = 0; e + 1 < n_events; e++) {
        const double xa = events[e], xb = events[e + 1];
        if (!(xb > xa)) continue;
        const double xm = 0.5 * (xa + xb);
        /* The last slab's lines that go on, in its order, then those that
         * begin: the order changes only where lines crossed, so the
         * insertion sort after moves few. */
        int m = 0;
        for (int j = 0; j < n_ys; j++) {
            const int i = line_of[j];
            const double y = lines[i].a * xm + lines[i].b;
            if ((i < 2 || (lines[i].x_lo < xm && xm < lines[i].x_hi)) && y >= y0 && y <= y1) {
                line_of[m] = i;
                ys[m++] = y;
            } else {
                listed[i] = 0;
            }
        }
        for (int i = 0; i < n_lines; i++) {
            if (listed[i] || !(i < 2 || (lines[i].x_lo < xm && xm < lines[i].x_hi))) continue;
            const double y = lines[i].a * xm + lines[i].b;
            if (!(y >= y0 && y <= y1)) continue;
            listed[i] = 1;
            line_of[m] = i;
            ys[m++] = y;
        }
        n_ys = m;
        for (int j = 1; j < n_ys; j++) {
            const double y = ys[j];
            const int32_t i = line_of[j];
            int at = j;
            while (at > 0 && ys[at - 1] > y) {
                ys[at] = ys[at - 1];
                line_of[at] = line_of[at - 1];
                at--;
            }
            ys[at] = y;
            line_of[at] = i;
        }
        int first = 0;  /* the lowest trapezoid with height */
        while (first + 1 < n_ys && !(ys[first + 1] > ys[first])) first++;
        if (first + 1 >= n_ys) continue;
        const double y_first = 0.5 * (ys[first] + ys[first + 1]);
        int n_wound = 0;
        for (int i = 0; i < n; i++) {
            const double *bb = boxes + 4 * i;
            winding[i] = surrounds[i] ? 1
                       : (xm < bb[0] || xm > bb[2] || y_first < bb[1] || y_first > bb[3]) ? 0
                       : ht__winding(c->xy, c->offsets[cand[i]], c->offsets[cand[i] + 1], xm, y_first);
            if (winding[i] != 0) {
                wound_at[i] = n_wound;
                wound[n_wound++] = i;
            }
        }
        for (int t = first; t + 1 < n_ys; t++) {
            if (t > first) {
                const ht__line *crossed = &lines[line_of[t]];
                const int o = crossed->owner;
                if (o >= 0) {
                    const int was = winding[o];
                    winding[o] += crossed->step;
                    if (was == 0) {
                        wound_at[o] = n_wound;
                        wound[n_wound++] = o;
                    } else if (winding[o] == 0) {
                        const int last = wound[--n_wound];
                        wound[wound_at[o]] = last;
                        wound_at[last] = wound_at[o];
                    }
                }
            }
            const double height = ys[t + 1] - ys[t];
            if (!(height > 0)) continue;
            const double ym = 0.5 * (ys[t] + ys[t + 1]);
            int best = n;  /* background */
            double best_key = INFINITY;
            for (int w = 0; w < n_wound; w++) {
                const int i = wound[w];
                const double key = key_at(c, cand[i], xm, ym);
                if (best == n || key < best_key || (key == best_key && cand[i] < cand[best])) {
                    best = i;
                    best_key = key;
                }
            }
            seen[best] += (xb - xa) * height;
        }
    }
    for (int i = 0; i < n; i++)
        if (seen[i] > 0) add(c, cand[i], seen[i]);
    if (seen[n] > 0) add(c, -1, seen[n]);
    return 1;
}

/* --- Exact, by clipping convex faces ---------------------------------------
 * A mesh seen from one side puts in most of its pixels a few faces that meet
 * edge to edge and overlap nowhere, and at its folds a few more behind them.
 * Then each face is seen in its outline clipped to the pixel, less the parts
 * of the faces in front of it, and what they leave is background.  Checking
 * that is cheap next to the slabs: faces convex; two that overlap told apart
 * by the line of an edge of one of them (orientations taken from the edge's
 * own end points, so that two faces sharing an edge are told apart exactly);
 * and of two that do overlap, one in front of the other all over their
 * common part (areas_that_add). */

enum { SIMPLE_MAX_CANDIDATES = 48, SIMPLE_MAX_VERTICES = 12 };

static inline double orient(double ax, double ay, double bx, double by, double px, double py)
{
    return (bx - ax) * (py - ay) - (by - ay) * (px - ax);
}

/* The heading changes of one coordinate round the outline: a convex
 * outline goes each way once in x and once in y, so changes direction
 * twice in each (or not at all, along an axis it does not move in). */
static int reversals(const double *xy, int64_t b, int64_t e, int axis)
{
    const int64_t m = e - b;
    int count = 0, first = 0, heading = 0;
    for (int64_t i = 0; i < m; i++) {
        const double d = xy[2 * (b + (i + 1 < m ? i + 1 : 0)) + axis] - xy[2 * (b + i) + axis];
        if (d == 0) continue;
        const int h = d > 0 ? 1 : -1;
        if (heading == 0) first = h;
        else count += h != heading;
        heading = h;
    }
    return count + (heading != 0 && first != heading);
}

/* +1 or -1: the turn of a convex outline; 0 if it is not convex or has no
 * area.  Turning one way at every vertex is not enough: a five-pointed star
 * does, and so does a spike running back along its own line (a turn of
 * zero).  The outline must also have no edge of zero length (whose line
 * would "separate" anything) and go each way once in x and in y. */
static int convex_turn(const double *xy, int64_t b, int64_t e)
{
    int turn = 0;
    const int64_t m = e - b;
    for (int64_t i = 0; i < m; i++) {
        const double *p = xy + 2 * (b + i), *q = xy + 2 * (b + (i + 1 < m ? i + 1 : i + 1 - m)),
                     *r = xy + 2 * (b + (i + 2 < m ? i + 2 : i + 2 - m));
        if (p[0] == q[0] && p[1] == q[1]) return 0;
        const double o = orient(p[0], p[1], q[0], q[1], r[0], r[1]);
        if (o == 0) continue;
        const int t = o > 0 ? 1 : -1;
        if (turn != 0 && t != turn) return 0;
        turn = t;
    }
    /* (three points go each way at most once) */
    if (m > 3 && (reversals(xy, b, e, 0) > 2 || reversals(xy, b, e, 1) > 2)) return 0;
    return turn;
}

/* Whether some edge line of A (turning `turn`) has all of B on its outer side. */
static int edge_separates(const double *xy, int64_t ab, int64_t ae, int turn, int64_t bb, int64_t be)
{
    const int64_t m = ae - ab;
    for (int64_t i = 0; i < m; i++) {
        const double *p = xy + 2 * (ab + i), *q = xy + 2 * (ab + (i + 1 < m ? i + 1 : 0));
        int outside = 1;
        for (int64_t j = bb; j < be && outside; j++)
            outside = turn * orient(p[0], p[1], q[0], q[1], xy[2 * j], xy[2 * j + 1]) <= 0;
        if (outside) return 1;
    }
    return 0;
}

enum { CLIP_ROOM = 2 * SIMPLE_MAX_VERTICES + 8 };

static int clip_sides(const double *in, int m, const double *d, double *out);

/* Clip the convex outline in[0 .. m) to the half-plane where
 * side * orient(a, b, p) >= 0, into out; the new count, or -1 if it would
 * not fit (it cannot, for a convex outline: each line adds one vertex). */
static int clip_line(const double *in, int m, double *out,
                     double ax, double ay, double bx, double by, double side)
{
    if (m > CLIP_ROOM) return -1;
    double d[CLIP_ROOM];  /* each vertex's side, once: every vertex is the end of two edges */
    for (int i = 0; i < m; i++) d[i] = side * orient(ax, ay, bx, by, in[2 * i], in[2 * i + 1]);
    return clip_sides(in, m, d, out);
}

/* Clip the convex outline in[0 .. m) to where d >= 0, d[i] being vertex i's
 * signed distance (in any linear measure) from the line; the new count, or
 * -1 if it would not fit. */
static int clip_sides(const double *in, int m, const double *d, double *out)
{
    int k = 0;
    for (int i = 0; i < m; i++) {
        const int j = i + 1 < m ? i + 1 : 0;
        const double *p = in + 2 * i, *q = in + 2 * j;
        const double dp = d[i], dq = d[j];
        if (k + 2 > CLIP_ROOM) return -1;
        if (dp >= 0) {
            out[2 * k] = p[0];
            out[2 * k + 1] = p[1];
            k++;
        }
        if ((dp >= 0) != (dq >= 0)) {
            /* From the end nearer the line: from the far one, t close to 1
             * would cancel away the digits of a vertex far off. */
            const double *a = fabs(dp) <= fabs(dq) ? p : q, *b = a == p ? q : p;
            const double da = a == p ? dp : dq, db = a == p ? dq : dp;
            const double t = da / (da - db);
            out[2 * k] = a[0] + t * (b[0] - a[0]);
            out[2 * k + 1] = a[1] + t * (b[1] - a[1]);
            k++;
        }
    }
    return k;
}

/* The convex outline xy[b .. e) clipped to the square [x0, x0+size] x
 * [y0, y0+size], into out (CLIP_ROOM points): its count, or -1 if it did
 * not fit. */
static int clip_to_square(const double *xy, int64_t b, int64_t e, double x0, double y0, double size,
                          double *out)
{
    double buf[2 * CLIP_ROOM];
    int m = (int)(e - b);
    memcpy(out, xy + 2 * b, (size_t)m * 2 * sizeof(double));
    const double x1 = x0 + size, y1 = y0 + size;
    int inside = 1;  /* wholly in the square (a mesh's small faces): nothing to cut */
    for (int i = 0; i < m && inside; i++)
        inside = out[2 * i] >= x0 && out[2 * i] <= x1 && out[2 * i + 1] >= y0 && out[2 * i + 1] <= y1;
    if (inside) return m;
    /* Each side in turn, as clip_line would cut along it (bottom, right,
     * top, left, counter-clockwise in +y), with its orientations written
     * out: with one of a side's two coordinate differences zero, the same
     * values but for the sign of a zero (a vertex on the right or the top
     * side gets -0 where clip_line gave +0), which can change the sign of
     * a zero coordinate of the outline, and no area.  A side no vertex is
     * beyond cuts nothing and is passed by (a mesh's face at a pixel's
     * corner crosses one or two). */
    const double w = x1 - x0, hw = y1 - y0;
    double *from = out, *to = buf;
    for (int side = 0; side < 4 && m > 0; side++) {
        if (m > CLIP_ROOM) return -1;
        double d[CLIP_ROOM];
        int beyond = 0;
        for (int i = 0; i < m; i++) {
            const double x = from[2 * i], y = from[2 * i + 1];
            d[i] = side == 0 ? w * (y - y0)
                 : side == 1 ? -(hw * (x - x1))
                 : side == 2 ? (x0 - x1) * (y - y1)
                 : -((y0 - y1) * (x - x0));
            beyond |= !(d[i] >= 0);  /* (and NaN, which clip_sides drops) */
        }
        if (!beyond) continue;
        m = clip_sides(from, m, d, to);
        if (m < 0) return -1;
        double *t = from;
        from = to;
        to = t;
    }
    if (from != out) memcpy(out, from, (size_t)(m > 0 ? m : 0) * 2 * sizeof(double));
    return m;
}

/* The convex outline in[0 .. m) clipped to the convex outline xy[gb .. ge)
 * turning g_turn: their common part, into out (CLIP_ROOM points). */
static int clip_to_outline(const double *in, int m, const double *xy, int64_t gb, int64_t ge,
                           int g_turn, double *out)
{
    double buf[2][2 * CLIP_ROOM];
    const int64_t g_m = ge - gb;
    memcpy(buf[0], in, (size_t)m * 2 * sizeof(double));
    int from = 0;
    for (int64_t i = 0; i < g_m && m > 0; i++) {
        const double *p = xy + 2 * (gb + i), *q = xy + 2 * (gb + (i + 1 < g_m ? i + 1 : 0));
        m = clip_line(buf[from], m, buf[1 - from], p[0], p[1], q[0], q[1], (double)g_turn);
        if (m < 0) return -1;
        from = 1 - from;
    }
    memcpy(out, buf[from], (size_t)(m > 0 ? m : 0) * 2 * sizeof(double));
    return m;
}

/* Area of the outline v[0 .. m), taken about (x0, y0) (a corner of its
 * square: the coordinates are then small, and so is the rounding). */
static double outline_area(const double *v, int m, double x0, double y0)
{
    double twice = 0;
    for (int i = 0; i < m; i++) {
        const int j = i + 1 < m ? i + 1 : 0;
        twice += (v[2 * i] - x0) * (v[2 * j + 1] - y0) - (v[2 * j] - x0) * (v[2 * i + 1] - y0);
    }
    return 0.5 * fabs(twice);
}

enum { MAX_PIECES = 24 };

/* Area of the convex outline v[0 .. m) outside every one of the convex
 * outlines xy[fb[f] .. fe[f]) (turning f_turn[f]); -1 if it took more than
 * MAX_PIECES pieces.  Cutting a convex piece by a convex outline leaves the
 * parts outside each of its edges in turn, which are convex and do not
 * overlap: so the pieces stay convex and their areas add. */
static double area_outside(const double *v, int m, const double *xy, const int64_t *fb,
                           const int64_t *fe, const int *f_turn, int n_fronts, double x0, double y0)
{
    double pieces[2][MAX_PIECES][2 * CLIP_ROOM];
    int counts[2][MAX_PIECES], n_pieces = 1, from = 0;
    memcpy(pieces[0][0], v, (size_t)m * 2 * sizeof(double));
    counts[0][0] = m;
    for (int f = 0; f < n_fronts && n_pieces > 0; f++) {
        const int to = 1 - from;
        int n_to = 0;
        const int64_t g_m = fe[f] - fb[f];
        for (int p = 0; p < n_pieces; p++) {
            double rest[2][2 * CLIP_ROOM];
            int r_m = counts[from][p], r_at = 0;
            memcpy(rest[0], pieces[from][p], (size_t)r_m * 2 * sizeof(double));
            for (int64_t e = 0; e < g_m && r_m > 0; e++) {
                const double *a = xy + 2 * (fb[f] + e), *b = xy + 2 * (fb[f] + (e + 1 < g_m ? e + 1 : 0));
                if (n_to >= MAX_PIECES) return -1;
                /* the part outside this edge is a piece; the rest goes on */
                const int out_m = clip_line(rest[r_at], r_m, pieces[to][n_to], a[0], a[1], b[0], b[1],
                                            -(double)f_turn[f]);
                if (out_m < 0) return -1;
                if (out_m >= 3 && outline_area(pieces[to][n_to], out_m, x0, y0) > 0)
                    counts[to][n_to++] = out_m;
                r_m = clip_line(rest[r_at], r_m, rest[1 - r_at], a[0], a[1], b[0], b[1], (double)f_turn[f]);
                if (r_m < 0) return -1;
                r_at = 1 - r_at;
            }
            /* what is left is inside the front one: hidden */
        }
        n_pieces = n_to;
        from = to;
    }
    double area = 0;
    for (int p = 0; p < n_pieces; p++) area += outline_area(pieces[from][p], counts[from][p], x0, y0);
    return area;
}

/* +1 if polygon i is in front of polygon j all over the convex region
 * v[0 .. m), -1 if j is, 0 if their planes cross inside it.  The planes'
 * difference is linear, so its signs at the corners tell.  A corner where
 * the difference is at most a billionth of its largest in the region
 * counts for neither: there the two meet (a vertex they share, each plane
 * fitted to its own vertices), and the part of the region where the order
 * might differ from the one found is a few billionths of it at most.  Where
 * it is that small at every corner, the exact signs decide, ties going to
 * the lower number, as everywhere else. */
static int depth_order(const ht__coverage *c, int32_t i, int32_t j, const double *v, int m)
{
    double d[2 * CLIP_ROOM], largest = 0;
    for (int k = 0; k < m; k++) {
        d[k] = key_at(c, j, v[2 * k], v[2 * k + 1]) - key_at(c, i, v[2 * k], v[2 * k + 1]);
        largest = ht__fmax(largest, fabs(d[k]));
    }
    const double meeting = 1e-9 * largest;
    int i_ahead = 0, j_ahead = 0;
    for (int k = 0; k < m; k++) {
        i_ahead += d[k] > meeting;
        j_ahead += d[k] < -meeting;
    }
    if (i_ahead && j_ahead) return 0;
    if (i_ahead) return 1;
    if (j_ahead) return -1;
    i_ahead = 0;
    for (int k = 0; k < m; k++) i_ahead += d[k] > 0 || (d[k] == 0 && i < j);
    return i_ahead == m ? 1 : (i_ahead == 0 ? -1 : 0);
}

/* Add the exact areas to c->acc_* if the square is of that kind; else 0.
 * The kind: the candidates are convex, and wherever two overlap (a
 * surrounder overlaps everything), one is in front of the other all over
 * their common part of the square.  Then a candidate is seen in its part of
 * the square less the parts of those in front of it (Catmull's front-to-back
 * clipping): its common parts with them simply subtract where they do not
 * overlap each other, and else it is cut into convex pieces outside them
 * all.  The background has what is left.  A mesh's neighbours meeting edge
 * to edge overlap nowhere, and where they cover the square once between
 * them (covers_once) each is seen in all of its part, with no pair looked
 * at; where a mesh passes in front of itself, the faces behind are cut by
 * the few in front.
 *
 * The depth order is tested at the corners of the common part itself, not
 * of the square: the planes' difference is linear, so its sign there is its
 * sign all over the part.  (At a mesh's silhouette the face in front and
 * the one it hides, beyond the fold, are nearly in one plane, and their
 * planes, extended, often cross somewhere else in the pixel.) */
/* The candidates of a square as areas_that_add sees them. */
typedef struct square_parts {
    double x0, y0, size;
    const int32_t *cand;
    const uint8_t *surrounds;
    int turn[SIMPLE_MAX_CANDIDATES];
    double boxes[4 * SIMPLE_MAX_CANDIDATES];  /* of each one's part: x, y low, then high */
    double part[SIMPLE_MAX_CANDIDATES][2 * CLIP_ROOM];  /* each one's part of the square */
    int part_m[SIMPLE_MAX_CANDIDATES];
    double part_area[SIMPLE_MAX_CANDIDATES];
    double key_lo[SIMPLE_MAX_CANDIDATES], key_hi[SIMPLE_MAX_CANDIDATES];  /* depth keys over it */
    /* Of the pairs of one subset, as bit sets (candidate j is bit j):
     * overlaps[i], the candidates i overlaps; fronts[i], those of them in
     * front of i; common[i][j], the area of i's overlap with j.  A pixel's
     * candidates overlap few others, so only those few pairs are written. */
    uint64_t overlaps[SIMPLE_MAX_CANDIDATES], fronts[SIMPLE_MAX_CANDIDATES];
    double common[SIMPLE_MAX_CANDIDATES][SIMPLE_MAX_CANDIDATES];
} square_parts;

/* (a candidate's bit in a uint64_t) */
typedef char simple_candidates_fit_in_a_bit_set[SIMPLE_MAX_CANDIDATES <= 64 ? 1 : -1];

static inline uint64_t bit(int i)
{
    return (uint64_t)1 << i;
}

/* The area each of the candidates use[0 .. m) is seen in, into seen[], if
 * they alone were in the square; 0 where two of them cut through each other
 * or the pieces do not fit. */
static int seen_areas(const ht__coverage *c, square_parts *sp, const int *use, int m, double *seen)
{
    const int32_t *cand = sp->cand;
    const uint8_t *surrounds = sp->surrounds;
    /* The pairs whose parts' boxes overlap across x, by a sweep over the
     * parts in the order of their left sides: a pixel's faces overlap few
     * of the others.  Each pair is taken the same way round as in the
     * subset's order (the earlier one's part clipped to the other), so the
     * bits do not depend on the sweep. */
    int by_left[SIMPLE_MAX_CANDIDATES], position[SIMPLE_MAX_CANDIDATES], n_parts = 0;
    for (int u = 0; u < m; u++) {
        const int i = use[u];
        sp->overlaps[i] = sp->fronts[i] = 0;
        position[i] = u;
        if (!(sp->part_area[i] > 0)) continue;
        int at = n_parts++;
        for (; at > 0 && sp->boxes[4 * by_left[at - 1]] > sp->boxes[4 * i]; at--) by_left[at] = by_left[at - 1];
        by_left[at] = i;
    }
    for (int a = 0; a < n_parts; a++) {
        const int p = by_left[a];
        for (int b = a + 1; b < n_parts && sp->boxes[4 * by_left[b]] < sp->boxes[4 * p + 2]; b++) {
            const int q = by_left[b];
            const int i = position[p] < position[q] ? p : q, j = i == p ? q : p;
            double overlap[2 * CLIP_ROOM];
            const double *region;  /* the common part, whose corners order them */
            int region_m;
            if (surrounds[i] || surrounds[j]) {  /* the other's part, or the square */
                const int other = surrounds[i] ? j : i;
                region = sp->part[other];
                region_m = sp->part_m[other];
                sp->common[i][j] = sp->part_area[other];
            } else {
                /* (parts whose boxes only touch meet in a line at most) */
                const double *bi = sp->boxes + 4 * i, *bj = sp->boxes + 4 * j;
                if (bi[2] <= bj[0] || bj[2] <= bi[0] || bi[3] <= bj[1] || bj[3] <= bi[1]) continue;
                const int64_t ib = c->offsets[cand[i]], ie = c->offsets[cand[i] + 1];
                const int64_t jb = c->offsets[cand[j]], je = c->offsets[cand[j] + 1];
                if (edge_separates(c->xy, ib, ie, sp->turn[i], jb, je)
                    || edge_separates(c->xy, jb, je, sp->turn[j], ib, ie))
                    continue;
                region_m = clip_to_outline(sp->part[i], sp->part_m[i], c->xy, jb, je, sp->turn[j], overlap);
                if (region_m < 0) return 0;
                sp->common[i][j] = region_m > 0 ? outline_area(overlap, region_m, sp->x0, sp->y0) : 0;
                if (!(sp->common[i][j] > 0)) continue;  /* they meet in a line or a point */
                region = overlap;
            }
            sp->common[j][i] = sp->common[i][j];
            const int order = depth_order(c, cand[i], cand[j], region, region_m);
            if (order == 0) return 0;  /* they cut through each other here: slabs */
            sp->overlaps[i] |= bit(j);
            sp->overlaps[j] |= bit(i);
            if (order > 0) sp->fronts[j] |= bit(i);
            else sp->fronts[i] |= bit(j);
        }
    }
    for (int u = 0; u < m; u++) {
        const int i = use[u];
        double area = sp->part_area[i];
        int fronts[SIMPLE_MAX_CANDIDATES], n_fronts = 0, fronts_overlap = 0, hidden = 0;
        uint64_t listed = 0;
        /* Those in front of it, in the subset's order.  (All of them: where
         * they overlap each other, the sum takes off too much.) */
        for (int w = 0; w < m && sp->fronts[i] && sp->part_area[i] > 0; w++) {
            const int j = use[w];
            if (!(sp->fronts[i] & bit(j))) continue;
            if (surrounds[j]) {
                hidden = 1;  /* all of it is behind a surrounder */
                break;
            }
            fronts_overlap |= (sp->overlaps[j] & listed) != 0;
            listed |= bit(j);
            fronts[n_fronts++] = j;
            area -= sp->common[i][j];
        }
        if (hidden) {
            area = 0;
        } else if (fronts_overlap) {
            /* Those in front overlap each other: the part of i outside all
             * of them, cut out piece by piece. */
            int64_t fb[SIMPLE_MAX_CANDIDATES], fe[SIMPLE_MAX_CANDIDATES];
            int f_turn[SIMPLE_MAX_CANDIDATES];
            for (int f = 0; f < n_fronts; f++) {
                fb[f] = c->offsets[cand[fronts[f]]];
                fe[f] = c->offsets[cand[fronts[f]] + 1];
                f_turn[f] = sp->turn[fronts[f]];
            }
            area = area_outside(sp->part[i], sp->part_m[i], c->xy, fb, fe, f_turn, n_fronts, sp->x0, sp->y0);
            if (area < 0) return 0;  /* too many pieces */
        }
        seen[i] = area;
    }
    return 1;
}

/* --- Faces meeting edge to edge ------------------------------------------ */

/* Whether the segment pq may meet the open square (x0, x1) x (y0, y1): its
 * box overlaps the square's and, unless an end is inside, its line has
 * corners on both sides, or their sides are not known (NaN, from ends some
 * 1e200 off).  (A line within rounding of a corner may be taken as passing
 * it by: near the pixel a sliver of some 1e-30 of it, with ends 1e12 off
 * some 1e-4, far inside the 1e-6 the exact areas are held to.) */
static int may_enter(const double *p, const double *q, double x0, double y0, double x1, double y1)
{
    if (ht__fmax(p[0], q[0]) <= x0 || ht__fmin(p[0], q[0]) >= x1
        || ht__fmax(p[1], q[1]) <= y0 || ht__fmin(p[1], q[1]) >= y1)
        return 0;
    if ((p[0] > x0 && p[0] < x1 && p[1] > y0 && p[1] < y1)
        || (q[0] > x0 && q[0] < x1 && q[1] > y0 && q[1] < y1))
        return 1;
    const double o[4] = {orient(p[0], p[1], q[0], q[1], x0, y0), orient(p[0], p[1], q[0], q[1], x1, y0),
                         orient(p[0], p[1], q[0], q[1], x1, y1), orient(p[0], p[1], q[0], q[1], x0, y1)};
    const int none_below = o[0] >= 0 && o[1] >= 0 && o[2] >= 0 && o[3] >= 0;
    const int none_above = o[0] <= 0 && o[1] <= 0 && o[2] <= 0 && o[3] <= 0;
    return !none_below && !none_above;  /* (a NaN is neither: it may enter) */
}

enum { TILE_MAX_EDGES = 128, TILE_SLOTS = 256 };  /* (slots: a power of two, over twice the edges) */

typedef struct tile_edge {
    uint64_t ends[4];  /* the bits of x, y of the lesser end (by x, then y), then the other's */
    int balance;       /* the times it is run from the lesser end, less those from the other */
} tile_edge;

static inline uint64_t bits_of(double v)
{
    uint64_t u;
    memcpy(&u, &v, sizeof u);
    return u;
}

/* Whether the convex candidates use[0 .. m) (no surrounder; all turning
 * one way) cover every point of the square the same number of times.
 * Their winding numbers there, summed, change only across an edge: crossing
 * an edge run as often one way as the other changes the sum by as much up
 * as down, which is where two faces meet edge to edge.  If every edge that
 * enters the square is so (the very same points, bit for bit, as a mesh's
 * shared vertices give), the sum is the same all over it, and with one turn
 * it counts the faces over each point: their parts' areas add up to that
 * many squares.  (Of two turns, a face and its reverse would cancel.)
 * Edges that differ in a bit, or meet in a T, are not matched: the caller
 * then takes the pixel the longer way. */
static int tiles_square(const ht__coverage *c, const square_parts *sp, const int *use, int m)
{
    tile_edge edges[TILE_MAX_EDGES];
    int16_t slot_edge[TILE_SLOTS];
    memset(slot_edge, 0xff, sizeof slot_edge);  /* -1: empty */
    int n_edges = 0;
    const double x0 = sp->x0, y0 = sp->y0, x1 = x0 + sp->size, y1 = y0 + sp->size;
    for (int u = 0; u < m; u++) {
        const int32_t k = sp->cand[use[u]];
        const int64_t b = c->offsets[k], e = c->offsets[k + 1];
        for (int64_t v = b; v < e; v++) {
            const double *p = c->xy + 2 * v, *q = c->xy + 2 * (v + 1 < e ? v + 1 : b);
            if (!may_enter(p, q, x0, y0, x1, y1)) continue;
            const int from_lesser = p[0] < q[0] || (p[0] == q[0] && p[1] < q[1]);
            const double *lo = from_lesser ? p : q, *hi = from_lesser ? q : p;
            const uint64_t k0 = bits_of(lo[0]), k1 = bits_of(lo[1]), k2 = bits_of(hi[0]),
                           k3 = bits_of(hi[1]);
            const uint64_t mix = 0x9E3779B97F4A7C15u;
            const uint64_t h = ((((k0 * mix) ^ k1) * mix ^ k2) * mix ^ k3) * mix;
            for (unsigned slot = (unsigned)(h >> 56);; slot = (slot + 1) & (TILE_SLOTS - 1)) {
                const int at = slot_edge[slot];
                if (at < 0) {
                    if (n_edges == TILE_MAX_EDGES) return 0;
                    tile_edge *t = &edges[n_edges];
                    t->ends[0] = k0;
                    t->ends[1] = k1;
                    t->ends[2] = k2;
                    t->ends[3] = k3;
                    t->balance = from_lesser ? 1 : -1;
                    slot_edge[slot] = (int16_t)n_edges++;
                    break;
                }
                tile_edge *t = &edges[at];
                if (t->ends[0] == k0 && t->ends[1] == k1 && t->ends[2] == k2 && t->ends[3] == k3) {
                    t->balance += from_lesser ? 1 : -1;
                    break;
                }
            }
        }
    }
    for (int i = 0; i < n_edges; i++)
        if (edges[i].balance != 0) return 0;
    return 1;
}

/* Whether the candidates use[0 .. m) cover the square once, each point of
 * it: none surrounds it, all turn one way, their parts add up to it, and
 * they meet edge to edge in it (tiles_square).  Then they overlap nowhere. */
static int covers_once(const ht__coverage *c, const square_parts *sp, const int *use, int m)
{
    double sum = 0;
    for (int u = 0; u < m; u++) {
        const int i = use[u];
        if (sp->surrounds[i] || sp->turn[i] != sp->turn[use[0]]) return 0;
        sum += sp->part_area[i];
    }
    const double area = sp->size * sp->size;
    return m > 0 && fabs(sum - area) <= 1e-6 * area && tiles_square(c, sp, use, m);
}

/* Whether, of the candidates 0 .. n, those that do not surround the square
 * cover it once (covers_once) and every one that does (there are some) is
 * behind all of them all over the square: their planes compared at its
 * corners, where a linear difference is least, with a margin for the
 * rounding of the keys. */
static int faces_before_surrounders(const ht__coverage *c, const square_parts *sp, int n)
{
    int faces[SIMPLE_MAX_CANDIDATES], n_faces = 0;
    for (int i = 0; i < n; i++)
        if (!sp->surrounds[i]) faces[n_faces++] = i;
    if (n_faces == n || n_faces == 0 || !covers_once(c, sp, faces, n_faces)) return 0;
    const double x1 = sp->x0 + sp->size, y1 = sp->y0 + sp->size;
    const double xs[4] = {sp->x0, x1, x1, sp->x0}, ys[4] = {sp->y0, sp->y0, y1, y1};
    double faces_far = -INFINITY, behind_near = INFINITY, key_size = 0;
    for (int i = 0; i < n; i++) {
        const double *plane = c->planes + 3 * (size_t)sp->cand[i];
        for (int k = 0; k < 4; k++) {
            const double key = key_at(c, sp->cand[i], xs[k], ys[k]);
            if (sp->surrounds[i]) behind_near = ht__fmin(behind_near, key);
            else faces_far = ht__fmax(faces_far, key);
            key_size = ht__fmax(key_size, fabs(plane[0] * xs[k]) + fabs(plane[1] * ys[k]) + fabs(plane[2]));
        }
    }
    return behind_near > faces_far + 1e-12 * key_size;  /* (and not NaN) */
}

/* The areas seen[0 .. n) of cand[] added to c->acc_*, and the background's
 * rest; `covered`, the sum of those over `negligible`.  Less than that is
 * the residue of rounding, where a face's part in front cancels all of it:
 * no fragment for it (nor for the background). */
static int add_seen(ht__coverage *c, const int32_t *cand, const double *seen, int n, double size,
                    double covered)
{
    const double negligible = 1e-12 * size * size;
    for (int i = 0; i < n; i++)
        if (seen[i] > negligible) add(c, cand[i], seen[i]);
    if (size * size - covered > negligible) add(c, -1, size * size - covered);
    return 1;
}

static int areas_that_add(ht__coverage *c, double x0, double y0, double size,
                          const int32_t *cand, const uint8_t *surrounds, int n)
{
    if (n > SIMPLE_MAX_CANDIDATES) return 0;
    square_parts sp_store, *sp = &sp_store;
    sp->x0 = x0;
    sp->y0 = y0;
    sp->size = size;
    sp->cand = cand;
    sp->surrounds = surrounds;
    const double x1 = x0 + size, y1 = y0 + size;
    const double corners[8] = {x0, y0, x1, y0, x1, y1, x0, y1};
    int all[SIMPLE_MAX_CANDIDATES] = {0};  /* (each candidate, in order) */
    for (int i = 0; i < n; i++) {
        all[i] = i;
        const int64_t b = c->offsets[cand[i]], e = c->offsets[cand[i] + 1];
        sp->turn[i] = 0;
        if (surrounds[i]) {
            memcpy(sp->part[i], corners, sizeof corners);
            sp->part_m[i] = 4;
            sp->part_area[i] = size * size;
        } else {
            if (e - b > SIMPLE_MAX_VERTICES) return 0;
            int8_t *turn = &c->turns[cand[i]];  /* (a face is a candidate of a few pixels) */
            if (*turn == TURN_NOT_KNOWN) *turn = (int8_t)convex_turn(c->xy, b, e);
            sp->turn[i] = *turn;
            if (sp->turn[i] == 0) return 0;
            sp->part_m[i] = clip_to_square(c->xy, b, e, x0, y0, size, sp->part[i]);
            if (sp->part_m[i] < 0) return 0;
            sp->part_area[i] = sp->part_m[i] > 0 ? outline_area(sp->part[i], sp->part_m[i], x0, y0) : 0;
        }
    }
    const double negligible = 1e-12 * size * size;
    double seen[SIMPLE_MAX_CANDIDATES], covered = 0;

    /* A mesh's faces meeting edge to edge and covering the square once
     * between them (most of a dense mesh's pixels; tiles_square) overlap
     * nowhere: each is seen in all of its part, with no depth asked.  (Parts
     * that cover it once add up to it; twice, to twice.)  So also where
     * polygons round the square (a wall or a floor behind the mesh) are
     * behind all of those faces all over it. */
    if (covers_once(c, sp, all, n) || faces_before_surrounders(c, sp, n)) {
        for (int i = 0; i < n; i++) {
            seen[i] = surrounds[i] ? 0 : sp->part_area[i];
            covered += seen[i] > negligible ? seen[i] : 0;
        }
        c->edge_to_edge++;
        return add_seen(c, cand, seen, n, size, covered);
    }

    double key_size = 0;  /* of the terms of the keys: their rounding's scale */
    for (int i = 0; i < n; i++) {
        sp->key_lo[i] = INFINITY;
        sp->key_hi[i] = -INFINITY;
        double *box = sp->boxes + 4 * i;
        box[0] = box[1] = INFINITY;
        box[2] = box[3] = -INFINITY;
        const double *plane = c->planes + 3 * (size_t)cand[i];
        for (int v = 0; v < sp->part_m[i]; v++) {
            const double x = sp->part[i][2 * v], y = sp->part[i][2 * v + 1];
            box[0] = ht__fmin(box[0], x);
            box[1] = ht__fmin(box[1], y);
            box[2] = ht__fmax(box[2], x);
            box[3] = ht__fmax(box[3], y);
            const double key = key_at(c, cand[i], x, y);
            sp->key_lo[i] = ht__fmin(sp->key_lo[i], key);
            sp->key_hi[i] = ht__fmax(sp->key_hi[i], key);
            key_size = ht__fmax(key_size, fabs(plane[0] * x) + fabs(plane[1] * y) + fabs(plane[2]));
        }
    }
    /* The front layer: by nearest depth, the first ones whose parts could
     * fill the square, and all that are anywhere nearer than the farthest
     * point of one of those.  If they fill it, the rest are behind them
     * all, everywhere: hidden, whatever they do to each other.  (In a mesh
     * seen at its folds, most of a pixel's faces are there.) */
    int order[SIMPLE_MAX_CANDIDATES] = {0};
    for (int i = 0; i < n; i++) {
        int at = i;
        while (at > 0 && sp->key_lo[order[at - 1]] > sp->key_lo[i]) {
            order[at] = order[at - 1];
            at--;
        }
        order[at] = i;
    }
    int m = 0;
    double sum = 0, farthest = -INFINITY;
    while (m < n && sum < size * size - negligible) {
        sum += sp->part_area[order[m]];
        farthest = ht__fmax(farthest, sp->key_hi[order[m++]]);
    }
    /* (with a margin for the rounding of keys, taken at clipped corners) */
    while (m < n && sp->key_lo[order[m]] <= farthest + 1e-12 * key_size)
        farthest = ht__fmax(farthest, sp->key_hi[order[m++]]);

    int filled = 0;
    if (m < n && covers_once(c, sp, order, m)) {
        /* The front layer covers the square once: a mesh's faces before a
         * wall or a floor, which are then hidden. */
        for (int u = 0; u < m; u++) {
            seen[order[u]] = sp->part_area[order[u]];
            covered += seen[order[u]] > negligible ? seen[order[u]] : 0;
        }
        for (int u = m; u < n; u++) seen[order[u]] = 0;
        filled = 1;
        c->edge_to_edge++;
    } else if (m < n) {
        if (!seen_areas(c, sp, order, m, seen)) return 0;
        for (int u = 0; u < m; u++) covered += seen[order[u]] > negligible ? seen[order[u]] : 0;
        filled = covered >= size * size - negligible;
        for (int u = m; u < n && filled; u++) seen[order[u]] = 0;
    }
    if (!filled) {  /* all of them, then */
        if (!seen_areas(c, sp, order, n, seen)) return 0;
        covered = 0;
        for (int i = 0; i < n; i++) covered += seen[i] > negligible ? seen[i] : 0;
    }
    return add_seen(c, cand, seen, n, size, covered);
}

/* Do the exact shares found add up to the pixel, each in [0, 1]?  To
 * within 1e-6: far below what samples would be off by. */
static int areas_add_up(const ht__coverage *c)
{
    double sum = 0;
    for (int i = 0; i < c->n_acc; i++) {
        const double a = c->acc_area[i];
        if (!(a >= -1e-6 && a <= 1 + 1e-6)) return 0;  /* and not NaN */
        sum += a;
    }
    return fabs(sum - 1) <= 1e-6;
}

int ht__pixel_coverage(ht__coverage *c, int32_t px, int32_t py,
                       const int32_t *cand, const uint8_t *surrounds, int n, int classified)
{
    c->n_acc = 0;
    c->fallbacks = 0;
    c->edge_to_edge = 0;
    const int levels = c->aa == HT_AA_EXACT ? HT_AA_EXACT_FALLBACK : c->aa;
    const double sample = 1.0 / (double)(1 << levels);  /* (exact; ldexp was a call a pixel) */
    if (c->aa == HT_AA_EXACT && n > 2 * c->max_exact_candidates) {
        /* more polygons in one pixel than slabs can afford: 16 x 16 samples */
        c->aa = HT_AA_EXACT_FALLBACK;
        sample_square(c, px, py, 1.0, sample, cand, surrounds, n, 0, classified);
        c->aa = HT_AA_EXACT;
        return 0;
    }
    sample_square(c, px, py, 1.0, sample, cand, surrounds, n, 0, classified);
    if (c->aa == HT_AA_EXACT && !areas_add_up(c)) {
        /* Rounding gone wrong (vertices 1e200 pixels off, whose products
         * overflow): the pixel sampled 16 x 16 instead, whose shares add up
         * to it by construction. */
        c->n_acc = 0;
        c->edge_to_edge = 0;
        c->aa = HT_AA_EXACT_FALLBACK;
        sample_square(c, px, py, 1.0, sample, cand, surrounds, n, 0, classified);
        c->aa = HT_AA_EXACT;
        return 0;
    }
    return c->fallbacks == 0;  /* 0: exact had to sample somewhere */
}

int ht__push_fragment(ht_display_file *out, int32_t x, int32_t y, int32_t polygon, double weight)
{
    if (out->n_fragments >= out->fragments_capacity) return HT_ERR_CAPACITY;
    ht_fragment *f = &out->fragments[out->n_fragments++];
    f->weight = weight;
    f->x = x;
    f->y = y;
    f->polygon = polygon;
    f->unused = 0;
    return HT_OK;
}

int ht__antialias_pixel(ht__coverage *c, int32_t px, int32_t py, int n, int classified,
                        ht_display_file *out, ht_stats *stats)
{
    /* By polygon number: the subdivision's lists come in an order that
     * depends on the path to the pixel (threads take other paths), and the
     * sums below must not. */
    for (int i = 1; i < n; i++) {
        const int32_t k = c->cand[i];
        const uint8_t surrounds = c->cand_surrounds[i];
        int at = i;
        while (at > 0 && c->cand[at - 1] > k) {
            c->cand[at] = c->cand[at - 1];
            c->cand_surrounds[at] = c->cand_surrounds[at - 1];
            at--;
        }
        c->cand[at] = k;
        c->cand_surrounds[at] = surrounds;
    }
    c->tests = 0;
    const int exact = ht__pixel_coverage(c, px, py, c->cand, c->cand_surrounds, n, classified);
    stats->aa_pixels++;
    stats->aa_tests += c->tests;
    if (c->aa == HT_AA_EXACT && !exact) stats->aa_exact_fallbacks++;
    if (c->edge_to_edge > 0) stats->aa_edge_to_edge++;
    for (int i = 0; i < c->n_acc; i++) {
        if (!(c->acc_area[i] > 0)) continue;  /* candidates hidden everywhere in it */
        const int status = ht__push_fragment(out, px, py, c->acc_polygon[i], c->acc_area[i]);
        if (status != HT_OK) return status;
    }
    return HT_OK;
}
