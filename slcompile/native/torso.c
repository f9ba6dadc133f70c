/* The torso clearance's check of hands against the torso (slcompile.solve.clearance.
 * TorsoClearance, whose module docstring explains the torso's elliptic cylinder), hand by hand
 * in C: each hand's points (in the wrist's frame) placed by its wrist and frame, then how far
 * the hand must move out along the torso's normal at its deepest point for every point to
 * clear the torso by the margin, and whether a point comes within a distance of the torso.
 * The same operations in the same order as the numpy form it replaced
 * (tests/reference_clearance.py): the frame's product as numpy's stacked matmul does it here
 * (fused multiply-adds in turn), the squares as products, the norm's sum left to right; so
 * the same bits.
 */
#include <math.h>
#include <stdint.h>

#include "kernels.h"

typedef struct {
    double low, high, cx, cz;  /* the torso's heights and the centre of its ellipse */
    double ax, az, ax2, az2;   /* its semi-axes and their squares */
    double exit_a, exit_b, exit_a2, exit_b2;  /* grown by the margin, and their squares */
} Torso;

/* solve.body.ellipse_exit of one point */
static double ellipse_exit(double dx, double dz, double nx, double nz, double a, double b,
                           double a2, double b2) {
    double alpha = (nx / a) * (nx / a) + (nz / b) * (nz / b);
    double beta = 2 * (dx * nx / a2 + dz * nz / b2);
    double gamma = (dx / a) * (dx / a) + (dz / b) * (dz / b) - 1.0;
    return (-beta + sqrt(np_maximum(beta * beta - 4 * alpha * gamma, 0.0))) / (2 * alpha);
}

/* For each of rows hands: its points (wrist + local @ hand^T; local (rows, points, 3) in the
 * wrist's frame, hand (rows, 3, 3)); with pushes set, push[r] how far it must move, and
 * normal[r] (3) which way (0 and +z where no point is inside); with within_a > 0, within[r]
 * whether a point lies inside the ellipse of semi-axes (within_a, within_b) at the torso's
 * heights. */
void torso_check(const Torso *t, const double *wrist, const double *local, const double *hand,
                 int64_t rows, int64_t points, int pushes, double within_a, double within_b,
                 double *push, double *normal, uint8_t *within) {
    int64_t room = points > 0 ? points : 1;
    double placed[room][3], radius[room];
    for (int64_t r = 0; r < rows; r++) {
        const double *w = wrist + 3 * r, (*h)[3] = (const double (*)[3])(hand + 9 * r);
        for (int64_t p = 0; p < points; p++) {
            const double *x = local + 3 * (r * points + p);
            for (int j = 0; j < 3; j++)
                placed[p][j] = w[j] + fma(x[2], h[j][2], fma(x[1], h[j][1], x[0] * h[j][0]));
        }
        if (within_a > 0) {
            within[r] = 0;
            for (int64_t p = 0; p < points && !within[r]; p++) {
                double u = (placed[p][0] - t->cx) / within_a;
                double v = (placed[p][2] - t->cz) / within_b;
                within[r] = placed[p][1] > t->low && placed[p][1] < t->high && u * u + v * v < 1.0;
            }
        }
        if (!pushes) continue;
        int64_t deepest = -1;
        for (int64_t p = 0; p < points; p++) {
            double dx = (placed[p][0] - t->cx) / t->ax, dz = (placed[p][2] - t->cz) / t->az;
            int level = placed[p][1] > t->low && placed[p][1] < t->high;
            radius[p] = level ? dx * dx + dz * dz : INFINITY;
            /* the first point of least radius (np.argmin: the least is inside, if any is) */
            if (radius[p] < 1.0 && (deepest < 0 || radius[p] < radius[deepest])) deepest = p;
        }
        double *n = normal + 3 * r;
        push[r] = 0.0;
        n[0] = 0.0, n[1] = 0.0, n[2] = 1.0;
        if (deepest < 0) continue;
        double way[3] = {(placed[deepest][0] - t->cx) / t->ax2, 0.0,
                         (placed[deepest][2] - t->cz) / t->az2};
        double length = sqrt(way[0] * way[0] + way[1] * way[1] + way[2] * way[2]);
        if (length > 1e-9)
            for (int j = 0; j < 3; j++) n[j] = way[j] / (length > 1e-12 ? length : 1e-12);
        double most = 0.0;
        for (int64_t p = 0; p < points; p++) {
            double out = 0.0;
            if (radius[p] < 1.0)
                out = np_maximum(ellipse_exit(placed[p][0] - t->cx, placed[p][2] - t->cz, n[0],
                                              n[2], t->exit_a, t->exit_b, t->exit_a2,
                                              t->exit_b2), 0.0);
            most = p ? np_maximum(most, out) : out;
        }
        push[r] = most;
    }
}
