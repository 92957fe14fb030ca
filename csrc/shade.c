/* shade.c - the paper's shading functions at pixel centres, one pixel at a time.
 *
 * halftone/lighting.py gives the formulas, builds every per-polygon term
 * (the model) and keeps the numpy reading of the per-pixel ones
 * (LightingModel.evaluate), which the tests compare this with.  Here each
 * pixel is evaluated in registers, with no array a term: in numpy a point
 * light cost some thirty passes over each band of pixels, most of a lit
 * render's time.  Every quantity is computed as lighting.py writes it:
 * sums left to right, products in its order, no product fused with a sum
 * (-ffp-contract=off), so the two agree bit for bit but for exponents
 * neither whole nor half (pow here, numpy's power there) and fog (exp):
 * a rounding apart at most. */
#include <math.h>
#include <string.h>

#include "halftone.h"
#include "internal.h"

enum { FALLOFF_NONE = 0, FALLOFF_R = 1, FALLOFF_R2 = 2, FALLOFF_SQRT = 3 };
enum { HIGHLIGHT_PAPER = 0, HIGHLIGHT_PHONG = 1, HIGHLIGHT_BLINN = 2 };
enum { MAX_CHANNELS = 3 };

/* lighting.power: base ** e, whole exponents up to 1024 by repeated
 * squaring and halves with a square root (correctly rounded steps, the
 * same bits everywhere), others by pow. */
static double power(double base, double e)
{
    if (e == 1.0) return base;
    if (e > 0 && e <= 1024 && floor(e) == e) {
        long k = (long)e;
        double result = 0, square = base;
        int have = 0;
        while (k) {
            if (k & 1) {
                result = have ? result * square : square;
                have = 1;
            }
            k >>= 1;
            if (k) square = square * square;
        }
        return result;
    }
    if (e > 0 && e <= 1024 && floor(2 * e) == 2 * e) {
        const double root = sqrt(base);
        return e >= 1 ? power(base, floor(e)) * root : root;
    }
    return pow(base, e);
}

/* lighting.LightingModel._highlight_cos for one point. */
static double highlight_cos(double cos_theta, int code, double ndl, double ndv, double ldv)
{
    double out;
    if (code == HIGHLIGHT_PAPER) {
        out = cos_theta;
    } else {
        if (!(ndl * ndv > 0)) return 0.0;  /* light and eye on opposite sides */
        if (code == HIGHLIGHT_PHONG) {
            out = 2.0 * ndl * ndv - ldv;
        } else {
            const double twice = 2.0 + 2.0 * ldv;
            const double half = sqrt(twice > 0.0 || isnan(twice) ? twice : 0.0);  /* np.maximum keeps NaN */
            out = (fabs(ndl) + fabs(ndv)) / half;
        }
    }
    if (!isfinite(out)) return 0.0;
    return out < 0.0 ? 0.0 : (out > 1.0 ? 1.0 : out);
}

/* The evaluated value of polygon k at pixel pix, into s[channels]. */
static void evaluate(const ht_lit_model *m, int64_t pix, int32_t k, int32_t width, double *s,
                     ht_lit_counts *counts)
{
    const int ch = m->channels;
    const double sx = (double)(pix % width) + 0.5, sy = (double)(pix / width) + 0.5;
    const double *plane = m->planes + 3 * (size_t)k;
    const double key = plane[0] * sx + plane[1] * sy + plane[2];
    const double p = m->ax * sx + m->bx, q = m->ay * sy + m->by;
    double x, y, z;
    if (m->perspective) {
        const double zv = -1.0 / key;
        x = p * zv;
        y = q * zv;
        z = zv;
    } else {
        x = p;
        y = q;
        z = key;
    }
    double L[MAX_CHANNELS], S[MAX_CHANNELS] = {0, 0, 0};
    for (int c = 0; c < ch; c++) L[c] = m->dir_L[(size_t)k * ch + c];
    if (m->specular)
        for (int c = 0; c < ch; c++) S[c] = m->dir_S[(size_t)k * ch + c];
    const int has_w = m->specular && m->W[k] > 0;
    const int hl = m->highlight[k];
    const int view_pix = m->view_dependent && has_w && hl != HIGHLIGHT_PAPER;
    const double *normal = m->normals + 3 * (size_t)k;
    double eye_dist = 0, ndv = 0;
    if (view_pix || m->fog) eye_dist = m->perspective ? sqrt((x * x + y * y) + z * z) : z;
    if (view_pix) {
        counts->view_vector_per_pixel++;
        ndv = m->perspective ? -m->plane_h[k] / eye_dist : -normal[2];
        if (m->perspective) {  /* directional lights, with a view vector that changes over the picture */
            for (int32_t j = 0; j < m->n_directional; j++) {
                const double *to = m->to_light + 3 * (size_t)j;
                const double ldv = -(((to[0] * x + to[1] * y) + to[2] * z) / eye_dist);
                const double ndl = normal[0] * to[0] + normal[1] * to[1] + normal[2] * to[2];
                const double cos = highlight_cos(m->dir_cos[(size_t)k * m->n_directional + j], hl, ndl, ndv, ldv);
                counts->power_w++;
                const double hw = m->W[k] * power(cos, m->w[k]);
                for (int c = 0; c < ch; c++) S[c] += hw * m->dir_weight[(size_t)j * ch + c];
            }
        }
    }
    const double u = m->u[k];
    const int falloff = m->falloff[k];
    for (int32_t j = 0; j < m->n_point; j++) {
        const double *at = m->light_position + 3 * (size_t)j;
        const double dx = x - at[0], dy = y - at[1], dz = z - at[2];
        const double distance = sqrt((dx * dx + dy * dy) + dz * dz);
        counts->cos_theta_per_pixel++;
        double cos = m->numerators[(size_t)k * m->n_point + j] / distance;
        if (!(distance > 0)) cos = 1.0;  /* the light on the surface itself */
        if (cos > 1.0) cos = 1.0;        /* rounding only (a NaN stays, as np.minimum keeps it) */
        int has_inv = 0;
        double inv = 1.0;
        if (falloff != FALLOFF_NONE) {
            counts->falloff_per_pixel++;
            const double f = (falloff == FALLOFF_R ? distance
                              : falloff == FALLOFF_R2 ? distance * distance : sqrt(distance)) + m->C[k];
            inv = 1.0 / f;
            has_inv = 1;
        }
        double cu = cos;
        if (u != 1.0) {
            counts->power_u++;
            cu = power(cos, u);
        }
        const double term = has_inv ? cu * inv : cu;
        const double *weight = m->point_weight + (size_t)j * ch;
        for (int c = 0; c < ch; c++) L[c] = L[c] + term * weight[c];
        if (has_w) {
            double spec = cos;
            if (view_pix) {
                /* ndl = N.(L - X)/|L - X|; ldv = (L - X).V/|L - X|, V the unit
                 * vector to the eye (lighting.py); (dx, dy, dz) is X - L. */
                const double ndl = m->signed_numerators[(size_t)k * m->n_point + j] / distance;
                const double ldv = m->perspective ? ((dx * x + dy * y) + dz * z) / (distance * eye_dist)
                                                  : dz / distance;
                spec = highlight_cos(cos, hl, ndl, ndv, ldv);
            }
            counts->power_w++;
            const double hw = m->W[k] * power(spec, m->w[k]);
            const double h = has_inv ? hw * inv : hw;
            for (int c = 0; c < ch; c++) S[c] += h * weight[c];
        }
    }
    /* c K L + Mc M (+ S), as c (K L + M) when Mc is c (LightingModel._combine) */
    const double K = m->K[k], M = m->M[k];
    for (int c = 0; c < ch; c++) {
        const double colour = m->color[(size_t)k * ch + c];
        double v = m->m_color ? colour * (K * L[c]) + m->m_color[(size_t)k * ch + c] * M
                              : colour * (K * L[c] + M);
        if (m->specular) v += S[c];
        s[c] = v;
    }
    if (m->fog) {  /* atmosphere.Atmosphere.transmittance */
        counts->fog_per_pixel++;
        double linear = 0;
        if (m->fog == HT_FOG_LINEAR) {
            linear = (m->fog_end - eye_dist) / (m->fog_end - m->fog_start);
            linear = linear < 0.0 ? 0.0 : (linear > 1.0 ? 1.0 : linear);
        }
        double beyond = eye_dist - m->fog_start;
        if (beyond < 0.0) beyond = 0.0;  /* (NaN stays, as np.maximum keeps it) */
        for (int c = 0; c < ch; c++) {
            const double T = m->fog == HT_FOG_LINEAR ? linear : exp(-m->fog_density[c] * beyond);
            s[c] = T * s[c] + (1.0 - T) * m->fog_color[c];
        }
    }
}

static int model_valid(const ht_lit_model *m)
{
    if (!m || m->n_polygons < 0 || (m->channels != 1 && m->channels != 3)
        || m->n_directional < 0 || m->n_point < 0 || !m->varies || !m->table
        || m->fog < HT_FOG_NONE || m->fog > HT_FOG_LINEAR)
        return 0;
    if (m->fog && (!m->fog_color || (m->fog == HT_FOG_EXPONENTIAL && !m->fog_density)))
        return 0;
    if (m->varies[m->n_polygons]) return 0;  /* the background is never evaluated */
    if (m->n_polygons == 0) return 1;
    if (!m->falloff || !m->highlight) return 0;
    for (int64_t k = 0; k < m->n_polygons; k++)
        if (m->falloff[k] < FALLOFF_NONE || m->falloff[k] > FALLOFF_SQRT
            || m->highlight[k] < HIGHLIGHT_PAPER || m->highlight[k] > HIGHLIGHT_BLINN)
            return 0;
    return m->planes && m->normals && m->plane_h && m->color && m->K && m->M && m->C && m->u
        && m->W && m->w && m->falloff && m->highlight && m->dir_L && (!m->specular || m->dir_S)
        && (m->n_directional == 0 || (m->to_light && m->dir_weight && m->dir_cos))
        && (m->n_point == 0 || (m->light_position && m->point_weight && m->numerators
                                && m->signed_numerators));
}

/* Pixels a thread takes at a time, in turn with the others: the work of a
 * pixel depends on what it shows (sky or a lit, fogged floor), so halves
 * of the picture would not share it out evenly. */
enum { SHADE_CHUNK = 4096 };

/* One thread's share of the pixels: chunks `thread`, `thread + threads`, ... */
typedef struct shade_band {
    const ht_lit_model *m;
    const int32_t *ids;
    const int64_t *pixels;
    int64_t first, n;
    int32_t thread, threads;
    int32_t width;
    double *out;
    ht_lit_counts counts;
} shade_band;

/* Pixels [begin, end) of the band's list, into its out. */
static void shade_range(const shade_band *b, int64_t begin, int64_t end, ht_lit_counts *counts)
{
    const ht_lit_model *m = b->m;
    const int ch = m->channels;
    for (int64_t i = begin; i < end; i++) {
        const int32_t k = b->ids[i];
        const int64_t row = k < 0 ? m->n_polygons : k;  /* the background: the table's last row */
        double *s = b->out + (size_t)i * ch;
        if (m->varies[row]) {
            evaluate(m, b->pixels ? b->pixels[i] : b->first + i, k, b->width, s, counts);
            counts->evaluated++;
        } else {
            memcpy(s, m->table + (size_t)row * ch, (size_t)ch * sizeof *s);
        }
        /* Into the display's range (a NaN stays one, as numpy's clip leaves it) */
        int outside = 0;
        for (int c = 0; c < ch; c++) {
            if (s[c] < 0.0) {
                s[c] = 0.0;
                outside = 1;
            } else if (s[c] > 1.0) {
                s[c] = 1.0;
                outside = 1;
            }
        }
        counts->clamped += outside;
    }
}

static void *shade_band_run(void *arg)
{
    shade_band *b = arg;
    /* counted here, and stored once: the bands' records share cache lines */
    ht_lit_counts counts;
    memset(&counts, 0, sizeof counts);
    const int64_t step = (int64_t)b->threads * SHADE_CHUNK;
    for (int64_t chunk = (int64_t)b->thread * SHADE_CHUNK; chunk < b->n; chunk += step) {
        shade_range(b, chunk, b->n - chunk < SHADE_CHUNK ? b->n : chunk + SHADE_CHUNK, &counts);
        if (b->n - chunk <= step) break;  /* (the next chunk would be past the end, or overflow) */
    }
    b->counts = counts;
    return NULL;
}

int ht_shade_lit(const ht_lit_model *m, const int32_t *ids, const int64_t *pixels, int64_t first,
                 int64_t n, int32_t width, int32_t threads, double *out, ht_lit_counts *counts)
{
    if (!model_valid(m) || n < 0 || width < 1 || first < 0 || threads < 1 || threads > HT_MAX_THREADS
        || (n > 0 && (!ids || !out)) || !counts)
        return HT_ERR_ARGUMENT;
    for (int64_t i = 0; i < n; i++) {  /* all checked before a value is written */
        if (ids[i] < -1 || ids[i] >= m->n_polygons) return HT_ERR_ARGUMENT;
        if (pixels && pixels[i] < 0) return HT_ERR_ARGUMENT;
    }
    if (!pixels && n > INT64_MAX - first) return HT_ERR_ARGUMENT;
    /* Each pixel on its own: the same values on any number of threads */
    shade_band bands[HT_MAX_THREADS];
    for (int32_t t = 0; t < threads; t++) {
        shade_band *b = &bands[t];
        memset(b, 0, sizeof *b);
        b->m = m;
        b->ids = ids;
        b->pixels = pixels;
        b->first = first;
        b->width = width;
        b->out = out;
        b->n = n;
        b->thread = t;
        b->threads = threads;
    }
    ht__run_threads(threads, shade_band_run, bands, sizeof bands[0]);
    for (int32_t t = 0; t < threads; t++) {
        const ht_lit_counts *c = &bands[t].counts;
        counts->cos_theta_per_pixel += c->cos_theta_per_pixel;
        counts->falloff_per_pixel += c->falloff_per_pixel;
        counts->power_u += c->power_u;
        counts->power_w += c->power_w;
        counts->view_vector_per_pixel += c->view_vector_per_pixel;
        counts->fog_per_pixel += c->fog_per_pixel;
        counts->evaluated += c->evaluated;
        counts->clamped += c->clamped;
    }
    return HT_OK;
}

int ht_shade_table(const double *table, int64_t rows, int32_t channels, const int32_t *ids, int64_t n,
                   double *out)
{
    if (!table || rows < 1 || channels < 1 || channels > 4 || n < 0 || (n > 0 && (!ids || !out)))
        return HT_ERR_ARGUMENT;
    int bad = 0;
    for (int64_t i = 0; i < n; i++) bad |= ids[i] < -1 || ids[i] >= rows - 1;  /* (no branch a pixel) */
    if (bad) return HT_ERR_ARGUMENT;
    const double *background = table + (rows - 1) * channels;
    /* A run of one polygon is usual: its row is looked up once a run */
    int32_t last = -2;
    const double *row = background;
    if (channels == 3) {
        for (int64_t i = 0; i < n; i++) {
            if (ids[i] != last) {
                last = ids[i];
                row = last < 0 ? background : table + 3 * (int64_t)last;
            }
            out[3 * i] = row[0];
            out[3 * i + 1] = row[1];
            out[3 * i + 2] = row[2];
        }
        return HT_OK;
    }
    for (int64_t i = 0; i < n; i++) {
        if (ids[i] != last) {
            last = ids[i];
            row = last < 0 ? background : table + channels * (int64_t)last;
        }
        for (int32_t c = 0; c < channels; c++) out[channels * i + c] = row[c];
    }
    return HT_OK;
}
