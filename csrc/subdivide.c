/* subdivide.c - Warnock's area subdivision: squares in, display file out. */
#include <math.h>
#include <pthread.h>
#include <string.h>

#include "halftone.h"
#include "internal.h"

#define HT_MAX_SIDE (1 << 24)
#define NO_TAG INT32_MAX

/* The paper's list of polygons, in three parts per level (DATA STRUCTURE):
 *
 *   surround[s_lo .. s_hi)   part 1, surrounders: a stack, so that a
 *                            square's part 1 is its parent's plus those it
 *                            found, pushed on top
 *   list[p_lo .. p_hi)       part 2, polygons intersecting the parent: the
 *                            only ones a square re-tests
 *   list[p_hi .. n)          part 3, disjoint (or shelved as hidden)
 *
 * The per-level pointers (end of part 1, start of part 3) are the arguments
 * of visit().  A square partitions its parent's part 2 in place into
 * [intersecting | surrounding, disjoint or hidden]; that permutes only the
 * parent's own range, so the parent's lists are still valid for the brothers
 * without being restored.  When surrounders hidden behind the front one are
 * shelved, the survivors are copied to the top of the stack, so the parent's
 * part 1 below is untouched for the brothers. */

/* An entry of parts 2 and 3: the polygon with its bounding box, rounded
 * outwards to float, kept beside it so the classification loop reads the
 * list in order instead of chasing indices into a second array. */
typedef struct item {
    float x_min, y_min, x_max, y_max;
    int32_t k;
} item;

typedef struct subdivision {
    const double *xy;
    const int64_t *offsets;
    const double *planes;
    int64_t n;
    int64_t n_listed;         /* the root's list: polygons not left out (ht__holds_a_pixel_centre) */
    item *list;               /* [n] parts 2 and 3 */
    int32_t *surround;        /* [surround_capacity] part 1 stack */
    int64_t surround_capacity;
    int64_t *crossing;        /* [n] end vertex of the one edge crossing the
                                 current square, or -1 for several          */
    int32_t *tag_level;       /* [n] level where one edge was found crossing */
    int64_t *tag_edge;        /* [n] that edge's end vertex                  */
    int8_t *tag_inside;       /* [n] +1: inside is the edge's positive side  */
    const int8_t *orient;     /* [n] shared: a triangle's turn (triangle_turn) */
    int32_t width, height;
    int method, shelve_hidden, one_edge_tags, three_part_list;
    int aa;                   /* ht_options.aa */
    const uint8_t *translucent; /* [n] or NULL: 1 for a polygon others show through */
    double inset;             /* from a square's side to its outermost samples */
    ht__coverage cov;         /* anti-aliasing scratch of this context */
    ht_display_file *out;
    ht_stats *stats;
    int status;
    /* Parallel tiles: squares at this level are not visited but saved as
     * jobs, with a copy of the lists they inherit (-1: visit everything). */
    int frontier_level;
    struct tiles *tiles;
} subdivision;

static int root_levels(int32_t width, int32_t height, int32_t *root_size)
{
    int32_t side = 1, levels = 1;
    while (side < width || side < height) {
        side <<= 1;
        levels++;
    }
    *root_size = side;
    return levels;
}

void ht_default_options(ht_options *options)
{
    options->width = 0;
    options->height = 0;
    options->method = HT_METHOD_QUAD;
    options->shelve_hidden = 1;
    options->one_edge_tags = 1;
    options->three_part_list = 1;
    options->threads = 1;
    options->aa = 0;
}

static int options_valid(const ht_options *o)
{
    return o && o->width >= 1 && o->height >= 1
        && o->width <= HT_MAX_SIDE && o->height <= HT_MAX_SIDE
        && o->method >= HT_METHOD_QUAD && o->method <= HT_METHOD_SCANLINE
        && (o->aa == HT_AA_EXACT || (o->aa >= 0 && o->aa <= 8));
}

static size_t surround_capacity(int64_t n, int32_t levels)
{
    /* Along one root-to-pixel path each polygon is pushed as a new surrounder
     * at most once, and each level copies at most n survivors. */
    return (size_t)n * (size_t)(levels + 1) + 1;
}

/* Scratch of one context, largest alignment first: crossing and tag edges
 * (8 bytes), the item list (4), tag levels and the surrounder stack (4), tag
 * sides (1); see lay_out(). */

/* Nearest floats at or beyond a double, so a float box still holds the polygon. */
static float float_below(double v)
{
    float f = (float)v;
    return (double)f > v ? nextafterf(f, -INFINITY) : f;
}

static float float_above(double v)
{
    float f = (float)v;
    return (double)f < v ? nextafterf(f, INFINITY) : f;
}

/* The sides of the square of centre (cx, cy), half side h, grown by the
 * margin, as the nearest floats within them.  A polygon's float box
 * compares with these as it would with the doubles (no float lies between
 * a side and its float), without being converted. */
typedef struct grown_square {
    float lo_x, hi_x, lo_y, hi_y;
} grown_square;

static grown_square grown(double cx, double cy, double h)
{
    const grown_square g = {float_above(cx - h - HT_SQUARE_MARGIN), float_below(cx + h + HT_SQUARE_MARGIN),
                            float_above(cy - h - HT_SQUARE_MARGIN), float_below(cy + h + HT_SQUARE_MARGIN)};
    return g;
}

static inline double depth_key(const double *plane, double x, double y)
{
    return plane[0] * x + plane[1] * y + plane[2];
}

/* Is polygon q hidden behind front polygon f at every point of the square of
 * centre (cx, cy) and half side h?  The planes are extended: q's key minus
 * f's key is linear, so its minimum over the square is at a corner. */
static inline int hidden_behind(const double *pf, int32_t f, const double *pq, int32_t q,
                                double cx, double cy, double h)
{
    const double da = pq[0] - pf[0], db = pq[1] - pf[1];
    const double lowest = depth_key(pq, cx, cy) - depth_key(pf, cx, cy)
                        - h * (fabs(da) + fabs(db));
    return lowest > 0 || (lowest == 0 && f < q);  /* ties go to the lower number */
}

/* Does the segment a-b meet the closed square of centre c and half side h?
 * Boxes first (comparisons only), then the side of the line the corners are. */
static inline int segment_meets(double ax, double ay, double bx, double by,
                                double cx, double cy, double h)
{
    const double x_lo = ax < bx ? ax : bx, x_hi = ax < bx ? bx : ax;
    const double y_lo = ay < by ? ay : by, y_hi = ay < by ? by : ay;
    if (x_lo > cx + h || x_hi < cx - h || y_lo > cy + h || y_hi < cy - h) return 0;
    const double ex = bx - ax, ey = by - ay;
    const double side = ex * (cy - ay) - ey * (cx - ax);
    return fabs(side) <= h * (fabs(ex) + fabs(ey));
}

static inline int64_t edge_start(const subdivision *s, int32_t k, int64_t end_vertex)
{
    return end_vertex == s->offsets[k] ? s->offsets[k + 1] - 1 : end_vertex - 1;
}

/* Which side of each of its edges a triangle's inside is: +1 the positive
 * side (the side function of segment_meets and tag_one_edge), -1 the
 * negative, 0 not known this way (not a triangle, or one so thin that the
 * sign of its area might be rounding).  Where one edge alone of a simple
 * polygon meets a square and runs right across it, that edge cuts the
 * square in two and no other edge enters it, so one part is wholly inside:
 * the side this gives, with no winding numbers at the corners. */
static int8_t triangle_turn(const double *xy, const int64_t *offsets, int64_t k)
{
    const int64_t b = offsets[k];
    if (offsets[k + 1] - b != 3) return 0;
    const double ux = xy[2 * b + 2] - xy[2 * b], uy = xy[2 * b + 3] - xy[2 * b + 1];
    const double vx = xy[2 * b + 4] - xy[2 * b], vy = xy[2 * b + 5] - xy[2 * b + 1];
    const double cross = ux * vy - uy * vx;
    /* the products' rounding is about 1e-16 of their size: far below this */
    if (!(fabs(cross) > 1e-9 * (fabs(ux * vy) + fabs(uy * vx)))) return 0;
    return cross > 0 ? 1 : -1;
}

static inline int outside_square(double x, double y, double cx, double cy, double h)
{
    return x < cx - h || x > cx + h || y < cy - h || y > cy + h;
}

/* Where one edge alone of polygon k meets the square: are the parts of the
 * square on the edge's positive and negative sides inside k?  `spans`: the
 * edge's end points are both outside the (grown) square, so that it runs
 * right across it and the triangle's turn may tell; else the winding numbers
 * at (px, py), (nx, ny), the corners farthest from the edge on either side.
 * Returns the edge tests spent. */
static inline int corner_insides(const subdivision *s, int32_t k, int spans, double px, double py,
                                 double nx, double ny, int *pos_in, int *neg_in)
{
    if (s->orient[k] && spans) {
        *pos_in = s->orient[k] > 0;
        *neg_in = !*pos_in;
        return 0;
    }
    *pos_in = ht__winding(s->xy, s->offsets[k], s->offsets[k + 1], px, py) != 0;
    *neg_in = ht__winding(s->xy, s->offsets[k], s->offsets[k + 1], nx, ny) != 0;
    return (int)(2 * (s->offsets[k + 1] - s->offsets[k]));
}

/* The full classification, also counting the edges that cross the square (up
 * to two) and giving the first one, for the edge method and the tags. */
static int relation_counting(subdivision *s, int32_t k, const double *bbox,
                             double cx, double cy, double half, int64_t *first_edge,
                             int *crossings)
{
    const double *xy = s->xy;
    const int64_t begin = s->offsets[k], end = s->offsets[k + 1];
    const double h = half + HT_SQUARE_MARGIN;
    *crossings = 2;
    *first_edge = -1;
    if (bbox[0] >= cx - h && bbox[2] <= cx + h && bbox[1] >= cy - h && bbox[3] <= cy + h)
        return HT_INTERSECTING;  /* wholly inside the square: all its edges are */
    int winding = 0, found = 0;
    double ax = xy[2 * (end - 1)], ay = xy[2 * (end - 1) + 1];
    s->stats->edge_tests += end - begin;
    for (int64_t i = begin; i < end; i++) {
        const double bx = xy[2 * i], by = xy[2 * i + 1];
        if (segment_meets(ax, ay, bx, by, cx, cy, h)) {
            if (found++) return HT_INTERSECTING;  /* a second one: not simple */
            *first_edge = i;
        } else {
            winding += ht__crossing(ay, by, cy, (bx - ax) * (cy - ay) - (by - ay) * (cx - ax));
        }
        ax = bx;
        ay = by;
    }
    if (found) {
        *crossings = 1;
        return HT_INTERSECTING;
    }
    return winding != 0 ? HT_SURROUNDING : HT_DISJOINT;
}

/* Tag polygon k, found at this level with exactly one edge crossing the
 * square, with that edge and the side of it that is inside: sub-squares then
 * test that edge alone (DATA STRUCTURE: "tagging each polygon with the level
 * at which the condition was first discovered plus the number of the edge").
 * The sides are told by winding numbers at the square's corners farthest
 * from the edge on either side; no tag if a side has no corner, or if both
 * sides are inside (an outline that overlaps itself). */
static void tag_one_edge(subdivision *s, int32_t k, int64_t e, int level,
                         double cx, double cy, double h)
{
    s->tag_level[k] = NO_TAG;
    if (!s->one_edge_tags || h <= 0) return;
    const int64_t a = edge_start(s, k, e);
    const double ax = s->xy[2 * a], ay = s->xy[2 * a + 1];
    const double ex = s->xy[2 * e] - ax, ey = s->xy[2 * e + 1] - ay;
    double best_pos = 0, best_neg = 0, px = 0, py = 0, nx = 0, ny = 0;
    for (int c = 0; c < 4; c++) {
        const double x = cx + ((c & 1) ? h : -h), y = cy + ((c & 2) ? h : -h);
        const double side = ex * (y - ay) - ey * (x - ax);
        if (side > best_pos) { best_pos = side; px = x; py = y; }
        if (side < best_neg) { best_neg = side; nx = x; ny = y; }
    }
    if (!(best_pos > 0 && best_neg < 0)) return;
    int w_pos, w_neg;
    /* the turn tells only if the edge runs right across the (grown) square:
     * an end point on its boundary means the next edge met it too, though
     * rounding said not */
    const double hg = h + HT_SQUARE_MARGIN;
    const int spans = outside_square(ax, ay, cx, cy, hg)
                   && outside_square(s->xy[2 * e], s->xy[2 * e + 1], cx, cy, hg);
    s->stats->edge_tests += corner_insides(s, k, spans, px, py, nx, ny, &w_pos, &w_neg);
    if (w_pos == w_neg) return;
    s->tag_level[k] = level;
    s->tag_edge[k] = e;
    s->tag_inside[k] = w_pos ? 1 : -1;
}

/* Classify polygon k against the square, through its tag when it has one
 * from an ancestor.  Sets s->crossing[k] for intersecting polygons. */
static inline int classify(subdivision *s, const item *it, int level,
                           double cx, double cy, double h)
{
    const int32_t k = it->k;
    const int64_t n_edges = s->offsets[k + 1] - s->offsets[k];
    if (s->one_edge_tags && s->tag_level[k] < level) {
        /* Tagged at an ancestor on this path: the tag is still true here. */
        const int64_t e = s->tag_edge[k], a = edge_start(s, k, e);
        const double ax = s->xy[2 * a], ay = s->xy[2 * a + 1];
        const double bx = s->xy[2 * e], by = s->xy[2 * e + 1];
        s->stats->edge_tests++;
        s->stats->saved_by_one_edge_tags += n_edges - 1;
        if (segment_meets(ax, ay, bx, by, cx, cy, h + HT_SQUARE_MARGIN)) {
            s->crossing[k] = e;
            return HT_INTERSECTING;
        }
        const double side = (bx - ax) * (cy - ay) - (by - ay) * (cx - ax);
        return (side > 0) == (s->tag_inside[k] > 0) ? HT_SURROUNDING : HT_DISJOINT;
    }
    const double bb[4] = {it->x_min, it->y_min, it->x_max, it->y_max};
    if (s->method != HT_METHOD_EDGE && !s->one_edge_tags) {
        s->stats->edge_tests += n_edges;
        return ht__relation(s->xy, s->offsets[k], s->offsets[k + 1], bb, cx, cy, h);
    }
    int64_t e;
    int crossings;
    const int r = relation_counting(s, k, bb, cx, cy, h, &e, &crossings);
    s->crossing[k] = crossings == 1 ? e : -1;
    if (crossings == 1) tag_one_edge(s, k, e, level, cx, cy, h);
    else s->tag_level[k] = NO_TAG;
    return r;
}

static void emit_rect(subdivision *s, int32_t x, int32_t y, int32_t w, int32_t h, int32_t polygon)
{
    if (x >= s->width || y >= s->height || w <= 0 || h <= 0) return;
    ht_display_file *out = s->out;
    if (out->n_entries >= out->entries_capacity) {
        s->status = HT_ERR_CAPACITY;
        return;
    }
    if (out->layer_counts) out->layer_counts[out->n_entries] = 0;
    ht_entry *e = &out->entries[out->n_entries++];
    e->x = x;
    e->y = y;
    e->w = (x + w <= s->width ? w : s->width - x);   /* clip to the image */
    e->h = (y + h <= s->height ? h : s->height - y);
    e->polygon = polygon;
}

static void emit(subdivision *s, int32_t x, int32_t y, int32_t size, int32_t polygon)
{
    emit_rect(s, x, y, size, size, polygon);
}

/* Share of pixel (i, j)'s area (exact) or samples (aa levels) on the
 * positive side of the line through (px, py) with direction (dx, dy). */
static double positive_share(const subdivision *s, int32_t j, int32_t i,
                             double px, double py, double dx, double dy)
{
    if (s->aa == HT_AA_EXACT) {
        /* the pixel clipped to the half-plane, and its area */
        const double cx[4] = {j, j + 1.0, j + 1.0, j}, cy[4] = {i, i, i + 1.0, i + 1.0};
        double vx[8], vy[8];
        int n = 0;
        for (int c = 0; c < 4; c++) {
            const int d = (c + 1) & 3;
            const double sc = dx * (cy[c] - py) - dy * (cx[c] - px);
            const double sd = dx * (cy[d] - py) - dy * (cx[d] - px);
            if (sc >= 0) { vx[n] = cx[c]; vy[n++] = cy[c]; }
            if ((sc > 0 && sd < 0) || (sc < 0 && sd > 0)) {
                const double t = sc / (sc - sd);
                vx[n] = cx[c] + t * (cx[d] - cx[c]);
                vy[n++] = cy[c] + t * (cy[d] - cy[c]);
            }
        }
        double area = 0;
        for (int k = 0; k < n; k++) {
            const int l = (k + 1) % n;
            area += vx[k] * vy[l] - vx[l] * vy[k];
        }
        return fabs(area) * 0.5;
    }
    /* sample centres on the positive side, counted a row of samples at a time */
    const int samples = 1 << s->aa;
    int64_t count = 0;
    for (int t = 0; t < samples; t++) {
        const double ys = i + (t + 0.5) / samples;
        if (dy == 0) {
            count += dx * (ys - py) > 0 ? samples : 0;
            continue;
        }
        const double x_line = px + dx * (ys - py) / dy;
        /* left of the line is the positive side when dy > 0 */
        double left = ceil((x_line - j) * samples - 0.5);
        if (left < 0) left = 0;
        if (left > samples) left = samples;
        count += dy > 0 ? (int64_t)left : samples - (int64_t)left;
    }
    return (double)count / ((double)samples * samples);
}

static void emit_fragment(subdivision *s, int32_t x, int32_t y, int32_t polygon, double weight)
{
    if (ht__push_fragment(s->out, x, y, polygon, weight) != HT_OK) s->status = HT_ERR_CAPACITY;
}

/* With anti-aliasing, the pixels a one-line square's line passes through
 * get the shares of its two sides: found a row at a time from where the
 * line enters and leaves the row, so the cost goes with the line's length. */
static void line_fragments(subdivision *s, int32_t x0, int32_t y0, int32_t size,
                           double px, double py, double dx, double dy, int32_t pos, int32_t neg)
{
    const int32_t w = x0 + size <= s->width ? size : s->width - x0;
    const int32_t h = y0 + size <= s->height ? size : s->height - y0;
    for (int32_t i = y0; i < y0 + h && s->status == HT_OK; i++) {
        double lo, hi;
        if (dy == 0) {
            if (!(py >= i && py <= i + 1.0)) continue;
            lo = x0;
            hi = x0 + w - 1;
        } else {
            const double xa = px + dx * (i - py) / dy, xb = px + dx * (i + 1.0 - py) / dy;
            lo = floor(ht__fmin(xa, xb));
            hi = floor(ht__fmax(xa, xb));
            if (lo < x0) lo = x0;
            if (hi > x0 + w - 1) hi = x0 + w - 1;
            if (!(lo <= hi)) continue;  /* the line misses the row (or is NaN): no int conversion */
        }
        for (int32_t j = (int32_t)lo; j <= (int32_t)hi; j++) {
            const double share = positive_share(s, j, i, px, py, dx, dy);
            if (!(share > 0 && share < 1)) continue;
            s->stats->aa_pixels++;
            emit_fragment(s, j, i, pos, share);
            emit_fragment(s, j, i, neg, 1.0 - share);
        }
    }
}

/* Emit a square split by the line through (px, py) with direction (dx, dy):
 * `pos` is seen where dx*(y-py) - dy*(x-px) > 0, `neg` where it is < 0. */
static void emit_line(subdivision *s, int32_t x0, int32_t y0, int32_t size,
                      double px, double py, double dx, double dy, int32_t pos, int32_t neg)
{
    if (pos == neg) {
        emit(s, x0, y0, size, pos);
        return;
    }
    if (s->aa != 0) line_fragments(s, x0, y0, size, px, py, dx, dy, pos, neg);
    if (dy == 0) {
        /* A horizontal line splits the square into two rectangles of rows:
         * a row whose centre is above py (y < py) has the sign of -dx. */
        double split = ceil(py - 0.5);
        if (split < y0) split = y0;
        if (split > y0 + size) split = y0 + size;
        const int32_t rows = (int32_t)split - y0;
        const int32_t top = dx > 0 ? neg : pos;
        emit_rect(s, x0, y0, size, rows, top);
        emit_rect(s, x0, y0 + rows, size, size - rows, top == pos ? neg : pos);
        return;
    }
    ht_display_file *out = s->out;
    if (out->n_segments >= out->segments_capacity) {
        s->status = HT_ERR_CAPACITY;
        return;
    }
    ht_segment *g = &out->segments[out->n_segments++];
    g->dx_dy = dx / dy;
    g->x_first = px + dx * ((y0 + 0.5) - py) / dy;
    g->x = x0;
    g->y = y0;
    g->w = (x0 + size <= s->width ? size : s->width - x0);
    g->h = (y0 + size <= s->height ? size : s->height - y0);
    /* Left of the line on a row, the side function has the sign of dy. */
    g->left = dy > 0 ? pos : neg;
    g->right = dy > 0 ? neg : pos;
}

/* The polygon seen over a convex region (vertices (vx, vy)[0 .. nv)) if one
 * polygon is seen over all of it: the nearest at the region's centroid of
 * those that cover the whole region (`full`), provided it is in front of
 * every other one of them and of every polygon that may cover part of it
 * (`partial`) at all the region's vertices, the planes extended.  -1
 * (background) if nothing covers it. */
static int region_front(const subdivision *s, const int32_t *full, int n_full,
                        const int32_t *partial, int n_partial,
                        const double *vx, const double *vy, int nv, int32_t *front)
{
    if (n_full == 0) {
        *front = -1;
        return n_partial == 0;
    }
    double mx = 0, my = 0;
    for (int i = 0; i < nv; i++) {
        mx += vx[i];
        my += vy[i];
    }
    mx /= nv;
    my /= nv;
    int32_t f = full[0];
    double fk = depth_key(s->planes + 3 * (size_t)f, mx, my);
    for (int i = 1; i < n_full; i++) {
        const double key = depth_key(s->planes + 3 * (size_t)full[i], mx, my);
        if (key < fk || (key == fk && full[i] < f)) {
            f = full[i];
            fk = key;
        }
    }
    const double *pf = s->planes + 3 * (size_t)f;
    double f_at[6];
    for (int v = 0; v < nv; v++) f_at[v] = depth_key(pf, vx[v], vy[v]);
    for (int pass = 0; pass < 2; pass++) {
        const int32_t *set = pass ? partial : full;
        const int n_set = pass ? n_partial : n_full;
        for (int i = 0; i < n_set; i++) {
            const int32_t q = set[i];
            if (q == f) continue;
            const double *pq = s->planes + 3 * (size_t)q;
            for (int v = 0; v < nv; v++) {
                const double d = depth_key(pq, vx[v], vy[v]) - f_at[v];
                if (d < 0 || (d == 0 && q < f)) return 0;
            }
        }
    }
    *front = f;
    return 1;
}

/* The two parts of the square on either side of a line: vertices of each
 * (corners on that side plus the points where the line crosses the sides). */
typedef struct halves {
    double px[6], py[6], nx[6], ny[6];
    int n_pos, n_neg;
    int pos_corner, neg_corner;        /* corner farthest on each side, or -1 */
    double cxs[4], cys[4];
} halves;

static void split_square(halves *hv, double cx, double cy, double h,
                         double lx, double ly, double dx, double dy)
{
    double side[4];
    /* corners in cyclic order */
    const double sx[4] = {cx - h, cx + h, cx + h, cx - h};
    const double sy[4] = {cy - h, cy - h, cy + h, cy + h};
    double best_pos = 0, best_neg = 0;
    hv->pos_corner = hv->neg_corner = -1;
    for (int c = 0; c < 4; c++) {
        hv->cxs[c] = sx[c];
        hv->cys[c] = sy[c];
        side[c] = dx * (sy[c] - ly) - dy * (sx[c] - lx);
        if (side[c] > best_pos) { best_pos = side[c]; hv->pos_corner = c; }
        if (side[c] < best_neg) { best_neg = side[c]; hv->neg_corner = c; }
    }
    hv->n_pos = hv->n_neg = 0;
    for (int c = 0; c < 4; c++) {
        const int d = (c + 1) & 3;
        if (side[c] >= 0) { hv->px[hv->n_pos] = sx[c]; hv->py[hv->n_pos++] = sy[c]; }
        if (side[c] <= 0) { hv->nx[hv->n_neg] = sx[c]; hv->ny[hv->n_neg++] = sy[c]; }
        if ((side[c] > 0 && side[d] < 0) || (side[c] < 0 && side[d] > 0)) {
            const double t = side[c] / (side[c] - side[d]);
            const double x = sx[c] + t * (sx[d] - sx[c]), y = sy[c] + t * (sy[d] - sy[c]);
            hv->px[hv->n_pos] = x; hv->py[hv->n_pos++] = y;
            hv->nx[hv->n_neg] = x; hv->ny[hv->n_neg++] = y;
        }
    }
}

/* The edge method's test (VARIATIONS ON THE THEME): is what is seen in the
 * square two regions split by one line?  The line is either the line of
 * intersection of the front surrounder with the one other surrounder not
 * hidden behind it, or the one edge crossing the square of the intersecting
 * polygon nearest at its centre.  Polygons that share that edge exactly (as
 * a mesh's neighbours do) cover one side each; surrounders cover both; every
 * other polygon in the square may cover parts of either, so it must be behind
 * what is seen on each side.  If so, emit the split square and return 1. */
static int one_line(subdivision *s, int32_t x0, int32_t y0, int32_t size,
                    double cx, double cy, double h, int32_t front,
                    const int32_t *visible_surrounders, int n_visible_surrounders,
                    int64_t p_lo, int64_t p_seen)
{
    enum { MAX_SET = 24 };
    if (n_visible_surrounders > 1) return 0;
    if (s->translucent) {  /* translucent polygons are resolved as squares, in layers */
        if (front >= 0 && s->translucent[front]) return 0;
        for (int i = 0; i < n_visible_surrounders; i++)
            if (s->translucent[visible_surrounders[i]]) return 0;
        for (int64_t i = p_lo; i < p_seen; i++)
            if (s->translucent[s->list[i].k]) return 0;
    }
    /* Room for all of part 2 (at most MAX_SET, below) and a surrounder, so
     * that no set runs out partway through the list: which polygon came
     * last would then decide, and threads take the list in other orders. */
    int32_t pos_set[MAX_SET + 1], neg_set[MAX_SET + 1];
    int n_pos = 0, n_neg = 0;
    halves hv;
    double lx, ly, dx, dy;
    double ax = 0, ay = 0, bx = 0, by = 0;   /* the edge's own end points */
    int32_t k0 = -1;
    if (front >= 0 && n_visible_surrounders == 1) {
        /* Two surrounders cutting through each other along key_g = key_f:
         * by construction f is nearer on the positive side, g on the
         * negative, so each is compared only with the partial polygons there
         * (comparing them with each other at the line would be a tie). */
        const int32_t g = visible_surrounders[0];
        pos_set[n_pos++] = front;
        neg_set[n_neg++] = g;
        const double *pf = s->planes + 3 * (size_t)front, *pg = s->planes + 3 * (size_t)g;
        const double da = pg[0] - pf[0], db = pg[1] - pf[1];
        const double norm2 = da * da + db * db;
        if (!(norm2 > 0)) return 0;
        const double d = depth_key(pg, cx, cy) - depth_key(pf, cx, cy);
        lx = cx - d * da / norm2;
        ly = cy - d * db / norm2;
        dx = db;   /* the side function is then key_g - key_f: > 0 where f is nearer */
        dy = -da;
    } else {
        if (n_visible_surrounders > 0 || p_seen == p_lo) return 0;
        if (front >= 0) {
            pos_set[n_pos++] = front;
            neg_set[n_neg++] = front;
        }
        /* The edge of the intersecting polygon nearest at the centre */
        double best = INFINITY;
        for (int64_t i = p_lo; i < p_seen; i++) {
            const int32_t k = s->list[i].k;
            if (s->crossing[k] < 0) continue;
            const double key = depth_key(s->planes + 3 * (size_t)k, cx, cy);
            if (key < best || (key == best && k < k0)) {
                best = key;
                k0 = k;
            }
        }
        if (k0 < 0) return 0;
        const int64_t e0 = s->crossing[k0], a0 = edge_start(s, k0, e0);
        ax = s->xy[2 * a0];
        ay = s->xy[2 * a0 + 1];
        bx = s->xy[2 * e0];
        by = s->xy[2 * e0 + 1];
        lx = ax;
        ly = ay;
        dx = bx - ax;
        dy = by - ay;
    }
    /* The scanner follows the line by its x on each row: that must be a finite
     * number (an edge with a subnormal dy overflows it); else subdivide. */
    if (dy != 0 && !(isfinite(dx / dy) && isfinite(lx + dx * ((y0 + 0.5) - ly) / dy)))
        return 0;
    split_square(&hv, cx, cy, h, lx, ly, dx, dy);

    /* Intersecting polygons with exactly that edge cover one side each (or
     * both); their sides are told by winding numbers at the far corners. */
    int32_t partial[MAX_SET];
    int n_partial = 0;
    if (p_seen - p_lo > MAX_SET) return 0;
    const int spans = k0 >= 0 && outside_square(ax, ay, cx, cy, h + HT_SQUARE_MARGIN)
                      && outside_square(bx, by, cx, cy, h + HT_SQUARE_MARGIN);
    if (k0 >= 0) {
        for (int64_t i = p_lo; i < p_seen; i++) {
            const int32_t k = s->list[i].k;
            const int64_t e = s->crossing[k];
            int same = 0, same_way = 0;
            if (e >= 0) {
                const int64_t a = edge_start(s, k, e);
                const double ux = s->xy[2 * a], uy = s->xy[2 * a + 1];
                const double vx = s->xy[2 * e], vy = s->xy[2 * e + 1];
                same_way = ux == ax && uy == ay && vx == bx && vy == by;
                same = same_way || (ux == bx && uy == by && vx == ax && vy == ay);
            }
            if (!same) {
                partial[n_partial++] = k;
                continue;
            }
            int pos_in, neg_in;
            if (s->orient[k] && spans) {
                /* k's inside is on its edge's positive side; that is the
                 * line's positive side if k runs the edge the same way */
                pos_in = (s->orient[k] > 0) == same_way;
                neg_in = !pos_in;
            } else {
                const int64_t b = s->offsets[k], end = s->offsets[k + 1];
                pos_in = hv.pos_corner >= 0
                    && ht__winding(s->xy, b, end, hv.cxs[hv.pos_corner], hv.cys[hv.pos_corner]) != 0;
                neg_in = hv.neg_corner >= 0
                    && ht__winding(s->xy, b, end, hv.cxs[hv.neg_corner], hv.cys[hv.neg_corner]) != 0;
                s->stats->edge_tests += 2 * (end - b);
            }
            if (hv.pos_corner >= 0 && pos_in) pos_set[n_pos++] = k;
            if (hv.neg_corner >= 0 && neg_in) neg_set[n_neg++] = k;
        }
    } else {
        for (int64_t i = p_lo; i < p_seen; i++) partial[n_partial++] = s->list[i].k;
    }
    int32_t pos = -1, neg = -1;
    if (hv.pos_corner >= 0
        && !region_front(s, pos_set, n_pos, partial, n_partial, hv.px, hv.py, hv.n_pos, &pos))
        return 0;
    if (hv.neg_corner >= 0
        && !region_front(s, neg_set, n_neg, partial, n_partial, hv.nx, hv.ny, hv.n_neg, &neg))
        return 0;
    if (hv.pos_corner < 0) pos = neg;  /* the line only grazes the square */
    if (hv.neg_corner < 0) neg = pos;
    emit_line(s, x0, y0, size, lx, ly, dx, dy, pos, neg);
    s->stats->one_line_squares++;
    return 1;
}

static void save_job(subdivision *s, int level, int32_t x0, int32_t y0, int32_t size,
                     int64_t s_lo, int64_t s_hi, int64_t p_lo, int64_t p_hi, int64_t shelved);

/* --- Transparency ----------------------------------------------------------
 * A translucent polygon hides nothing, so only an opaque surrounder can be a
 * square's front one.  A square is simple in layers when what may be seen in
 * it is translucent surrounders in one front-to-back order over all of it
 * (each hidden behind the one before, the planes extended), in front of the
 * opaque front surrounder (or of nothing); at pixel size, the order at the
 * centre.  Such a record's layers are its polygons front to back, ending
 * with the first opaque one or -1 (background). */

static void emit_layers(subdivision *s, int32_t x0, int32_t y0, int32_t size,
                        const int32_t *layers, int32_t n)
{
    ht_display_file *out = s->out;
    if (out->n_layers + n > out->layers_capacity) {
        s->status = HT_ERR_CAPACITY;
        return;
    }
    emit(s, x0, y0, size, layers[0]);
    if (s->status != HT_OK) return;
    out->layer_counts[out->n_entries - 1] = n;
    memcpy(out->layers + out->n_layers, layers, (size_t)n * sizeof(int32_t));
    out->n_layers += n;
}

static int layered_square(subdivision *s, int32_t x0, int32_t y0, int32_t size,
                          double cx, double cy, double h, int32_t front,
                          const int32_t *visible, int n_visible)
{
    int32_t order[9];
    double keys[9];
    int n = 0;
    for (int i = 0; i < n_visible; i++) {
        const int32_t k = visible[i];
        if (!s->translucent[k]) return 0;
        const double key = depth_key(s->planes + 3 * (size_t)k, cx, cy);
        int j = n++;
        while (j > 0 && (keys[j - 1] > key || (keys[j - 1] == key && order[j - 1] > k))) {
            order[j] = order[j - 1];
            keys[j] = keys[j - 1];
            j--;
        }
        order[j] = k;
        keys[j] = key;
    }
    for (int i = 0; i + 1 < n; i++)
        if (!hidden_behind(s->planes + 3 * (size_t)order[i], order[i],
                           s->planes + 3 * (size_t)order[i + 1], order[i + 1], cx, cy, h))
            return 0;
    if (front >= 0 && !hidden_behind(s->planes + 3 * (size_t)order[n - 1], order[n - 1],
                                     s->planes + 3 * (size_t)front, front, cx, cy, h))
        return 0;
    order[n++] = front;  /* the opaque one behind, or -1 */
    emit_layers(s, x0, y0, size, order, n);
    return 1;
}

/* At pixel size with translucent polygons: all that cover the centre, front
 * to back, down to the first opaque one (a selection, not a sort: usually
 * only a few layers are taken). */
static void pixel_layers(subdivision *s, int32_t x0, int32_t y0,
                         int64_t s_lo, int64_t top, int64_t p_lo, int64_t p_end)
{
    const double cx = x0 + 0.5, cy = y0 + 0.5;
    /* The crossing edges are only read by the square that wrote them: free
     * at pixel size, so they hold the candidates here. */
    int32_t *cand = (int32_t *)s->crossing;
    int64_t m = 0;
    for (int64_t i = s_lo; i < top; i++) cand[m++] = s->surround[i];
    for (int64_t i = p_lo; i < p_end; i++) {
        const int32_t k = s->list[i].k;
        if (ht__winding(s->xy, s->offsets[k], s->offsets[k + 1], cx, cy) != 0) cand[m++] = k;
    }
    int32_t layers[64];
    int32_t n = 0;
    for (;;) {
        int64_t best = -1;
        double best_key = INFINITY;
        for (int64_t i = 0; i < m; i++) {
            if (cand[i] < 0) continue;
            const double key = depth_key(s->planes + 3 * (size_t)cand[i], cx, cy);
            if (best < 0 || key < best_key || (key == best_key && cand[i] < cand[best])) {
                best = i;
                best_key = key;
            }
        }
        if (best < 0) {
            layers[n++] = -1;
            break;
        }
        const int32_t k = cand[best];
        cand[best] = -1;
        layers[n++] = k;
        if (!s->translucent[k]) break;
        if (n == 63) {  /* deeper than anyone can see through: the background */
            layers[n++] = -1;
            break;
        }
    }
    if (n == 1 || (n >= 1 && layers[0] >= 0 && !s->translucent[layers[0]])) {
        emit(s, x0, y0, 1, layers[0]);  /* opaque in front, or nothing */
        return;
    }
    emit_layers(s, x0, y0, 1, layers, n);
}

/* The polygon nearest at (cx, cy) of the surrounders surround[s_lo .. s_hi)
 * (which cover it) and the list items [p_lo, p_hi) that do (tested by their
 * winding number, and only when their box holds the point and they are
 * nearer than the best so far); -1 if none.  Ties go to the lower number. */
static int32_t nearest_at(subdivision *s, int64_t s_lo, int64_t s_hi, int64_t p_lo, int64_t p_hi,
                          double cx, double cy)
{
    int32_t best = -1;
    double best_key = INFINITY;
    for (int64_t i = s_lo; i < s_hi; i++) {
        const int32_t k = s->surround[i];
        const double key = depth_key(s->planes + 3 * (size_t)k, cx, cy);
        if (best < 0 || key < best_key || (key == best_key && k < best)) {
            best = k;
            best_key = key;
        }
    }
    /* (as in visit: the centre as the floats either side, the boxes as they are) */
    const float cx_above = float_above(cx), cx_below = float_below(cx);
    const float cy_above = float_above(cy), cy_below = float_below(cy);
    for (int64_t i = p_lo; i < p_hi; i++) {
        const item *it = &s->list[i];
        if (it->x_max < cx_above || it->x_min > cx_below || it->y_max < cy_above || it->y_min > cy_below) continue;
        const int32_t k = it->k;
        const double key = depth_key(s->planes + 3 * (size_t)k, cx, cy);
        if (best >= 0 && (key > best_key || (key == best_key && k > best))) continue;
        s->stats->edge_tests += s->offsets[k + 1] - s->offsets[k];
        if (ht__winding(s->xy, s->offsets[k], s->offsets[k + 1], cx, cy) != 0) {
            best = k;
            best_key = key;
        }
    }
    return best;
}

static void antialias(subdivision *s, int32_t x0, int32_t y0,
                      int64_t s_lo, int64_t top, int64_t p_lo, int64_t p_seen)
{
    ht__coverage *c = &s->cov;
    int n = 0;
    for (int64_t i = s_lo; i < top; i++) {
        c->cand[n] = s->surround[i];
        c->cand_surrounds[n++] = 1;
    }
    for (int64_t i = p_lo; i < p_seen; i++) {
        c->cand[n] = s->list[i].k;
        c->cand_surrounds[n++] = 0;
    }
    emit(s, x0, y0, 1, nearest_at(s, s_lo, top, p_lo, p_seen, x0 + 0.5, y0 + 0.5));
    /* (classified against this very square just now, in visit) */
    const int status = ht__antialias_pixel(c, x0, y0, n, 1, s->out, s->stats);
    if (status != HT_OK) s->status = status;
}

static void visit(subdivision *s, int level, int32_t x0, int32_t y0, int32_t size,
                  int64_t s_lo, int64_t s_hi, int64_t p_lo, int64_t p_hi, int64_t shelved)
{
    if (s->status != HT_OK) return;
    if (level == s->frontier_level) {
        save_job(s, level, x0, y0, size, s_lo, s_hi, p_lo, p_hi, shelved);
        return;
    }
    ht_stats *stats = s->stats;
    stats->squares_per_level[level]++;
    stats->polygons_per_level[level] += (s_hi - s_lo) + (p_hi - p_lo);
    stats->saved_by_three_part_list += s->n_listed - (p_hi - p_lo);
    stats->saved_by_shelving += shelved;
    item *list = s->list;
    int32_t *surround = s->surround;

    /* What is seen is sampled at pixel centres, so a polygon is classified
     * against the square the square's pixel centres span (half side
     * size/2 - 1/2; at pixel size, the centre itself): an edge that passes
     * between the centres and the square's boundary changes no pixel, and an
     * edge on a square boundary does not force subdivision down to pixels. */
    const double cx = x0 + 0.5 * size, cy = y0 + 0.5 * size, h = 0.5 * size - s->inset;

    /* A pixel: no need to sort its polygons into three parts, only to find
     * the nearest one covering its centre.  Its surrounders cover it; of the
     * rest, a polygon is tested for the centre (its winding number) only if
     * its box holds the centre and it is nearer than the best so far. */
    if (size == 1 && s->aa == 0 && !s->translucent) {
        stats->classification_tests += p_hi - p_lo;
        emit(s, x0, y0, 1, nearest_at(s, s_lo, s_hi, p_lo, p_hi, cx, cy));
        return;
    }

    /* Classify the parent's intersecting polygons against the square */
    int64_t p_end = p_hi, top = s_hi;
    /* (as floats: four conversions a polygon a square fewer) */
    const grown_square g = grown(cx, cy, h);
    const float lo_x = g.lo_x, hi_x = g.hi_x, lo_y = g.lo_y, hi_y = g.hi_y;
    stats->classification_tests += p_hi - p_lo;
    for (int64_t i = p_lo; i < p_end;) {
        const item it = list[i];
        int r;
        if (it.x_max < lo_x || it.x_min > hi_x || it.y_max < lo_y || it.y_min > hi_y) {
            r = HT_DISJOINT;  /* the common case, decided here from the list alone */
        } else if (it.x_min >= lo_x && it.x_max <= hi_x && it.y_min >= lo_y && it.y_max <= hi_y) {
            /* Wholly inside, as classify would find first, but without its
             * reads of the polygon's arrays: the next common case, a mesh's
             * small polygons in the squares above them.  (No tag can apply:
             * a tag means one edge alone meets an ancestor.) */
            s->crossing[it.k] = -1;
            s->tag_level[it.k] = NO_TAG;
            i++;
            continue;
        } else {
            r = classify(s, &it, level, cx, cy, h);
        }
        if (r == HT_INTERSECTING) {
            i++;
            continue;
        }
        if (r == HT_SURROUNDING) surround[top++] = it.k;  /* onto the tail of part 1 */
        list[i] = list[--p_end];                         /* onto the head of part 3 */
        list[p_end] = it;
    }

    /* Nothing in the square: background */
    if (top == s_lo && p_end == p_lo) {
        emit(s, x0, y0, size, -1);
        return;
    }

    /* A pixel with translucent polygons: its layers at the centre.  (With
     * anti-aliasing the pixel may still be simple over its samples: below.) */
    if (size == 1 && s->aa == 0 && s->translucent) {
        pixel_layers(s, x0, y0, s_lo, top, p_lo, p_end);
        return;
    }

    /* Is there a surrounder in front of everything else in the square? */
    int32_t front = -1;
    int64_t p_seen = p_end;            /* part 2 not hidden: [p_lo, p_seen) */
    enum { MAX_VISIBLE = 8 };
    int32_t visible[MAX_VISIBLE];      /* surrounders not hidden, but the front one */
    int n_visible = 0;
    int64_t n_surround_visible = 0;
    if (top > s_lo) {
        /* The only candidate is the surrounder nearest at the centre: one in
         * front at all four corners is also in front at their mean.  Only an
         * opaque polygon hides what is behind it. */
        double front_key = INFINITY;
        for (int64_t i = s_lo; i < top; i++) {
            const int32_t k = surround[i];
            if (s->translucent && s->translucent[k]) continue;
            const double key = depth_key(s->planes + 3 * (size_t)k, cx, cy);
            if (front < 0 || key < front_key || (key == front_key && k < front)) {
                front = k;
                front_key = key;
            }
        }
    }
    if (front < 0 && top > s_lo) {
        /* translucent surrounders only: nothing is hidden */
        for (int64_t i = s_lo; i < top; i++) {
            if (n_visible < MAX_VISIBLE) visible[n_visible] = surround[i];
            n_visible++;
        }
        n_surround_visible = top - s_lo;
    } else if (front >= 0) {
        const double *pf = s->planes + 3 * (size_t)front;

        /* Part 2 polygons hidden behind it go to the end of part 2 */
        for (int64_t i = p_lo; i < p_seen;) {
            const item it = list[i];
            stats->depth_tests++;
            if (hidden_behind(pf, front, s->planes + 3 * (size_t)it.k, it.k, cx, cy, h)) {
                list[i] = list[--p_seen];
                list[p_seen] = it;
            } else {
                i++;
            }
        }
        /* ... and the surrounders hidden behind it */
        for (int64_t i = s_lo; i < top; i++) {
            const int32_t k = surround[i];
            if (k == front) continue;
            stats->depth_tests++;
            if (!hidden_behind(pf, front, s->planes + 3 * (size_t)k, k, cx, cy, h)) {
                if (n_visible < MAX_VISIBLE) visible[n_visible] = k;
                n_visible++;
                n_surround_visible++;
            }
        }

        if (p_seen == p_lo && n_surround_visible == 0) {
            emit(s, x0, y0, size, front);  /* the front surrounder fills the square */
            return;
        }
        if (s->shelve_hidden && s->three_part_list) {
            const int64_t hidden = (p_end - p_seen) + (top - s_lo - 1 - n_surround_visible);
            stats->polygons_shelved += hidden;
            shelved += p_end - p_seen;
            p_end = p_seen;
            if (n_surround_visible + 1 < top - s_lo) {
                /* Copy the survivors above the stack top; the parent's part 1
                 * below stays as it was for the brothers. */
                const int64_t base = top;
                if (base + n_surround_visible + 1 > s->surround_capacity) {
                    s->status = HT_ERR_SCRATCH;
                    return;
                }
                int64_t n = base;
                for (int64_t i = s_lo; i < top; i++) {
                    const int32_t k = surround[i];
                    if (k == front || !hidden_behind(pf, front, s->planes + 3 * (size_t)k,
                                                     k, cx, cy, h))
                        surround[n++] = k;
                }
                s_lo = base;
                top = n;
            }
        }
    }

    /* Translucent surrounders in one order over the whole square, in front
     * of the opaque one (or of nothing): the square is simple, in layers */
    if (s->translucent && p_seen == p_lo && n_surround_visible > 0 && n_visible <= MAX_VISIBLE
        && layered_square(s, x0, y0, size, cx, cy, h, front, visible, n_visible))
        return;

    /* The edge method: one line through the square is simple enough too */
    if (s->method == HT_METHOD_EDGE && n_visible <= MAX_VISIBLE
        && one_line(s, x0, y0, size, cx, cy, h, front, visible, n_visible, p_lo, p_seen))
        return;

    /* Anti-aliasing: a pixel still complex gets the polygon at its centre
     * for the map, and the share of its area each polygon is seen in. */
    if (size == 1) {
        antialias(s, x0, y0, s_lo, top, p_lo, p_seen);
        return;
    }

    /* Otherwise split into four, in prefix order, skipping those off the image */
    const int32_t half = size / 2;
    for (int q = 0; q < 4; q++) {
        const int32_t x = x0 + (q & 1) * half, y = y0 + (q >> 1) * half;
        if (x >= s->width || y >= s->height) continue;
        if (s->three_part_list)
            visit(s, level + 1, x, y, half, s_lo, top, p_lo, p_end, shelved);
        else  /* without inherited lists every polygon is tested again */
            visit(s, level + 1, x, y, half, top, top, 0, s->n_listed, 0);
    }
}

/* Polygons a thread takes at the least in checking and listing the root's:
 * fewer are done sooner than a thread starts. */
enum { SETUP_MIN_SHARE = 16384 };

/* One run of the polygons checked: its offsets, then (if they are good)
 * its points and planes. */
typedef struct check_share {
    const ht_polygons *polygons;
    int64_t k_begin, k_end;
    int status;
} check_share;

static void *check_run(void *arg)
{
    check_share *c = arg;
    const ht_polygons *p = c->polygons;
    c->status = HT_OK;
    for (int64_t k = c->k_begin; k < c->k_end; k++) {
        const int64_t b = p->offsets[k], e = p->offsets[k + 1];
        /* (e - b could overflow; a run's first b is the run before's last e,
         * so checked here too, whatever that run found) */
        if (b < 0 || e > p->n_vertices || e < 3 || b > e - 3) {
            c->status = HT_ERR_OFFSETS;
            return NULL;
        }
    }
    if (c->k_end > c->k_begin) {
        const int64_t vb = p->offsets[c->k_begin], ve = p->offsets[c->k_end];
        if (!ht__all_finite(p->xy + 2 * vb, 2 * (ve - vb))
            || !ht__all_finite(p->planes + 3 * c->k_begin, 3 * (c->k_end - c->k_begin)))
            c->status = HT_ERR_NONFINITE;
    }
    return NULL;
}

int ht__check_polygons(const ht_polygons *polygons, int32_t threads)
{
    const int64_t n = polygons->n_polygons;
    if (n < 0 || n > INT32_MAX || polygons->n_vertices < 0) return HT_ERR_ARGUMENT;
    if (n > 0 && (!polygons->xy || !polygons->offsets || !polygons->planes))
        return HT_ERR_ARGUMENT;
    if (n > 0 && polygons->offsets[0] != 0) return HT_ERR_OFFSETS;
    /* In runs on the threads for a big scene; a bad offset anywhere is
     * reported before a number that is not finite, as one pass would. */
    if (threads < 1 || n < (int64_t)threads * SETUP_MIN_SHARE) threads = 1;
    if (threads > HT_MAX_THREADS) threads = HT_MAX_THREADS;
    check_share shares[HT_MAX_THREADS];
    for (int32_t t = 0; t < threads; t++) {
        shares[t].polygons = polygons;
        shares[t].k_begin = n * t / threads;  /* (n <= INT32_MAX: no overflow) */
        shares[t].k_end = n * (t + 1) / threads;
    }
    ht__run_threads(threads, check_run, shares, sizeof shares[0]);
    int status = HT_OK;
    for (int32_t t = 0; t < threads; t++)
        if (shares[t].status == HT_ERR_OFFSETS || (status == HT_OK && shares[t].status != HT_OK))
            status = shares[t].status;
    return status;
}

/* --- Parallel tiles -----------------------------------------------------
 *
 * The squares of one level are independent once their inherited lists are
 * known.  With threads, the subdivision first runs down to a frontier level,
 * saving each frontier square as a job with a copy of what it inherits (its
 * part 1 and part 2, their tags, the shelved count); threads then run the
 * jobs, each writing its records to a region of its own, and the records
 * are put back in prefix order.  Every job computes exactly what the single
 * thread would, so the display file is the same record for record. */

typedef struct job {
    int32_t x0, y0, size, level;
    int64_t n_items, n_surround, shelved;
    int64_t n_boxed_out;                       /* of its parent's part 2, left out (save_job) */
    item *items;
    int32_t *tag_level;
    int64_t *tag_edge;
    int8_t *tag_inside;
    int32_t *surround;
    int64_t entries_before, segments_before;   /* frontier-phase records before it */
    int64_t fragments_before;                  /* ... and fragments (one-line squares') */
    int64_t offset, capacity;                  /* its region of the output arrays */
    int64_t fragment_offset, fragment_capacity;
    int64_t n_entries, n_segments, n_fragments;
    ht_stats stats;
    int status;
} job;

typedef struct tiles {
    job *jobs;
    int64_t n_jobs, max_jobs, n;
    item *item_pool;
    int32_t *level_pool, *surround_pool;
    int64_t *edge_pool;
    int8_t *inside_pool;
    int64_t reserve;                           /* records kept for the frontier phase */
    const subdivision *proto;
    char *thread_scratch;
    size_t per_thread;
    ht_display_file *final_out;
    int64_t next_job;
    int64_t *order;                            /* the jobs, dearest first (run_tiles) */
    pthread_mutex_t lock;
} tiles;

static int frontier_for(int32_t threads, int32_t levels)
{
    if (threads <= 1) return -1;
    int t = 1;
    while ((1 << (2 * t)) < 4 * threads) t++;  /* about four jobs a thread */
    return t <= levels - 3 ? t : -1;           /* too small an image: one thread */
}

static size_t per_thread_scratch(int64_t n, int32_t levels, int aa)
{
    const size_t m = (size_t)n;
    /* the last int8_t: the triangles' turns, kept in the first context's block */
    size_t bytes = m * (2 * sizeof(int64_t) + sizeof(item) + sizeof(int32_t) + 2 * sizeof(int8_t))
                 + surround_capacity(n, levels) * sizeof(int32_t);
    bytes = (bytes + 15) & ~(size_t)15;
    return bytes + ht__coverage_scratch_size(n, aa);
}

static int64_t frontier_reserve(int frontier)
{
    /* at most one record per square above the frontier; a split square two */
    int64_t squares = 0;
    for (int l = 0; l < frontier; l++) squares += (int64_t)1 << (2 * l);
    return 2 * squares;
}

static size_t tiles_scratch(int64_t n, int frontier)
{
    const size_t jobs = (size_t)1 << (2 * frontier), m = (size_t)n;
    return jobs * (sizeof(job) + sizeof(int64_t))
         + jobs * m * (sizeof(item) + sizeof(int64_t) + 2 * sizeof(int32_t) + sizeof(int8_t))
         + (size_t)frontier_reserve(frontier) * (sizeof(ht_entry) + sizeof(ht_segment)) + 64;
}

static int32_t effective_threads(const ht_options *o)
{
    return o->threads < 1 ? 1 : (o->threads > 64 ? 64 : o->threads);
}

size_t ht_subdivide_scratch_size(const ht_polygons *polygons, const ht_options *options)
{
    if (!polygons || !options_valid(options)) return 0;
    const int64_t n = polygons->n_polygons;
    if (n < 0 || n > INT32_MAX || polygons->n_vertices < 0) return 0;
    if (options->method == HT_METHOD_SCANLINE)
        return ht__scanline_scratch_size(n, polygons->n_vertices, options);
    int32_t root;
    const int32_t levels = root_levels(options->width, options->height, &root);
    const int32_t threads = effective_threads(options);
    const int frontier = frontier_for(threads, levels);
    if (frontier < 0) return per_thread_scratch(n, levels, options->aa);
    return (size_t)(threads + 1) * per_thread_scratch(n, levels, options->aa)
         + tiles_scratch(n, frontier);
}

int64_t ht_display_file_capacity(const ht_options *options)
{
    if (!options_valid(options)) return 0;
    const int64_t pixels = (int64_t)options->width * options->height;
    if (options->method == HT_METHOD_SCANLINE) return pixels;
    int32_t root;
    const int frontier = frontier_for(effective_threads(options),
                                      root_levels(options->width, options->height, &root));
    return frontier < 0 ? pixels : pixels + frontier_reserve(frontier);
}

/* Point a context's private arrays into its scratch block. */
static void lay_out(subdivision *s, char *scratch, int32_t levels)
{
    const int64_t n = s->n;
    s->crossing = (int64_t *)scratch;
    s->tag_edge = s->crossing + n;
    s->list = (item *)(s->tag_edge + n);
    s->tag_level = (int32_t *)(s->list + n);
    s->surround = s->tag_level + n;
    s->surround_capacity = (int64_t)surround_capacity(n, levels);
    s->tag_inside = (int8_t *)(s->surround + s->surround_capacity);
    if (s->aa != 0) {
        const size_t used = per_thread_scratch(n, levels, 0);
        ht__coverage_lay_out(&s->cov, scratch + used, n, s->aa);
        s->cov.xy = s->xy;
        s->cov.offsets = s->offsets;
        s->cov.planes = s->planes;
    }
}

static void save_job(subdivision *s, int level, int32_t x0, int32_t y0, int32_t size,
                     int64_t s_lo, int64_t s_hi, int64_t p_lo, int64_t p_hi, int64_t shelved)
{
    tiles *t = s->tiles;
    if (t->n_jobs >= t->max_jobs) {
        s->status = HT_ERR_SCRATCH;
        return;
    }
    job *j = &t->jobs[t->n_jobs];
    const int64_t slot = t->n_jobs++ * t->n;
    j->x0 = x0;
    j->y0 = y0;
    j->size = size;
    j->level = level;
    j->n_surround = s_hi - s_lo;
    j->shelved = shelved;
    j->items = t->item_pool + slot;
    j->tag_level = t->level_pool + slot;
    j->tag_edge = t->edge_pool + slot;
    j->tag_inside = t->inside_pool + slot;
    j->surround = t->surround_pool + slot;
    /* Only the parent's part 2 whose boxes meet the square: the rest its
     * visit would find disjoint by their boxes alone, first thing (and
     * counted as tested in run_job, as they would have been).  The job is
     * then copied, twice, and ordered by the polygons it has in fact.
     * Without the three-part list its descendants test every polygon, and
     * get them all. */
    j->n_items = 0;
    if (s->three_part_list) {
        const grown_square g = grown(x0 + 0.5 * size, y0 + 0.5 * size, 0.5 * size - s->inset);
        for (int64_t i = p_lo; i < p_hi; i++) {
            const item *it = &s->list[i];
            if (!(it->x_max < g.lo_x || it->x_min > g.hi_x || it->y_max < g.lo_y || it->y_min > g.hi_y))
                j->items[j->n_items++] = *it;
        }
    } else {
        memcpy(j->items, s->list + p_lo, (size_t)(p_hi - p_lo) * sizeof(item));
        j->n_items = p_hi - p_lo;
    }
    j->n_boxed_out = (p_hi - p_lo) - j->n_items;
    memcpy(j->surround, s->surround + s_lo, (size_t)j->n_surround * sizeof(int32_t));
    for (int64_t i = 0; i < j->n_items; i++) {
        const int32_t k = j->items[i].k;
        j->tag_level[i] = s->tag_level[k];
        j->tag_edge[i] = s->tag_edge[k];
        j->tag_inside[i] = s->tag_inside[k];
    }
    j->entries_before = s->out->n_entries;
    j->segments_before = s->out->n_segments;
    j->fragments_before = s->out->n_fragments;
    const int64_t w = x0 + size <= s->width ? size : s->width - x0;
    const int64_t h = y0 + size <= s->height ? size : s->height - y0;
    j->capacity = w * h;
}

static void run_job(tiles *t, job *j, char *scratch)
{
    subdivision s = *t->proto;
    int32_t root;
    lay_out(&s, scratch, root_levels(s.width, s.height, &root));
    for (int64_t i = 0; i < j->n_items; i++) {
        const int32_t k = j->items[i].k;
        s.list[i] = j->items[i];
        s.tag_level[k] = j->tag_level[i];
        s.tag_edge[k] = j->tag_edge[i];
        s.tag_inside[k] = j->tag_inside[i];
    }
    memcpy(s.surround, j->surround, (size_t)j->n_surround * sizeof(int32_t));
    ht_display_file region;
    memset(&region, 0, sizeof region);  /* no layers: translucency runs on one thread */
    region.entries = t->final_out->entries + j->offset;
    region.entries_capacity = j->capacity;
    region.n_entries = 0;
    region.segments = t->final_out->segments ? t->final_out->segments + j->offset : NULL;
    region.segments_capacity = t->final_out->segments ? j->capacity : 0;
    region.n_segments = 0;
    region.fragments = t->final_out->fragments ? t->final_out->fragments + j->fragment_offset : NULL;
    region.fragments_capacity = t->final_out->fragments ? j->fragment_capacity : 0;
    region.n_fragments = 0;
    memset(&j->stats, 0, sizeof j->stats);
    s.out = &region;
    s.stats = &j->stats;
    s.status = HT_OK;
    s.frontier_level = -1;
    s.tiles = NULL;
    j->stats.classification_tests += j->n_boxed_out;  /* (save_job) */
    j->stats.polygons_per_level[j->level] += j->n_boxed_out;
    j->stats.saved_by_three_part_list -= j->n_boxed_out;
    visit(&s, j->level, j->x0, j->y0, j->size, 0, j->n_surround, 0, j->n_items, j->shelved);
    j->n_entries = region.n_entries;
    j->n_segments = region.n_segments;
    j->n_fragments = region.n_fragments;
    j->status = s.status;
}

typedef struct worker {
    tiles *t;
    char *scratch;
} worker;

static void *work(void *arg)
{
    worker *w = arg;
    tiles *t = w->t;
    for (;;) {
        pthread_mutex_lock(&t->lock);
        const int64_t i = t->next_job++;
        pthread_mutex_unlock(&t->lock);
        if (i >= t->n_jobs) return NULL;
        run_job(t, &t->jobs[t->order[i]], w->scratch);
    }
}

void ht__add_stats(ht_stats *into, const ht_stats *from)
{
    for (int l = 0; l < 32; l++) {
        into->squares_per_level[l] += from->squares_per_level[l];
        into->polygons_per_level[l] += from->polygons_per_level[l];
    }
    into->classification_tests += from->classification_tests;
    into->edge_tests += from->edge_tests;
    into->depth_tests += from->depth_tests;
    into->polygons_shelved += from->polygons_shelved;
    into->saved_by_three_part_list += from->saved_by_three_part_list;
    into->saved_by_shelving += from->saved_by_shelving;
    into->saved_by_one_edge_tags += from->saved_by_one_edge_tags;
    into->one_line_squares += from->one_line_squares;
    into->aa_pixels += from->aa_pixels;
    into->aa_tests += from->aa_tests;
    into->aa_exact_fallbacks += from->aa_exact_fallbacks;
    into->aa_edge_to_edge += from->aa_edge_to_edge;
}

/* What a job is expected to cost: the polygons it holds. */
static int64_t job_cost(const job *j)
{
    return j->n_items + j->n_surround;
}

/* Run the saved jobs on threads and put every record back in prefix order.
 * The frontier phase's fragments (from one-line squares above the
 * frontier, with anti-aliasing) are the last nf of out->fragments. */
static int run_tiles(tiles *t, int32_t threads, const ht_display_file *frontier_out,
                     ht_display_file *out, ht_stats *stats)
{
    const int64_t nf = frontier_out->n_fragments;
    const ht_fragment *frontier_fragments = nf ? out->fragments + out->fragments_capacity - nf : NULL;
    int64_t offset = t->reserve, fragment_offset = nf;
    /* Fragments: each job a share of the room by its pixels and the
     * polygons it inherits, after room for the frontier's fragments to be
     * put between them (so that no job's are written over before they are
     * moved) and before where those wait.  A tile along a mesh's silhouette
     * holds a few fragments for each small face there, more than its
     * pixels' share, and a job that runs out of room has the whole
     * subdivision run again with more (kernel.subdivide). */
    const int64_t room = out->fragments ? out->fragments_capacity - 2 * nf : 0;
    int64_t weights = 0;
    for (int64_t i = 0; i < t->n_jobs; i++) weights += t->jobs[i].capacity + t->jobs[i].n_items;
    for (int64_t i = 0; i < t->n_jobs; i++) {
        job *j = &t->jobs[i];
        j->offset = offset;
        offset += j->capacity;
        j->fragment_offset = fragment_offset;
        j->fragment_capacity = room > 0 && weights > 0
            ? (int64_t)((double)room * (double)(j->capacity + j->n_items) / (double)weights)
            : 0;
        /* (a share rounded up, once room x weight passes 2^53, stays in the room) */
        if (j->fragment_capacity > nf + room - fragment_offset)
            j->fragment_capacity = nf + room - fragment_offset > 0 ? nf + room - fragment_offset : 0;
        fragment_offset += j->fragment_capacity;
    }
    if (offset > out->entries_capacity || (out->segments && offset > out->segments_capacity))
        return HT_ERR_CAPACITY;
    /* Dearest first, by the polygons each has (then in prefix order), so
     * that no thread is left with a large one at the end while the others
     * wait: the tiles over a mesh's middle hold most of it.  Records are
     * put back in prefix order below, whichever thread ran what. */
    for (int64_t i = 0; i < t->n_jobs; i++) {
        const int64_t cost = job_cost(&t->jobs[i]);
        int64_t at = i;
        while (at > 0 && job_cost(&t->jobs[t->order[at - 1]]) < cost) {
            t->order[at] = t->order[at - 1];
            at--;
        }
        t->order[at] = i;
    }
    t->next_job = 0;
    if (pthread_mutex_init(&t->lock, NULL) != 0) return HT_ERR_ARGUMENT;
    worker workers[64];
    for (int i = 0; i < threads; i++) {
        workers[i].t = t;
        workers[i].scratch = t->thread_scratch + (size_t)i * t->per_thread;
    }
    /* (a worker with no thread runs after the first, and finds the jobs taken) */
    ht__run_threads(threads, work, workers, sizeof workers[0]);
    pthread_mutex_destroy(&t->lock);

    /* Each write lands at or before what it copies, and before everything
     * not yet copied: the frontier's waiting fragments lie beyond every
     * job's room, and each job's room begins after nf plus its
     * predecessors' rooms. */
    int64_t we = 0, wg = 0, wf = 0, te = 0, tg = 0, tf = 0;
    for (int64_t i = 0; i < t->n_jobs; i++) {
        job *j = &t->jobs[i];
        if (j->status != HT_OK) return j->status;
        for (; te < j->entries_before; te++) out->entries[we++] = frontier_out->entries[te];
        for (; tg < j->segments_before; tg++) out->segments[wg++] = frontier_out->segments[tg];
        for (; tf < j->fragments_before; tf++) out->fragments[wf++] = frontier_fragments[tf];
        memmove(out->entries + we, out->entries + j->offset, (size_t)j->n_entries * sizeof(ht_entry));
        we += j->n_entries;
        if (j->n_segments) {
            memmove(out->segments + wg, out->segments + j->offset,
                    (size_t)j->n_segments * sizeof(ht_segment));
            wg += j->n_segments;
        }
        if (j->n_fragments) {
            memmove(out->fragments + wf, out->fragments + j->fragment_offset,
                    (size_t)j->n_fragments * sizeof(ht_fragment));
            wf += j->n_fragments;
        }
        ht__add_stats(stats, &j->stats);
    }
    for (; te < frontier_out->n_entries; te++) out->entries[we++] = frontier_out->entries[te];
    for (; tg < frontier_out->n_segments; tg++) out->segments[wg++] = frontier_out->segments[tg];
    for (; tf < nf; tf++) out->fragments[wf++] = frontier_fragments[tf];
    out->n_entries = we;
    out->n_segments = wg;
    out->n_fragments = wf;
    return HT_OK;
}


/* A run of polygons k_begin .. k_end - 1 of the root's list. */
typedef struct setup_share {
    subdivision *s;
    int8_t *turns;  /* [n]: what s->orient reads */
    int64_t k_begin, k_end, listed;
} setup_share;

/* Each polygon's tag cleared and its turn found (if a triangle), and, unless
 * it is seen at no pixel centre when only those are sampled, its box
 * listed, from the run's first polygon's place on. */
static void *list_run(void *arg)
{
    setup_share *sh = arg;
    subdivision *s = sh->s;
    int64_t listed = 0;
    for (int64_t k = sh->k_begin; k < sh->k_end; k++) {
        double bb[4];
        ht__bbox(s->xy, s->offsets[k], s->offsets[k + 1], bb);
        s->tag_level[k] = NO_TAG;
        sh->turns[k] = triangle_turn(s->xy, s->offsets, k);
        if (s->aa == 0 && !ht__holds_a_pixel_centre(bb, s->width, s->height)) continue;
        item *it = &s->list[sh->k_begin + listed++];
        it->x_min = float_below(bb[0]);
        it->y_min = float_below(bb[1]);
        it->x_max = float_above(bb[2]);
        it->y_max = float_above(bb[3]);
        it->k = (int32_t)k;
    }
    sh->listed = listed;
    return NULL;
}

int ht_subdivide(const ht_polygons *polygons, const ht_options *options,
                 void *scratch, size_t scratch_size,
                 ht_display_file *out, ht_stats *stats)
{
    if (!polygons || !options_valid(options) || !out || out->entries_capacity < 0
        || out->segments_capacity < 0 || (out->entries_capacity > 0 && !out->entries)
        || (out->segments_capacity > 0 && !out->segments)
        || out->fragments_capacity < 0 || (out->fragments_capacity > 0 && !out->fragments))
        return HT_ERR_ARGUMENT;
    out->n_entries = 0;
    out->n_segments = 0;
    out->n_fragments = 0;
    out->n_layers = 0;
    const int64_t n = polygons->n_polygons;
    /* Check the arrays before trusting any index in them */
    const int checked = ht__check_polygons(polygons, options->method == HT_METHOD_SCANLINE
                                                         ? options->threads : effective_threads(options));
    if (checked != HT_OK) return checked;
    const size_t needed = ht_subdivide_scratch_size(polygons, options);
    if (!scratch || scratch_size < needed) return HT_ERR_SCRATCH;

    ht_stats local_stats;
    if (!stats) stats = &local_stats;
    memset(stats, 0, sizeof *stats);
    if (options->method == HT_METHOD_SCANLINE)
        return ht__scanline(polygons, options, scratch, out, stats);

    int32_t root;
    const int32_t levels = root_levels(options->width, options->height, &root);
    stats->levels = levels;
    /* Layer records are not split among threads: one thread with translucency */
    const int32_t threads = polygons->translucent ? 1 : effective_threads(options);
    const int frontier = frontier_for(threads, levels);

    subdivision s;
    memset(&s, 0, sizeof s);
    s.xy = polygons->xy;
    s.offsets = polygons->offsets;
    s.planes = polygons->planes;
    s.n = n;
    s.translucent = polygons->translucent;
    if (s.translucent) {
        int any = 0;
        for (int64_t k = 0; k < n && !any; k++) any = s.translucent[k] != 0;
        if (!any) s.translucent = NULL;  /* all opaque: the plain procedures */
    }
    if (s.translucent && (!out->layer_counts || out->layers_capacity < 1 || options->aa != 0))
        return HT_ERR_ARGUMENT;
    s.aa = options->aa;
    s.inset = ht__sample_inset(options->aa);
    lay_out(&s, (char *)scratch, levels);
    s.width = options->width;
    s.height = options->height;
    s.method = options->method;
    s.shelve_hidden = options->shelve_hidden != 0;
    s.three_part_list = options->three_part_list != 0;
    /* A tag is only known true on the path where it was set if every
     * polygon's classification at each level is inherited: not without
     * the three-part list. */
    s.one_edge_tags = options->one_edge_tags != 0 && s.three_part_list;
    s.out = out;
    s.stats = stats;
    s.status = HT_OK;
    s.frontier_level = -1;
    /* after the first context's private arrays; the jobs' copies share it */
    int8_t *turns = s.tag_inside + n;
    s.orient = turns;

    /* The root's list, shared among the threads in runs of polygons for a
     * big scene; each run listed from its first polygon's place, then moved
     * up behind the ones before. */
    const int32_t setup_threads = n >= (int64_t)threads * SETUP_MIN_SHARE ? threads : 1;
    setup_share shares[HT_MAX_THREADS];
    for (int32_t t = 0; t < setup_threads; t++) {
        shares[t].s = &s;
        shares[t].turns = turns;
        shares[t].k_begin = n * t / setup_threads;  /* (n <= INT32_MAX) */
        shares[t].k_end = n * (t + 1) / setup_threads;
    }
    ht__run_threads(setup_threads, list_run, shares, sizeof shares[0]);
    int64_t listed = 0;
    for (int32_t t = 0; t < setup_threads; t++) {
        if (t > 0) memmove(s.list + listed, s.list + shares[t].k_begin, (size_t)shares[t].listed * sizeof(item));
        listed += shares[t].listed;
    }
    stats->between_pixel_centres = n - listed;
    s.n_listed = listed;
    if (frontier < 0) {
        /* The root's "parent" has every polygon listed in part 2 and none in part 1. */
        visit(&s, 0, 0, 0, root, 0, 0, 0, listed, 0);
        return s.status;
    }

    /* Down to the frontier on this thread, the rest on `threads` threads */
    const size_t per = per_thread_scratch(n, levels, options->aa);
    char *base = (char *)scratch + per;
    tiles t;
    memset(&t, 0, sizeof t);
    t.max_jobs = (int64_t)1 << (2 * frontier);
    t.n = n;
    t.reserve = frontier_reserve(frontier);
    t.thread_scratch = base;
    t.per_thread = per;
    char *p = base + (size_t)threads * per;
    t.jobs = (job *)p;
    p += (size_t)t.max_jobs * sizeof(job);
    t.order = (int64_t *)p;
    p += (size_t)t.max_jobs * sizeof(int64_t);
    const size_t slots = (size_t)t.max_jobs * (size_t)n;
    t.edge_pool = (int64_t *)p;
    p += slots * sizeof(int64_t);
    t.item_pool = (item *)p;
    p += slots * sizeof(item);
    t.level_pool = (int32_t *)p;
    p += slots * sizeof(int32_t);
    t.surround_pool = (int32_t *)p;
    p += slots * sizeof(int32_t);
    t.inside_pool = (int8_t *)p;
    p += slots * sizeof(int8_t);
    p = (char *)(((uintptr_t)p + 15) & ~(uintptr_t)15);
    ht_display_file frontier_out;
    memset(&frontier_out, 0, sizeof frontier_out);
    /* With anti-aliasing, a one-line square above the frontier gives the
     * pixels along its line fragments: written at the start of the output,
     * then moved to its end (below) to wait for their places. */
    frontier_out.fragments = out->fragments;
    frontier_out.fragments_capacity = out->fragments ? out->fragments_capacity : 0;
    frontier_out.entries = (ht_entry *)p;
    frontier_out.entries_capacity = t.reserve;
    frontier_out.n_entries = 0;
    p += (size_t)t.reserve * sizeof(ht_entry);
    frontier_out.segments = (ht_segment *)(((uintptr_t)p + 7) & ~(uintptr_t)7);
    frontier_out.segments_capacity = out->segments ? t.reserve : 0;
    frontier_out.n_segments = 0;

    s.out = &frontier_out;
    s.frontier_level = frontier;
    s.tiles = &t;
    t.proto = &s;
    t.final_out = out;
    visit(&s, 0, 0, 0, root, 0, 0, 0, listed, 0);
    if (s.status != HT_OK) return s.status;
    const int64_t nf = frontier_out.n_fragments;
    if (nf > 0) {
        if (2 * nf > out->fragments_capacity) return HT_ERR_CAPACITY;  /* again, with more room */
        memmove(out->fragments + out->fragments_capacity - nf, out->fragments, (size_t)nf * sizeof(ht_fragment));
    }
    s.frontier_level = -1;  /* the jobs' copies of s visit everything */
    return run_tiles(&t, threads, &frontier_out, out, stats);
}

const char *ht_strerror(int status)
{
    switch (status) {
    case HT_OK: return "success";
    case HT_ERR_ARGUMENT: return "argument out of range";
    case HT_ERR_OFFSETS: return "polygon offsets not increasing or a polygon has fewer than 3 vertices";
    case HT_ERR_NONFINITE: return "non-finite coordinate or plane coefficient";
    case HT_ERR_SCRATCH: return "scratch memory too small";
    case HT_ERR_CAPACITY: return "display file capacity exceeded";
    case HT_ERR_TILING: return "display file entries do not tile the image";
    default: return "unknown status";
    }
}
