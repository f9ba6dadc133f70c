/* The joint-limit clamp of slcompile.body.limits (_clamp_rows, whose docstring explains the
 * method: the two Euler triples of each rotation, the splits at gimbal lock, the clamp round
 * the circle), written out row by row so that a batch costs one pass instead of some hundred
 * numpy calls.  Each row is worked out alone, in the order of operations of the numpy form it
 * replaced (tests/reference_limits.py), with the C library's functions: numpy has its own
 * vectorised atan2, arccos..., so the two agree to rounding, not to the bit (and where two
 * clamps tie, rounding may pick either).  Built with -ffp-contract=off (no fused
 * multiply-adds), so a build rounds as written here.
 */
#include <math.h>
#include <stdint.h>

#include "kernels.h"

#define TWO_PI (2.0 * PI)

typedef struct {
    int i, j, k;    /* the axes of the order, first to last */
    double sign;    /* 1 for the even orders (xyz, yzx, zxy), -1 for the odd ones */
    double gimbal;  /* cos b below which a and c cannot be told apart (c is set to 0) */
} Order;

double sl_np_mod(double a, double b) {  /* numpy's float remainder: the sign of b */
    double mod = fabs(a) < fabs(b) ? a : fmod(a, b);  /* what fmod gives, without its cost */
    if (mod != 0.0) {
        if ((b < 0) != (mod < 0)) mod += b;
    } else {
        mod = copysign(0.0, b);
    }
    return mod;
}

double sl_wrap(double x) { return PI - sl_np_mod(PI - x, TWO_PI); }  /* into (-pi, pi] */

static double round_circle(double x) {
    if (fabs(x) >= TWO_PI) return sl_np_mod(x, TWO_PI);
    return x < 0 ? x + TWO_PI : x;
}

static double box_excess(const double *angles, const double *lo, const double *hi) {
    double total = 0.0;
    for (int n = 0; n < 3; n++) {
        double a = angles[n];
        int inside = (a >= lo[n]) && (a <= hi[n]);
        double e = inside ? 0.0 : np_minimum(round_circle(lo[n] - a), round_circle(a - hi[n]));
        total = n ? total + e : e;
    }
    return total;
}

static void clamp_circular(const double *angles, const double *lo, const double *hi,
                           double *out) {
    for (int n = 0; n < 3; n++) {
        double a = angles[n];
        if ((a >= lo[n]) && (a <= hi[n])) {
            out[n] = a;
            continue;
        }
        double to_lo = round_circle(lo[n] - a), to_hi = round_circle(a - hi[n]);
        if (fabs(to_lo - to_hi) <= 1e-12)  /* equally far: the end nearer the rest pose */
            out[n] = fabs(lo[n]) <= fabs(hi[n]) ? lo[n] : hi[n];
        else
            out[n] = to_lo < to_hi ? lo[n] : hi[n];
    }
}

static void other_euler(const double *t, double *out) {
    double a = t[0], b = t[1], c = t[2];
    out[0] = sl_wrap(a + PI);
    out[1] = sl_wrap(PI - b);
    out[2] = sl_wrap(c + PI);
}

/* index of the least excess; ties (to 1e-9) go to the triple nearest the rest pose */
static int preferred(const double *excess, const double (*triples)[3], int count) {
    int best = 0;
    double best_key = 0.0;
    for (int n = 0; n < count; n++) {
        double size = fabs(triples[n][0]) + fabs(triples[n][1]) + fabs(triples[n][2]);
        double key = rint(excess[n] * 1e9) / 1e9 + 1e-12 * size;
        if (isnan(key)) return n;  /* np.argmin: the first NaN */
        if (n == 0 || key < best_key) {
            best = n;
            best_key = key;
        }
    }
    return best;
}

void sl_matrix(const double *q, double m[3][3]) {
    double w = q[0], x = q[1], y = q[2], z = q[3];
    m[0][0] = 1 - 2 * (y * y + z * z);
    m[0][1] = 2 * (x * y - w * z);
    m[0][2] = 2 * (x * z + w * y);
    m[1][0] = 2 * (x * y + w * z);
    m[1][1] = 1 - 2 * (x * x + z * z);
    m[1][2] = 2 * (y * z - w * x);
    m[2][0] = 2 * (x * z - w * y);
    m[2][1] = 2 * (y * z + w * x);
    m[2][2] = 1 - 2 * (x * x + y * y);
}

/* Angles (a, b, c) in the order's axes with R = R3(c) R2(b) R1(a), b in [-pi/2, pi/2] (c
 * from what is left of R once a and b are undone: exact to rounding near the lock too);
 * returns cos(b). */
static double euler(const double *q, Order o, double *out) {
    int i = o.i, j = o.j, k = o.k;
    double m[3][3];
    sl_matrix(q, m);
    double cos_b = hypot(m[k][j], m[k][k]);
    double b = atan2(-o.sign * m[k][i], cos_b);
    double a = atan2(o.sign * m[k][j], m[k][k]);
    double cb = cos(b), sb = sin(b), ca = cos(a), sa = sin(a);
    /* column i of R R1(a)^T R2(b)^T: a rotation about the last axis */
    double row[3] = {0.0, 0.0, 0.0}, u[3];
    int j1 = (j + 1) % 3, j2 = (j + 2) % 3;
    if (i == j1) {
        row[j1] = cb;
        row[j2] = -sb;
    } else {
        row[j1] = sb;
        row[j2] = cb;
    }
    int i1 = (i + 1) % 3, i2 = (i + 2) % 3;
    u[i] = row[i];
    u[i1] = row[i1] * ca + row[i2] * sa;
    u[i2] = row[i2] * ca - row[i1] * sa;
    double c = atan2(o.sign * (m[j][0] * u[0] + m[j][1] * u[1] + m[j][2] * u[2]),
                     m[i][0] * u[0] + m[i][1] * u[1] + m[i][2] * u[2]);
    if (cos_b < o.gimbal) {  /* c = 0: R2(b)^T R is a pure rotation about the first axis */
        double axis[3][3] = {{0}};
        axis[j][j] = 1.0;
        axis[j1][j1] = cb;
        axis[j1][j2] = -sb;
        axis[j2][j1] = sb;
        axis[j2][j2] = cb;
        double rest_kj = axis[0][k] * m[0][j] + axis[1][k] * m[1][j] + axis[2][k] * m[2][j];
        double rest_jj = axis[0][j] * m[0][j] + axis[1][j] * m[1][j] + axis[2][j] * m[2][j];
        a = atan2(o.sign * rest_kj, rest_jj);
        c = 0.0;
    }
    out[0] = a;
    out[1] = b;
    out[2] = c;
    return cb;
}

static void quaternion(const double *angles, Order o, double *q) {
    double ca = cos(angles[0] / 2), cb = cos(angles[1] / 2), cc = cos(angles[2] / 2);
    double sa = sin(angles[0] / 2), sb = sin(angles[1] / 2), sc = sin(angles[2] / 2);
    double s = o.sign;
    q[0] = cc * cb * ca + s * sc * sb * sa;
    q[1 + o.i] = cc * cb * sa - s * sc * sb * ca;
    q[1 + o.j] = cc * sb * ca + s * sc * cb * sa;
    q[1 + o.k] = sc * cb * ca - s * cc * sb * sa;
}

/* the angle (radians) of the rotation taking unit quaternion p to q, exact for tiny angles */
static double angle_between(const double *p, const double *q) {
    double pw = q[0], px = q[1], py = q[2], pz = q[3];
    double qw = p[0], qx = -p[1], qy = -p[2], qz = -p[3];
    double w = pw * qw - px * qx - py * qy - pz * qz;
    double x = pw * qx + px * qw + py * qz - pz * qy;
    double y = pw * qy - px * qz + py * qw + pz * qx;
    double z = pw * qz + px * qy - py * qx + pz * qw;
    return 2 * atan2(sqrt(x * x + y * y + z * z), fabs(w));
}

/* at gimbal lock only a + s c is fixed: the split of a and c inside their ranges, or
 * needing the least clamping (an angle at a range end, or the one given) */
static void best_gimbal_split(const double *angles, const double *lo, const double *hi,
                              Order o, double *out) {
    double b = angles[1];
    double sign_b = b > 0 ? 1.0 : (b < 0 ? -1.0 : (b == 0 ? 0.0 : b));
    double s = -o.sign * sign_b;
    double fixed = angles[0] + s * angles[2];
    double middle = copysign(PI / 2, b);
    double firsts[5] = {angles[0], lo[0], hi[0], fixed - s * lo[2], fixed - s * hi[2]};
    double candidates[5][3], excess[5];
    for (int n = 0; n < 5; n++) {
        candidates[n][0] = sl_wrap(firsts[n]);
        candidates[n][1] = middle;
        candidates[n][2] = sl_wrap(s * (fixed - firsts[n]));
        excess[n] = box_excess(candidates[n], lo, hi);
    }
    int pick = preferred(excess, (const double (*)[3])candidates, 5);
    for (int n = 0; n < 3; n++) out[n] = candidates[pick][n];
}

/* Clamp rows of quaternions (w, x, y, z) of one Euler order (axes i, j, k; sign) to their
 * boxes [lo, hi] (radians, listed in the order): result gets each clamped quaternion (a row
 * inside is copied as given), outside whether it changed, moved the angle it moved.  The
 * thresholds on cos b (gimbal, near_gimbal, lock_clamp) are the reference's. */
void clamp_rows(const double *quats, int64_t rows, int axis_i, int axis_j, int axis_k,
                double sign, const double *lo_all, const double *hi_all, double tolerance,
                double gimbal, double near_gimbal, double lock_clamp, double *result,
                uint8_t *outside, double *moved) {
    Order o = {axis_i, axis_j, axis_k, sign, gimbal};
    for (int64_t r = 0; r < rows; r++) {
        const double *q = quats + 4 * r, *lo = lo_all + 3 * r, *hi = hi_all + 3 * r;
        double *out = result + 4 * r;
        double norm = sqrt(q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3]);
        double unit[4] = {q[0] / norm, q[1] / norm, q[2] / norm, q[3] / norm};
        double first[3], second[3];
        double cos_b = euler(unit, o, first);
        double excess_first = box_excess(first, lo, hi);
        for (int n = 0; n < 4; n++) out[n] = q[n];
        moved[r] = 0.0;
        outside[r] = 0;
        /* inside with the first triple, away from the lock: the second cannot change that */
        if (cos_b >= near_gimbal && excess_first <= tolerance) continue;
        other_euler(first, second);
        double excess_second = box_excess(second, lo, hi);
        double excess = np_minimum(excess_first, excess_second);
        if (cos_b < near_gimbal) {
            double split[3], split_other[3], at_lock_q[4];
            best_gimbal_split(first, lo, hi, o, split);
            other_euler(split, split_other);
            double split_excess = np_minimum(box_excess(split, lo, hi),
                                             box_excess(split_other, lo, hi));
            quaternion(split, o, at_lock_q);
            double at_lock = angle_between(unit, at_lock_q);
            if (split_excess <= tolerance && at_lock <= tolerance) excess = 0.0;
            /* what is outside is clamped from the split */
            for (int n = 0; n < 3; n++) {
                first[n] = split[n];
                second[n] = split_other[n];
            }
            excess_first = box_excess(first, lo, hi);
            excess_second = box_excess(second, lo, hi);
        }
        outside[r] = excess > tolerance;
        if (!outside[r]) continue;
        /* clamp the triple needing the smaller correction */
        double both[2][3] = {{first[0], first[1], first[2]}, {second[0], second[1], second[2]}};
        double excesses[2] = {excess_first, excess_second};
        int pick = preferred(excesses, (const double (*)[3])both, 2);
        double clamped[3], target[4];
        clamp_circular(both[pick], lo, hi, clamped);
        quaternion(clamped, o, target);
        double distance = angle_between(unit, target);
        if (cos_b < lock_clamp) {  /* or b kept, with the best split of a and c at the lock */
            double split[3], slid[4];
            best_gimbal_split(first, lo, hi, o, split);
            split[1] = first[1];
            clamp_circular(split, lo, hi, clamped);
            quaternion(clamped, o, slid);
            double slid_distance = angle_between(unit, slid);
            if (slid_distance < distance) {
                for (int n = 0; n < 4; n++) target[n] = slid[n];
                distance = slid_distance;
            }
        }
        double dot = unit[0] * target[0] + unit[1] * target[1] + unit[2] * target[2]
                     + unit[3] * target[3];
        for (int n = 0; n < 4; n++) out[n] = dot < 0 ? -target[n] : target[n];
        moved[r] = distance;
    }
}

/* whether rotation q lies more than tolerance outside the box with both of its triples */
static int outside_one(const double *q, Order o, const double *lo, const double *hi,
                       double tolerance) {
    double first[3], second[3];
    euler(q, o, first);
    if (box_excess(first, lo, hi) <= tolerance) return 0;
    other_euler(first, second);
    return box_excess(second, lo, hi) > tolerance;
}

/* limits.outside_box: per row of quats (w, x, y, z), whether it lies more than tolerance
 * outside its box [lo, hi] (radians, listed in the order) with both of its Euler triples */
void outside_box_rows(const double *quats, int64_t rows, int axis_i, int axis_j, int axis_k,
                      double sign, double gimbal, const double *lo, const double *hi,
                      double tolerance, uint8_t *out) {
    Order o = {axis_i, axis_j, axis_k, sign, gimbal};
    for (int64_t r = 0; r < rows; r++)
        out[r] = outside_one(quats + 4 * r, o, lo + 3 * r, hi + 3 * r, tolerance);
}

/* limits.euler_in_box: per row, the Euler triple of the rotation that lies in its box, or
 * nearer to it (the first unless the second's excess is smaller by more than 1e-12) */
void euler_in_box_rows(const double *quats, int64_t rows, int axis_i, int axis_j, int axis_k,
                       double sign, double gimbal, const double *lo, const double *hi,
                       double *out) {
    Order o = {axis_i, axis_j, axis_k, sign, gimbal};
    for (int64_t r = 0; r < rows; r++) {
        double first[3], second[3];
        const double *l = lo + 3 * r, *h = hi + 3 * r;
        euler(quats + 4 * r, o, first);
        other_euler(first, second);
        int better = box_excess(second, l, h) < box_excess(first, l, h) - 1e-12;
        for (int n = 0; n < 3; n++) out[3 * r + n] = better ? second[n] : first[n];
    }
}

/* Per row: whether the slerp halfway between the unit quaternions first and last (their
 * normalised sum, the shorter way) lies more than tolerance outside the box [lo, hi]: how
 * far a viewer's slerp between two keys strays, where it strays most. */
void halfway_outside_rows(const double *first, const double *last, int64_t rows, int axis_i,
                          int axis_j, int axis_k, double sign, double gimbal,
                          const double *lo, const double *hi, double tolerance,
                          uint8_t *out) {
    Order o = {axis_i, axis_j, axis_k, sign, gimbal};
    for (int64_t r = 0; r < rows; r++) {
        const double *q0 = first + 4 * r, *q1 = last + 4 * r;
        double total[4];
        double dot = q0[0] * q1[0] + q0[1] * q1[1] + q0[2] * q1[2] + q0[3] * q1[3];
        for (int n = 0; n < 4; n++) total[n] = q0[n] + (dot < 0 ? -q1[n] : q1[n]);
        double norm = sqrt(total[0] * total[0] + total[1] * total[1] + total[2] * total[2]
                           + total[3] * total[3]);
        for (int n = 0; n < 4; n++) total[n] /= norm;
        out[r] = outside_one(total, o, lo + 3 * r, hi + 3 * r, tolerance);
    }
}

/* limits.euler_from_quaternion: per row, the Euler triple (a, b, c) of the order */
void euler_rows(const double *quats, int64_t rows, int axis_i, int axis_j, int axis_k,
                double sign, double gimbal, double *out) {
    Order o = {axis_i, axis_j, axis_k, sign, gimbal};
    for (int64_t r = 0; r < rows; r++) euler(quats + 4 * r, o, out + 3 * r);
}

/* limits.quaternion_from_euler: per row, the unit quaternion of the Euler triple */
void quaternion_rows(const double *angles, int64_t rows, int axis_i, int axis_j, int axis_k,
                     double sign, double gimbal, double *out) {
    Order o = {axis_i, axis_j, axis_k, sign, gimbal};
    for (int64_t r = 0; r < rows; r++) quaternion(angles + 3 * r, o, out + 4 * r);
}
