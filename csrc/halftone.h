/* halftone.h - the one public header of halftone's C kernel (Warnock 1969).
 *
 * This file is the contract between C and Python: cffi's cdef() reads it
 * (with the preprocessor lines removed) and the compiled module #includes it,
 * so the two never drift.  Keep declarations plain C: no macros in them.
 *
 * Data layout
 * -----------
 * | what            | C type                 | shape / meaning                                  |
 * |-----------------|------------------------|--------------------------------------------------|
 * | screen point    | double x, y            | pixels; x to the right, y DOWN, origin top-left  |
 * | pixel (i, j)    |                        | covers [j, j+1) x [i, i+1); centre (j+.5, i+.5)   |
 * | xy              | double[n_vertices][2]  | all polygons' projected vertices, row-major      |
 * | offsets         | int64_t[n_polygons+1]  | polygon k owns xy[offsets[k] .. offsets[k+1])    |
 * | planes          | double[n_polygons][3]  | depth key d = A*x + B*y + C, SMALLER is NEARER   |
 * | ht_entry        | int32_t[5]             | display file square: x, y, w, h, polygon         |
 * | ht_segment      | see below              | display file square split by one line            |
 * | ids             | int32_t[height][width] | row-major, row 0 at the top                      |
 *
 * A polygon is a closed path (the last vertex joins the first); a point is
 * inside by the nonzero winding rule, so concave and self-crossing outlines
 * work.  The depth key must be linear in screen x, y (reciprocal depth in a
 * perspective view); the caller makes it so.
 *
 * Ties: where two polygons have the same key at a pixel centre, the lower
 * polygon number wins.  This rule is deterministic and applied everywhere.
 *
 * No function keeps global state, prints, or allocates: the caller passes
 * scratch memory of the size the matching *_size() function returns.
 */
#ifndef HALFTONE_H
#define HALFTONE_H

#include <stddef.h>
#include <stdint.h>

/* Status codes; ht_strerror() names each. */
typedef enum ht_status {
    HT_OK = 0,
    HT_ERR_ARGUMENT = 1,   /* a size, count or pointer is out of range        */
    HT_ERR_OFFSETS = 2,    /* offsets not increasing, or a polygon under 3 vertices */
    HT_ERR_NONFINITE = 3,  /* a coordinate or plane coefficient is NaN or infinite */
    HT_ERR_SCRATCH = 4,    /* scratch smaller than ht_*_scratch_size() asked   */
    HT_ERR_CAPACITY = 5,   /* display file longer than the output capacity     */
    HT_ERR_TILING = 6      /* display file entries do not tile the image       */
} ht_status;

/* How a polygon relates to a square (the paper's three conditions). */
typedef enum ht_relation {
    HT_DISJOINT = 0,       /* condition 3: the square is wholly outside        */
    HT_INTERSECTING = 1,   /* condition 2: an edge or vertex is in the square  */
    HT_SURROUNDING = 2     /* condition 1: the square is wholly inside         */
} ht_relation;

/* The polygons as the kernel sees them: already projected to the screen. */
typedef struct ht_polygons {
    int64_t n_polygons;
    int64_t n_vertices;
    const double *xy;        /* [n_vertices][2] */
    const int64_t *offsets;  /* [n_polygons + 1], offsets[0] == 0 */
    const double *planes;    /* [n_polygons][3] */
    const uint8_t *translucent; /* [n_polygons] or NULL: 1 where others show through */
} ht_polygons;

/* The paper's decision procedures: when is a square simple enough? */
typedef enum ht_method {
    HT_METHOD_QUAD = 0,      /* empty, or one surrounder in front of the rest   */
    HT_METHOD_EDGE = 1,      /* ... or at most one edge or one line of
                                intersection crosses it (VARIATIONS ON THE THEME) */
    HT_METHOD_SCANLINE = 2   /* scan lines subdivided in halves (ht_scanline)   */
} ht_method;

/* options.aa for exact visible areas in edge pixels. */
typedef enum ht_aa {
    HT_AA_EXACT = -1
} ht_aa;

/* Options of one subdivision; ht_default_options() fills the defaults. */
typedef struct ht_options {
    int32_t width;           /* image width in pixels, 1 .. 2^24 (no default)  */
    int32_t height;          /* image height in pixels, 1 .. 2^24 (no default) */
    int32_t method;          /* an ht_method (default HT_METHOD_QUAD)           */
    int32_t shelve_hidden;   /* 1 (default): polygons hidden behind a front
                                surrounder are shelved for all sub-squares    */
    int32_t one_edge_tags;   /* 1 (default): a polygon with exactly one edge
                                crossing a square is tagged, and sub-squares
                                test that edge only                           */
    int32_t three_part_list; /* 1 (default): a square re-tests only what
                                intersected its parent; 0: every polygon      */
    int32_t aa;              /* anti-aliasing: 0 (default) one sample at each
                                pixel centre; 1 .. 8: squares still complex at
                                pixel size are subdivided that many levels
                                more; HT_AA_EXACT: their exact areas        */
    int32_t threads;         /* 1 (default) .. 64: squares (or rows, for the
                                scan-line method) run on this many threads;
                                the display file is the same for any number  */
} ht_options;

/* One display file record: a square the subdivision resolved, clipped to the
 * image, and the polygon seen in all of it (-1: background). */
typedef struct ht_entry {
    int32_t x;
    int32_t y;
    int32_t w;
    int32_t h;
    int32_t polygon;
} ht_entry;

/* A display file square split by one straight line (the edge method's
 * segments): in row r of the square (y <= r < y+h), the line crosses the row's
 * centre line at x_r = x_first + (r - y) * dx_dy; pixels whose centre is left
 * of x_r show `left`, the others `right` (-1: background). */
typedef struct ht_segment {
    double x_first;
    double dx_dy;
    int32_t x;
    int32_t y;
    int32_t w;
    int32_t h;
    int32_t left;
    int32_t right;
} ht_segment;

/* With anti-aliasing, a pixel that is still complex at pixel size gets a
 * record (the polygon at its centre, for the visible-polygon map; for
 * HT_METHOD_SCANLINE, part of a run when its neighbour shows that polygon
 * too) and one fragment for each polygon seen in it: `weight` is the
 * fraction of the pixel's area where that polygon is seen (-1: background);
 * a pixel's fragments sum to 1. */
typedef struct ht_fragment {
    double weight;
    int32_t x;
    int32_t y;
    int32_t polygon;
    int32_t unused;
} ht_fragment;

/* The kernel's output: caller-allocated arrays and the counts written. */
typedef struct ht_display_file {
    ht_entry *entries;
    int64_t entries_capacity;
    int64_t n_entries;
    ht_segment *segments;        /* may be NULL with capacity 0 (but edge method) */
    int64_t segments_capacity;
    int64_t n_segments;
    ht_fragment *fragments;      /* may be NULL with capacity 0 (but with aa)    */
    int64_t fragments_capacity;  /* too small: HT_ERR_CAPACITY, call again larger */
    int64_t n_fragments;
    /* With translucent polygons: layer_counts[i] (parallel to entries) is
     * how many of `layers` entry i has, in order: its polygons front to back
     * down to the first opaque one, or -1; 0 where its polygon is opaque.  */
    int32_t *layer_counts;       /* [entries_capacity], or NULL without translucency */
    int32_t *layers;
    int64_t layers_capacity;     /* too small: HT_ERR_CAPACITY, call again larger */
    int64_t n_layers;
} ht_display_file;

/* What one subdivision did. Level 0 is the root square. */
typedef struct ht_stats {
    int32_t levels;                     /* levels of the root square: log2(size) + 1 */
    int64_t squares_per_level[32];      /* squares visited at each level            */
    int64_t polygons_per_level[32];     /* polygons examined at each level          */
    int64_t classification_tests;       /* polygon-against-square classifications   */
    int64_t edge_tests;                 /* polygon edges tested against squares     */
    int64_t depth_tests;                /* polygon-against-front-surrounder tests   */
    int64_t polygons_shelved;           /* polygons shelved as hidden (all levels)  */
    int64_t saved_by_three_part_list;   /* classifications not made: part 1 and 3   */
    int64_t saved_by_shelving;          /* classifications not made: shelved ones   */
    int64_t saved_by_one_edge_tags;     /* edge tests not made: tagged polygons     */
    int64_t one_line_squares;           /* squares resolved by the edge method's line */
    int64_t aa_pixels;                  /* pixels anti-aliased                      */
    int64_t aa_tests;                   /* classifications below pixel size         */
    int64_t aa_exact_fallbacks;         /* exact pixels too full, sampled instead   */
    int64_t between_pixel_centres;      /* polygons left out: no pixel centre in their box (aa 0) */
    int64_t aa_edge_to_edge;            /* exact pixels whose faces met edge to edge */
} ht_stats;

void ht_default_options(ht_options *options);
const char *ht_strerror(int status);

/* Classify polygon k of `polygons` against the closed square
 * [x0, x0+size] x [y0, y0+size]; returns an ht_relation, or -1 when k is
 * out of range.  Touching the square counts as intersecting. */
int ht_classify(const ht_polygons *polygons, int64_t k,
                double x0, double y0, double size);

/* Nonzero winding number of polygon k around the point (x, y). */
int ht_winding(const ht_polygons *polygons, int64_t k, double x, double y);

/* Bytes of scratch ht_subdivide needs for these polygons and options; 0 when
 * the arguments are out of range. */
size_t ht_subdivide_scratch_size(const ht_polygons *polygons, const ht_options *options);

/* Records each array of the display file must have room for: width*height
 * (every record covers a pixel of its own), plus a few with threads. */
int64_t ht_display_file_capacity(const ht_options *options);

/* Warnock's subdivision of the smallest power-of-two square holding the image,
 * in prefix order (or, for HT_METHOD_SCANLINE, of each scan line in halves).
 * Writes the display file, whose arrays must have room for
 * ht_display_file_capacity() records (segments may be NULL for methods other
 * than HT_METHOD_EDGE).  stats may be NULL. */
int ht_subdivide(const ht_polygons *polygons, const ht_options *options,
                 void *scratch, size_t scratch_size,
                 ht_display_file *out, ht_stats *stats);

/* Bytes of scratch ht_scan needs; 0 when the arguments are out of range. */
size_t ht_scan_scratch_size(int64_t n_records, int32_t width, int32_t height, int32_t threads);

/* Scan a display file in raster order (top to bottom, left to right) into
 * the visible-polygon map ids[height][width], in bands of rows on `threads`
 * threads (1 .. 64; the map is the same for any number).  Its squares and
 * segments must tile the image exactly (HT_ERR_TILING otherwise). */
int ht_scan(const ht_display_file *display_file, int32_t width, int32_t height, int32_t threads,
            void *scratch, size_t scratch_size, int32_t *ids);

/* Anti-aliased pixels (composite.c): each pixel a fragment names gets the
 * sum over its fragments of weight x value, clipped to [0, 1]; the other
 * pixels keep theirs.  A fragment's value is its own row of `values`, or,
 * when `values` is NULL, its polygon's row of `table`, whose last row is the
 * background's (polygon -1).  The sums run in the fragments' order. */
typedef struct ht_composite_input {
    const ht_fragment *fragments;  /* [n_fragments], each in the image       */
    int64_t n_fragments;
    const double *values;          /* [n_fragments][channels], or NULL ...   */
    const double *table;           /* ... [table_rows][channels]             */
    int64_t table_rows;
    int32_t width;
    int32_t height;
    int32_t channels;              /* 1 .. 4                                 */
} ht_composite_input;

/* Writes image[height][width][channels]; HT_ERR_ARGUMENT (and no pixel
 * changed) for a fragment off the image or a polygon not in the table. */
int ht_composite(const ht_composite_input *in, double *image);

/* Display-file records (records.c): n_records records of record_bytes each
 * copied into `out`, each int32 field at field_offsets[0 .. n_fields) (at
 * most 4) replaced by its row of lookup[lookup_rows], -1 taking the last.
 * HT_ERR_ARGUMENT for a value outside -1 .. lookup_rows - 2 (what `out`
 * then holds is not to be used), fields that overlap, or arguments that do
 * not fit (nothing written). */
int ht_renumber_records(const void *records, void *out, int64_t n_records, int64_t record_bytes,
                        const int64_t *field_offsets, int32_t n_fields,
                        const int32_t *lookup, int64_t lookup_rows);

/* The shading functions' terms per polygon and light, as
 * halftone/lighting.py's LightingModel builds them (shade.c): arrays per
 * polygon k (n_polygons of them), per directional light j and per point
 * light j, row-major; `channels` values a colour. */
enum { HT_FOG_NONE = 0, HT_FOG_EXPONENTIAL = 1, HT_FOG_LINEAR = 2 };

typedef struct ht_lit_model {
    int64_t n_polygons;
    int32_t channels;              /* 1 or 3                                      */
    int32_t perspective;
    double ax, bx, ay, by;         /* screen to view plane: p = ax sx + bx, ...   */
    const double *planes;          /* [n][3] depth keys                            */
    const double *normals;         /* [n][3] unit, view space                      */
    const double *plane_h;         /* [n]                                          */
    const double *color;           /* [n][channels]                                */
    const double *m_color;         /* [n][channels], or NULL: `color`              */
    const double *K, *M, *C, *u, *W, *w;  /* [n] each                             */
    const int8_t *falloff;         /* [n] 0 none, 1 r, 2 r2, 3 sqrt                */
    const int8_t *highlight;       /* [n] 0 paper, 1 phong, 2 blinn                */
    const double *dir_L, *dir_S;   /* [n][channels]; dir_S NULL unless specular    */
    int32_t n_directional, n_point;
    const double *to_light;        /* [n_directional][3] unit                      */
    const double *dir_weight;      /* [n_directional][channels]                    */
    const double *dir_cos;         /* [n][n_directional]                           */
    const double *light_position;  /* [n_point][3] view space                      */
    const double *point_weight;    /* [n_point][channels]                          */
    const double *numerators;      /* [n][n_point] |h - n . L|                     */
    const double *signed_numerators; /* [n][n_point] n . L - h                     */
    int32_t specular;              /* some polygon has a highlight (W > 0)         */
    int32_t view_dependent;        /* some highlight needs the view vector         */
    int32_t fog;                   /* HT_FOG_*                                     */
    double fog_start, fog_end;
    const double *fog_density;     /* [channels] (exponential)                     */
    const double *fog_color;       /* [channels]                                   */
    const uint8_t *varies;         /* [n + 1] evaluated per pixel; last (the background) 0 */
    const double *table;           /* [n + 1][channels] the value where it does not vary */
} ht_lit_model;

/* What was evaluated: added to, per evaluated pixel, as lighting.py counts. */
typedef struct ht_lit_counts {
    int64_t cos_theta_per_pixel, falloff_per_pixel, power_u, power_w;
    int64_t view_vector_per_pixel, fog_per_pixel;
    int64_t evaluated;             /* pixels whose polygon's shading varies        */
    int64_t clamped;               /* pixels with a channel outside [0, 1]         */
} ht_lit_counts;

/* out[i][channels] = the value of polygon ids[i] (-1: the background) at the
 * centre of flat pixel pixels[i] (or, pixels NULL, first + i) of a picture
 * `width` wide, clipped to [0, 1]: its row of the table, or where its
 * shading varies, the shading functions there; on `threads` threads (1 ..
 * 64; the same values for any number).  Adds to *counts.  HT_ERR_ARGUMENT
 * (and nothing written) for a polygon out of the model or a negative pixel. */
int ht_shade_lit(const ht_lit_model *model, const int32_t *ids, const int64_t *pixels, int64_t first,
                 int64_t n, int32_t width, int32_t threads, double *out, ht_lit_counts *counts);

/* out[i][channels] = row ids[i] of table [rows][channels] (-1: the last
 * row, the background's), for i < n: a picture whose polygons each have one
 * value all over (flat mode).  channels 1 to 4.  HT_ERR_ARGUMENT (and nothing
 * written) for an id outside -1 .. rows - 2. */
int ht_shade_table(const double *table, int64_t rows, int32_t channels, const int32_t *ids, int64_t n,
                   double *out);

/* World polygons, for finding the back faces of closed surfaces (closed.c). */
typedef struct ht_back_faces_input {
    int64_t n_polygons;
    int64_t n_vertices;
    const double *xyz;         /* [n_vertices][3] world coordinates        */
    const int64_t *offsets;    /* [n_polygons + 1], as for ht_polygons      */
    const uint8_t *opaque;     /* [n_polygons] or NULL (all opaque)         */
    double eye[3];
    double forward[3];         /* unit view direction; depth zv = (p - eye) . forward */
    double near;               /* only zv > near is seen                    */
    double thickness;          /* a surface whose volume over its area is
                                  under this fraction of its box's diagonal
                                  is flat (faces back to back): left whole */
    int32_t perspective;       /* 1: rays from the eye; 0: along forward    */
    int32_t threads;           /* 1 .. 64 (0: one) to share the faces among
                                  (8 at most are used); the answer is the
                                  same on any number                         */
} ht_back_faces_input;

/* Bytes of scratch ht_hidden_back_faces needs on `threads` threads (1 ..
 * 64); 0 when out of range. */
size_t ht_back_faces_scratch_size(int64_t n_polygons, int64_t n_vertices, int32_t threads);

/* hidden[k] = 1 where polygon k is a back face of a closed, consistently
 * oriented, opaque surface wholly in front of the near plane with the eye
 * outside it, and not flat: no ray reaches it before a front face of the
 * same surface.
 * Vertices are joined by exact equality of their coordinates.  The same as
 * ht_find_closed_surfaces then ht_back_faces_in_view. */
int ht_hidden_back_faces(const ht_back_faces_input *in, void *scratch, size_t scratch_size,
                         uint8_t *hidden, int64_t *n_hidden);

/* A closed surface that may hide its back faces, as no view changes it. */
typedef struct ht_closed_surface {
    double volume;      /* six times its signed volume: > 0 when its faces' normals point out */
    double area;        /* twice its area                                                     */
    double diagonal2;   /* its box's diagonal squared (all three in the surface's own units)  */
    double lo[3], hi[3];  /* its box, in world units                                          */
} ht_closed_surface;

/* What of the back faces depends on no view: the faces' closed, opaque
 * surfaces, and each face's normal (twice its fan normal, from its first
 * vertex). */
typedef struct ht_closed_surfaces {
    int32_t *surface_of;          /* [n_polygons]: its surface's number, -1 if on none */
    double *normals;              /* [n_polygons][3]                                   */
    ht_closed_surface *surfaces;  /* [n_polygons] room; n_surfaces written              */
    int32_t n_surfaces;
} ht_closed_surfaces;

/* The closed surfaces of in's polygons (in->eye, forward, near, thickness
 * and perspective are not read), into out's arrays; scratch as for
 * ht_hidden_back_faces. */
int ht_find_closed_surfaces(const ht_back_faces_input *in, void *scratch, size_t scratch_size,
                            ht_closed_surfaces *out);

/* Bytes of scratch ht_back_faces_in_view needs for n_surfaces on `threads`. */
size_t ht_back_faces_view_scratch_size(int32_t n_surfaces, int32_t threads);

/* ht_hidden_back_faces for the view in `in`, from the closed surfaces
 * ht_find_closed_surfaces found for the same polygons (and opaque flags). */
int ht_back_faces_in_view(const ht_back_faces_input *in, const ht_closed_surfaces *surfaces,
                          void *scratch, size_t scratch_size, uint8_t *hidden, int64_t *n_hidden);

/* A camera's view of the world (camera.py's View), for ht_project. */
typedef struct ht_view {
    double eye[3];
    double basis[9];           /* rows r, u, f: view coordinates are (p - eye) . row */
    double near;               /* only zv > near is seen                    */
    double ax, bx, ay, by;     /* view plane p = ax*sx + bx, q = ay*sy + by  */
    int32_t width, height;     /* the image, in pixels                      */
    int32_t perspective;       /* 1: p = xv/zv, q = yv/zv; 0: p = xv, q = yv */
} ht_view;

/* ht_project's output: caller-allocated arrays, room for every polygon. */
typedef struct ht_projection {
    double *xy;                /* [xy_capacity][2] screen points            */
    int64_t xy_capacity;       /* too small: HT_ERR_CAPACITY; a polygon cut at
                                  the near plane can gain half its points    */
    int64_t *offsets;          /* [n_polygons + 1]                           */
    double *planes;            /* [n_polygons][3] depth key coefficients     */
    double *normals;           /* [n_polygons][3] unit normals, view space   */
    double *h;                 /* [n_polygons] plane offsets: normal . X = h */
    int64_t *source;           /* [n_polygons] input number of each one kept */
    int64_t n_polygons;        /* polygons written                          */
    int64_t n_vertices;
    int64_t dropped;           /* no area, edge-on, or a key that overflowed */
    int64_t culled_behind;     /* wholly behind the near plane              */
    int64_t culled_outside;    /* wholly off the image                      */
    int64_t culled_hidden;     /* marked hidden by the caller               */
} ht_projection;

/* Bytes of scratch ht_project needs for these polygons on `threads`
 * threads (1 .. 64); 0 when offsets do not run from 0 to n_vertices, a
 * polygon has under 3 points, or threads is out of range. */
size_t ht_project_scratch_size(const int64_t *offsets, int64_t n_polygons, int64_t n_vertices,
                               int32_t threads);

/* The summed length, in pixels, of the edges of screen polygons (xy
 * [n_vertices][2], offsets [n_polygons + 1] from 0 to n_vertices, each
 * polygon closed from its last point to its first), their points held to
 * the image [0, width] x [0, height] first (project.c); HT_ERR_ARGUMENT
 * for offsets out of order or out of the points. */
int ht_outline_length(const double *xy, int64_t n_vertices, const int64_t *offsets, int64_t n_polygons,
                      int32_t width, int32_t height, double *length);

/* World polygons (points [n_vertices][3], offsets as for ht_polygons) to
 * screen polygons with depth planes, leaving out those marked in hidden
 * (NULL: none), those behind the near plane, off the image or with no area,
 * and cutting those that cross the near plane (project.c).  The polygons
 * are shared among `threads` (1 .. 64), with the same output on any number;
 * but on more than one, each has its part of xy_capacity, and room for
 * twice the points always suffices where room for the points may not. */
int ht_project(const double *points, int64_t n_vertices, const int64_t *offsets, int64_t n_polygons,
               const uint8_t *hidden, const ht_view *view, int32_t threads,
               void *scratch, size_t scratch_size, ht_projection *out);

/* Bytes of scratch ht_share_coplanar_planes needs; 0 when out of range. */
size_t ht_coplanar_scratch_size(int64_t n_polygons);

/* Give polygons that lie in one plane one depth plane (coplanar.c): those
 * whose keys agree within 1e-10 (relative) at every vertex of both, found
 * among neighbours in the order of their scaled constant coefficients, are
 * joined, and each takes the plane of the lowest-numbered of its group
 * (in place).  *n_shared: how many polygons took another's plane. */
int ht_share_coplanar_planes(double *planes, const double *xy, const int64_t *offsets,
                             int64_t n_polygons, int64_t n_vertices, int32_t width, int32_t height,
                             void *scratch, size_t scratch_size, int64_t *n_shared);

/* Memory at p (bytes) that the caller will fill only in part, such as a
 * display file sized for a record per pixel: ask the system for ordinary
 * pages there.  numpy asks Linux for huge pages on large arrays, and a huge
 * page is zeroed whole at its first write, so records spread thinly over
 * such an array (one region per tile) would have all of it zeroed.  Does
 * nothing where the system has no such advice (memory.c). */
void ht_advise_sparse(void *p, size_t bytes);

/* Have the C library keep memory that is freed for the next allocation
 * rather than hand it back to the system at once: blocks under
 * mmap_threshold bytes come from its heap, and up to trim_threshold bytes
 * of free heap are kept.  Each render allocates its arrays afresh; handed
 * back and asked for again, their every 4 KiB page is zeroed anew by a
 * page fault (memory.c).  Returns 1 where it took effect (glibc), else 0. */
int ht_keep_freed_memory(size_t mmap_threshold, size_t trim_threshold);

#endif
