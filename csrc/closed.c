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
 * united into surfaces with union-find. */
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

/* What one thread finds of a surface from its faces: their box, and
 * whether they keep it a candidate (min and max, and "and", give the same
 * answers merged in any order). */
typedef struct surface_part {
    double lo[3], hi[3];
    int32_t ok;
} surface_part;

typedef struct edge_record {
    int32_t high;       /* the higher point */
    uint32_t face_way;  /* its face times two, plus one if it runs low -> high */
} edge_record;

static size_t pow2_at_least(size_t n)
{
    size_t p = 16;
    while (p < n) p <<= 1;
    return p;
}

/* The vertex table holds at most one key per vertex: linear probing at a
 * load of at most 3/4. */
static size_t table_slots(size_t n_vertices)
{
    return pow2_at_least(n_vertices + n_vertices / 3 + 1);
}

size_t ht_back_faces_scratch_size(int64_t n_polygons, int64_t n_vertices, int32_t threads)
{
    if (n_polygons < 0 || n_vertices < 0 || n_polygons > INT32_MAX || n_vertices > INT32_MAX
        || threads < 1 || threads > HT_MAX_THREADS)
        return 0;
    const size_t nv = (size_t)n_vertices, n = (size_t)n_polygons;
    return n * sizeof(surface)                          /* per surface (at most n)    */
         + (size_t)threads * n * sizeof(surface_part)   /* each thread's share of them */
         + nv * sizeof(double)                          /* the faces' volume terms     */
         + n * sizeof(double)                           /* and their areas             */
         + nv * sizeof(int32_t)                         /* welded point of each vertex */
         + table_slots(nv) * sizeof(int32_t)            /* vertex table, then edges' starts */
         + nv * sizeof(edge_record)                     /* edges by their lower point  */
         + n * (2 * sizeof(int32_t) + 1) + 64;          /* parent, surface, bad face   */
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

/* point[i]: the number of vertex i's point (its coordinates), numbered in
 * the order first met, so that a mesh's neighbours get near numbers;
 * returns how many points, or -1 if a coordinate is not finite (checked
 * here, where every vertex is read anyway, rather than in a pass of its
 * own over a mesh's megabytes). */
static int32_t weld(const double *xyz, int64_t nv, int32_t *table, size_t slots, int32_t *point)
{
    int32_t n_points = 0;
    for (size_t s = 0; s < slots; s++) table[s] = -1;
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
            if (held >= 0) PREFETCH(xyz + 3 * (size_t)held);
        }
        for (;;) {
            const int32_t j = table[s];
            if (j < 0) {
                table[s] = (int32_t)i;
                point[i] = n_points++;
                break;
            }
            const double *q = xyz + 3 * j;
            if (q[0] == p[0] && q[1] == p[1] && q[2] == p[2]) {
                point[i] = point[j];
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
 * so is their whole surface, which is all that matters). */
typedef struct edge_lists {
    int32_t *start;     /* [n_points + 1] */
    edge_record *edges; /* [nv] */
} edge_lists;

static int by_high(const void *a, const void *b)
{
    const edge_record *p = a, *q = b;
    return (p->high > q->high) - (p->high < q->high);
}

static void match_edges(const int64_t *offsets, int64_t n, const int32_t *point, int32_t n_points,
                        const edge_lists *g, int32_t *parent, uint8_t *bad)
{
    memset(g->start, 0, ((size_t)n_points + 1) * sizeof(int32_t));
    for (int64_t f = 0; f < n; f++) {
        const int64_t b = offsets[f], e = offsets[f + 1];
        for (int64_t i = b; i < e; i++) {
            const int32_t u = point[i], v = point[i + 1 < e ? i + 1 : b];
            if (u == v) bad[f] = 1;  /* a repeated vertex */
            else g->start[(u < v ? u : v) + 1]++;
        }
    }
    for (int32_t p = 0; p < n_points; p++) g->start[p + 1] += g->start[p];
    for (int64_t f = 0; f < n; f++) {  /* fill, moving each start on; undone below */
        const int64_t b = offsets[f], e = offsets[f + 1];
        for (int64_t i = b; i < e; i++) {
            const int32_t u = point[i], v = point[i + 1 < e ? i + 1 : b];
            if (u == v) continue;
            edge_record *r = &g->edges[g->start[u < v ? u : v]++];
            r->high = u < v ? v : u;
            r->face_way = (uint32_t)f << 1 | (u < v);
        }
    }
    for (int32_t p = n_points; p > 0; p--) g->start[p] = g->start[p - 1];
    g->start[0] = 0;
    /* A point's edges by their other end (a cone's apex has thousands),
     * then each run of one edge: met twice, once each way? */
    for (int32_t p = 0; p < n_points; p++) {
        edge_record *list = g->edges + g->start[p];
        const int32_t count = g->start[p + 1] - g->start[p];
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
    uint8_t *bad;              /* [n]: read, then each face's facing */
    int64_t f_begin, f_end;
} face_pass;

/* Faces f_begin .. f_end - 1 of candidate surfaces: whether each is in
 * front of the near plane, the box of its vertices, its volume terms and
 * area, and which way it looks, for either orientation of its surface (into
 * its byte of `bad`, which has been read).  A surface found no candidate is
 * passed by for the rest of the faces here: nothing more of it matters. */
static void *face_pass_run(void *arg)
{
    face_pass *fp = arg;
    const ht_back_faces_input *in = fp->in;
    const double *xyz = in->xyz;
    const int64_t *offsets = in->offsets;
    for (int32_t k = 0; k < fp->n_candidates; k++) {
        surface_part *p = &fp->part[k];
        p->ok = 1;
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
        if (!p->ok) continue;
        for (int64_t i = offsets[f]; i < offsets[f + 1]; i++) {
            const double *q = xyz + 3 * i;
            const double rel[3] = {q[0] - in->eye[0], q[1] - in->eye[1], q[2] - in->eye[2]};
            if (!(dot3(rel, in->forward) > in->near)) p->ok = 0;
            for (int d = 0; d < 3; d++) {
                if (q[d] < p->lo[d]) p->lo[d] = q[d];
                if (q[d] > p->hi[d]) p->hi[d] = q[d];
            }
        }
        fan(xyz, offsets[f], offsets[f + 1], s->origin, s->inverse, normal,
            fp->volume_terms + offsets[f] - 2 * f);
        fp->areas[f] = length3(normal);
        const double *p0 = xyz + 3 * offsets[f];
        fan(xyz, offsets[f], offsets[f + 1], p0, 1.0, normal, NULL);
        double ray[3];
        for (int d = 0; d < 3; d++) ray[d] = in->perspective ? p0[d] - in->eye[d] : in->forward[d];
        fp->bad[f] = (uint8_t)facing(normal, ray);
    }
    return NULL;
}

int ht_hidden_back_faces(const ht_back_faces_input *in, void *scratch, size_t scratch_size,
                         uint8_t *hidden, int64_t *n_hidden)
{
    if (!in || !hidden || !n_hidden || !in->xyz || !in->offsets) return HT_ERR_ARGUMENT;
    const int64_t n = in->n_polygons, nv = in->n_vertices;
    const size_t need = ht_back_faces_scratch_size(n, nv, in->threads < 1 ? 1 : in->threads);
    if (need == 0) return HT_ERR_ARGUMENT;
    if (!scratch || scratch_size < need) return HT_ERR_SCRATCH;
    if (in->offsets[0] != 0 || in->offsets[n] != nv) return HT_ERR_OFFSETS;
    for (int64_t f = 0; f < n; f++)  /* offsets[f] >= 0 here, so no overflow */
        if (in->offsets[f + 1] < in->offsets[f] || in->offsets[f + 1] - in->offsets[f] < 3)
            return HT_ERR_OFFSETS;
    if (n < 4) {  /* a closed surface has four faces at least */
        if (!ht__all_finite(in->xyz, 3 * nv)) return HT_ERR_NONFINITE;
        memset(hidden, 0, (size_t)n);
        *n_hidden = 0;
        return HT_OK;
    }

    const size_t slots = table_slots((size_t)nv);
    char *at = scratch;
    surface *surfaces = (surface *)at;  /* doubles first: aligned */
    at += (size_t)n * sizeof(surface);
    surface_part *parts = (surface_part *)at;
    at += (size_t)(in->threads < 1 ? 1 : in->threads) * (size_t)n * sizeof(surface_part);
    double *volume_terms = (double *)at;  /* (nv - 2 n of them) */
    at += (size_t)nv * sizeof(double);
    double *areas = (double *)at;
    at += (size_t)n * sizeof(double);
    int32_t *point = (int32_t *)at;
    at += (size_t)nv * sizeof(int32_t);
    int32_t *table = (int32_t *)at;
    at += slots * sizeof(int32_t);
    edge_lists edges;
    edges.start = table;  /* once the points are welded: slots > nv >= the points */
    edges.edges = (edge_record *)at;
    at += (size_t)nv * sizeof(edge_record);
    int32_t *parent = (int32_t *)at;
    at += (size_t)n * sizeof(int32_t);
    int32_t *surface_of = (int32_t *)at;
    at += (size_t)n * sizeof(int32_t);
    uint8_t *bad = (uint8_t *)at;  /* then, once read, each face's facing (below) */

    const double *xyz = in->xyz;
    const int64_t *offsets = in->offsets;
    const int32_t n_points = weld(xyz, nv, table, slots, point);
    if (n_points < 0) return HT_ERR_NONFINITE;
    memset(hidden, 0, (size_t)n);
    *n_hidden = 0;
    for (int64_t f = 0; f < n; f++) parent[f] = (int32_t)f;
    memset(bad, 0, (size_t)n);
    match_edges(offsets, n, point, n_points, &edges, parent, bad);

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
    /* Each surface: closed, opaque, in front of the near plane, its box,
     * its volume (whose sign says which way its faces point) and its area.
     * In front of the near plane puts the eye outside it too: a surface
     * round the eye would pass behind it as well, and so would one of its
     * vertices.  The volume is taken from a point on the surface, so its
     * rounding is that of the surface's size, not of its distance from the
     * world's origin.  The faces are shared among the threads, each finding
     * its part of each surface and each face's terms; the terms are then
     * summed in the faces' order, so the sums are the same bits on any
     * number of threads. */
    /* Surfaces with a face that is bad (or not opaque) are out: the others
     * are numbered for the threads' parts of them (a mesh is one). */
    for (int64_t f = 0; f < n; f++)
        if (bad[f] || (in->opaque && !in->opaque[f])) surfaces[surface_of[f]].ok = 0;
    int32_t n_candidates = 0;
    for (int32_t k = 0; k < n_surfaces; k++) surfaces[k].part = surfaces[k].ok ? n_candidates++ : -1;
    if (n_candidates == 0) return HT_OK;  /* nothing hidden */
    face_pass passes[HT_MAX_THREADS];
    const int32_t threads = in->threads < 1 ? 1 : in->threads;
    for (int32_t t = 0; t < threads; t++) {
        face_pass *fp = &passes[t];
        fp->in = in;
        fp->surface_of = surface_of;
        fp->surfaces = surfaces;
        fp->n_candidates = n_candidates;
        /* (n apart, not n_candidates: a mesh's one part on each thread, side
         * by side, would pass its cache line between the cores at every face) */
        fp->part = parts + (size_t)t * (size_t)n;
        fp->volume_terms = volume_terms;
        fp->areas = areas;
        fp->bad = bad;
        fp->f_begin = n * t / threads;  /* (n <= INT32_MAX: no overflow) */
        fp->f_end = n * (t + 1) / threads;
    }
    ht__run_threads(threads, face_pass_run, passes, sizeof passes[0]);
    for (int32_t k = 0; k < n_surfaces; k++) {
        surface *s = &surfaces[k];
        if (!s->ok) continue;
        for (int32_t t = 0; t < threads; t++) {
            const surface_part *p = &passes[t].part[s->part];
            s->ok &= p->ok;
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
    /* Too thin to trust: its mean thickness (volume over area) under
     * in->thickness of its size.  Faces back to back are a tie, not one in
     * front of the other, and faces that leave their planes by as much as
     * the scene allows can enclose a sliver of volume between them. */
    for (int32_t k = 0; k < n_surfaces; k++) {
        surface *s = &surfaces[k];
        double diagonal2 = 0;
        for (int d = 0; d < 3; d++) {
            const double side = (s->hi[d] - s->lo[d]) * s->inverse;
            diagonal2 += side * side;
        }
        /* V / A > t d, with s->volume = 6 V and s->area = 2 A, all three in units of 2^scale.
         * A sum that left the range (a first face 1e-100 of its surface,
         * whose units make the others' volumes overflow) has lost its sign:
         * such a surface keeps its back faces. */
        if (!isfinite(s->volume) || !isfinite(s->area)
            || !(fabs(s->volume) > 3 * s->area * in->thickness * sqrt(diagonal2)))
            s->ok = 0;
    }

    /* Back faces: the normal, turned by the surface's orientation to point
     * out, points along the ray that reaches the face. */
    int64_t count = 0;
    for (int64_t f = 0; f < n; f++) {
        const surface *s = &surfaces[surface_of[f]];
        if (!s->ok) continue;
        hidden[f] = (bad[f] >> (s->volume > 0 ? 0 : 1)) & 1;
        count += hidden[f];
    }
    *n_hidden = count;
    return HT_OK;
}
