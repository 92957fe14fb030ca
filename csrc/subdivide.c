/* subdivide.c - Warnock's area subdivision: squares in, display file out. */
#include <math.h>
#include <string.h>

#include "halftone.h"
#include "internal.h"

#define HT_MAX_SIDE (1 << 24)

/* The paper's list of polygons, in three parts per level (DATA STRUCTURE):
 *
 *   surrounders: surround[s_lo .. s_hi)   part 1, a stack: a square's part 1
 *                                         is its parent's plus those it found
 *   list[p_lo .. p_hi)                    part 2, intersecting the parent: the
 *                                         only polygons a square re-tests
 *   list[p_hi .. n)                       part 3, disjoint (or shelved)
 *
 * A square partitions its parent's part 2 in place into
 * [intersecting | surrounding or disjoint or hidden]; that permutes only the
 * parent's own range, so the parent's lists stay valid for the brothers
 * without being restored.  Part 1 grows by pushing; when polygons hidden
 * behind the front surrounder are shelved, the survivors are copied to the
 * top of the stack, so the parent's part 1 is untouched for the brothers. */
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
    item *list;               /* [n]    parts 2 and 3 */
    int32_t *surround;        /* [surround_capacity] part 1 stack */
    int64_t surround_capacity;
    int32_t width, height;
    int shelve_hidden;
    ht_entry *out;
    int64_t out_capacity, out_count;
    ht_stats *stats;
    int status;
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
    options->shelve_hidden = 1;
}

static int options_valid(const ht_options *o)
{
    return o && o->width >= 1 && o->height >= 1
        && o->width <= HT_MAX_SIDE && o->height <= HT_MAX_SIDE;
}

/* Layout of the scratch block: the item list, then the surrounder stack. */
static size_t surround_capacity(int64_t n, int32_t levels)
{
    /* Along one root-to-pixel path each polygon is pushed as a new surrounder
     * at most once, and each level copies at most n survivors. */
    return (size_t)n * (size_t)(levels + 1) + 1;
}

size_t ht_subdivide_scratch_size(int64_t n_polygons, const ht_options *options)
{
    if (n_polygons < 0 || n_polygons > INT32_MAX || !options_valid(options)) return 0;
    int32_t root;
    const int32_t levels = root_levels(options->width, options->height, &root);
    const size_t n = (size_t)n_polygons;
    return n * sizeof(item) + surround_capacity(n_polygons, levels) * sizeof(int32_t);
}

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

static void emit(subdivision *s, int32_t x, int32_t y, int32_t size, int32_t polygon)
{
    if (s->out_count >= s->out_capacity) {
        s->status = HT_ERR_CAPACITY;
        return;
    }
    ht_entry *e = &s->out[s->out_count++];
    e->x = x;
    e->y = y;
    e->w = (x + size <= s->width ? size : s->width - x);   /* clip to the image */
    e->h = (y + size <= s->height ? size : s->height - y);
    e->polygon = polygon;
}

static void visit(subdivision *s, int level, int32_t x0, int32_t y0, int32_t size,
                  int64_t s_lo, int64_t s_hi, int64_t p_lo, int64_t p_hi)
{
    if (s->status != HT_OK) return;
    s->stats->squares_per_level[level]++;
    item *list = s->list;
    int32_t *surround = s->surround;

    /* What is seen is sampled at pixel centres, so a polygon is classified
     * against the square the square's pixel centres span (half side
     * size/2 - 1/2; at pixel size, the centre itself): an edge that passes
     * between the centres and the square's boundary changes no pixel, and an
     * edge on a square boundary does not force subdivision down to pixels. */
    const double cx = x0 + 0.5 * size, cy = y0 + 0.5 * size, h = 0.5 * size - 0.5;

    /* Classify the parent's intersecting polygons against the square */
    int64_t p_end = p_hi, top = s_hi;
    const double lo_x = cx - h - HT_SQUARE_MARGIN, hi_x = cx + h + HT_SQUARE_MARGIN;
    const double lo_y = cy - h - HT_SQUARE_MARGIN, hi_y = cy + h + HT_SQUARE_MARGIN;
    s->stats->classification_tests += p_hi - p_lo;
    for (int64_t i = p_lo; i < p_end;) {
        const item it = list[i];
        int r;
        if (it.x_max < lo_x || it.x_min > hi_x || it.y_max < lo_y || it.y_min > hi_y) {
            r = HT_DISJOINT;  /* the common case, decided here from the list alone */
        } else {
            const double bb[4] = {it.x_min, it.y_min, it.x_max, it.y_max};
            r = ht__relation(s->xy, s->offsets[it.k], s->offsets[it.k + 1], bb, cx, cy, h);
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

    /* At pixel size: the polygon nearest at the pixel centre.  The square was
     * classified against the centre itself, so every surrounder covers it and
     * only polygons with an edge through it need their winding number. */
    if (size == 1) {
        int32_t best = -1;
        double best_key = INFINITY;
        for (int64_t i = s_lo; i < top; i++) {
            const int32_t k = surround[i];
            const double key = depth_key(s->planes + 3 * (size_t)k, cx, cy);
            if (best < 0 || key < best_key || (key == best_key && k < best)) {
                best = k;
                best_key = key;
            }
        }
        for (int64_t i = p_lo; i < p_end; i++) {
            const int32_t k = list[i].k;
            const double key = depth_key(s->planes + 3 * (size_t)k, cx, cy);
            if (best >= 0 && (key > best_key || (key == best_key && k > best))) continue;
            if (ht__winding(s->xy, s->offsets[k], s->offsets[k + 1], cx, cy) != 0) {
                best = k;
                best_key = key;
            }
        }
        emit(s, x0, y0, 1, best);
        return;
    }

    /* Is there a surrounder in front of everything else in the square? */
    if (top > s_lo) {
        /* The only candidate is the surrounder nearest at the centre: one in
         * front at all four corners is also in front at their mean. */
        int32_t front = surround[s_lo];
        double front_key = depth_key(s->planes + 3 * (size_t)front, cx, cy);
        for (int64_t i = s_lo + 1; i < top; i++) {
            const int32_t k = surround[i];
            const double key = depth_key(s->planes + 3 * (size_t)k, cx, cy);
            if (key < front_key || (key == front_key && k < front)) {
                front = k;
                front_key = key;
            }
        }
        const double *pf = s->planes + 3 * (size_t)front;

        /* Shelve the polygons of part 2 hidden behind it */
        int64_t seen_end = p_end;
        for (int64_t i = p_lo; i < seen_end;) {
            const item it = list[i];
            s->stats->depth_tests++;
            if (hidden_behind(pf, front, s->planes + 3 * (size_t)it.k, it.k, cx, cy, h)) {
                list[i] = list[--seen_end];
                list[seen_end] = it;
            } else {
                i++;
            }
        }
        /* ... and the surrounders hidden behind it */
        int64_t visible_surrounders = 0;
        for (int64_t i = s_lo; i < top; i++) {
            const int32_t k = surround[i];
            if (k == front) continue;
            s->stats->depth_tests++;
            if (!hidden_behind(pf, front, s->planes + 3 * (size_t)k, k, cx, cy, h))
                visible_surrounders++;
        }

        if (seen_end == p_lo && visible_surrounders == 0) {
            emit(s, x0, y0, size, front);  /* the front surrounder fills the square */
            return;
        }
        if (s->shelve_hidden) {
            s->stats->polygons_shelved += (p_end - seen_end)
                                        + (top - s_lo - 1 - visible_surrounders);
            p_end = seen_end;
            if (visible_surrounders + 1 < top - s_lo) {
                /* Copy the survivors above the stack top; the parent's part 1
                 * below stays as it was for the brothers. */
                const int64_t base = top;
                if (base + visible_surrounders + 1 > s->surround_capacity) {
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

    /* Otherwise split into four, in prefix order, skipping those off the image */
    const int32_t half = size / 2;
    for (int q = 0; q < 4; q++) {
        const int32_t x = x0 + (q & 1) * half, y = y0 + (q >> 1) * half;
        if (x >= s->width || y >= s->height) continue;
        visit(s, level + 1, x, y, half, s_lo, top, p_lo, p_end);
    }
}

int ht_subdivide(const ht_polygons *polygons, const ht_options *options,
                 void *scratch, size_t scratch_size,
                 ht_entry *out, int64_t out_capacity, int64_t *out_count,
                 ht_stats *stats)
{
    if (!polygons || !options_valid(options) || !out || !out_count || out_capacity < 0)
        return HT_ERR_ARGUMENT;
    *out_count = 0;
    const int64_t n = polygons->n_polygons;
    if (n < 0 || n > INT32_MAX || polygons->n_vertices < 0) return HT_ERR_ARGUMENT;
    if (n > 0 && (!polygons->xy || !polygons->offsets || !polygons->planes))
        return HT_ERR_ARGUMENT;
    const size_t needed = ht_subdivide_scratch_size(n, options);
    if (!scratch || scratch_size < needed) return HT_ERR_SCRATCH;

    /* Check the arrays before trusting any index in them */
    if (n > 0 && polygons->offsets[0] != 0) return HT_ERR_OFFSETS;
    for (int64_t k = 0; k < n; k++) {
        const int64_t b = polygons->offsets[k], e = polygons->offsets[k + 1];
        if (e - b < 3 || e > polygons->n_vertices) return HT_ERR_OFFSETS;
    }
    const int64_t nv = n > 0 ? polygons->offsets[n] : 0;
    for (int64_t i = 0; i < 2 * nv; i++)
        if (!isfinite(polygons->xy[i])) return HT_ERR_NONFINITE;
    for (int64_t i = 0; i < 3 * n; i++)
        if (!isfinite(polygons->planes[i])) return HT_ERR_NONFINITE;

    ht_stats local_stats;
    if (!stats) stats = &local_stats;
    memset(stats, 0, sizeof *stats);
    int32_t root;
    stats->levels = root_levels(options->width, options->height, &root);

    subdivision s;
    s.xy = polygons->xy;
    s.offsets = polygons->offsets;
    s.planes = polygons->planes;
    s.list = (item *)scratch;
    s.surround = (int32_t *)(s.list + n);
    s.surround_capacity = (int64_t)surround_capacity(n, stats->levels);
    s.width = options->width;
    s.height = options->height;
    s.shelve_hidden = options->shelve_hidden != 0;
    s.out = out;
    s.out_capacity = out_capacity;
    s.out_count = 0;
    s.stats = stats;
    s.status = HT_OK;

    for (int64_t k = 0; k < n; k++) {
        double bb[4];
        ht__bbox(s.xy, s.offsets[k], s.offsets[k + 1], bb);
        s.list[k].x_min = float_below(bb[0]);
        s.list[k].y_min = float_below(bb[1]);
        s.list[k].x_max = float_above(bb[2]);
        s.list[k].y_max = float_above(bb[3]);
        s.list[k].k = (int32_t)k;
    }
    /* The root's "parent" has every polygon in part 2 and none in part 1. */
    visit(&s, 0, 0, 0, root, 0, 0, 0, n);

    *out_count = s.out_count;
    stats->entries = s.out_count;
    return s.status;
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
