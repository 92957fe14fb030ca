/* fuzz_kernel.c - feeds the kernel random and adversarial arrays; built with sanitizers.
 *
 * LLVMFuzzerTestOneInput() turns a byte string into one call of each public
 * entry point: polygons (NaN, infinities, huge and tiny values, zero-area and
 * degenerate outlines, vertex coordinates on pixel centres and square
 * boundaries, wrong offsets), options (every method, device, aa and thread
 * setting, and out-of-range ones), scratch and output sizes (exact, one
 * short), then ht_scan on what came back and on a hand-made display file, and
 * ht_classify and ht_winding with any polygon number, and
 * ht_hidden_back_faces on those polygons lifted to 3-D and on tetrahedra, and
 * ht_project on them from any camera, and ht_share_coplanar_planes on their
 * planes, and ht_composite on made-up fragments, and ht_renumber_records on
 * made-up records, and ht_shade_lit on a
 * made-up lighting model.  The kernel must return
 * a status, never crash, hang or read out of bounds (every buffer is a
 * malloc of exactly the size asked, so AddressSanitizer sees one byte over),
 * and an HT_OK display file must scan to ids in -1 .. n_polygons - 1.
 *
 * With clang: clang -fsanitize=fuzzer,address,undefined -DHT_LIBFUZZER ...
 * (libFuzzer provides main).  Otherwise main() below runs a bounded number
 * of inputs from a seeded generator, libFuzzer-style flags:
 *   fuzz_kernel [-runs=N] [-max_total_time=SECONDS] [-seed=N] [-slow=S] [-hang=S]
 * and prints the count of executions; an input that runs longer than -slow
 * (1 s) is reported, and longer than -hang (60 s) fails the run.  `make fuzz` builds and runs it.
 */
#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "halftone.h"
#include "internal.h"

#define MAX_POLYGONS 24
#define MAX_VERTICES 24
#define MAX_SIDE 96

/* Reading the input: bytes run out as zeros. */
typedef struct reader {
    const uint8_t *data;
    size_t size, at;
} reader;

static uint64_t take(reader *r, int bytes)
{
    uint64_t v = 0;
    for (int i = 0; i < bytes; i++) v |= (uint64_t)(r->at < r->size ? r->data[r->at++] : 0) << (8 * i);
    return v;
}

/* A coordinate or coefficient; `hostile`: NaN and infinities too. */
static double take_double(reader *r, int32_t side, int hostile)
{
    static const double special[] = {
        0.0, -0.0, 0.5, 1.0, -1.0, 1e-300, 4.9e-324, 2.2250738585072014e-308, 1e-12,
        1e12, 1e150, -1e150, 1e300, -1e300, 1.7976931348623157e308, -1.7976931348623157e308,
        INFINITY, -INFINITY, NAN, 16777216.0, 2147483648.0, -2147483649.0, 9.2e18};
    const uint8_t mode = (uint8_t)take(r, 1);
    switch (mode % 8) {
    case 0: {  /* raw bits: NaNs, infinities, subnormals, anything */
        const uint64_t bits = take(r, 8);
        double d;
        memcpy(&d, &bits, sizeof d);
        return hostile || isfinite(d) ? d : 0.25;
    }
    case 1: {
        const double d = special[take(r, 1) % (sizeof special / sizeof special[0])];
        return hostile || isfinite(d) ? d : -0.75;
    }
    case 2:  /* on a square boundary or pixel centre, or just off one */
        return (double)(int32_t)(take(r, 2) % (uint32_t)(3 * side + 1)) - side
             + 0.5 * (double)(take(r, 1) % 2) + (take(r, 1) % 4 == 0 ? 1e-9 : 0.0);
    case 3:  /* a power of two */
        return ldexp(1.0, (int)(take(r, 1) % 16));
    default: /* somewhere around the image */
        return ((double)take(r, 4) / 4294967296.0) * 3.0 * side - side;
    }
}

static void *xmalloc(size_t n)
{
    void *p = malloc(n ? n : 1);
    if (!p) {
        fprintf(stderr, "fuzz_kernel: out of memory\n");
        abort();
    }
    return p;
}

/* What the current input asked for, printed with a failure. */
static char context[256];
/* Statuses ht_subdivide returned, for the closing line. */
static long long statuses[HT_ERR_TILING + 1];

static void fail(const char *what)
{
    fprintf(stderr, "fuzz_kernel: %s (%s)\n", what, context);
    abort();
}

/* An anti-aliased pixel's fragments: one run of them per pixel, inside the
 * picture, of polygons that exist (or -1), with positive weights that add
 * up to the pixel's whole area, 1 (exact areas or samples alike; with
 * vertices far off, to within rounding). */
static void check_fragments(const ht_display_file *d, int32_t width, int32_t height, int64_t n_polygons)
{
    static uint8_t seen[MAX_SIDE * MAX_SIDE];
    memset(seen, 0, sizeof seen);
    for (int64_t i = 0; i < d->n_fragments;) {
        const ht_fragment *f = &d->fragments[i];
        if (f->x < 0 || f->x >= width || f->y < 0 || f->y >= height)
            fail("a fragment outside the picture");
        uint8_t *was = &seen[(size_t)f->y * MAX_SIDE + (size_t)f->x];
        if (*was) fail("a pixel's fragments not in one run");
        *was = 1;
        double sum = 0;
        int64_t j = i;
        for (; j < d->n_fragments && d->fragments[j].x == f->x && d->fragments[j].y == f->y; j++) {
            const ht_fragment *g = &d->fragments[j];
            /* (rounding's share, with vertices up to 1e300 pixels off: 1e-6) */
            if (!(g->weight > 0 && g->weight <= 1 + 1e-6)) fail("a fragment's weight not in (0, 1]");
            if (g->polygon < -1 || g->polygon >= n_polygons) fail("a fragment of no polygon");
            sum += g->weight;
        }
        if (!(fabs(sum - 1) <= 1e-6)) fail("an anti-aliased pixel's fragments do not add up to 1");
        i = j;
    }
}

/* Scan a display file the kernel wrote and check the ids it gives. */
static void scan_and_check(const ht_display_file *d, int32_t width, int32_t height, int64_t n_polygons)
{
    const size_t size = ht_scan_scratch_size(d->n_entries + d->n_segments, width, height, 1);
    if (size == 0) fail("ht_scan_scratch_size refused a display file ht_subdivide wrote");
    void *scratch = xmalloc(size);
    int32_t *ids = xmalloc((size_t)width * height * sizeof *ids);
    const int status = ht_scan(d, width, height, 1, scratch, size, ids);
    if (status != HT_OK) {
        snprintf(context + strlen(context), sizeof context - strlen(context), "; ht_scan status %d, %lld squares, "
                 "%lld segments", status, (long long)d->n_entries, (long long)d->n_segments);
        for (int64_t i = 0; i < d->n_entries && i < 8; i++)
            fprintf(stderr, "square %d %d %d %d: %d\n", d->entries[i].x, d->entries[i].y, d->entries[i].w,
                    d->entries[i].h, d->entries[i].polygon);
        for (int64_t i = 0; i < d->n_segments && i < 8; i++)
            fprintf(stderr, "segment %d %d %d %d: x_first %.17g dx_dy %.17g left %d right %d\n", d->segments[i].x,
                    d->segments[i].y, d->segments[i].w, d->segments[i].h, d->segments[i].x_first,
                    d->segments[i].dx_dy, d->segments[i].left, d->segments[i].right);
        fail("a display file ht_subdivide wrote does not scan");
    }
    for (int64_t i = 0; i < (int64_t)width * height; i++)
        if (ids[i] < -1 || ids[i] >= n_polygons) fail("an id out of range");
    /* One byte short of scratch must be refused, not overrun. */
    if (size > 1 && ht_scan(d, width, height, 1, scratch, size - 1, ids) != HT_ERR_SCRATCH)
        fail("ht_scan took too little scratch");
    /* Bands of rows on threads: the same map */
    const int32_t threads = 2 + (width + height) % 3;
    const size_t banded_size = ht_scan_scratch_size(d->n_entries + d->n_segments, width, height, threads);
    void *banded_scratch = xmalloc(banded_size);
    int32_t *banded = xmalloc((size_t)width * height * sizeof *banded);
    if (ht_scan(d, width, height, threads, banded_scratch, banded_size, banded) != HT_OK)
        fail("ht_scan in bands refused what one band scanned");
    if (ht_scan(d, width, height, 1, scratch, size, ids) != HT_OK
        || memcmp(ids, banded, (size_t)width * height * sizeof *ids) != 0)
        fail("ht_scan in bands differs from one band");
    free(banded);
    free(banded_scratch);
    free(ids);
    free(scratch);
}

/* A display file made up from the input: the scanner must refuse or tile it. */
static void scan_made_up(reader *r)
{
    const int32_t width = 1 + (int32_t)(take(r, 1) % 32), height = 1 + (int32_t)(take(r, 1) % 32);
    ht_display_file d;
    memset(&d, 0, sizeof d);
    d.n_entries = d.entries_capacity = (int64_t)(take(r, 1) % 16);
    d.n_segments = d.segments_capacity = (int64_t)(take(r, 1) % 8);
    d.entries = xmalloc((size_t)d.n_entries * sizeof *d.entries);
    d.segments = xmalloc((size_t)d.n_segments * sizeof *d.segments);
    for (int64_t i = 0; i < d.n_entries; i++) {
        ht_entry *e = &d.entries[i];
        e->x = (int32_t)take(r, 1) - 8;
        e->y = (int32_t)take(r, 1) - 8;
        e->w = (int32_t)(take(r, 1) % 40) - 2;
        e->h = (int32_t)(take(r, 1) % 40) - 2;
        e->polygon = (int32_t)take(r, 4);
        if (take(r, 1) % 4 == 0) { e->x = 0; e->y = 0; e->w = width; e->h = height; }
    }
    for (int64_t i = 0; i < d.n_segments; i++) {
        ht_segment *g = &d.segments[i];
        g->x_first = take_double(r, width, 1);
        g->dx_dy = take_double(r, width, 1);
        g->x = (int32_t)take(r, 1) - 8;
        g->y = (int32_t)take(r, 1) - 8;
        g->w = (int32_t)(take(r, 1) % 40) - 2;
        g->h = (int32_t)(take(r, 1) % 40) - 2;
        g->left = (int32_t)take(r, 4);
        g->right = (int32_t)take(r, 4);
        if (take(r, 1) % 4 == 0) { g->x = 0; g->y = 0; g->w = width; g->h = height; }
    }
    const int32_t threads = 1 + (int32_t)(take(r, 1) % 4);
    const size_t size = ht_scan_scratch_size(d.n_entries + d.n_segments, width, height, threads);
    void *scratch = xmalloc(size);
    int32_t *ids = xmalloc((size_t)width * height * sizeof *ids);
    const int status = ht_scan(&d, width, height, threads, scratch, size, ids);
    if (status != HT_OK && status != HT_ERR_TILING) fail("ht_scan: unexpected status on a made-up file");
    free(ids);
    free(scratch);
    free(d.entries);
    free(d.segments);
}

/* ht_composite on made-up fragments: some off the image or naming polygons
 * not in the table, weights and values of any bits.  It must refuse those
 * and leave the image as it was, and else change only the pixels named,
 * each to a value in [0, 1] or a NaN. */
static void composite_made_up(reader *r)
{
    const int32_t width = (int32_t)(take(r, 1) % 20) - 1, height = (int32_t)(take(r, 1) % 20) - 1;
    const int32_t channels = (int32_t)(take(r, 1) % 6);
    const int64_t n = (int64_t)(take(r, 1) % 48), rows = (int64_t)(take(r, 1) % 8);
    const int by_table = (int)(take(r, 1) % 2);
    const size_t pixels = width > 0 && height > 0 ? (size_t)width * (size_t)height : 0;
    const size_t c = channels > 0 ? (size_t)channels : 0;
    ht_fragment *fragments = xmalloc((size_t)n * sizeof *fragments);
    double *values = xmalloc((size_t)n * c * sizeof *values);
    double *table = xmalloc((size_t)rows * c * sizeof *table);
    double *image = xmalloc(pixels * c * sizeof *image), *before = xmalloc(pixels * c * sizeof *before);
    for (int64_t i = 0; i < n; i++) {
        ht_fragment *f = &fragments[i];
        f->weight = take_double(r, 1, (int)(take(r, 1) % 2));
        f->x = (int32_t)(take(r, 1) % 24) - 2;
        f->y = (int32_t)(take(r, 1) % 24) - 2;
        f->polygon = (int32_t)(take(r, 1) % 12) - 2;
        f->unused = 0;
    }
    if (take(r, 1) % 2)  /* each pixel's fragments in one run, as the kernel writes them */
        for (int64_t i = 1; i < n; i++)
            for (int64_t j = i; j > 0 && (fragments[j - 1].y > fragments[j].y
                                          || (fragments[j - 1].y == fragments[j].y
                                              && fragments[j - 1].x > fragments[j].x)); j--) {
                const ht_fragment t = fragments[j];
                fragments[j] = fragments[j - 1];
                fragments[j - 1] = t;
            }
    for (size_t i = 0; i < (size_t)n * c; i++) values[i] = take_double(r, 1, (int)(take(r, 1) % 2));
    for (size_t i = 0; i < (size_t)rows * c; i++) table[i] = take_double(r, 1, (int)(take(r, 1) % 2));
    for (size_t i = 0; i < pixels * c; i++) image[i] = before[i] = 0.5;
    ht_composite_input in = {fragments, n, by_table ? NULL : values, by_table ? table : NULL, rows,
                             width, height, channels};
    const int status = ht_composite(&in, image);
    if (status != HT_OK && status != HT_ERR_ARGUMENT) fail("ht_composite: unexpected status");
    if (status == HT_OK) {
        uint8_t *named = xmalloc(pixels);
        memset(named, 0, pixels);
        for (int64_t i = 0; i < n; i++) named[(size_t)fragments[i].y * (size_t)width + (size_t)fragments[i].x] = 1;
        for (size_t p = 0; p < pixels; p++)
            for (size_t k = 0; k < c; k++) {
                const double v = image[p * c + k];
                if (named[p] ? !(isnan(v) || (v >= 0 && v <= 1)) : v != before[p * c + k])
                    fail("ht_composite: a pixel out of [0, 1], or one not named changed");
            }
        /* The sums as documented: each named pixel cleared, its fragments'
         * products added in the list's order, then clipped; bit for bit. */
        for (int64_t i = 0; i < n; i++)
            for (size_t k = 0; k < c; k++)
                before[((size_t)fragments[i].y * (size_t)width + (size_t)fragments[i].x) * c + k] = 0;
        for (int64_t i = 0; i < n; i++) {
            const int32_t polygon = fragments[i].polygon;
            const double *v = by_table ? table + (size_t)(polygon == -1 ? rows - 1 : polygon) * c
                                       : values + (size_t)i * c;
            for (size_t k = 0; k < c; k++)
                before[((size_t)fragments[i].y * (size_t)width + (size_t)fragments[i].x) * c + k]
                    += fragments[i].weight * v[k];
        }
        for (size_t p = 0; p < pixels; p++)
            for (size_t k = 0; k < c && named[p]; k++) {
                double *v = &before[p * c + k];
                *v = *v < 0 ? 0 : (*v > 1 ? 1 : *v);
            }
        if (pixels * c > 0 && memcmp(image, before, pixels * c * sizeof *image) != 0)
            fail("ht_composite: the sums differ from the fragments added in their order");
        free(named);
    } else if (pixels * c > 0 && memcmp(image, before, pixels * c * sizeof *image) != 0) {
        fail("ht_composite: refused, but changed the image");
    }
    free(before);
    free(image);
    free(table);
    free(values);
    free(fragments);
}

/* ht_renumber_records on made-up records, fields and lookups: refused
 * with nothing written, or a copy with exactly its fields mapped. */
static void renumber_made_up(reader *r)
{
    const int64_t n = (int64_t)(take(r, 1) % 24) - 1, bytes = (int64_t)(take(r, 1) % 40) - 1;
    const int32_t n_fields = (int32_t)(take(r, 1) % 7) - 1;
    const int64_t rows = (int64_t)(take(r, 1) % 7) - 1;
    const size_t size = n > 0 && bytes > 0 ? (size_t)(n * bytes) : 0;
    uint8_t *records = xmalloc(size), *out = xmalloc(size), *before = xmalloc(size);
    for (size_t i = 0; i < size; i++) records[i] = (uint8_t)(take(r, 1) % 4 == 0 ? 0xFF : take(r, 1) % 5);
    for (size_t i = 0; i < size; i++) out[i] = before[i] = 0xA5;
    int64_t offsets[6] = {0};
    for (int32_t f = 0; f < n_fields && f < 6; f++) offsets[f] = (int64_t)(take(r, 1) % 44) - 2;
    int32_t lookup[6] = {0};
    for (int64_t i = 0; i < rows && i < 6; i++) lookup[i] = (int32_t)take(r, 4);
    for (int64_t i = 0; i < n && bytes > 0; i++)  /* mostly numbers the lookup has, -1 among them */
        for (int32_t f = 0; f < n_fields && f < 6; f++)
            if (offsets[f] >= 0 && offsets[f] + 4 <= bytes && rows > 0 && take(r, 1) % 32 != 0) {
                const int32_t v = (int32_t)(take(r, 1) % (uint64_t)rows) - 1;
                memcpy(records + i * bytes + offsets[f], &v, sizeof v);
            }
    const int status = ht_renumber_records(records, out, n, bytes, offsets, n_fields, lookup, rows);
    if (status != HT_OK && status != HT_ERR_ARGUMENT) fail("ht_renumber_records: unexpected status");
    if (status != HT_OK) {
        /* (a value out of the lookup's range may be found after records were copied) */
        int values_ok = rows > 0 && n > 0 && bytes >= 4;
        for (int64_t i = 0; i < n && values_ok; i++)
            for (int32_t f = 0; f < n_fields && f < 6 && values_ok; f++)
                if (offsets[f] >= 0 && offsets[f] + 4 <= bytes) {
                    int32_t v;
                    memcpy(&v, records + i * bytes + offsets[f], 4);
                    values_ok = v >= -1 && v < rows - 1;
                }
        if (values_ok && size && memcmp(out, before, size) != 0) fail("ht_renumber_records: refused, but wrote");
    } else {
        for (int64_t i = 0; i < n; i++)
            for (int64_t b = 0; b < bytes; b++) {
                int field = -1;
                for (int32_t f = 0; f < n_fields; f++)
                    if (b >= offsets[f] && b < offsets[f] + 4) field = f;
                const size_t at = (size_t)(i * bytes + b);
                if (field < 0 && out[at] != records[at]) fail("ht_renumber_records: a byte not of a field changed");
            }
        for (int64_t i = 0; i < n && n_fields == 1; i++) {  /* (one field: its value mapped) */
            int32_t v, w;
            memcpy(&v, records + i * bytes + offsets[0], 4);
            memcpy(&w, out + i * bytes + offsets[0], 4);
            if (w != lookup[v < 0 ? rows - 1 : v]) fail("ht_renumber_records: a value not its lookup row");
        }
    }
    free(before);
    free(out);
    free(records);
}

/* ht_shade_table on a made-up table and ids, -1 and those out of range
 * among them: each pixel its id's row, bit for bit, or refused unwritten. */
static void shade_table_made_up(reader *r)
{
    const int64_t rows = (int64_t)(take(r, 1) % 6) - 1, n = (int64_t)(take(r, 1) % 40) - 1;
    const int32_t channels = (int32_t)(take(r, 1) % 6);
    double table[5 * 5];
    for (int i = 0; i < 25; i++) {  /* any bits: NaNs too, compared as bits */
        const uint64_t bits = take(r, 8);
        memcpy(&table[i], &bits, sizeof bits);
    }
    int32_t ids[40];
    double out[40 * 5], before[40 * 5];
    for (int64_t i = 0; i < n; i++)
        ids[i] = take(r, 1) % 16 == 0 ? (int32_t)take(r, 4) : (int32_t)(take(r, 1) % 7) - 1;
    for (int i = 0; i < 40 * 5; i++) out[i] = before[i] = 7.0;
    const int status = ht_shade_table(rows > 0 ? table : NULL, rows, channels, n > 0 ? ids : NULL, n,
                                      n > 0 ? out : NULL);
    if (status != HT_OK && status != HT_ERR_ARGUMENT) fail("ht_shade_table: unexpected status");
    int valid = rows >= 1 && channels >= 1 && channels <= 4 && n >= 0;
    for (int64_t i = 0; i < n && valid; i++) valid = ids[i] >= -1 && ids[i] < rows - 1;
    if ((status == HT_OK) != valid) fail("ht_shade_table: accepted what it should refuse, or the reverse");
    if (status != HT_OK) {
        if (memcmp(out, before, sizeof out) != 0) fail("ht_shade_table: refused, but wrote");
        return;
    }
    for (int64_t i = 0; i < n; i++) {
        const int64_t row = ids[i] < 0 ? rows - 1 : ids[i];
        if (memcmp(&out[i * channels], &table[row * channels], (size_t)channels * sizeof(double)) != 0)
            fail("ht_shade_table: a pixel not its row of the table");
    }
}

/* ht_shade_lit on a made-up model: any numbers in every term (NaN,
 * infinities, zero distances, exponents of any size, negative or huge
 * polygon numbers and pixels), any lights, fog and thread count, every
 * array a malloc of exactly its documented size.  A refused call must
 * write nothing; an accepted one gives every value in [0, 1] or NaN, the
 * same on one thread as on several (sometimes thousands of pixels, so
 * that the threads share them out). */
static long long shade_outcomes[2];  /* refused, accepted: reported at the end */

/* count doubles drawn from r, in a buffer of exactly that size */
static double *drawn_doubles(reader *r, size_t count, int hostile)
{
    double *d = xmalloc(count * sizeof *d);
    for (size_t i = 0; i < count; i++) d[i] = take_double(r, 4, hostile && take(r, 1) % 4 == 0);
    return d;
}

static void shade_made_up(reader *r)
{
    enum { MAX_N = 6, MAX_LIGHTS = 3, MAX_PIXELS = 64, MANY_PIXELS = 9000 };
    /* (bytes run out as zeros: zeros make a valid call) */
    const int32_t n = (int32_t)(take(r, 1) % (MAX_N + 1));
    const int32_t ch = take(r, 1) % 8 == 7 ? (int32_t)(take(r, 1) % 5) : (take(r, 1) % 2 ? 1 : 3);
    const int32_t nd = (int32_t)(take(r, 1) % (MAX_LIGHTS + 1)), np = (int32_t)(take(r, 1) % (MAX_LIGHTS + 1));
    const int64_t count = take(r, 1) % 8 == 7 ? (int64_t)(take(r, 2) % MANY_PIXELS) : (int64_t)(take(r, 1) % MAX_PIXELS);
    const int32_t width = take(r, 1) % 16 == 15 ? -(int32_t)(take(r, 1) % 2) : 1 + (int32_t)(take(r, 1) % 40);
    const int32_t threads = take(r, 1) % 16 == 15 ? (take(r, 1) % 2 ? 0 : 65) : 1 + (int32_t)(take(r, 1) % 4);
    const int hostile = (int)(take(r, 1) % 2);
    const size_t c = ch > 0 ? (size_t)ch : 1, un = (size_t)n;
    int8_t *falloff = xmalloc(un), *highlight = xmalloc(un);
    uint8_t *varies = xmalloc(un + 1);
    for (int32_t k = 0; k < n; k++) {
        falloff[k] = (int8_t)(take(r, 1) % 4);
        highlight[k] = (int8_t)(take(r, 1) % 3);
        varies[k] = (uint8_t)(take(r, 1) % 2);
    }
    if (n > 0 && take(r, 1) % 16 == 15) falloff[take(r, 1) % un] = 4;   /* a code out of range: refused */
    if (n > 0 && take(r, 1) % 16 == 15) highlight[take(r, 1) % un] = -1;
    varies[n] = take(r, 1) % 16 == 15;  /* the background never varies: refused */
    ht_lit_model m;
    memset(&m, 0, sizeof m);
    m.n_polygons = take(r, 1) % 16 == 15 ? -1 : n;
    m.channels = ch;
    m.perspective = (int32_t)(take(r, 1) % 2);
    double *view = drawn_doubles(r, 4, hostile);
    m.ax = view[0], m.bx = view[1], m.ay = view[2], m.by = view[3];
    double *planes = drawn_doubles(r, 3 * un, hostile), *normals = drawn_doubles(r, 3 * un, hostile);
    double *plane_h = drawn_doubles(r, un, hostile), *color = drawn_doubles(r, c * un, hostile);
    double *m_color = take(r, 1) % 2 ? drawn_doubles(r, c * un, hostile) : NULL;
    double *terms = drawn_doubles(r, 6 * un, hostile);  /* K, M, C, u, W, w, each its own run */
    double *dir_L = drawn_doubles(r, c * un, hostile);
    m.specular = (int32_t)(take(r, 1) % 2);
    double *dir_S = m.specular || take(r, 1) % 2 ? drawn_doubles(r, c * un, hostile) : NULL;
    double *to_light = drawn_doubles(r, 3 * (size_t)nd, hostile), *dir_weight = drawn_doubles(r, c * (size_t)nd, hostile);
    double *dir_cos = drawn_doubles(r, un * (size_t)nd, hostile);
    double *position = drawn_doubles(r, 3 * (size_t)np, hostile), *point_weight = drawn_doubles(r, c * (size_t)np, hostile);
    double *numerators = drawn_doubles(r, un * (size_t)np, hostile), *signed_numerators = drawn_doubles(r, un * (size_t)np, hostile);
    double *fog = drawn_doubles(r, 2 + 2 * c, hostile), *table = drawn_doubles(r, c * (un + 1), hostile);
    m.planes = planes, m.normals = normals, m.plane_h = plane_h, m.color = color, m.m_color = m_color;
    m.K = terms, m.M = terms + un, m.C = terms + 2 * un, m.u = terms + 3 * un, m.W = terms + 4 * un, m.w = terms + 5 * un;
    m.falloff = falloff, m.highlight = highlight, m.dir_L = dir_L, m.dir_S = dir_S;
    m.view_dependent = (int32_t)(take(r, 1) % 2);
    m.n_directional = nd, m.n_point = np;
    m.to_light = to_light, m.dir_weight = dir_weight, m.dir_cos = dir_cos;
    m.light_position = position, m.point_weight = point_weight;
    m.numerators = numerators, m.signed_numerators = signed_numerators;
    m.fog = (int32_t)(take(r, 1) % 4);  /* 3: out of range */
    m.fog_start = fog[0], m.fog_end = fog[1], m.fog_density = fog + 2, m.fog_color = fog + 2 + c;
    m.varies = varies, m.table = table;
    int32_t *ids = xmalloc((size_t)count * sizeof *ids);
    int64_t *pixels = xmalloc((size_t)count * sizeof *pixels);
    for (int64_t i = 0; i < count; i++) {
        ids[i] = (int32_t)(take(r, 1) % (uint32_t)(n + 1)) - 1;
        pixels[i] = (int64_t)(take(r, 2) % 4000);
    }
    if (count > 0 && take(r, 1) % 8 == 7) {  /* one out of range */
        const int64_t i = (int64_t)(take(r, 1) % (uint64_t)count);
        if (take(r, 1) % 2) ids[i] = take(r, 1) % 2 ? n : -2;
        else pixels[i] = -1;
    }
    const int use_pixels = (int)(take(r, 1) % 2);
    const int64_t first = take(r, 1) % 16 == 15 ? INT64_MAX - 5 : (int64_t)(take(r, 2) % 5000);
    const size_t values = (size_t)count * c;
    double *out = xmalloc(values * sizeof *out), *again = xmalloc(values * sizeof *out);
    for (size_t i = 0; i < values; i++) out[i] = again[i] = 7.0;
    ht_lit_counts counts, counts_again;
    memset(&counts, 0, sizeof counts);
    memset(&counts_again, 0, sizeof counts_again);
    const int status = ht_shade_lit(&m, ids, use_pixels ? pixels : NULL, first, count, width, threads, out, &counts);
    if (status != HT_OK && status != HT_ERR_ARGUMENT) fail("ht_shade_lit: unexpected status");
    shade_outcomes[status == HT_OK]++;
    if (status == HT_OK) {
        for (size_t i = 0; i < values; i++)
            if (!(isnan(out[i]) || (out[i] >= 0 && out[i] <= 1))) fail("ht_shade_lit: a value out of [0, 1]");
        if (ht_shade_lit(&m, ids, use_pixels ? pixels : NULL, first, count, width, 1, again, &counts_again) != HT_OK
            || memcmp(out, again, values * sizeof *out) != 0 || memcmp(&counts, &counts_again, sizeof counts) != 0)
            fail("ht_shade_lit: another answer on one thread");
    } else {
        for (size_t i = 0; i < values; i++)
            if (memcmp(&out[i], &(double){7.0}, sizeof(double)) != 0) fail("ht_shade_lit: refused, but wrote");
    }
    double *arrays[] = {again, out, table, fog, signed_numerators, numerators, point_weight, position, dir_cos,
                        dir_weight, to_light, dir_S, dir_L, terms, m_color, color, plane_h, normals, planes, view};
    for (size_t i = 0; i < sizeof arrays / sizeof arrays[0]; i++) free(arrays[i]);
    free(pixels);
    free(ids);
    free(varies);
    free(highlight);
    free(falloff);
}

/* ht_hidden_back_faces on the polygons lifted to 3-D (offsets as they are,
 * corrupt or not), and on tetrahedra sharing the input's points, some faces
 * flipped, so that closed surfaces are met too. */
static void check_back_faces(const ht_back_faces_input *given, int32_t threads)
{
    ht_back_faces_input in = *given;
    in.threads = threads;
    const size_t size = ht_back_faces_scratch_size(in.n_polygons, in.n_vertices, threads);
    if (size == 0) {  /* counts out of range: every entry refuses them, at once */
        uint8_t scratch[64], hidden[8];
        int32_t surface_of[8];
        double normals[24];
        ht_closed_surface surfaces[8];
        ht_closed_surfaces cs = {surface_of, normals, surfaces, 0};
        int64_t count;
        if (ht_hidden_back_faces(&in, scratch, sizeof scratch, hidden, &count) != HT_ERR_ARGUMENT
            || ht_find_closed_surfaces(&in, scratch, sizeof scratch, &cs) != HT_ERR_ARGUMENT
            || ht_back_faces_in_view(&in, &cs, scratch, sizeof scratch, hidden, &count) != HT_ERR_ARGUMENT)
            fail("back faces: counts out of range not refused");
        return;
    }
    void *scratch = xmalloc(size);
    uint8_t *hidden = xmalloc((size_t)in.n_polygons + 1);
    int64_t count = -1;
    const int status = ht_hidden_back_faces(&in, scratch, size, hidden, &count);
    if (status < HT_OK || status > HT_ERR_TILING) fail("ht_hidden_back_faces: status out of range");
    if (status == HT_OK) {
        int64_t marked = 0;
        for (int64_t k = 0; k < in.n_polygons; k++) marked += hidden[k] != 0;
        if (marked != count) fail("ht_hidden_back_faces: count disagrees with the flags");
    }
    if (threads > 1) {  /* the same status, and faces, as on one thread */
        in.threads = 1;
        const size_t one = ht_back_faces_scratch_size(in.n_polygons, in.n_vertices, 1);
        void *scratch1 = xmalloc(one);
        uint8_t *hidden1 = xmalloc((size_t)in.n_polygons + 1);
        int64_t count1 = -1;
        const int status1 = ht_hidden_back_faces(&in, scratch1, one, hidden1, &count1);
        if (status1 != status
            || (status == HT_OK && (count1 != count || memcmp(hidden, hidden1, (size_t)in.n_polygons) != 0)))
            fail("ht_hidden_back_faces: another answer on one thread");
        free(hidden1);
        free(scratch1);
        in.threads = threads;
    }
    {  /* in two steps, the surfaces and then the view: the same status and faces */
        const int64_t n = in.n_polygons;
        ht_closed_surfaces cs;
        cs.surface_of = xmalloc((size_t)n * sizeof(int32_t) + 4);
        cs.normals = xmalloc((size_t)n * 3 * sizeof(double) + 8);
        cs.surfaces = xmalloc((size_t)n * sizeof(ht_closed_surface) + 8);
        cs.n_surfaces = -1;
        int step = ht_find_closed_surfaces(&in, scratch, size, &cs);
        uint8_t *hidden2 = xmalloc((size_t)n + 1);
        int64_t count2 = -1;
        if (step == HT_OK) {
            if (cs.n_surfaces < 0 || cs.n_surfaces > n) fail("ht_find_closed_surfaces: surfaces out of range");
            const size_t view_size = ht_back_faces_view_scratch_size(cs.n_surfaces, threads);
            uint8_t *view_scratch = xmalloc(view_size);
            step = ht_back_faces_in_view(&in, &cs, view_scratch, view_size, hidden2, &count2);
            if (view_size > 1 && ht_back_faces_in_view(&in, &cs, view_scratch, view_size - 1, hidden2, &count2)
                                     != HT_ERR_SCRATCH)
                fail("ht_back_faces_in_view took too little scratch");
            if (n > 0 && step == HT_OK) {  /* a face on a surface there is not: refused */
                const int32_t kept = cs.surface_of[0];
                cs.surface_of[0] = cs.n_surfaces;
                if (ht_back_faces_in_view(&in, &cs, view_scratch, view_size, hidden2, &count2) != HT_ERR_ARGUMENT)
                    fail("ht_back_faces_in_view: took a surface out of range");
                cs.surface_of[0] = kept;
                step = ht_back_faces_in_view(&in, &cs, view_scratch, view_size, hidden2, &count2);
            }
            free(view_scratch);
        }
        if (step != status
            || (status == HT_OK && (count2 != count || memcmp(hidden, hidden2, (size_t)n) != 0)))
            fail("ht_find_closed_surfaces then ht_back_faces_in_view: another answer than ht_hidden_back_faces");
        free(hidden2);
        free(cs.surfaces);
        free(cs.normals);
        free(cs.surface_of);
    }
    if (size > 1 && ht_hidden_back_faces(&in, scratch, size - 1, hidden, &count) != HT_ERR_SCRATCH)
        fail("ht_hidden_back_faces took too little scratch");
    free(hidden);
    free(scratch);
}

static void back_faces(reader *r, const double *xy, const int64_t *offsets, int64_t n, int64_t nv,
                       int32_t side, int hostile)
{
    ht_back_faces_input in;
    memset(&in, 0, sizeof in);
    for (int d = 0; d < 3; d++) {
        in.eye[d] = take_double(r, side, hostile);
        in.forward[d] = take_double(r, side, 0);
    }
    in.near = take_double(r, side, hostile);
    in.thickness = take(r, 1) % 2 ? 1e-4 : 0.0;
    in.perspective = (int32_t)(take(r, 1) & 1);

    double *xyz = xmalloc((size_t)nv * 3 * sizeof *xyz);
    for (int64_t i = 0; i < nv; i++) {
        xyz[3 * i] = xy[2 * i];
        xyz[3 * i + 1] = xy[2 * i + 1];
        xyz[3 * i + 2] = take_double(r, side, hostile);
    }
    in.n_polygons = n;
    in.n_vertices = nv;
    in.xyz = xyz;
    in.offsets = offsets;
    const int32_t threads = 1 + (int32_t)(take(r, 1) % 4);  /* the faces shared among 1 to 4 */
    check_back_faces(&in, threads);
    if (take(r, 1) % 16 == 0) {  /* counts no array could hold */
        ht_back_faces_input huge = in;
        huge.n_vertices = take(r, 1) % 2 ? INT64_MAX : (int64_t)INT32_MAX + 1;
        huge.n_polygons = take(r, 1) % 2 ? n : INT64_MAX / 2;
        check_back_faces(&huge, 1);
    }
    free(xyz);

    /* Tetrahedra: four points each from the input, faces outward or flipped */
    enum { MAX_TETRA = 6 };
    static const int face[4][3] = {{0, 2, 1}, {0, 1, 3}, {1, 2, 3}, {0, 3, 2}};
    const int n_tetra = 1 + (int)(take(r, 1) % MAX_TETRA);
    double points[MAX_TETRA * 4][3];
    double corners[MAX_TETRA * 4 * 3][3];
    int64_t tetra_offsets[MAX_TETRA * 4 + 1];
    uint8_t opaque[MAX_TETRA * 4];
    for (int i = 0; i < 4 * n_tetra; i++)
        for (int d = 0; d < 3; d++)
            points[i][d] = take(r, 1) % 4 == 0 && i > 0 ? points[i - 1][d] : take_double(r, side, hostile);
    const uint8_t flips = (uint8_t)take(r, 1);
    int64_t at = 0;
    for (int f = 0; f < 4 * n_tetra; f++) {
        const int t = f / 4, flip = (flips >> (f % 8)) & 1 && flips % 3 == 0;
        tetra_offsets[f] = at;
        for (int c = 0; c < 3; c++) {
            const int v = face[f % 4][flip ? 2 - c : c];
            memcpy(corners[at++], points[4 * t + v], sizeof corners[0]);
        }
        opaque[f] = take(r, 1) % 8 != 0;
    }
    tetra_offsets[4 * n_tetra] = at;
    in.n_polygons = 4 * n_tetra;
    in.n_vertices = at;
    in.xyz = &corners[0][0];
    in.offsets = tetra_offsets;
    in.opaque = take(r, 1) % 2 ? opaque : NULL;
    check_back_faces(&in, threads);
}

/* ht_share_coplanar_planes on a copy of the planes: in bounds, and every
 * polygon left with its own plane or an earlier one's. */
static void share_planes(const double *xy, const int64_t *offsets, int64_t n, int64_t nv,
                         const double *planes, int32_t width, int32_t height)
{
    const size_t size = ht_coplanar_scratch_size(n);
    if (size == 0) return;
    double *copy = xmalloc((size_t)n * 3 * sizeof *copy);
    memcpy(copy, planes, (size_t)n * 3 * sizeof *copy);
    void *scratch = xmalloc(size);
    int64_t shared = -1;
    const int status = ht_share_coplanar_planes(copy, xy, offsets, n, nv, width, height, scratch, size, &shared);
    if (status < HT_OK || status > HT_ERR_TILING) fail("ht_share_coplanar_planes: status out of range");
    if (status == HT_OK) {
        if (shared < 0 || (n > 0 && shared >= n)) fail("ht_share_coplanar_planes: count out of range");
        for (int64_t k = 0; k < n; k++) {
            int64_t from = k;
            while (from >= 0 && memcmp(copy + 3 * k, planes + 3 * from, 3 * sizeof *copy) != 0) from--;
            if (from < 0) fail("ht_share_coplanar_planes: a plane no polygon had before it");
        }
    }
    if (size > 1 && status == HT_OK
        && ht_share_coplanar_planes(copy, xy, offsets, n, nv, width, height, scratch, size - 1, &shared)
               != HT_ERR_SCRATCH)
        fail("ht_share_coplanar_planes took too little scratch");
    free(scratch);
    free(copy);
}

/* Output arrays for ht_project, each an exact-size malloc. */
static void new_projection(ht_projection *out, int64_t n, int64_t capacity)
{
    memset(out, 0, sizeof *out);
    out->xy = xmalloc((size_t)capacity * 2 * sizeof *out->xy);
    out->xy_capacity = capacity;
    out->offsets = xmalloc((size_t)(n + 1) * sizeof *out->offsets);
    out->planes = xmalloc((size_t)n * 3 * sizeof *out->planes);
    out->normals = xmalloc((size_t)n * 3 * sizeof *out->normals);
    out->h = xmalloc((size_t)n * sizeof *out->h);
    out->source = xmalloc((size_t)n * sizeof *out->source);
}

static void free_projection(ht_projection *out)
{
    free(out->source);
    free(out->h);
    free(out->normals);
    free(out->planes);
    free(out->offsets);
    free(out->xy);
}

/* Two projections' counts and kept arrays, bit for bit. */
static int same_projection(const ht_projection *a, const ht_projection *b)
{
    const size_t n = (size_t)a->n_polygons, nv = (size_t)a->n_vertices;
    return a->n_polygons == b->n_polygons && a->n_vertices == b->n_vertices && a->dropped == b->dropped
        && a->culled_behind == b->culled_behind && a->culled_outside == b->culled_outside
        && a->culled_hidden == b->culled_hidden
        && !memcmp(a->offsets, b->offsets, (n + 1) * sizeof *a->offsets)
        && !memcmp(a->xy, b->xy, nv * 2 * sizeof *a->xy)
        && !memcmp(a->planes, b->planes, n * 3 * sizeof *a->planes)
        && !memcmp(a->normals, b->normals, n * 3 * sizeof *a->normals)
        && !memcmp(a->h, b->h, n * sizeof *a->h) && !memcmp(a->source, b->source, n * sizeof *a->source);
}

/* ht_project on the polygons lifted to 3-D, from any camera: what it
 * keeps and what it counts out must add up, in order and in bounds. */
static void project_polygons(reader *r, const double *xy, const int64_t *offsets, int64_t n, int64_t nv,
                             int32_t side, int hostile)
{
    ht_view view;
    memset(&view, 0, sizeof view);
    const int sensible = take(r, 1) % 4 != 3;  /* a camera that sees the polygons, or any */
    for (int d = 0; d < 3; d++) view.eye[d] = sensible ? (d == 2 ? 3.0 : 0.5) : take_double(r, side, hostile);
    const int upright = take(r, 1) % 2;  /* view depths exact: ties everywhere */
    for (int d = 0; d < 9; d++) {
        const double axis = d == 0 || d == 4 ? 1.0 : d == 8 ? -1.0 : 0.0;
        view.basis[d] = !sensible ? take_double(r, side, 0) / side
                      : upright ? axis : axis + 0.1 * fmod(take_double(r, side, 0) / side, 1.0);
    }
    view.near = take(r, 1) % 4 ? 0.5 : take_double(r, side, hostile);
    view.width = side, view.height = 1 + (int32_t)(take(r, 1) % MAX_SIDE);
    view.perspective = (int32_t)(take(r, 1) & 1);
    if (sensible) {  /* the view plane's [-1, 1] square on the image */
        view.ax = 2.0 / view.width, view.bx = -1.0, view.ay = -2.0 / view.height, view.by = 1.0;
    } else {
        view.ax = take_double(r, side, 0) / side, view.bx = take_double(r, side, 0) / side;
        view.ay = take_double(r, side, 0) / side, view.by = take_double(r, side, 0) / side;
    }

    double *points = xmalloc((size_t)nv * 3 * sizeof *points);
    for (int64_t i = 0; i < nv; i++) {
        points[3 * i] = xy[2 * i] / side;
        points[3 * i + 1] = xy[2 * i + 1] / side;
        points[3 * i + 2] = take(r, 1) % 3 == 1 ? view.eye[2] - 0.5 : take_double(r, side, hostile) / side;
    }
    uint8_t *hidden = xmalloc((size_t)n + 1);
    for (int64_t k = 0; k < n; k++) hidden[k] = take(r, 1) % 5 == 0;
    const int32_t threads = 1 + (int32_t)(take(r, 1) % 4);  /* shared among 1 to 4 */
    const size_t size = ht_project_scratch_size(offsets, n, nv, threads);
    const uint8_t room = (uint8_t)take(r, 1);
    const int64_t capacity = room % 4 == 1 ? (int64_t)(room >> 2) : 2 * nv + 2;  /* sometimes too little */
    ht_projection out;
    new_projection(&out, n, capacity);
    void *scratch = xmalloc(size);
    const uint8_t *flags = take(r, 1) % 2 ? hidden : NULL;
    const int status = ht_project(points, nv, offsets, n, flags, &view, threads, scratch, size, &out);
    if (status < HT_OK || status > HT_ERR_TILING) fail("ht_project: status out of range");
    if (size == 0 && status == HT_OK && n > 0) fail("ht_project accepted offsets ht_project_scratch_size refused");
    if (status == HT_ERR_CAPACITY && capacity >= 2 * nv + 2)
        fail("ht_project: room for twice the points did not suffice");
    if (status == HT_OK) {
        if (out.n_polygons + out.dropped + out.culled_behind + out.culled_outside + out.culled_hidden != n)
            fail("ht_project: polygons kept and left out do not add up");
        if (out.offsets[0] != 0 || out.offsets[out.n_polygons] != out.n_vertices || out.n_vertices > capacity)
            fail("ht_project: offsets out of bounds");
        for (int64_t k = 0; k < out.n_polygons; k++) {
            if (out.offsets[k + 1] - out.offsets[k] < 3) fail("ht_project: a polygon under 3 points");
            if (out.source[k] < 0 || out.source[k] >= n || (k > 0 && out.source[k] <= out.source[k - 1]))
                fail("ht_project: source numbers out of order");
            if (flags && flags[out.source[k]]) fail("ht_project kept a hidden polygon");
            for (int d = 0; d < 3; d++)
                if (!isfinite(out.planes[3 * k + d])) fail("ht_project: a plane not finite");
        }
    }
    if (threads > 1) {  /* the same output, and status, as on one thread (but several may want more room) */
        const size_t one_size = ht_project_scratch_size(offsets, n, nv, 1);
        void *one_scratch = xmalloc(one_size);
        ht_projection one;
        new_projection(&one, n, capacity);
        const int one_status = ht_project(points, nv, offsets, n, flags, &view, 1, one_scratch, one_size, &one);
        const int room_only = status == HT_ERR_CAPACITY && one_status == HT_OK && capacity < 2 * nv + 2;
        if ((one_status != status && !room_only) || (status == HT_OK && !same_projection(&out, &one)))
            fail("ht_project: another output or status on one thread");
        free_projection(&one);
        free(one_scratch);
    }
    if (size > 1 && status != HT_ERR_NONFINITE
        && ht_project(points, nv, offsets, n, flags, &view, threads, scratch, size - 1, &out) != HT_ERR_SCRATCH)
        fail("ht_project took too little scratch");
    free(scratch);
    free_projection(&out);
    free(hidden);
    free(points);
}

/* ht__fmin and ht__fmax (internal.h) against libm's, called through
 * pointers so that the compiler cannot put its own in: the same bits for
 * any two values but a signalling NaN, on x and y, each with 0, -0, its
 * negation and itself, and two NaNs of either sign. */
static double (*volatile libm_fmin)(double, double) = fmin;
static double (*volatile libm_fmax)(double, double) = fmax;

static uint64_t bits(double v)
{
    uint64_t u;
    memcpy(&u, &v, sizeof u);
    return u;
}

static int signalling(double v)
{
    const uint64_t u = bits(v);
    return (u & 0x7FF0000000000000ull) == 0x7FF0000000000000ull && (u & 0x000FFFFFFFFFFFFFull)
        && !(u & 0x0008000000000000ull);
}

static void check_min_max(double x, double y)
{
    const double quiet = NAN;
    const double pairs[][2] = {{x, y}, {y, x}, {x, 0.0}, {0.0, x}, {x, -0.0}, {-0.0, x}, {x, -x},
                               {x, x}, {0.0, -0.0}, {-0.0, 0.0}, {quiet, -quiet}, {-quiet, x}};
    for (size_t i = 0; i < sizeof pairs / sizeof pairs[0]; i++) {
        const double a = pairs[i][0], b = pairs[i][1];
        if (signalling(a) || signalling(b)) continue;
        if (bits(ht__fmin(a, b)) != bits(libm_fmin(a, b))) fail("ht__fmin differs from fmin");
        if (bits(ht__fmax(a, b)) != bits(libm_fmax(a, b))) fail("ht__fmax differs from fmax");
    }
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    reader r = {data, size, 0};

    /* Options, some out of range */
    ht_options options;
    ht_default_options(&options);
    const uint8_t shape = (uint8_t)take(&r, 1);
    options.width = 1 + (int32_t)(take(&r, 1) % MAX_SIDE);
    options.height = 1 + (int32_t)(take(&r, 1) % MAX_SIDE);
    if (shape % 16 == 0) options.width = (int32_t)take(&r, 4);   /* anything: 0, negative, 2^31-1 */
    if (shape % 16 == 1) options.height = -(int32_t)(take(&r, 1));
    if (shape % 16 == 2) options.width = 1 << 24;                /* the largest allowed: sizes only */
    if (shape % 16 == 3) options.width = (1 << 24) + 1;
    const uint8_t o = (uint8_t)take(&r, 1), aa = (uint8_t)take(&r, 1);
    options.method = o % 8 < 6 ? o % 3 : (int32_t)(o % 7) - 3;  /* 0 1 2, and -3 .. 3 */
    options.shelve_hidden = (o >> 3) & 1;
    options.one_edge_tags = (o >> 4) & 1;
    options.three_part_list = (o >> 5) & 1;
    options.aa = aa % 4 != 0 ? 0 : (aa >> 2) % 12 == 11 ? HT_AA_EXACT : (int32_t)((aa >> 2) % 12) - 1;
    if (options.aa > 3 && (int64_t)options.width * options.height > 64) options.aa = 3;  /* 4^aa samples a pixel */
    options.threads = 1 + (int32_t)(take(&r, 1) % 4);
    if (o >> 6 == 3) options.threads = (int32_t)take(&r, 1) % 80 - 8;

    /* Polygons: consistent offsets, or wrong ones */
    const uint8_t mood = (uint8_t)take(&r, 1);
    const int hostile = mood % 4 == 0;       /* NaN and infinities among the numbers */
    const int short_polygons = mood % 8 == 1;  /* polygons of 0 .. 2 vertices */
    const int64_t n = (int64_t)(take(&r, 1) % (MAX_POLYGONS + 1));
    int64_t *offsets = xmalloc((size_t)(n + 1) * sizeof *offsets);
    offsets[0] = 0;
    for (int64_t k = 0; k < n; k++) {
        const uint8_t c = (uint8_t)take(&r, 1);
        offsets[k + 1] = offsets[k] + (short_polygons && c % 4 == 0 ? (int64_t)(c >> 4) % 3
                                                                     : 3 + (int64_t)(c % MAX_VERTICES));
    }
    const int64_t nv = offsets[n];
    const uint8_t corrupt = (uint8_t)take(&r, 1);
    if (n > 0 && corrupt % 16 == 0) {  /* out-of-range indices */
        const int64_t k = (int64_t)(take(&r, 1) % (uint64_t)(n + 1));
        switch ((corrupt >> 3) % 5) {
        case 0: offsets[k] = -offsets[k] - 1; break;
        case 1: offsets[k] += (int64_t)take(&r, 4); break;
        case 2: offsets[k] = INT64_MAX; break;
        case 3: offsets[k] = INT64_MIN; break;
        default: offsets[k] = nv + 1; break;
        }
    }
    double *xy = xmalloc((size_t)nv * 2 * sizeof *xy);
    double *planes = xmalloc((size_t)n * 3 * sizeof *planes);
    const uint8_t style = (uint8_t)take(&r, 1);
    const int32_t side = options.width > 0 && options.width <= MAX_SIDE ? options.width : MAX_SIDE;
    for (int64_t i = 0; i < nv; i++) {
        if (style % 4 == 0 && i > 0 && take(&r, 1) % 3 == 0) {  /* repeated and collinear points */
            xy[2 * i] = xy[2 * i - 2] + (take(&r, 1) % 2) * (xy[2 * i - 2] - (i > 1 ? xy[2 * i - 4] : 0));
            xy[2 * i + 1] = xy[2 * i - 1];
            continue;
        }
        xy[2 * i] = take_double(&r, side, hostile);
        xy[2 * i + 1] = take_double(&r, side, hostile);
    }
    for (int64_t i = 0; i < 3 * n; i++) {
        planes[i] = style % 8 == 1 ? 0.0 : take_double(&r, side, hostile) * (i % 3 == 2 ? 1.0 : 1e-3);
        if (style % 8 == 2 && i % 3 == 2) planes[i] = 1.0;  /* all coplanar: ties everywhere */
    }
    ht_polygons polygons = {n, nv, xy, offsets, planes};
    for (int64_t i = 0; i + 1 < 2 * nv && i < 64; i++) check_min_max(xy[i], xy[i + 1]);

    /* Queries on single polygons, any number */
    for (int q = 0; q < 3; q++) {
        const int64_t k = (int64_t)(take(&r, 1) % (uint64_t)(n + 3)) - 1;
        const double x = take_double(&r, side, hostile), y = take_double(&r, side, hostile), s = take_double(&r, side, hostile);
        const int rel = ht_classify(&polygons, k, x, y, s);
        if (rel < -1 || rel > HT_SURROUNDING) fail("ht_classify: relation out of range");
        (void)ht_winding(&polygons, k, x, y);
    }

    /* The subdivision */
    const size_t scratch_size = ht_subdivide_scratch_size(&polygons, &options);
    const int64_t capacity = ht_display_file_capacity(&options);
    const int small = options.width > 0 && options.height > 0
                   && (int64_t)options.width * options.height <= (int64_t)MAX_SIDE * MAX_SIDE;
    if (scratch_size > 0 && capacity > 0 && small) {
        const int short_scratch = take(&r, 1) % 16 == 5;  /* not when the bytes have run out */
        const uint8_t room = (uint8_t)take(&r, 1);
        const int64_t cap = room % 8 == 5 ? (int64_t)(room >> 3) : capacity;  /* sometimes too little */
        void *scratch = xmalloc(scratch_size);
        ht_display_file out;
        memset(&out, 0, sizeof out);
        out.entries = xmalloc((size_t)cap * sizeof *out.entries);
        out.entries_capacity = cap;
        out.segments = xmalloc((size_t)cap * sizeof *out.segments);
        out.segments_capacity = cap;
        const int64_t fragments = options.aa != 0 ? 4 * cap : 0;
        out.fragments = xmalloc((size_t)fragments * sizeof *out.fragments);
        out.fragments_capacity = fragments;
        ht_stats stats;
        snprintf(context, sizeof context, "%dx%d, method %d, aa %d, threads %d, shelve %d, tags %d, "
                 "three parts %d, %lld polygons, %lld vertices, capacity %lld", options.width, options.height,
                 options.method, options.aa, options.threads, options.shelve_hidden, options.one_edge_tags,
                 options.three_part_list, (long long)n, (long long)nv, (long long)cap);
        const int status = ht_subdivide(&polygons, &options, scratch,
                                        short_scratch ? scratch_size - 1 : scratch_size, &out, &stats);
        if (short_scratch && status == HT_OK) fail("ht_subdivide took too little scratch");
        if (!short_scratch && status == HT_ERR_SCRATCH)
            fail("ht_subdivide wants more scratch than ht_subdivide_scratch_size said");
        if (status < HT_OK || status > HT_ERR_TILING) fail("ht_subdivide: status out of range");
        statuses[status]++;
        if (status == HT_ERR_CAPACITY && !short_scratch && cap == capacity && options.aa != 0) {
            /* Out of fragment room: with room for a fragment per polygon and
             * the background in every pixel, twice over, it must succeed
             * (once it could not, above the threads' tiles). */
            const int64_t room = 2 * (int64_t)options.width * options.height * (n + 1) + 64;
            ht_display_file again = out;
            again.n_entries = again.n_segments = again.n_fragments = 0;
            again.fragments = xmalloc((size_t)room * sizeof *again.fragments);
            again.fragments_capacity = room;
            if (ht_subdivide(&polygons, &options, scratch, scratch_size, &again, NULL) == HT_ERR_CAPACITY)
                fail("ht_subdivide: out of room with room for every fragment");
            free(again.fragments);
        }
        if (status == HT_OK) {
            if (out.n_entries < 0 || out.n_entries > cap || out.n_segments < 0 || out.n_segments > cap
                || out.n_fragments < 0 || out.n_fragments > fragments)
                fail("ht_subdivide: counts beyond the capacities");
            scan_and_check(&out, options.width, options.height, n);
            check_fragments(&out, options.width, options.height, n);
        }
        free(out.entries);
        free(out.segments);
        free(out.fragments);
        free(scratch);
    }

    if (scratch_size == 0 || capacity <= 0) {  /* refused options: ht_subdivide must refuse them too */
        uint8_t scratch[64];
        ht_entry entry;
        ht_display_file out;
        memset(&out, 0, sizeof out);
        out.entries = &entry;
        out.entries_capacity = 1;
        const int status = ht_subdivide(&polygons, &options, scratch, sizeof scratch, &out, NULL);
        if (status == HT_OK) fail("ht_subdivide accepted what ht_subdivide_scratch_size refused");
        statuses[status >= HT_OK && status <= HT_ERR_TILING ? status : HT_ERR_ARGUMENT]++;
    }

    back_faces(&r, xy, offsets, n, nv, side, hostile);
    {  /* the outline's length: refused or a sum of lengths (NaN from NaN points) */
        double length = -1;
        const int status = ht_outline_length(xy, nv, offsets, n, options.width, options.height, &length);
        if (status != HT_OK && status != HT_ERR_ARGUMENT) fail("ht_outline_length: unexpected status");
        if (status == HT_OK && !(length >= 0 || isnan(length))) fail("ht_outline_length: a negative length");
    }
    project_polygons(&r, xy, offsets, n, nv, side, hostile);
    share_planes(xy, offsets, n, nv, planes, options.width, options.height);
    scan_made_up(&r);
    composite_made_up(&r);
    renumber_made_up(&r);
    shade_table_made_up(&r);
    reader again = {data, size, 0};  /* the input read afresh: the calls above used most of it */
    shade_made_up(&again);
    free(planes);
    free(xy);
    free(offsets);
    return 0;
}

#ifndef HT_LIBFUZZER
/* splitmix64: the driver's own seeded generator. */
static uint64_t next(uint64_t *s)
{
    uint64_t z = (*s += 0x9e3779b97f4a7c15ULL);
    z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ULL;
    z = (z ^ (z >> 27)) * 0x94d049bb133111ebULL;
    return z ^ (z >> 31);
}

int main(int argc, char **argv)
{
    long long runs = 100000;
    double seconds = 0, slow = 1.0, hang = 60.0;
    unsigned long long seed = 1;
    for (int i = 1; i < argc; i++) {
        if (!strncmp(argv[i], "-runs=", 6)) runs = atoll(argv[i] + 6);
        else if (!strncmp(argv[i], "-max_total_time=", 16)) seconds = atof(argv[i] + 16);
        else if (!strncmp(argv[i], "-seed=", 6)) seed = strtoull(argv[i] + 6, NULL, 10);
        else if (!strncmp(argv[i], "-slow=", 6)) slow = atof(argv[i] + 6);
        else if (!strncmp(argv[i], "-hang=", 6)) hang = atof(argv[i] + 6);
        else {
            fprintf(stderr, "usage: %s [-runs=N] [-max_total_time=SECONDS] [-seed=N] [-slow=SECONDS] "
                            "[-hang=SECONDS]\n", argv[0]);
            return 2;
        }
    }
    uint64_t state = seed;
    uint8_t buffer[4096];
    const clock_t start = clock();
    long long done = 0;
    for (; done < runs; done++) {
        if (seconds > 0 && done % 64 == 0 && (double)(clock() - start) / CLOCKS_PER_SEC > seconds) break;
        size_t size = (size_t)(next(&state) % sizeof buffer);
        if (done % 7 == 0) size = (size_t)(next(&state) % 64);  /* short inputs: bytes run out */
        for (size_t i = 0; i < size; i += 8) {
            const uint64_t v = next(&state);
            memcpy(buffer + i, &v, size - i < 8 ? size - i : 8);
        }
        const clock_t t0 = clock();
        LLVMFuzzerTestOneInput(buffer, size);
        const double took = (double)(clock() - t0) / CLOCKS_PER_SEC;
        if (took > slow) {
            fprintf(stderr, "fuzz_kernel: run %lld took %.2f s (%s)\n", done, took, context);
            if (took > hang) fail("an input ran longer than the -hang limit");
        }
    }
    printf("fuzz_kernel: %lld executions (seed %llu), no crash, no sanitizer report; ht_subdivide:", done, seed);
    for (int i = 0; i <= HT_ERR_TILING; i++) printf(" %s %lld%s", i == HT_OK ? "ok" : ht_strerror(i), statuses[i],
                                                   i < HT_ERR_TILING ? "," : ";");
    printf(" ht_shade_lit: ok %lld, refused %lld\n", shade_outcomes[1], shade_outcomes[0]);
    return 0;
}
#endif
