/* The densifier's check of its steps (slcompile.solve.interpolate.PoseInterpolator.
 * _slerps_inside, whose docstring explains it), interval by interval in C: each interval's
 * moving joints split in their steps along the Euler way, and whether a viewer's slerp
 * between neighbouring steps stays within the joint's box halfway, and near gimbal lock
 * along its length.  The numpy form it replaced is tests/reference_interpolate.py's
 * slerps_inside.  An interval is done at its first step found straying (the answer is
 * whether any does), so most of a failing trial is never worked out.  The same operations in
 * the same order as the numpy form (its sums of four left to right, its 4x4 product as fused
 * multiply-adds in turn), with the C library's trigonometry: the two agree to rounding.
 */
#include <math.h>
#include <stdint.h>

#include "kernels.h"

typedef struct {  /* what every interval of one call shares (one order group) */
    int axes[3];
    double sign, gimbal, near_gimbal, lock_clamp;  /* the order's and the limits' thresholds */
    double slerp_product;  /* the bound's product below which a joint is not checked */
    double tolerance;      /* how far outside its box a slerp may be (radians) */
    double lock_pass_sine; /* |sin b| above which a step is checked along its length */
    double form[4][4];     /* q^T F q = the sine of the middle angle, up to sign */
    int64_t lock_samples;  /* a step near the lock is checked at these fractions of it */
    double spread[16];     /* and at these around where it comes nearest the lock */
    int64_t spread_count;
} SlerpCheck;

static double dot4(const double *a, const double *b) {
    return a[0] * b[0] + a[1] * b[1] + a[2] * b[2] + a[3] * b[3];
}

/* solve.timing.minimum_jerk */
static double minimum_jerk(double t) {
    t = clip(t, 0.0, 1.0);
    return t * t * t * (10 - 15 * t + 6 * t * t);
}

/* solve.quaternions.slerp of one pair at one fraction */
static void slerp(const double *q0, const double *q1, double f, double *out) {
    double dot = dot4(q0, q1), other[4];
    for (int n = 0; n < 4; n++) other[n] = dot < 0 ? -q1[n] : q1[n];
    double angle = acos(clip(fabs(dot), -1.0, 1.0));
    double s = sin(angle);
    int near = s < 1e-6;
    double safe = near ? 1.0 : s;
    double a = near ? 1 - f : sin((1 - f) * angle) / safe;
    double b = near ? f : sin(f * angle) / safe;
    for (int n = 0; n < 4; n++) out[n] = a * q0[n] + b * other[n];
    double norm = sqrt(dot4(out, out));
    for (int n = 0; n < 4; n++) out[n] /= norm;
}

/* interpolate._lock_sine_along of one step: the largest |sin| of the middle angle along the
 * slerp from q0 to q1, returned, and the fraction of the way where it is (nearest) */
static double lock_sine_along(const SlerpCheck *k, const double *q0, const double *q1,
                              double *nearest) {
    double other[4], along[4], u[4], formed_q0[4], formed_u[4];
    int flip = dot4(q0, q1) < 0;
    for (int n = 0; n < 4; n++) other[n] = flip ? -q1[n] : q1[n];
    double cos_angle = clip(dot4(q0, other), -1.0, 1.0);
    double angle = acos(cos_angle);
    for (int n = 0; n < 4; n++) along[n] = other[n] - cos_angle * q0[n];
    double norm = sqrt(dot4(along, along));
    for (int n = 0; n < 4; n++) u[n] = norm > 1e-12 ? along[n] / norm : 0.0;
    for (int j = 0; j < 4; j++) {
        const double (*f)[4] = k->form;
        formed_q0[j] = fma(q0[3], f[3][j], fma(q0[2], f[2][j], fma(q0[1], f[1][j],
                                                                     q0[0] * f[0][j])));
        formed_u[j] = fma(u[3], f[3][j], fma(u[2], f[2][j], fma(u[1], f[1][j],
                                                                 u[0] * f[0][j])));
    }
    double a = dot4(q0, formed_q0), b = dot4(u, formed_q0), c = dot4(u, formed_u);
    double mean = (a + c) / 2, r = hypot((a - c) / 2, b), phi = atan2(b, (a - c) / 2);
    /* 2t runs over [0, 2 angle]: its ends and the extremes phi + m pi inside */
    double twice[7] = {0.0, 2 * angle};
    for (int m = 0; m < 5; m++) twice[2 + m] = clip(phi + PI * (m - 2), 0.0, 2 * angle);
    int best = 0;
    double best_sine = 0.0;
    for (int m = 0; m < 7; m++) {
        double sine = fabs(mean + r * cos(twice[m] - phi));
        if (isnan(sine)) {  /* np.argmax: the first NaN */
            best = m;
            best_sine = sine;
            break;
        }
        if (m == 0 || sine > best_sine) {
            best = m;
            best_sine = sine;
        }
    }
    *nearest = angle > 0 ? twice[best] / (2 * angle > 1e-300 ? 2 * angle : 1e-300) : 0.0;
    return best_sine;
}

/* interpolate.PoseInterpolator._strays_along of one step: whether its slerp leaves the box
 * by more than the tolerance at its lock_samples-ths or around nearest, by how far the limits
 * would turn the point */
static int strays_along(const SlerpCheck *k, const double *q0, const double *q1,
                        const double *lo, const double *hi, double nearest) {
    int64_t count = k->lock_samples - 1 + k->spread_count;
    for (int64_t m = 0; m < count; m++) {
        double share = m < k->lock_samples - 1
                           ? (double)(m + 1) / (double)k->lock_samples
                           : clip(nearest + k->spread[m - (k->lock_samples - 1)], 0.0, 1.0);
        double point[4], clamped[4], moved;
        uint8_t far, changed;
        slerp(q0, q1, share, point);
        outside_box_rows(point, 1, k->axes[0], k->axes[1], k->axes[2], k->sign, k->gimbal, lo,
                         hi, k->tolerance, &far);
        if (!far) continue;
        clamp_rows(point, 1, k->axes[0], k->axes[1], k->axes[2], k->sign, lo, hi, 0.0,
                   k->gimbal, k->near_gimbal, k->lock_clamp, clamped, &changed, &moved);
        if (moved > k->tolerance) return 1;
    }
    return 0;
}

/* the Euler angles of step s of count from first to last (eased: at minimum-jerk fractions),
 * and their quaternion */
static void step_at(const SlerpCheck *k, const double *first, const double *last, int64_t s,
                    int64_t count, int eased, double *angles, double *q) {
    double uniform = (double)s / (double)count;
    double fraction = eased ? minimum_jerk(uniform) : uniform;
    for (int n = 0; n < 3; n++) angles[n] = first[n] + fraction * (last[n] - first[n]);
    quaternion_rows(angles, 1, k->axes[0], k->axes[1], k->axes[2], k->sign, k->gimbal, q);
}

/* For each interval n (after key pairs[n] of keys, split in counts[n] steps, eased[n] at
 * minimum-jerk fractions) still marked in inside: each joint j of the group whose coupled
 * product (keys - 1, joints) is above the bound's, its angles (keys, joints, 3) split in the
 * steps, and the interval's mark cleared at the first step whose slerp strays from the box
 * [lo[j], hi[j]] (joints, 3): halfway, and with near_lock also along a step that crosses the
 * lock or comes near it. */
void slerps_inside(const SlerpCheck *k, const double *angles, int64_t joints,
                   const double *coupled, const int64_t *pairs, const int64_t *counts,
                   const uint8_t *eased, int64_t intervals, const double *lo,
                   const double *hi, int near_lock, uint8_t *inside) {
    for (int64_t n = 0; n < intervals; n++) {
        int64_t pair = pairs[n], count = counts[n];
        for (int64_t j = 0; j < joints && inside[n]; j++) {
            if (!(coupled[pair * joints + j] > k->slerp_product)) continue;
            const double *first = angles + 3 * (pair * joints + j);
            const double *last = angles + 3 * ((pair + 1) * joints + j);
            const double *l = lo + 3 * j, *h = hi + 3 * j;
            double step[2][3], q[2][4];
            step_at(k, first, last, 0, count, eased[n], step[0], q[0]);
            for (int64_t s = 0; s < count; s++) {
                int at = s & 1, next = !at;
                step_at(k, first, last, s + 1, count, eased[n], step[next], q[next]);
                uint8_t strays;
                halfway_outside_rows(q[at], q[next], 1, k->axes[0], k->axes[1], k->axes[2],
                                     k->sign, k->gimbal, l, h, k->tolerance, &strays);
                if (!strays && near_lock) {
                    double b0 = step[at][1], b1 = step[next][1], nearest;
                    double sine = lock_sine_along(k, q[at], q[next], &nearest);
                    int crosses = (fabs(b0) - PI / 2) * (fabs(b1) - PI / 2) < 0;
                    if (crosses || sine > k->lock_pass_sine)
                        strays = strays_along(k, q[at], q[next], l, h, nearest);
                }
                if (strays) {
                    inside[n] = 0;
                    break;
                }
            }
        }
    }
}

/* lock_sine_along row by row (for the tests: the sine is checked against its numpy form and
 * against the slerp sampled finely) */
void lock_sine_rows(const SlerpCheck *k, const double *q0, const double *q1, int64_t rows,
                    double *sine, double *nearest) {
    for (int64_t r = 0; r < rows; r++)
        sine[r] = lock_sine_along(k, q0 + 4 * r, q1 + 4 * r, nearest + r);
}
