/* Which keys of a solved sign's joints add something to the interpolation
 * (slcompile.solve.motion.keyed_groups), in one pass over the keys instead of numpy's
 * temporaries over every key (2.4 times as fast on a sign's keys).  The same comparisons as
 * the numpy form it replaced (tests/reference_keys.py), so the same answers.  (Which joints
 * move at all, _finish's test, took as long in C as numpy's reductions: it stays numpy.) */
#include <math.h>
#include <stdint.h>

#include "kernels.h"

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
