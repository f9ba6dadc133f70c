/* What a solved sign's keys tell (slcompile.solve.motion): which keys of its joints add
 * something to the interpolation (kept_keys, for keyed_groups; 2.4 times as fast as numpy's
 * temporaries on a sign's keys), and how far its joints turn at most over each step of the
 * densified keys (nearest_dots, for frames_to_add), in one pass over the keys each.  The same
 * comparisons and sums as the numpy forms they replaced (tests/reference_keys.py), so the same
 * answers.  (Which joints move at all, _finish's test, took as long in C as numpy's
 * reductions: it stays numpy.) */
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

/* For motion.frames_to_add: per step from key k to k + 1 of dense keys (count, joints, 4),
 * the smallest |dot| of a joint's two quaternions over the joints (the joint that turns
 * furthest over the step), the dot summed as numpy's einsum sums four here: (p0 + p2) + (p1
 * + p3), two lanes added. */
void nearest_dots(const double *keys, int64_t count, int64_t joints, double *out) {
    for (int64_t k = 0; k + 1 < count; k++) {
        const double *a = keys + 4 * joints * k, *b = a + 4 * joints;
        double least = 0.0;
        for (int64_t j = 0; j < joints; j++) {
            const double *p = a + 4 * j, *q = b + 4 * j;
            double dot = fabs((p[0] * q[0] + p[2] * q[2]) + (p[1] * q[1] + p[3] * q[3]));
            least = j == 0 ? dot : np_minimum(least, dot);
        }
        out[k] = least;
    }
}
