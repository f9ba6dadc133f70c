/* Rotation keys as a glTF file stores them (slcompile.emit.animation._stored), row by row in
 * C: each key normalised, in the hemisphere of the key before it in its row, reordered to
 * (x, y, z, w) and rounded to float32.  The same operations in the same order as the numpy
 * form it replaced (its sums of four left to right, IEEE division and square root, the
 * rounding of a cast), so the same bits.
 */
#include <math.h>
#include <stdint.h>

/* values: tracks end to end, track t being shapes[2t] rows of shapes[2t + 1] keys (w, x, y,
 * z each); out gets (x, y, z, w) float32 per key. */
void stored_rotations(const double *values, int64_t tracks, const int64_t *shapes, float *out) {
    int64_t at = 0;
    for (int64_t t = 0; t < tracks; t++) {
        for (int64_t r = 0; r < shapes[2 * t]; r++) {
            int odd = 0;
            double before[4] = {0.0, 0.0, 0.0, 0.0};
            for (int64_t k = 0; k < shapes[2 * t + 1]; k++, at++) {
                const double *q = values + 4 * at;
                double norm = sqrt(q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3]);
                double unit[4] = {q[0] / norm, q[1] / norm, q[2] / norm, q[3] / norm};
                if (k > 0) {
                    double dot = unit[0] * before[0] + unit[1] * before[1]
                                 + unit[2] * before[2] + unit[3] * before[3];
                    if (dot < 0) odd = !odd;  /* flipped against the key before, as given */
                }
                float *o = out + 4 * at;
                o[0] = (float)unit[1];
                o[1] = (float)unit[2];
                o[2] = (float)unit[3];
                o[3] = (float)unit[0];
                if (odd)
                    for (int n = 0; n < 4; n++) o[n] = -o[n];
                for (int n = 0; n < 4; n++) before[n] = unit[n];
            }
        }
    }
}
