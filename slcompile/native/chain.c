/* Forward kinematics of one chain of joints for many rows (slcompile.solve.arms.chain_pose):
 * each joint's world position and orientation from its parent's, its rest offset and its
 * joint-local rotation, row by row.
 */
#include <stdint.h>

#include "kernels.h"

/* joints root first; parents[n] the chain index of joint n's parent (-1: the root, whose
 * offset is its rest position); rotated[n] whether locals holds its rotations (J, N, 4;
 * w, x, y, z), else it turns with its parent.  positions (J, N, 3) and orientations
 * (J, N, 3, 3) are the world pose. */
void chain_pose_rows(int64_t joints, const int64_t *parents, const double *offsets,
                     const uint8_t *rotated, const double *locals, int64_t rows,
                     double *positions, double *orientations) {
    for (int64_t n = 0; n < joints; n++) {
        const double *offset = offsets + 3 * n;
        int64_t up = parents[n];
        for (int64_t r = 0; r < rows; r++) {
            double *p = positions + 3 * (n * rows + r);
            double (*turn)[3] = (double (*)[3])(orientations + 9 * (n * rows + r));
            double local[3][3] = {{1.0, 0.0, 0.0}, {0.0, 1.0, 0.0}, {0.0, 0.0, 1.0}};
            if (rotated[n]) sl_matrix(locals + 4 * (n * rows + r), local);
            if (up < 0) {
                for (int i = 0; i < 3; i++) {
                    p[i] = offset[i];
                    for (int j = 0; j < 3; j++) turn[i][j] = local[i][j];
                }
                continue;
            }
            const double *at = positions + 3 * (up * rows + r);
            const double (*parent)[3] = (const double (*)[3])(orientations + 9 * (up * rows + r));
            for (int i = 0; i < 3; i++) {
                p[i] = at[i] + (parent[i][0] * offset[0] + parent[i][1] * offset[1]
                                + parent[i][2] * offset[2]);
                for (int j = 0; j < 3; j++)
                    turn[i][j] = rotated[n] ? parent[i][0] * local[0][j]
                                                  + parent[i][1] * local[1][j]
                                                  + parent[i][2] * local[2][j]
                                            : parent[i][j];
            }
        }
    }
}
