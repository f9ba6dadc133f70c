/* What a solved sign keeps of its keys (slcompile.solve.motion): which joints move at all
 * (moving_joints, for _finish) and which keys of a joint add something to the interpolation
 * (kept_keys, for keyed_groups), in one pass over the keys each instead of numpy's
 * reductions and temporaries over every key.  The same comparisons as the numpy forms they
 * replaced (tests/reference_keys.py), so the same answers. */
#include <math.h>
#include <stdint.h>

#include "kernels.h"

/* keys (count, joints, 4): moving[j] = 1 where some component of some key of joint j is
 * more than tolerance above or below that of its first key (the largest and the smallest
 * key against the first, as numpy's max and min over the keys tell it). */
void moving_joints(const double *keys, int64_t count, int64_t joints, double tolerance,
                   uint8_t *moving) {
    for (int64_t j = 0; j < joints; j++) {
        const double *first = keys + 4 * j;
        int moves = 0;
        for (int c = 0; c < 4 && !moves; c++) {
            double most = first[c], least = first[c];
            for (int64_t k = 1; k < count; k++) {
                double value = keys[4 * (k * joints + j) + c];
                most = np_maximum(most, value);
                least = np_minimum(least, value);
            }
            moves = (most - first[c] > tolerance) | (first[c] - least > tolerance);
        }
        moving[j] = (uint8_t)moves;
    }
}

/* rotations (joints, count, 4): kept[j, k] = 0 where key k of joint j holds still on both
 * sides (each component within tolerance of the key before and of the key after), 1
 * elsewhere (the first and the last key always). */
void kept_keys(const double *rotations, int64_t joints, int64_t count, double tolerance,
               uint8_t *kept) {
    for (int64_t j = 0; j < joints; j++) {
        const double *row = rotations + 4 * count * j;
        uint8_t *keep = kept + count * j;
        int still_before = 0;
        for (int64_t k = 0; k < count; k++) {
            int still_after = 0;
            if (k + 1 < count) {
                const double *a = row + 4 * k, *b = a + 4;
                still_after = fabs(b[0] - a[0]) < tolerance && fabs(b[1] - a[1]) < tolerance
                              && fabs(b[2] - a[2]) < tolerance && fabs(b[3] - a[3]) < tolerance;
            }
            keep[k] = (uint8_t)(k == 0 || k + 1 == count || !(still_before && still_after));
            still_before = still_after;
        }
    }
}
