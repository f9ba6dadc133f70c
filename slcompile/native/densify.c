/* The keys PoseInterpolator.densify inserts, for the joints of one Euler order: each moving
 * joint's angles interpolated from its interval's first key to the next, made a quaternion
 * and kept in the hemisphere of the key it starts from, written in place, in one pass rather
 * than half a dozen numpy temporaries over every inserted key.  Row by row in the order of
 * operations of the numpy form it replaced (tests/reference_interpolate.py's
 * inserted_keys), to the bit: a lerp, limits.c's quaternion and a dot product summed left
 * to right (as numpy sums four along an axis). */
#include <stdint.h>

#include "kernels.h"

/* out holds (rows, joints, 4) keys, the inserted ones (slots) still their interval's first
 * key (pair); angles the group's Euler angles (K, width, 3) of the keys, index its joints'
 * columns, moved (K - 1, joints) whether a joint's key differs from the one before. */
void inserted_keys(const double *angles, int64_t width, const int64_t *index,
                   const uint8_t *moved, int64_t joints, const int64_t *pair,
                   const int64_t *slots, const double *fraction, int64_t count, int axis_i,
                   int axis_j, int axis_k, double sign, double gimbal, double *out) {
    for (int64_t n = 0; n < count; n++) {
        int64_t p = pair[n];
        double f = fraction[n];
        for (int64_t c = 0; c < width; c++) {
            int64_t j = index[c];
            if (!moved[p * joints + j]) continue;
            const double *first = angles + 3 * (p * width + c), *next = first + 3 * width;
            double wanted[3], q[4];
            for (int d = 0; d < 3; d++) wanted[d] = first[d] + f * (next[d] - first[d]);
            quaternion_rows(wanted, 1, axis_i, axis_j, axis_k, sign, gimbal, q);
            double *key = out + 4 * (slots[n] * joints + j);
            double dot = q[0] * key[0];
            dot += q[1] * key[1];
            dot += q[2] * key[2];
            dot += q[3] * key[3];
            for (int d = 0; d < 4; d++) key[d] = dot < 0 ? -q[d] : q[d];
        }
    }
}
