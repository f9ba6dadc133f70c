/* The densifier's inner loops over every key of a batch's signs (PoseInterpolator.densify),
 * for the joints of one Euler order: the keys' Euler angles (key_angles), the bound's
 * coupling of each interval's joints (coupling_rows), and the keys it inserts
 * (inserted_keys: each moving joint's angles interpolated from its interval's first key to
 * the next, made a quaternion and kept in the hemisphere of the key it starts from, written
 * in place), each in one pass rather than numpy's gathers and temporaries over every key.
 * Row by row in the order of operations of the numpy forms they replaced
 * (tests/reference_interpolate.py's key_angles, coupling and densify), to the bit: numpy's
 * maximum and minimum of three in turn, its cos (the C library's), a lerp, limits.c's Euler
 * triple and quaternion, and a dot product summed left to right (as numpy sums four along an
 * axis). */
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

/* interpolate._coupling, row by row: per row of Euler angles first and last (rows, 3 each),
 * the largest product of two angle changes over the square of the nearness to gimbal lock
 * (|cos| of the middle angle at the ends and halfway, the least; 0 where the way crosses
 * the lock), the nearness at least floor. */
void coupling_rows(const double *first, const double *last, int64_t rows, double floor,
                   double *out) {
    for (int64_t r = 0; r < rows; r++) {
        const double *a = first + 3 * r, *b = last + 3 * r;
        double t0 = fabs(b[0] - a[0]), t1 = fabs(b[1] - a[1]), t2 = fabs(b[2] - a[2]);
        double products = np_maximum(np_maximum(t0 * t1, t1 * t2), t0 * t2);
        int crosses = (fabs(a[1]) - PI / 2) * (fabs(b[1]) - PI / 2) < 0;
        double nearness = 0.0;
        if (!crosses)
            nearness = np_minimum(np_minimum(fabs(cos(a[1])), fabs(cos(b[1]))),
                                  fabs(cos((a[1] + b[1]) / 2)));
        double bounded = np_maximum(nearness, floor);
        out[r] = products / (bounded * bounded);
    }
}

/* PoseInterpolator._key_angles: the Euler angles (keys, width, 3; out) of the keys (keys,
 * joints, 4) of one order group's joints (index, their columns), each in its joint's box
 * [lo, hi] (width, 3) where the rotation has a triple there (limits.c's euler_in_box),
 * worked out only where the joint's key differs from the one before (moved, (keys - 1,
 * joints)): a joint holding still keeps its angles. */
void key_angles(const double *keys, int64_t count, int64_t joints, const int64_t *index,
                int64_t width, const uint8_t *moved, const double *lo, const double *hi,
                int axis_i, int axis_j, int axis_k, double sign, double gimbal, double *out) {
    for (int64_t k = 0; k < count; k++) {
        for (int64_t c = 0; c < width; c++) {
            int64_t j = index[c];
            double *angles = out + 3 * (k * width + c);
            if (k > 0 && !moved[(k - 1) * joints + j]) {
                for (int d = 0; d < 3; d++) angles[d] = angles[d - 3 * width];
                continue;
            }
            euler_in_box_rows(keys + 4 * (k * joints + j), 1, axis_i, axis_j, axis_k, sign,
                              gimbal, lo + 3 * c, hi + 3 * c, angles);
        }
    }
}
