/* records.c - display-file records copied with their polygon numbers mapped. */
#include <string.h>

#include "halftone.h"

int ht_renumber_records(const void *records, void *out, int64_t n_records, int64_t record_bytes,
                        const int64_t *field_offsets, int32_t n_fields,
                        const int32_t *lookup, int64_t lookup_rows)
{
    if (n_records < 0 || record_bytes < 1 || n_fields < 0 || n_fields > 4 || lookup_rows < 1
        || (n_records > 0 && (!records || !out)) || (n_fields > 0 && !field_offsets) || !lookup)
        return HT_ERR_ARGUMENT;
    for (int32_t f = 0; f < n_fields; f++) {
        if (field_offsets[f] < 0 || field_offsets[f] > record_bytes - (int64_t)sizeof(int32_t))
            return HT_ERR_ARGUMENT;
        for (int32_t g = 0; g < f; g++)  /* fields that overlap: no one answer */
            if (field_offsets[f] - field_offsets[g] < 4 && field_offsets[g] - field_offsets[f] < 4)
                return HT_ERR_ARGUMENT;
    }
    const char *from = records;
    char *to = out;
    /* One pass, record by record: -1 takes the last row. */
    for (int64_t i = 0; i < n_records; i++) {
        memcpy(to + i * record_bytes, from + i * record_bytes, (size_t)record_bytes);
        for (int32_t f = 0; f < n_fields; f++) {
            char *at = to + i * record_bytes + field_offsets[f];
            int32_t v;
            memcpy(&v, at, sizeof v);
            if (v < -1 || v >= lookup_rows - 1) return HT_ERR_ARGUMENT;
            v = lookup[v < 0 ? lookup_rows - 1 : v];
            memcpy(at, &v, sizeof v);
        }
    }
    return HT_OK;
}
