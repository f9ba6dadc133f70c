/* What the kernels share: numpy's float remainder and angle wrap, the rotation matrix of a
 * quaternion (limits.c), the joint-limit clamp that the arm kernel calls per candidate, and
 * the chain's pose (chain.c) that the arm's geometry starts from. */
#ifndef SLCOMPILE_KERNELS_H
#define SLCOMPILE_KERNELS_H
#include <stdint.h>

#define PI 3.14159265358979323846 /* np.pi, the double nearest pi */

double sl_np_mod(double a, double b);
double sl_wrap(double x);
void sl_matrix(const double *q, double m[3][3]);
void clamp_rows(const double *quats, int64_t rows, int axis_i, int axis_j, int axis_k,
                double sign, const double *lo_all, const double *hi_all, double tolerance,
                double gimbal, double near_gimbal, double lock_clamp, double *result,
                uint8_t *outside, double *moved);
void chain_pose_rows(int64_t joints, const int64_t *parents, const double *offsets,
                     const uint8_t *rotated, const double *locals, int64_t rows,
                     double *positions, double *orientations);

#endif
