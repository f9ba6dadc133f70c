/* What the kernels share: numpy's minimum, maximum and clip of two doubles, its float
 * remainder and angle wrap, the rotation matrix of a quaternion and the row kernels of the
 * joint limits (limits.c) that the arm and densifier kernels call, and the chain's pose
 * (chain.c) that the arm's geometry starts from. */
#ifndef SLCOMPILE_KERNELS_H
#define SLCOMPILE_KERNELS_H
#include <math.h>
#include <stdint.h>

#define PI 3.14159265358979323846 /* np.pi, the double nearest pi */

static inline double np_minimum(double a, double b) {  /* np.minimum: NaN wins */
    if (isnan(a) || isnan(b)) return NAN;
    return a <= b ? a : b;
}

static inline double np_maximum(double a, double b) {  /* np.maximum: NaN wins */
    if (isnan(a) || isnan(b)) return NAN;
    return a >= b ? a : b;
}

static inline double clip(double x, double lo, double hi) {
    return x < lo ? lo : (x > hi ? hi : x);
}

double sl_np_mod(double a, double b);
double sl_wrap(double x);
void sl_matrix(const double *q, double m[3][3]);
void clamp_rows(const double *quats, int64_t rows, int axis_i, int axis_j, int axis_k,
                double sign, const double *lo_all, const double *hi_all, double tolerance,
                double gimbal, double near_gimbal, double lock_clamp, double *result,
                uint8_t *outside, double *moved);
void outside_box_rows(const double *quats, int64_t rows, int axis_i, int axis_j, int axis_k,
                      double sign, double gimbal, const double *lo, const double *hi,
                      double tolerance, uint8_t *out);
void halfway_outside_rows(const double *first, const double *last, int64_t rows, int axis_i,
                          int axis_j, int axis_k, double sign, double gimbal,
                          const double *lo, const double *hi, double tolerance,
                          uint8_t *out);
void quaternion_rows(const double *angles, int64_t rows, int axis_i, int axis_j, int axis_k,
                     double sign, double gimbal, double *out);
void euler_in_box_rows(const double *quats, int64_t rows, int axis_i, int axis_j, int axis_k,
                       double sign, double gimbal, const double *lo, const double *hi,
                       double *out);
void chain_pose_rows(int64_t joints, const int64_t *parents, const double *offsets,
                     const uint8_t *rotated, const double *locals, int64_t rows,
                     double *positions, double *orientations);

#endif
