/* closed.c - back faces of closed surfaces, which no ray from the eye reaches.
 *
 * Where polygons join edge to edge into a closed, consistently oriented
 * surface and the eye is outside it, a ray meeting the surface from inside
 * (at a back face) has entered it through a front face before, so the back
 * faces are hidden whatever else the scene holds (halftone/closed_surfaces.py
 * gives the conditions and what is assumed).  This runs before the
 * subdivision, in world space, in time near linear in the polygons: vertices are
 * joined by exact equality of their coordinates in a hash table, edges are
 * matched in lists by their lower point, and faces joined at an edge are
 * united into surfaces with union-find.  On several threads each welds and
 * matches a run of faces, and the edges between points two runs share are
 * sorted and matched at the end (n log n in those: few for a mesh in its
 * own order; a soup in no order is done on one thread). */
#include <math.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

#include "halftone.h"
#include "internal.h"

/* A face whose plane passes the eye within this fraction of its distance is
 * kept: too near edge-on to call its side. */
static const double FACING_MARGIN = 1e-9;

typedef struct surface {
    double lo[3], hi[3];  /* bounding box                                    */
    double origin[3];     /* its first vertex, which volumes are taken from  */
    double volume;        /* six times the enclosed volume, signed, and      */
    double area;          /* twice its area, both in units of 2^scale        */
    int32_t ok;           /* still a candidate                                */
    int32_t scale;        /* its first face's size's power of two            */
    int32_t part;         /* its number among the candidates (the threads' parts) */
    double inverse;       /* 2^-scale                                         */
} surface;

/* What one thread finds of a surface from its faces: their box (min and
 * max give the same answers merged in any order). */
typedef struct surface_part {
    double lo[3], hi[3];
} surface_part;

typedef struct edge_record {
    int32_t high;       /* the higher point */
    uint32_t face_way;  /* its face times two, plus one if it runs low -> high */
} edge_record;

/* An edge between two points that other threads' faces have too: matched
 * with theirs after all the threads are done, by the points' numbers for
 * all of them. */
typedef struct deferred_edge {
    int32_t low, high;
    uint32_t face_way;
} deferred_edge;

static size_t pow2_at_least(size_t n)
{
    size_t p = 16;
    while (p < n && p <= SIZE_MAX / 2) p <<= 1;  /* (counts in range never come near) */
    return p;
}

/* The vertex table holds at most one key per vertex: linear probing at a
 * load of at most 3/4. */
static size_t table_slots(size_t n_vertices)
{
    return pow2_at_least(n_vertices + n_vertices / 3 + 1);
}

/* Slots of the threads' vertex tables together: each thread's is
 * table_slots of its vertices, at most 2 (4/3 x + 1) or 16. */
static size_t tables_slots(size_t n_vertices, int32_t threads)
{
    return threads == 1 ? table_slots(n_vertices) : 8 * (n_vertices / 3 + 1) + 18 * (size_t)threads;
}

/* The threads the work is shared among at most: each has a part of every
 * surface in its scratch, and two cores already give most of the gain. */
enum { CLOSED_MAX_THREADS = 8 };

static int32_t closed_threads(int32_t asked)
{
    return asked < 1 ? 1 : (asked > CLOSED_MAX_THREADS ? CLOSED_MAX_THREADS : asked);
}

static uint64_t mix(uint64_t x)  /* splitmix64's finaliser */
{
    x ^= x >> 30;
    x *= 0xBF58476D1CE4E5B9ull;
    x ^= x >> 27;
    x *= 0x94D049BB133111EBull;
    return x ^ (x >> 31);
}

static uint64_t bits_of(double v)
{
    if (v == 0) v = 0;  /* -0.0 and 0.0 are one point */
    uint64_t u;
    memcpy(&u, &v, sizeof u);
    return u;
}

static uint64_t rotl(uint64_t x, int k)
{
    return (x << k) | (x >> (64 - k));
}

/* A point's slot.  The coordinates' bits are turned apart before they are
 * combined, so that points on a grid (whose bits differ only in their
 * high ones) do not cancel, and then mixed once. */
static size_t slot_of(const double *p, size_t slots)
{
    return (size_t)mix(bits_of(p[0]) ^ rotl(bits_of(p[1]), 21) ^ rotl(bits_of(p[2]), 42)) & (slots - 1);
}

/* Vertices ahead of the one being joined whose slots are fetched into the
 * cache meanwhile: a mesh's table is megabytes, and without this a third of
 * the whole pass waited on its probes.  Halfway there, the vertex a slot
 * already holds is fetched too, which the probe compares with. */
enum { PREFETCH_AHEAD = 16, PREFETCH_HELD = 8 };

#if defined(__GNUC__) || defined(__clang__)
#define PREFETCH(address) __builtin_prefetch(address)
#else
#define PREFETCH(address) ((void)0)
#endif

/* point[i]: the number of vertex i's point (its coordinates) among those of
 * vertices v_begin .. v_end - 1, numbered in the order first met, so that a
 * mesh's neighbours get near numbers; table[] holds each point's first
 * vertex.  Returns how many points, or -1 if a coordinate is not finite
 * (checked here, where every vertex is read anyway, rather than in a pass
 * of its own over a mesh's megabytes). */
static int32_t weld(const double *xyz, int64_t v_begin, int64_t v_end, int32_t *table, size_t slots,
                    int32_t *point)
{
    int32_t n_points = 0;
    for (size_t s = 0; s < slots; s++) table[s] = -1;
    const int64_t nv = v_end - v_begin;
    xyz += 3 * v_begin;
    point += v_begin;
    size_t ahead[PREFETCH_AHEAD];  /* the slots of vertices i .. i + PREFETCH_AHEAD - 1, by i mod */
    for (int64_t i = 0; i < nv && i < PREFETCH_AHEAD; i++) ahead[i] = slot_of(xyz + 3 * i, slots);
    uint64_t nonfinite = 0;
    for (int64_t i = 0; i < nv; i++) {
        const double *p = xyz + 3 * i;
        nonfinite |= !ht__all_finite(p, 3);
        size_t s = ahead[i % PREFETCH_AHEAD];
        if (i + PREFETCH_AHEAD < nv) {
            const size_t later = slot_of(p + 3 * PREFETCH_AHEAD, slots);
            PREFETCH(&table[later]);
            ahead[i % PREFETCH_AHEAD] = later;
        }
        if (i + PREFETCH_HELD < nv) {
            const int32_t held = table[ahead[(i + PREFETCH_HELD) % PREFETCH_AHEAD]];
            if (held >= 0) PREFETCH(xyz + 3 * ((size_t)held - (size_t)v_begin));
        }
        for (;;) {
            const int32_t j = table[s];
            if (j < 0) {
                table[s] = (int32_t)(v_begin + i);
                point[i] = n_points++;
                break;
            }
            const double *q = xyz + 3 * (j - v_begin);
            if (q[0] == p[0] && q[1] == p[1] && q[2] == p[2]) {
                point[i] = point[j - v_begin];
                break;
            }
            s = (s + 1) & (slots - 1);
        }
    }
    return nonfinite ? -1 : n_points;
}

static int32_t find(int32_t *parent, int32_t f)
{
    while (parent[f] != f) {
        parent[f] = parent[parent[f]];  /* path halving */
        f = parent[f];
    }
    return f;
}

static void unite(int32_t *parent, int32_t a, int32_t b)
{
    a = find(parent, a);
    b = find(parent, b);
    if (a != b) parent[a > b ? a : b] = a < b ? a : b;
}

/* The edges, grouped by their lower point (a counting sort: a mesh's
 * edges at one point are few), each with its higher point, its face and
 * its way; then every edge is matched with the others between the same two
 * points.  Faces along an edge are united; those beside an edge that is not
 * met exactly twice, once each way, are marked bad (and through the union,
 * so is their whole surface, which is all that matters).
 *
 * On several threads each takes a run of faces and welds, lists and
 * matches their vertices and edges alone.  An edge between two points that
 * another thread's faces have too may have its match there: it is put by,
 * with the points' numbers for all threads (the lowest-numbered thread's
 * that has it, counted from that thread's first vertex), and matched after
 * all the threads are done.  The surfaces and bad faces found are the same
 * on any number of threads; only the order of the unions differs, and the
 * union keeps the lowest face as a surface's root whatever the order. */
typedef struct weld_share {
    const double *xyz;
    const int64_t *offsets;
    int64_t f_begin, f_end, v_begin, v_end;
    int32_t *table;          /* its own [slots]: then its edges' starts */
    size_t slots;
    int32_t *point;          /* [nv]: its vertices' points, numbered from 0 */
    int32_t *everyone;       /* [nv]: from v_begin, its points' numbers for all */
    uint8_t *shared;         /* [nv]: from v_begin, whether another's faces have it */
    edge_record *edges;      /* [nv]: its edges from v_begin */
    deferred_edge *deferred; /* [nv]: those put by, from v_begin */
    int64_t n_deferred;
    int32_t *parent;
    uint8_t *bad;
    const struct weld_share *all;
    int32_t threads, n_points, n_shared;
    int32_t every;           /* share_run looks up every such point (1: all) */
    double lo[3], hi[3];     /* the box of its vertices */
} weld_share;

static void *weld_run(void *arg)
{
    weld_share *w = arg;
    w->n_points = weld(w->xyz, w->v_begin, w->v_end, w->table, w->slots, w->point);
    if (w->threads > 1 && w->n_points >= 0) {  /* (only points in another's box can be its) */
        for (int d = 0; d < 3; d++) {
            w->lo[d] = INFINITY;
            w->hi[d] = -INFINITY;
        }
        for (int64_t i = w->v_begin; i < w->v_end; i++)
            for (int d = 0; d < 3; d++) {
                const double c = w->xyz[3 * i + d];
                w->lo[d] = c < w->lo[d] ? c : w->lo[d];
                w->hi[d] = c > w->hi[d] ? c : w->hi[d];
            }
    }
    return NULL;
}

static int in_box(const double *p, const double *lo, const double *hi)
{
    return p[0] >= lo[0] && p[0] <= hi[0] && p[1] >= lo[1] && p[1] <= hi[1] && p[2] >= lo[2] && p[2] <= hi[2];
}

/* The first vertex table[] holds with the coordinates p, or -1, from the
 * slot p hashes to. */
static int32_t held_from(const double *xyz, const double *p, const int32_t *table, size_t slots, size_t s)
{
    for (;; s = (s + 1) & (slots - 1)) {
        const int32_t j = table[s];
        if (j < 0) return -1;
        const double *q = xyz + 3 * (size_t)j;
        if (q[0] == p[0] && q[1] == p[1] && q[2] == p[2]) return j;
    }
}

enum { SHARE_BATCH = 32 };

/* One point in this many is looked up first, to tell a mesh in its own
 * order (few points shared between runs) from a soup. */
enum { SHARE_SAMPLE = 16 };

/* Each of its points (or every w->every-th) looked up in the other
 * threads' tables (those whose box it is in), its first vertices in order,
 * SHARE_BATCH at a time: the
 * slots of a batch are fetched into the cache, then the vertices they
 * hold, and then they are compared (a third of the time, one by one). */
static void *share_run(void *arg)
{
    weld_share *w = arg;
    const double *xyz = w->xyz;
    int32_t next = 0;  /* the next point to be met: its first vertex */
    for (int64_t i = w->v_begin; i < w->v_end;) {
        int64_t batch[SHARE_BATCH];
        int nb = 0;
        for (; i < w->v_end && nb < SHARE_BATCH; i++)
            if (w->point[i] == next) {
                if (next % w->every == 0) batch[nb++] = i;
                next++;
            }
        int32_t lowest[SHARE_BATCH];
        uint8_t shared[SHARE_BATCH];
        for (int b = 0; b < nb; b++) {
            lowest[b] = (int32_t)w->v_begin + w->point[batch[b]];
            shared[b] = 0;
        }
        for (int32_t t = 0; t < w->threads; t++) {
            const weld_share *o = &w->all[t];
            if (o == w) continue;
            size_t slot[SHARE_BATCH];
            for (int b = 0; b < nb; b++) {
                const double *p = xyz + 3 * batch[b];
                slot[b] = in_box(p, o->lo, o->hi) ? slot_of(p, o->slots) : SIZE_MAX;
                if (slot[b] != SIZE_MAX) PREFETCH(&o->table[slot[b]]);
            }
            for (int b = 0; b < nb; b++)
                if (slot[b] != SIZE_MAX && o->table[slot[b]] >= 0) PREFETCH(xyz + 3 * (size_t)o->table[slot[b]]);
            for (int b = 0; b < nb; b++) {
                if (slot[b] == SIZE_MAX) continue;
                const int32_t k = held_from(xyz, xyz + 3 * batch[b], o->table, o->slots, slot[b]);
                if (k < 0) continue;
                shared[b] = 1;
                const int32_t theirs = (int32_t)o->v_begin + w->point[k];
                if (theirs < lowest[b]) lowest[b] = theirs;
            }
        }
        for (int b = 0; b < nb; b++) {
            const int32_t mine = w->point[batch[b]];
            w->everyone[w->v_begin + mine] = lowest[b];
            w->shared[w->v_begin + mine] = shared[b];
            w->n_shared += shared[b];
        }
    }
    return NULL;
}

static int by_high(const void *a, const void *b)
{
    const edge_record *p = a, *q = b;
    return (p->high > q->high) - (p->high < q->high);
}

static int by_points(const void *a, const void *b)
{
    const deferred_edge *p = a, *q = b;
    if (p->low != q->low) return (p->low > q->low) - (p->low < q->low);
    return (p->high > q->high) - (p->high < q->high);
}

/* Whether the edge u-v (a thread's points; `shared` from its first) is
 * put by for the end: both its points are other threads' too. */
static inline int put_by(const uint8_t *shared, int32_t u, int32_t v)
{
    return shared && shared[u] && shared[v];
}

static void *match_run(void *arg)
{
    weld_share *w = arg;
    const int64_t *offsets = w->offsets;
    const int32_t *point = w->point;
    int32_t *start = w->table;  /* (slots > its vertices >= its points) */
    edge_record *edges = w->edges + w->v_begin;
    uint8_t *bad = w->bad;
    int32_t *parent = w->parent;
    const int32_t n_points = w->n_points;
    const uint8_t *shared = w->threads > 1 ? w->shared + w->v_begin : NULL;
    memset(start, 0, ((size_t)n_points + 1) * sizeof(int32_t));
    for (int64_t f = w->f_begin; f < w->f_end; f++) {
        const int64_t b = offsets[f], e = offsets[f + 1];
        for (int64_t i = b; i < e; i++) {
            const int32_t u = point[i], v = point[i + 1 < e ? i + 1 : b];
            if (u == v) bad[f] = 1;  /* a repeated vertex */
            else if (!put_by(shared, u, v)) start[(u < v ? u : v) + 1]++;
        }
    }
    for (int32_t p = 0; p < n_points; p++) start[p + 1] += start[p];
    w->n_deferred = 0;
    for (int64_t f = w->f_begin; f < w->f_end; f++) {  /* fill, moving each start on; undone below */
        const int64_t b = offsets[f], e = offsets[f + 1];
        for (int64_t i = b; i < e; i++) {
            const int32_t u = point[i], v = point[i + 1 < e ? i + 1 : b];
            if (u == v) continue;
            if (put_by(shared, u, v)) {
                const int32_t cu = w->everyone[w->v_begin + u], cv = w->everyone[w->v_begin + v];
                deferred_edge *d = &w->deferred[w->v_begin + w->n_deferred++];
                d->low = cu < cv ? cu : cv;
                d->high = cu < cv ? cv : cu;
                d->face_way = (uint32_t)f << 1 | (cu < cv);
                continue;
            }
            edge_record *r = &edges[start[u < v ? u : v]++];
            r->high = u < v ? v : u;
            r->face_way = (uint32_t)f << 1 | (u < v);
        }
    }
    for (int32_t p = n_points; p > 0; p--) start[p] = start[p - 1];
    start[0] = 0;
    /* A point's edges by their other end (a cone's apex has thousands),
     * then each run of one edge: met twice, once each way? */
    for (int32_t p = 0; p < n_points; p++) {
        edge_record *list = edges + start[p];
        const int32_t count = start[p + 1] - start[p];
        if (count > 16) {
            qsort(list, (size_t)count, sizeof *list, by_high);
        } else {
            for (int32_t i = 1; i < count; i++) {
                const edge_record r = list[i];
                int32_t j = i;
                for (; j > 0 && list[j - 1].high > r.high; j--) list[j] = list[j - 1];
                list[j] = r;
            }
        }
        for (int32_t a = 0; a < count;) {
            int32_t b = a, forward = 0;
            while (b < count && list[b].high == list[a].high) forward += list[b++].face_way & 1;
            if (b - a == 2 && forward == 1) {
                unite(parent, (int32_t)(list[a].face_way >> 1), (int32_t)(list[a + 1].face_way >> 1));
            } else {
                for (int32_t c = a; c < b; c++) bad[list[c].face_way >> 1] = 1;
            }
            a = b;
        }
    }
    return NULL;
}

/* The edges put by, all together, matched as match_run matches its own. */
static void match_deferred(weld_share *shares, int32_t threads, deferred_edge *all, int32_t *parent,
                           uint8_t *bad)
{
    int64_t m = 0;
    for (int32_t t = 0; t < threads; t++) {
        memmove(all + m, all + shares[t].v_begin, (size_t)shares[t].n_deferred * sizeof *all);
        m += shares[t].n_deferred;
    }
    qsort(all, (size_t)m, sizeof *all, by_points);
    for (int64_t a = 0; a < m;) {
        int64_t b = a, forward = 0;
        while (b < m && all[b].low == all[a].low && all[b].high == all[a].high) forward += all[b++].face_way & 1;
        if (b - a == 2 && forward == 1) {
            unite(parent, (int32_t)(all[a].face_way >> 1), (int32_t)(all[a + 1].face_way >> 1));
        } else {
            for (int64_t c = a; c < b; c++) bad[all[c].face_way >> 1] = 1;
        }
        a = b;
    }
}

static double dot3(const double *a, const double *b)
{
    return a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
}

/* v's largest component's power of two: v scaled by 2^-e has its largest
 * component in [0.5, 1); 0 for the zero vector. */
static int scale_of(const double *v)
{
    int e = 0;
    (void)frexp(ht__fmax(ht__fmax(fabs(v[0]), fabs(v[1])), fabs(v[2])), &e);
    return e;
}

/* Squares of lengths in this range of powers of two are summed without
 * overflow, and their products and square roots stay in range. */
static int square_in_range(double v)
{
    return v >= 0x1p-480 && v <= 0x1p480;
}

/* The length of a, without overflow or underflow.  Where its square is in
 * range the plain formula is used; elsewhere a is first scaled by a power
 * of two, which changes no bit but the exponent's (as halftone/vectors.py
 * does for the geometry). */
static double length3(const double *a)
{
    const double aa = dot3(a, a);
    if (square_in_range(aa)) return sqrt(aa);
    const int e = scale_of(a);
    const double sa[3] = {ldexp(a[0], -e), ldexp(a[1], -e), ldexp(a[2], -e)};
    return ldexp(sqrt(dot3(sa, sa)), e);
}

/* Which way a face of normal n looks along `ray`: bit 0 set if n points
 * along it, bit 1 if against it, by more than FACING_MARGIN of their
 * lengths (neither: too near edge-on to tell).  A face's normal has the
 * units of an area, so n . ray those of a volume: at coordinates of 1e77
 * the squares overflow, below 1e-100 the product underflows into noise.
 * Out of the safe range both vectors are first scaled by powers of two,
 * which changes no bit of the answer, so a scene scaled by a power of two
 * hides the same faces. */
static int facing(const double *n, const double *ray)
{
    const double nn = dot3(n, n), rr = dot3(ray, ray);
    double along, margin;
    if (square_in_range(nn) && square_in_range(rr)) {
        along = dot3(n, ray);
        margin = FACING_MARGIN * sqrt(nn * rr);
    } else {
        const int en = scale_of(n), er = scale_of(ray);
        const double sn[3] = {ldexp(n[0], -en), ldexp(n[1], -en), ldexp(n[2], -en)};
        const double sr[3] = {ldexp(ray[0], -er), ldexp(ray[1], -er), ldexp(ray[2], -er)};
        along = dot3(sn, sr);
        margin = FACING_MARGIN * sqrt(dot3(sn, sn) * dot3(sr, sr));
    }
    return (along > margin) | (-along > margin) << 1;
}

static void cross3(const double *a, const double *b, double *out)
{
    out[0] = a[1] * b[2] - a[2] * b[1];
    out[1] = a[2] * b[0] - a[0] * b[2];
    out[2] = a[0] * b[1] - a[1] * b[0];
}

/* Twice the fan normal of face f, by its vertex order, from points relative
 * to `origin` and scaled by `inverse`, a power of two (and, when `volume` is
 * given, six times the signed volume each triangle of its fan spans with the
 * origin, into volume[0 .. e - b - 2)).  The scaling is exact, and keeps a
 * volume, a product of three coordinates, in range for a surface of any
 * size. */
static void fan(const double *xyz, int64_t b, int64_t e, const double *origin, double inverse,
                double *normal, double *volume)
{
    double p0[3], p1[3], p2[3], n[3];
    normal[0] = normal[1] = normal[2] = 0;
    for (int d = 0; d < 3; d++) p0[d] = (xyz[3 * b + d] - origin[d]) * inverse;
    for (int d = 0; d < 3; d++) p1[d] = (xyz[3 * (b + 1) + d] - origin[d]) * inverse;
    for (int64_t i = b + 2; i < e; i++) {
        for (int d = 0; d < 3; d++) p2[d] = (xyz[3 * i + d] - origin[d]) * inverse;
        double u[3] = {p1[0] - p0[0], p1[1] - p0[1], p1[2] - p0[2]};
        double v[3] = {p2[0] - p0[0], p2[1] - p0[1], p2[2] - p0[2]};
        cross3(u, v, n);
        for (int d = 0; d < 3; d++) normal[d] += n[d];
        if (volume) {
            double c[3];
            cross3(p1, p2, c);
            volume[i - b - 2] = dot3(p0, c);
        }
        memcpy(p1, p2, sizeof p1);
    }
}

/* One thread's faces of the pass over each face (below). */
typedef struct face_pass {
    const ht_back_faces_input *in;
    const int32_t *surface_of;
    const surface *surfaces;   /* read only: their origins, scales, candidacy */
    int32_t n_candidates;
    surface_part *part;        /* [n_candidates]: this thread's own */
    double *volume_terms;      /* face f's fan triangles from offsets[f] - 2 f */
    double *areas;             /* [n] */
    double *normals;           /* [n][3] */
    int64_t f_begin, f_end;
} face_pass;

/* Faces f_begin .. f_end - 1 of candidate surfaces: the box of its
 * vertices, its volume terms and area, and its normal from its first
 * vertex (which way it looks is the view's: view_pass_run). */
static void *face_pass_run(void *arg)
{
    face_pass *fp = arg;
    const ht_back_faces_input *in = fp->in;
    const double *xyz = in->xyz;
    const int64_t *offsets = in->offsets;
    for (int32_t k = 0; k < fp->n_candidates; k++) {
        surface_part *p = &fp->part[k];
        for (int d = 0; d < 3; d++) {
            p->lo[d] = INFINITY;
            p->hi[d] = -INFINITY;
        }
    }
    double normal[3];
    for (int64_t f = fp->f_begin; f < fp->f_end; f++) {
        const surface *s = &fp->surfaces[fp->surface_of[f]];
        if (!s->ok) continue;
        surface_part *p = &fp->part[s->part];
        for (int64_t i = offsets[f]; i < offsets[f + 1]; i++) {
            const double *q = xyz + 3 * i;
            for (int d = 0; d < 3; d++) {
                if (q[d] < p->lo[d]) p->lo[d] = q[d];
                if (q[d] > p->hi[d]) p->hi[d] = q[d];
            }
        }
        fan(xyz, offsets[f], offsets[f + 1], s->origin, s->inverse, normal,
            fp->volume_terms + offsets[f] - 2 * f);
        fp->areas[f] = length3(normal);
        fan(xyz, offsets[f], offsets[f + 1], xyz + 3 * offsets[f], 1.0, fp->normals + 3 * f, NULL);
    }
    return NULL;
}

/* The scratch ht_find_closed_surfaces uses (ht_hidden_back_faces' has its
 * answer's arrays and the view's scratch before it). */
static size_t closed_scratch_size(size_t n, size_t nv, int32_t threads)
{
    return n * sizeof(surface)                          /* per surface (at most n)    */
         + (n + 2) * sizeof(surface_part)               /* one thread's part of them   */
         + nv * sizeof(double)                          /* the faces' volume terms     */
         + n * sizeof(double)                           /* and their areas             */
         + nv * sizeof(deferred_edge)                   /* edges between threads' points */
         + nv * (2 * sizeof(int32_t) + 1)               /* each vertex's point; each point's
                                                           number for all, and if shared */
         + tables_slots(nv, threads) * sizeof(int32_t)  /* vertex tables, then edges' starts */
         + nv * sizeof(edge_record)                     /* edges by their lower point  */
         + n * (2 * sizeof(int32_t) + 1) + 64;          /* parent, surface, bad face   */
}

size_t ht_back_faces_view_scratch_size(int32_t n_surfaces, int32_t threads)
{
    if (n_surfaces < 0 || threads < 1 || threads > HT_MAX_THREADS) return 0;
    return ((size_t)closed_threads(threads) + 1) * ((size_t)n_surfaces + 64);
}

/* ht_hidden_back_faces' scratch before ht_find_closed_surfaces' own: the
 * surfaces' arrays and the view's scratch, each from a multiple of 16. */
static size_t round16(size_t bytes)
{
    return (bytes + 15) & ~(size_t)15;
}

static size_t answer_bytes(size_t n, int32_t threads)
{
    return n * (sizeof(ht_closed_surface) + 3 * sizeof(double)) + round16(n * sizeof(int32_t))
         + round16(ht_back_faces_view_scratch_size((int32_t)n, threads));
}

size_t ht_back_faces_scratch_size(int64_t n_polygons, int64_t n_vertices, int32_t threads)
{
    if (n_polygons < 0 || n_vertices < 0 || n_polygons > INT32_MAX || n_vertices > INT32_MAX
        || threads < 1 || threads > HT_MAX_THREADS)
        return 0;
    threads = closed_threads(threads);
    return answer_bytes((size_t)n_polygons, threads) + closed_scratch_size((size_t)n_polygons, (size_t)n_vertices, threads);
}

/* The input's numbers in range, before any size is worked out from them. */
static int input_in_range(const ht_back_faces_input *in)
{
    if (!in || !in->xyz || !in->offsets) return 0;
    if (in->threads < 0 || in->threads > HT_MAX_THREADS) return 0;
    return ht_back_faces_scratch_size(in->n_polygons, in->n_vertices, in->threads < 1 ? 1 : in->threads) != 0;
}

/* The input in range (HT_ERR_ARGUMENT), and then, once the scratch is
 * known to be enough (needed: its bytes), its offsets. */
static int check_input(const ht_back_faces_input *in, size_t scratch_size, size_t needed)
{
    if (!input_in_range(in)) return HT_ERR_ARGUMENT;
    if (scratch_size < needed) return HT_ERR_SCRATCH;
    const int64_t n = in->n_polygons;
    if (in->offsets[0] != 0 || in->offsets[n] != in->n_vertices) return HT_ERR_OFFSETS;
    for (int64_t f = 0; f < n; f++)  /* offsets[f] >= 0 here, so no overflow */
        if (in->offsets[f + 1] < in->offsets[f] || in->offsets[f + 1] - in->offsets[f] < 3)
            return HT_ERR_OFFSETS;
    return HT_OK;
}

int ht_find_closed_surfaces(const ht_back_faces_input *in, void *scratch, size_t scratch_size,
                            ht_closed_surfaces *out)
{
    if (!out || !input_in_range(in)) return HT_ERR_ARGUMENT;
    const int checked = check_input(in, scratch ? scratch_size : 0,
                                    closed_scratch_size((size_t)in->n_polygons, (size_t)in->n_vertices,
                                                        closed_threads(in->threads)));
    if (checked != HT_OK) return checked;
    const int64_t n = in->n_polygons, nv = in->n_vertices;
    if (n > 0 && (!out->surface_of || !out->normals || !out->surfaces)) return HT_ERR_ARGUMENT;
    out->n_surfaces = 0;
    if (n < 4) {  /* a closed surface has four faces at least */
        if (!ht__all_finite(in->xyz, 3 * nv)) return HT_ERR_NONFINITE;
        for (int64_t f = 0; f < n; f++) out->surface_of[f] = -1;
        return HT_OK;
    }

    const int32_t threads = closed_threads(in->threads);
    char *at = scratch;
    surface *surfaces = (surface *)at;  /* doubles first: aligned */
    at += (size_t)n * sizeof(surface);
    surface_part *parts = (surface_part *)at;
    at += ((size_t)n + 2) * sizeof(surface_part);
    double *volume_terms = (double *)at;  /* (nv - 2 n of them) */
    at += (size_t)nv * sizeof(double);
    double *areas = (double *)at;
    at += (size_t)n * sizeof(double);
    deferred_edge *deferred_edges = (deferred_edge *)at;
    at += (size_t)nv * sizeof(deferred_edge);
    int32_t *point = (int32_t *)at;
    at += (size_t)nv * sizeof(int32_t);
    int32_t *everyone = (int32_t *)at;
    at += (size_t)nv * sizeof(int32_t);
    int32_t *tables = (int32_t *)at;
    at += tables_slots((size_t)nv, threads) * sizeof(int32_t);
    edge_record *edges = (edge_record *)at;
    at += (size_t)nv * sizeof(edge_record);
    int32_t *parent = (int32_t *)at;
    at += (size_t)n * sizeof(int32_t);
    int32_t *surface_of = (int32_t *)at;
    at += (size_t)n * sizeof(int32_t);
    uint8_t *bad = (uint8_t *)at;
    at += (size_t)n;
    uint8_t *shared = (uint8_t *)at;

    const double *xyz = in->xyz;
    const int64_t *offsets = in->offsets;
    weld_share shares[HT_MAX_THREADS];
    int32_t *table = tables;
    for (int32_t t = 0; t < threads; t++) {
        weld_share *w = &shares[t];
        memset(w, 0, sizeof *w);
        w->xyz = xyz;
        w->offsets = offsets;
        w->f_begin = n * t / threads;  /* (n <= INT32_MAX: no overflow) */
        w->f_end = n * (t + 1) / threads;
        w->v_begin = offsets[w->f_begin];
        w->v_end = offsets[w->f_end];
        w->table = table;
        w->slots = table_slots((size_t)(w->v_end - w->v_begin));
        table += w->slots;
        w->point = point;
        w->everyone = everyone;
        w->shared = shared;
        w->edges = edges;
        w->deferred = deferred_edges;
        w->parent = parent;
        w->bad = bad;
        w->all = shares;
        w->threads = threads;
    }
    ht__run_threads(threads, weld_run, shares, sizeof shares[0]);
    for (int32_t t = 0; t < threads; t++)
        if (shares[t].n_points < 0) return HT_ERR_NONFINITE;
    for (int64_t f = 0; f < n; f++) parent[f] = (int32_t)f;
    memset(bad, 0, (size_t)n);
    int32_t match_threads = threads;
    if (threads > 1) {
        /* A sample of the points first: how many do other runs have too? */
        int64_t n_shared = 0, n_sampled = 0;
        for (int32_t t = 0; t < threads; t++) shares[t].every = SHARE_SAMPLE;
        ht__run_threads(threads, share_run, shares, sizeof shares[0]);
        for (int32_t t = 0; t < threads; t++) {
            n_shared += shares[t].n_shared;
            n_sampled += (shares[t].n_points + SHARE_SAMPLE - 1) / SHARE_SAMPLE;
            shares[t].n_shared = 0;
            shares[t].every = 1;
        }
        if (n_shared <= n_sampled / 8) {
            ht__run_threads(threads, share_run, shares, sizeof shares[0]);
        } else {
            /* Faces in no order (a soup of triangles): most edges would be
             * put by, and matched on one thread at the end in n log n.
             * Welded again on one thread instead, for the same answer. */
            weld_share *w = &shares[0];
            w->f_begin = 0, w->f_end = n, w->v_begin = 0, w->v_end = nv;
            w->table = tables;
            w->slots = table_slots((size_t)nv);  /* (within tables_slots) */
            w->threads = match_threads = 1;
            weld_run(w);
        }
    }
    ht__run_threads(match_threads, match_run, shares, sizeof shares[0]);
    if (match_threads > 1) match_deferred(shares, match_threads, deferred_edges, parent, bad);

    /* The surfaces, numbered in the order of their first faces: a root face
     * comes before the rest of its surface (unite keeps the lower number),
     * so surface_of[r] is set when its other faces ask.  Only as many
     * records are touched as there are surfaces, which for a mesh is a few,
     * and not one a face.  A surface's scale is its first face's: in units
     * of it a mesh's volume, whatever its size, stays far inside the float
     * range (unless that face is some 1e-100 of the surface: see below). */
    int32_t n_surfaces = 0;
    for (int64_t f = 0; f < n; f++) {
        const int32_t r = find(parent, (int32_t)f);
        if (r == f) {
            surface *s = &surfaces[n_surfaces];
            s->ok = 1;
            s->volume = s->area = 0;
            double size = 0;
            for (int d = 0; d < 3; d++) {
                s->lo[d] = INFINITY;
                s->hi[d] = -INFINITY;
                s->origin[d] = xyz[3 * offsets[f] + d];
            }
            for (int64_t i = offsets[f] + 1; i < offsets[f + 1]; i++)
                for (int d = 0; d < 3; d++) size = ht__fmax(size, fabs(xyz[3 * i + d] - s->origin[d]));
            (void)frexp(size, &s->scale);
            /* (not so far that 2^-scale leaves the range: a face of 1e-300) */
            s->scale = s->scale < -1000 ? -1000 : (s->scale > 1000 ? 1000 : s->scale);
            s->inverse = ldexp(1.0, -s->scale);
            surface_of[f] = n_surfaces++;
        } else {
            surface_of[f] = surface_of[r];
        }
    }
    /* Each surface: closed, opaque, its box, its volume (whose sign says
     * which way its faces point) and its area.  The volume is taken from a
     * point on the surface, so its rounding is that of the surface's size,
     * not of its distance from the world's origin.  The faces are shared
     * among the threads, each finding its part of each surface and each
     * face's terms; the terms are then summed in the faces' order, so the
     * sums are the same bits on any number of threads. */
    /* Surfaces with a face that is bad (or not opaque) are out: the others
     * are numbered for the threads' parts of them (a mesh is one). */
    for (int64_t f = 0; f < n; f++)
        if (bad[f] || (in->opaque && !in->opaque[f])) surfaces[surface_of[f]].ok = 0;
    int32_t n_candidates = 0;
    for (int32_t k = 0; k < n_surfaces; k++) surfaces[k].part = surfaces[k].ok ? n_candidates++ : -1;
    for (int64_t f = 0; f < n; f++) out->surface_of[f] = surfaces[surface_of[f]].part;
    if (n_candidates == 0) return HT_OK;  /* nothing can be hidden */
    /* Each thread's part of the candidates, two apart (a mesh's one part on
     * each thread, side by side, would pass its cache line between the
     * cores at every face), where the vertex tables and edge lists were:
     * as many threads as that room takes, one at least (its own room). */
    const size_t part_room = (size_t)((char *)(edges + nv) - (char *)deferred_edges);
    const size_t per_part = ((size_t)n_candidates + 2) * sizeof(surface_part);
    int32_t face_threads = threads;
    while (face_threads > 1 && (size_t)face_threads * per_part > part_room) face_threads--;
    if (face_threads > 1) parts = (surface_part *)(void *)deferred_edges;  /* (8-byte aligned) */
    face_pass passes[HT_MAX_THREADS];
    for (int32_t t = 0; t < face_threads; t++) {
        face_pass *fp = &passes[t];
        fp->in = in;
        fp->surface_of = surface_of;
        fp->surfaces = surfaces;
        fp->n_candidates = n_candidates;
        fp->part = parts + (size_t)t * ((size_t)n_candidates + 2);
        fp->volume_terms = volume_terms;
        fp->areas = areas;
        fp->normals = out->normals;
        fp->f_begin = n * t / face_threads;  /* (n <= INT32_MAX: no overflow) */
        fp->f_end = n * (t + 1) / face_threads;
    }
    ht__run_threads(face_threads, face_pass_run, passes, sizeof passes[0]);
    for (int32_t k = 0; k < n_surfaces; k++) {
        surface *s = &surfaces[k];
        if (!s->ok) continue;
        for (int32_t t = 0; t < face_threads; t++) {
            const surface_part *p = &passes[t].part[s->part];
            for (int d = 0; d < 3; d++) {
                s->lo[d] = ht__fmin(s->lo[d], p->lo[d]);
                s->hi[d] = ht__fmax(s->hi[d], p->hi[d]);
            }
        }
    }
    for (int64_t f = 0; f < n; f++) {
        surface *s = &surfaces[surface_of[f]];
        if (!s->ok) continue;
        const double *term = volume_terms + offsets[f] - 2 * f;
        for (int64_t i = 0; i < offsets[f + 1] - offsets[f] - 2; i++) s->volume += term[i];
        s->area += areas[f];
    }
    for (int32_t k = 0; k < n_surfaces; k++) {
        const surface *s = &surfaces[k];
        if (!s->ok) continue;
        ht_closed_surface *o = &out->surfaces[s->part];
        o->volume = s->volume;
        o->area = s->area;
        o->diagonal2 = 0;
        for (int d = 0; d < 3; d++) {
            const double side = (s->hi[d] - s->lo[d]) * s->inverse;
            o->diagonal2 += side * side;
            o->lo[d] = s->lo[d];
            o->hi[d] = s->hi[d];
        }
    }
    out->n_surfaces = n_candidates;
    return HT_OK;
}

/* One thread's faces of the pass for a view. */
typedef struct view_pass {
    const ht_back_faces_input *in;
    const ht_closed_surfaces *cs;
    const uint8_t *state;    /* [n_surfaces]: SURFACE_* */
    uint8_t *behind;         /* [n_surfaces]: this thread's own: a vertex at or behind the near plane */
    uint8_t *facing;         /* [n]: each face's facing() bits */
    int64_t f_begin, f_end;
} view_pass;

enum { SURFACE_OUT = 0, SURFACE_IN_FRONT = 1, SURFACE_CHECK_VERTICES = 2 };

/* Is every vertex of face f in front of the near plane? */
static int face_in_front(const ht_back_faces_input *in, int64_t f)
{
    for (int64_t i = in->offsets[f]; i < in->offsets[f + 1]; i++) {
        const double *q = in->xyz + 3 * i;
        const double rel[3] = {q[0] - in->eye[0], q[1] - in->eye[1], q[2] - in->eye[2]};
        if (!(dot3(rel, in->forward) > in->near)) return 0;
    }
    return 1;
}

static void *view_pass_run(void *arg)
{
    view_pass *vp = arg;
    const ht_back_faces_input *in = vp->in;
    const double *xyz = in->xyz;
    for (int64_t f = vp->f_begin; f < vp->f_end; f++) {
        const int32_t k = vp->cs->surface_of[f];
        if (k < 0 || vp->state[k] == SURFACE_OUT || vp->behind[k]) continue;
        if (vp->state[k] == SURFACE_CHECK_VERTICES && !face_in_front(in, f)) {
            vp->behind[k] = 1;
            continue;
        }
        const double *p0 = xyz + 3 * in->offsets[f];
        double ray[3];
        for (int d = 0; d < 3; d++) ray[d] = in->perspective ? p0[d] - in->eye[d] : in->forward[d];
        vp->facing[f] = (uint8_t)facing(vp->cs->normals + 3 * f, ray);
    }
    return NULL;
}

/* Is all of the box in front of the near plane, by a margin no rounding
 * of a vertex's depth in it crosses?  (Else its vertices are asked.) */
static int box_in_front(const ht_back_faces_input *in, const double *lo, const double *hi)
{
    /* A vertex's depth and a corner's are each within some ulps of this of
     * their own, and the vertex's is no less than the least corner's */
    double size = fabs(in->near);
    for (int d = 0; d < 3; d++) size += (ht__fmax(fabs(lo[d]), fabs(hi[d])) + fabs(in->eye[d])) * fabs(in->forward[d]);
    const double margin = 1e-9 * size;
    for (int c = 0; c < 8; c++) {
        const double q[3] = {(c & 1) ? hi[0] : lo[0], (c & 2) ? hi[1] : lo[1], (c & 4) ? hi[2] : lo[2]};
        const double rel[3] = {q[0] - in->eye[0], q[1] - in->eye[1], q[2] - in->eye[2]};
        if (!(dot3(rel, in->forward) > in->near + margin)) return 0;
    }
    return 1;
}

int ht_back_faces_in_view(const ht_back_faces_input *in, const ht_closed_surfaces *cs,
                          void *scratch, size_t scratch_size, uint8_t *hidden, int64_t *n_hidden)
{
    if (!input_in_range(in) || !cs || !hidden || !n_hidden || cs->n_surfaces < 0
        || cs->n_surfaces > in->n_polygons)
        return HT_ERR_ARGUMENT;
    const int32_t m = cs->n_surfaces, threads = closed_threads(in->threads);
    const int checked = check_input(in, scratch ? scratch_size : 0, ht_back_faces_view_scratch_size(m, threads));
    if (checked != HT_OK) return checked;
    const int64_t n = in->n_polygons;
    if (n > 0 && (!cs->surface_of || !cs->normals || (m > 0 && !cs->surfaces))) return HT_ERR_ARGUMENT;
    for (int64_t f = 0; f < n; f++)
        if (cs->surface_of[f] < -1 || cs->surface_of[f] >= m) return HT_ERR_ARGUMENT;
    memset(hidden, 0, (size_t)n);
    *n_hidden = 0;
    if (m == 0) return HT_OK;
    /* Each surface: not flat, and in front of the near plane (its box, or
     * else every vertex), which puts the eye outside it too: a surface
     * round the eye would pass behind it as well, and so would one of its
     * vertices. */
    uint8_t *state = scratch, *behind = state + m + 64;
    int any = 0;
    for (int32_t k = 0; k < m; k++) {
        const ht_closed_surface *s = &cs->surfaces[k];
        /* Too thin to trust: its mean thickness (volume over area) under
         * in->thickness of its size.  Faces back to back are a tie, not one in
         * front of the other, and faces that leave their planes by as much as
         * the scene allows can enclose a sliver of volume between them.
         * V / A > t d, with volume = 6 V and area = 2 A, all three in the
         * surface's units.  A sum that left the range (a first face 1e-100
         * of its surface, whose units make the others' volumes overflow) has
         * lost its sign: such a surface keeps its back faces. */
        if (!isfinite(s->volume) || !isfinite(s->area)
            || !(fabs(s->volume) > 3 * s->area * in->thickness * sqrt(s->diagonal2)))
            state[k] = SURFACE_OUT;
        else
            state[k] = box_in_front(in, s->lo, s->hi) ? SURFACE_IN_FRONT : SURFACE_CHECK_VERTICES;
        any |= state[k] != SURFACE_OUT;
    }
    if (!any) return HT_OK;
    view_pass passes[HT_MAX_THREADS];
    for (int32_t t = 0; t < threads; t++) {
        view_pass *vp = &passes[t];
        vp->in = in;
        vp->cs = cs;
        vp->state = state;
        vp->behind = behind + (size_t)t * ((size_t)m + 64);  /* (apart: a cache line between) */
        memset(vp->behind, 0, (size_t)m);
        vp->facing = hidden;  /* (each face's bits, made its answer below) */
        vp->f_begin = n * t / threads;
        vp->f_end = n * (t + 1) / threads;
    }
    ht__run_threads(threads, view_pass_run, passes, sizeof passes[0]);
    for (int32_t t = 0; t < threads; t++)
        for (int32_t k = 0; k < m; k++)
            if (passes[t].behind[k]) state[k] = SURFACE_OUT;
    /* Back faces: the normal, turned by the surface's orientation to point
     * out, points along the ray that reaches the face. */
    int64_t count = 0;
    for (int64_t f = 0; f < n; f++) {
        const int32_t k = cs->surface_of[f];
        if (k < 0 || state[k] == SURFACE_OUT) {
            hidden[f] = 0;
            continue;
        }
        hidden[f] = (hidden[f] >> (cs->surfaces[k].volume > 0 ? 0 : 1)) & 1;
        count += hidden[f];
    }
    *n_hidden = count;
    return HT_OK;
}

int ht_hidden_back_faces(const ht_back_faces_input *in, void *scratch, size_t scratch_size,
                         uint8_t *hidden, int64_t *n_hidden)
{
    if (!hidden || !n_hidden || !input_in_range(in)) return HT_ERR_ARGUMENT;
    const int checked = check_input(in, scratch ? scratch_size : 0,
                                    ht_back_faces_scratch_size(in->n_polygons, in->n_vertices,
                                                               in->threads < 1 ? 1 : in->threads));
    if (checked != HT_OK) return checked;
    const int64_t n = in->n_polygons;
    const int32_t threads = closed_threads(in->threads);
    /* The answer's arrays first, doubles aligned; the surfaces' scratch after */
    char *at = scratch;
    ht_closed_surfaces cs;
    cs.surfaces = (ht_closed_surface *)(void *)at;
    at += (size_t)n * sizeof(ht_closed_surface);
    cs.normals = (double *)(void *)at;
    at += (size_t)n * 3 * sizeof(double);
    cs.surface_of = (int32_t *)(void *)at;
    at += round16((size_t)n * sizeof(int32_t));
    const size_t view_size = ht_back_faces_view_scratch_size((int32_t)n, threads);
    uint8_t *view_scratch = (uint8_t *)at;
    at += round16(view_size);  /* (answer_bytes in all) */
    const int status = ht_find_closed_surfaces(in, at, scratch_size - (size_t)(at - (char *)scratch), &cs);
    if (status != HT_OK) return status;
    return ht_back_faces_in_view(in, &cs, view_scratch, view_size, hidden, n_hidden);
}
