/* sort.c - a stable radix sort of 64-bit keys. */
#include <stdint.h>
#include <string.h>

#include "internal.h"

/* order[] := 0 .. n-1 sorted by key, ties in index order: least significant
 * byte first, each pass stable, between two pairs of buffers; all eight
 * bytes' counts are taken in one pass, and a pass whose byte is the same
 * for all keys is skipped.  key[] is overwritten. */
void ht__radix_order(uint64_t *key, int32_t *order, uint64_t *key_tmp, int32_t *order_tmp, int64_t n)
{
    static const int BYTES = 8;
    int64_t count[8][257];
    memset(count, 0, sizeof count);
    for (int64_t i = 0; i < n; i++) {
        order[i] = (int32_t)i;
        for (int b = 0; b < BYTES; b++) count[b][((key[i] >> (8 * b)) & 0xFF) + 1]++;
    }
    uint64_t *from_key = key, *to_key = key_tmp;
    int32_t *from = order, *to = order_tmp;
    for (int b = 0; b < BYTES; b++) {
        int64_t *c = count[b];
        int same = 0;
        for (int v = 1; v <= 256; v++) same |= c[v] == n;
        if (same) continue;
        for (int v = 0; v < 256; v++) c[v + 1] += c[v];
        const int shift = 8 * b;
        for (int64_t i = 0; i < n; i++) {
            const int64_t at = c[(from_key[i] >> shift) & 0xFF]++;
            to_key[at] = from_key[i];
            to[at] = from[i];
        }
        uint64_t *tk = from_key;
        from_key = to_key;
        to_key = tk;
        int32_t *t = from;
        from = to;
        to = t;
    }
    if (from != order) memcpy(order, from, (size_t)n * sizeof *order);
}
