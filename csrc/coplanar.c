/* coplanar.c - polygons that lie in one plane get one depth plane, bit for bit.
 *
 * Each polygon's plane is fitted to its own vertices, so two polygons in one
 * plane get depth keys that differ in their last bits, and which is nearer at
 * a pixel would be decided by rounding.  Polygons whose keys agree within
 * COPLANAR_TOLERANCE (relative) at every vertex of both are joined, and every
 * polygon of a group takes the plane of its lowest-numbered one: their keys
 * are then equal, and the kernel's tie rule (lower number wins) decides.
 *
 * Candidates are found without comparing all pairs: the coefficients scaled
 * to the image, sorted by the constant one (a radix sort, stable, NaN last),
 * each compared with the COPLANAR_NEIGHBOURS sorted ones after it while any
 * is within the window; groups by union-find, whose roots are the lowest
 * numbers.  tests/projection_reference.py does the same in numpy, and the
 * tests compare the two bit for bit. */
#include <math.h>
#include <stdint.h>
#include <string.h>

#include "halftone.h"
#include "internal.h"

static const double COPLANAR_TOLERANCE = 1e-10;
static const double COPLANAR_WINDOW = 1e-8;
enum { COPLANAR_NEIGHBOURS = 8 };

static int32_t find(int32_t *parent, int32_t k)
{
    while (parent[k] != k) {
        parent[k] = parent[parent[k]];
        k = parent[k];
    }
    return k;
}

/* Do the keys of planes i and j agree at every vertex of both? */
static int same_plane_at_vertices(const double *planes, const double *xy, const int64_t *offsets,
                                  int32_t i, int32_t j)
{
    for (int side = 0; side < 2; side++) {
        const int32_t own = side ? j : i, other = side ? i : j;
        const double *pk = planes + 3 * own, *po = planes + 3 * other;
        for (int64_t v = offsets[own]; v < offsets[own + 1]; v++) {
            const double x = xy[2 * v], y = xy[2 * v + 1];
            const double key_k = pk[0] * x + pk[1] * y + pk[2];
            const double key_o = po[0] * x + po[1] * y + po[2];
            const double a = fabs(key_k), b = fabs(key_o);
            /* (a NaN key makes the difference NaN, and the pair is not told apart) */
            if (fabs(key_k - key_o) > COPLANAR_TOLERANCE * (a > b ? a : b)) return 0;
        }
    }
    return 1;
}

size_t ht_coplanar_scratch_size(int64_t n_polygons)
{
    if (n_polygons < 0 || n_polygons > INT32_MAX) return 0;
    const size_t n = (size_t)n_polygons;
    return n * (3 * sizeof(double) + 2 * sizeof(uint64_t) + 3 * sizeof(int32_t)) + 16;
}

int ht_share_coplanar_planes(double *planes, const double *xy, const int64_t *offsets,
                             int64_t n_polygons, int64_t n_vertices, int32_t width, int32_t height,
                             void *scratch, size_t scratch_size, int64_t *n_shared)
{
    if (!n_shared || !offsets || n_polygons < 0 || n_vertices < 0 || (n_polygons > 0 && !planes)
        || (n_vertices > 0 && !xy))
        return HT_ERR_ARGUMENT;
    *n_shared = 0;
    const size_t need = ht_coplanar_scratch_size(n_polygons);
    if (need == 0) return HT_ERR_ARGUMENT;
    if (!scratch || scratch_size < need) return HT_ERR_SCRATCH;
    if (offsets[0] != 0 || offsets[n_polygons] != n_vertices) return HT_ERR_OFFSETS;
    for (int64_t k = 0; k < n_polygons; k++)  /* offsets[k] >= 0 here: no overflow */
        if (offsets[k + 1] < offsets[k]) return HT_ERR_OFFSETS;
    const int64_t n = n_polygons;
    if (n < 2) return HT_OK;

    double *scale = scratch;                    /* [n]                       */
    double *constant = scale + n;               /* [n] by polygon            */
    double *sorted = constant + n;              /* [n] the same, sorted      */
    uint64_t *key = (uint64_t *)(sorted + n);
    uint64_t *key_tmp = key + n;
    int32_t *order = (int32_t *)(key_tmp + n);
    int32_t *order_tmp = order + n;
    int32_t *parent = order_tmp + n;

    for (int64_t k = 0; k < n; k++) {
        const double *p = planes + 3 * k;
        scale[k] = fabs(p[0]) * width + fabs(p[1]) * height + fabs(p[2]);
        constant[k] = p[2] * (1.0 / scale[k]);
        key[k] = ht__sort_key(constant[k]);
        parent[k] = (int32_t)k;
    }
    ht__radix_order(key, order, key_tmp, order_tmp, n);
    for (int64_t at = 0; at < n; at++) sorted[at] = constant[order[at]];

    int64_t joined = 0;
    for (int lag = 1; lag <= COPLANAR_NEIGHBOURS && lag < n; lag++) {
        int any = 0;
        for (int64_t at = 0; at + lag < n; at++) {
            if (!(sorted[at + lag] - sorted[at] <= COPLANAR_WINDOW)) continue;
            any = 1;
            const int32_t i = order[at], j = order[at + lag];
            /* The slopes, scaled likewise, only for the few candidates. */
            const double *pi = planes + 3 * (int64_t)i, *pj = planes + 3 * (int64_t)j;
            const double dx = pj[0] * (width / scale[j]) - pi[0] * (width / scale[i]);
            const double dy = pj[1] * (height / scale[j]) - pi[1] * (height / scale[i]);
            if (!(fabs(dx) <= COPLANAR_WINDOW && fabs(dy) <= COPLANAR_WINDOW)) continue;
            const int32_t a = find(parent, i), b = find(parent, j);
            if (a == b || !same_plane_at_vertices(planes, xy, offsets, i, j)) continue;
            parent[a > b ? a : b] = a < b ? a : b;  /* the root is the lowest number */
            joined++;
        }
        if (!any) break;  /* sorted: no closer pairs at larger lags */
    }
    if (!joined) return HT_OK;
    /* Each polygon takes its group's first plane.  Every link points to a
     * lower number, so in increasing order each parent is a root already. */
    for (int64_t k = 0; k < n; k++) {
        const int32_t r = parent[parent[k]];
        parent[k] = r;
        if (r != k) {
            memcpy(planes + 3 * k, planes + 3 * (int64_t)r, 3 * sizeof *planes);
            (*n_shared)++;
        }
    }
    return HT_OK;
}
