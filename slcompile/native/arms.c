/* The candidates of the batched arm solver (slcompile.solve.arms, whose module docstring
 * explains the method), row by row in C: for each (row, candidate) pair, the elbow's flexion
 * and the forearm's pronation by fixed-point rounds, the shoulder and wrist rotations, those
 * through the joint limits (clamp_rows of limits.c) and the candidate's score.  Each pair is
 * worked out alone, in the order of operations of the numpy form it replaced, with the C
 * library's functions (so the two agree to rounding, not to the bit).
 */
#include <math.h>
#include <stdint.h>

#include "kernels.h"

typedef struct {
    int has_limits;  /* 0: a free joint, passed as it is */
    int axes[3];     /* the Euler order's axes, first to last */
    double sign;     /* 1 for an even order, -1 for an odd one */
    double lo[3], hi[3];  /* radians, listed in the order */
} JointBox;

typedef struct {  /* what every pair of a batch shares (one arm of one skeleton) */
    double a0[3], f0[3];        /* the upper arm's and forearm's rest vectors */
    double sense;               /* which way a positive swivel turns the elbow */
    double flexion[2], pronation[2];  /* the elbow's x and y ranges (radians) */
    double finger[3], palm[3];  /* the hand's rest finger direction and palm normal */
    double lesser_axis_weight, read_limit, unread_cost[2];
    double shoulder_clamp_cost, swivel_cost;
    double tolerance, gimbal, near_gimbal, lock_clamp;  /* of the joint limits */
    JointBox shoulder, wrist;
} ArmConstants;

static double max0(double x) { return x > 0 ? x : 0.0; }

static double dot3(const double *a, const double *b) {
    return a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
}

static void cross3(const double *a, const double *b, double *out) {
    out[0] = a[1] * b[2] - a[2] * b[1];
    out[1] = a[2] * b[0] - a[0] * b[2];
    out[2] = a[0] * b[1] - a[1] * b[0];
}

static void matmul(const double a[3][3], const double b[3][3], double out[3][3]) {
    for (int i = 0; i < 3; i++)
        for (int k = 0; k < 3; k++)
            out[i][k] = a[i][0] * b[0][k] + a[i][1] * b[1][k] + a[i][2] * b[2][k];
}

/* An arm's flexion theta with its cosine and sine, and the cosine and sine of the pronation
 * psi it was found for (worked out once, used again by the forearm turn and the wrist). */
typedef struct {
    double theta, cos_theta, sin_theta, cos_psi, sin_psi;
} Bend;

/* flexion theta in [lo, hi] making |a0 + Rx(theta) Ry(psi) f0| nearest d, and that
 * shoulder->wrist vector p in the upper arm's rest frame */
static Bend flexion(const ArmConstants *k, double d, double psi, double *p) {
    const double *a0 = k->a0, *f0 = k->f0;
    double c = cos(psi), s = sin(psi);
    double v[3] = {c * f0[0] + s * f0[2], f0[1], -s * f0[0] + c * f0[2]};
    double A = a0[1] * v[1] + a0[2] * v[2];
    double B = a0[2] * v[1] - a0[1] * v[2];
    double C = (d * d - dot3(a0, a0) - dot3(v, v)) / 2 - a0[0] * v[0];
    double radius = hypot(A, B);
    double phi = atan2(B, A);
    double delta = acos(clip(C / (radius > 1e-12 ? radius : 1e-12), -1.0, 1.0));
    double options[2] = {sl_wrap(phi + delta), sl_wrap(phi - delta)};
    double lo = k->flexion[0], hi = k->flexion[1];
    double key0 = max0(lo - options[0]) + max0(options[0] - hi) + 1e-9 * fabs(options[0]);
    double key1 = max0(lo - options[1]) + max0(options[1] - hi) + 1e-9 * fabs(options[1]);
    double theta = clip(key1 < key0 ? options[1] : options[0], lo, hi);
    double ct = cos(theta), st = sin(theta);
    p[0] = a0[0] + v[0];
    p[1] = a0[1] + (ct * v[1] - st * v[2]);
    p[2] = a0[2] + (st * v[1] + ct * v[2]);
    Bend bend = {theta, ct, st, c, s};
    return bend;
}

/* the shoulder rotation taking p (upper-arm frame) and the elbow's bending plane onto the
 * target frame (columns: toward the target, across, the elbow's side) */
static void shoulder(const double frame[3][3], const double *p, double out[3][3]) {
    double norm = sqrt(dot3(p, p));
    double p_hat[3] = {p[0] / norm, p[1] / norm, p[2] / norm};
    double ref[3] = {-1.0, 0.0, 0.0};  /* the elbow's flexion axis */
    double along = dot3(p_hat, ref), n_s[3], third[3];
    for (int i = 0; i < 3; i++) n_s[i] = ref[i] - along * p_hat[i];
    norm = sqrt(dot3(n_s, n_s));
    for (int i = 0; i < 3; i++) n_s[i] /= norm;
    cross3(p_hat, n_s, third);
    for (int i = 0; i < 3; i++)
        for (int j = 0; j < 3; j++)
            out[i][j] = frame[i][0] * p_hat[j] + frame[i][1] * n_s[j] + frame[i][2] * third[j];
}

/* the forearm turn that carries the hand's twist (the wrist's twist axis is locked) */
static double turned(const ArmConstants *k, Bend bend, const double r_sh[3][3],
                     const double *hand_z, double branch, double near) {
    double m[3];
    for (int i = 0; i < 3; i++)
        m[i] = r_sh[0][i] * hand_z[0] + r_sh[1][i] * hand_z[1] + r_sh[2][i] * hand_z[2];
    double raw = sl_wrap(atan2(m[0], bend.cos_theta * m[2] - bend.sin_theta * m[1]) + branch);
    if (!isnan(near)) raw = near + sl_wrap(raw - near);
    return clip(raw, k->pronation[0], k->pronation[1]);
}

/* Shepperd's method, as slcompile.solve.kinematics.q_wxyz_from_matrix: w >= 0 */
static void quaternion_of(const double r[3][3], double *q) {
    double trace = r[0][0] + r[1][1] + r[2][2];
    double diag[4] = {trace, r[0][0], r[1][1], r[2][2]};
    int pick = 0;
    for (int n = 1; n < 4; n++)
        if (diag[n] > diag[pick]) pick = n;
    if (pick == 0) {
        double s = sqrt(1.0 + trace) * 2;
        q[0] = s / 4;
        q[1] = (r[2][1] - r[1][2]) / s;
        q[2] = (r[0][2] - r[2][0]) / s;
        q[3] = (r[1][0] - r[0][1]) / s;
    } else {
        int i = pick - 1, j = (i + 1) % 3, l = (i + 2) % 3;
        double s = sqrt(1.0 + r[i][i] - r[j][j] - r[l][l]) * 2;
        q[0] = (r[l][j] - r[j][l]) / s;
        q[1 + i] = s / 4;
        q[1 + j] = (r[j][i] + r[i][j]) / s;
        q[1 + l] = (r[l][i] + r[i][l]) / s;
    }
    double norm = sqrt(q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3]);
    double flip = q[0] < 0 ? -1.0 : 1.0;
    for (int n = 0; n < 4; n++) q[n] = q[n] / norm * flip;
}

static void limited(const ArmConstants *k, const JointBox *box, const double *q, double *out) {
    if (!box->has_limits) {
        for (int n = 0; n < 4; n++) out[n] = q[n];
        return;
    }
    uint8_t changed;
    double moved;
    clamp_rows(q, 1, box->axes[0], box->axes[1], box->axes[2], box->sign, box->lo, box->hi,
               k->tolerance, k->gimbal, k->near_gimbal, k->lock_clamp, out, &changed, &moved);
}

/* how far the wrist rotation reached turns the hand's finger and palm off where wanted puts
 * them: the larger angle, the smaller weighted, and a cost for each past reading */
static double axes_error(const ArmConstants *k, const double wanted[3][3], const double *reached) {
    double r[3][3], error[2];
    sl_matrix(reached, r);
    const double *axes[2] = {k->finger, k->palm};
    for (int n = 0; n < 2; n++) {
        double w[3], got[3];
        for (int i = 0; i < 3; i++) {
            w[i] = dot3(wanted[i], axes[n]);
            got[i] = dot3(r[i], axes[n]);
        }
        error[n] = acos(clip(dot3(w, got), -1.0, 1.0));
    }
    double finger = error[0], palm = error[1];
    double larger = finger > palm ? finger : palm, smaller = finger < palm ? finger : palm;
    return larger + k->lesser_axis_weight * smaller + k->unread_cost[0] * (finger > k->read_limit)
           + k->unread_cost[1] * (palm > k->read_limit);
}

/* For each pair n: row rows[n] of the batch (its shoulder->target distance and direction, the
 * natural elbow side and the one across it, the hand asked for: all in the clavicle's frame;
 * near[row] the pronation to stay near, NaN for none; near itself NULL for none) with the
 * candidate candidates[n] (swivels[c % swivel_count], twists[c / swivel_count]): its pronation
 * psi, flexion theta, shoulder and wrist rotations q_sh, q_wr (w, x, y, z).  With score set,
 * also those through the limits and the candidate's score.  first_bend (rows) and first_p
 * (rows, 3) are scratch, with first_done (rows) zero on entry: a row's flexion at no
 * pronation, the same for all its candidates, is worked out once.
 *
 * With row_best (rows; NULL for none), a pair whose score cannot come below row_best[row] (on
 * entry: +infinity, or a score the caller already has for the row) nor below the lowest of its
 * row's pairs worked out before it is not finished: its swivel's cost alone, or its swivel's
 * and shoulder clamp's costs (which rounding keeps at or below the whole score, the wrist's
 * error being >= 0), are above that lowest.  Its score is set to +infinity, its wrist through
 * the limits to NaN, and where the swivel alone tells, its whole arm to NaN.  Which pair of a
 * row scores lowest below its row_best on entry, and that score, are unchanged; so they are
 * by the order the pairs are worked out in: order (pairs; NULL for in turn) lists them, the
 * cheapest swivels first, so that the lowest is found early. */
void arm_candidates(const ArmConstants *k, int64_t pairs, const int64_t *rows,
                    const int64_t *candidates, const double *distance, const double *t_hat,
                    const double *q_side, const double *across, const double *to_hand,
                    const double *near, const double *swivels, int64_t swivel_count,
                    const double *twists, int score, double *psi_out, double *theta_out,
                    double *q_sh, double *q_wr, double *limited_sh, double *limited_wr,
                    double *score_out, double *first_bend, double *first_p,
                    uint8_t *first_done, double *row_best, const int64_t *order) {
    double cos_swivel[swivel_count], sin_swivel[swivel_count];  /* the elbow's turn */
    for (int64_t c = 0; c < swivel_count; c++) {
        cos_swivel[c] = cos(k->sense * swivels[c]);
        sin_swivel[c] = sin(k->sense * swivels[c]);
    }
    for (int64_t m = 0; m < pairs; m++) {
        int64_t n = order ? order[m] : m;
        int64_t row = rows[n], c = candidates[n];
        double turn = swivels[c % swivel_count], branch = twists[c / swivel_count];
        if (row_best && k->swivel_cost * fabs(turn) > row_best[row]) {
            psi_out[n] = theta_out[n] = NAN;
            for (int i = 0; i < 4; i++)
                q_sh[4 * n + i] = q_wr[4 * n + i] = limited_sh[4 * n + i] = limited_wr[4 * n + i]
                    = NAN;
            score_out[n] = INFINITY;
            continue;
        }
        double cos_angle = cos_swivel[c % swivel_count], sin_angle = sin_swivel[c % swivel_count];
        const double *t = t_hat + 3 * row, *qs = q_side + 3 * row, *sq = across + 3 * row;
        double elbow[3], middle[3], frame[3][3], hand[3][3], hand_z[3];
        for (int i = 0; i < 3; i++) elbow[i] = cos_angle * qs[i] + sin_angle * sq[i];
        cross3(elbow, t, middle);
        for (int i = 0; i < 3; i++) {
            frame[i][0] = t[i];
            frame[i][1] = middle[i];
            frame[i][2] = elbow[i];
            for (int j = 0; j < 3; j++) hand[i][j] = to_hand[9 * row + 3 * i + j];
            hand_z[i] = hand[i][2];
        }
        double d = distance[row], stay = near ? near[row] : NAN;
        double p[3], r_sh[3][3];
        /* two rounds of fixed-point iteration from no pronation, then the arm once more for
         * the pronation found (where it did not change, it is that arm) */
        Bend bend;
        double *bend_at = first_bend + 5 * row, *p_at = first_p + 3 * row;
        if (first_done[row]) {
            bend = (Bend){bend_at[0], bend_at[1], bend_at[2], bend_at[3], bend_at[4]};
            for (int i = 0; i < 3; i++) p[i] = p_at[i];
        } else {
            bend = flexion(k, d, 0.0, p);
            bend_at[0] = bend.theta, bend_at[1] = bend.cos_theta, bend_at[2] = bend.sin_theta;
            bend_at[3] = bend.cos_psi, bend_at[4] = bend.sin_psi;
            for (int i = 0; i < 3; i++) p_at[i] = p[i];
            first_done[row] = 1;
        }
        shoulder(frame, p, r_sh);
        double psi = turned(k, bend, r_sh, hand_z, branch, stay);
        bend = flexion(k, d, psi, p);
        shoulder(frame, p, r_sh);
        double used = psi;
        psi = turned(k, bend, r_sh, hand_z, branch, stay);
        if (psi != used) {
            bend = flexion(k, d, psi, p);
            shoulder(frame, p, r_sh);
        }
        /* the wrist: Ry(-psi) Rx(-theta) R_shoulder^T to_hand (cos and sin being even and
         * odd, those of -psi and -theta from the ones of the bend) */
        double theta = bend.theta;
        double cp = bend.cos_psi, sp = -bend.sin_psi, ct = bend.cos_theta, st = -bend.sin_theta;
        double ry[3][3] = {{cp, 0.0, sp}, {0.0, 1.0, 0.0}, {-sp, 0.0, cp}};
        double rx[3][3] = {{1.0, 0.0, 0.0}, {0.0, ct, -st}, {0.0, st, ct}};
        double r_sh_t[3][3], step[3][3], step2[3][3], r_wrist[3][3];
        for (int i = 0; i < 3; i++)
            for (int j = 0; j < 3; j++) r_sh_t[i][j] = r_sh[j][i];
        matmul((const double (*)[3])ry, (const double (*)[3])rx, step);
        matmul((const double (*)[3])step, (const double (*)[3])r_sh_t, step2);
        matmul((const double (*)[3])step2, (const double (*)[3])hand, r_wrist);
        psi_out[n] = psi;
        theta_out[n] = theta;
        quaternion_of((const double (*)[3])r_sh, q_sh + 4 * n);
        quaternion_of((const double (*)[3])r_wrist, q_wr + 4 * n);
        if (!score) continue;
        limited(k, &k->shoulder, q_sh + 4 * n, limited_sh + 4 * n);
        const double *asked = q_sh + 4 * n, *got = limited_sh + 4 * n;
        double agree = fabs(asked[0] * got[0] + asked[1] * got[1] + asked[2] * got[2]
                            + asked[3] * got[3]);
        double shoulder_clamp = 2 * acos(clip(agree, -1.0, 1.0));
        if (row_best && k->shoulder_clamp_cost * shoulder_clamp + k->swivel_cost * fabs(turn)
                            > row_best[row]) {
            score_out[n] = INFINITY;
            for (int i = 0; i < 4; i++) limited_wr[4 * n + i] = NAN;
            continue;
        }
        limited(k, &k->wrist, q_wr + 4 * n, limited_wr + 4 * n);
        score_out[n] = axes_error(k, (const double (*)[3])r_wrist, limited_wr + 4 * n)
                       + k->shoulder_clamp_cost * shoulder_clamp + k->swivel_cost * fabs(turn);
        if (row_best && score_out[n] < row_best[row]) row_best[row] = score_out[n];
    }
}

static double norm3(const double *a) { return sqrt(dot3(a, a)); }

/* a . b as numpy's einsum("ni,ni->n") sums three products here: in two lanes, (0 + 2) + 1 */
static double einsum_dot3(const double *a, const double *b) {
    return (a[0] * b[0] + a[2] * b[2]) + a[1] * b[1];
}

/* a' v for a 3x3 frame a (the frame's transpose times v) */
static void transposed_times(const double a[3][3], const double *v, double *out) {
    for (int i = 0; i < 3; i++) out[i] = a[0][i] * v[0] + a[1][i] * v[1] + a[2][i] * v[2];
}

/* What an arm solve starts from (slcompile.solve.arms._geometry, with _clavicle_help), row
 * by row.  The chain runs from the root to the shoulder (joints, parents, offsets as
 * chain_pose_rows takes them; rotated and locals (J, N, 4) the rows' local rotations, the
 * clavicle's at chain index ac written here, as the base it leaves); shoulder is the
 * shoulder's chain index.  First the clavicle turns toward targets beyond comfort_reach of
 * the shoulder (where any row's is, every row goes through the clavicle's limits, ac_box,
 * as apply_limits would take them all), then, in the clavicle's frame: each row's
 * shoulder->target distance and direction t_hat (N, 3), the natural elbow side q from the
 * pole (x already turned to the side) and the side across it, side_q (N, 3), and the hand
 * asked for, to_hand (N, 3, 3).  positions and orientations are scratch for the chain's pose
 * (J, N, 3 and J, N, 3, 3). */
void arm_geometry_rows(const ArmConstants *k, int64_t joints, const int64_t *parents,
                       const double *offsets, uint8_t *rotated, double *locals, int64_t rows,
                       int64_t ac, int64_t shoulder, const double *targets,
                       const double *hands, double comfort_reach, const double *pole_axis,
                       const JointBox *ac_box, double *positions, double *orientations,
                       double *distance, double *t_hat, double *q, double *side_q,
                       double *to_hand) {
    static const double identity[4] = {1.0, 0.0, 0.0, 0.0};
    static const double backward[3] = {0.0, 0.0, -1.0};
    double *clavicle = locals + 4 * ac * rows;
    chain_pose_rows(joints, parents, offsets, rotated, locals, rows, positions, orientations);
    int any_far = 0;
    for (int64_t r = 0; r < rows; r++) {
        const double *at_shoulder = positions + 3 * (shoulder * rows + r);
        const double *target = targets + 3 * r;
        double d[3] = {target[0] - at_shoulder[0], target[1] - at_shoulder[1],
                       target[2] - at_shoulder[2]};
        if (norm3(d) - comfort_reach > 0) any_far = 1;
    }
    if (!rotated[ac])
        for (int64_t r = 0; r < rows; r++)
            for (int n = 0; n < 4; n++) clavicle[4 * r + n] = identity[n];
    if (any_far) {
        int64_t up = parents[ac];
        for (int64_t r = 0; r < rows; r++) {
            const double *at_shoulder = positions + 3 * (shoulder * rows + r);
            const double *at_ac = positions + 3 * (ac * rows + r);
            const double *target = targets + 3 * r;
            const double (*parent)[3] = (const double (*)[3])(orientations + 9 * (up * rows + r));
            double d[3], v[3], u[3], axis[3], local_axis[3];
            for (int i = 0; i < 3; i++) {
                d[i] = target[i] - at_shoulder[i];
                v[i] = at_shoulder[i] - at_ac[i];
                u[i] = target[i] - at_ac[i];
            }
            double excess = norm3(d) - comfort_reach;
            cross3(v, u, axis);
            double norm_axis = norm3(axis);
            double cos_between = einsum_dot3(v, u) / (norm3(v) * norm3(u));
            double between = acos(clip(cos_between, -1.0, 1.0));
            double angle = (excess > 0 && norm_axis > 1e-9)
                ? np_minimum(between, np_maximum(excess, 0.0) / norm3(v)) : 0.0;
            transposed_times(parent, axis, local_axis);
            double scale = np_maximum(norm_axis, 1e-12);
            double half = angle / 2;
            double turn[4] = {cos(half), sin(half) * (local_axis[0] / scale),
                              sin(half) * (local_axis[1] / scale),
                              sin(half) * (local_axis[2] / scale)};
            double *c = clavicle + 4 * r;  /* quaternion_multiply(turn, current) */
            double wanted[4] = {
                turn[0] * c[0] - turn[1] * c[1] - turn[2] * c[2] - turn[3] * c[3],
                turn[0] * c[1] + turn[1] * c[0] + turn[2] * c[3] - turn[3] * c[2],
                turn[0] * c[2] - turn[1] * c[3] + turn[2] * c[0] + turn[3] * c[1],
                turn[0] * c[3] + turn[1] * c[2] - turn[2] * c[1] + turn[3] * c[0]};
            limited(k, ac_box, wanted, c);
        }
    }
    rotated[ac] = 1;
    chain_pose_rows(joints, parents, offsets, rotated, locals, rows, positions, orientations);
    for (int64_t r = 0; r < rows; r++) {
        const double *at_shoulder = positions + 3 * (shoulder * rows + r);
        const double *target = targets + 3 * r;
        const double (*frame)[3] = (const double (*)[3])(orientations + 9 * (ac * rows + r));
        double d[3], local[3], pole[3], *t = t_hat + 3 * r, *e = q + 3 * r;
        for (int i = 0; i < 3; i++) d[i] = target[i] - at_shoulder[i];
        transposed_times(frame, d, local);
        distance[r] = norm3(local);
        transposed_times(frame, pole_axis, pole);
        if (distance[r] > 1e-9) {
            double scale = np_maximum(distance[r], 1e-12);
            for (int i = 0; i < 3; i++) t[i] = local[i] / scale;
        } else {
            double scale = norm3(pole);
            for (int i = 0; i < 3; i++) t[i] = pole[i] / scale;
        }
        double along = einsum_dot3(pole, t);
        for (int i = 0; i < 3; i++) e[i] = pole[i] - along * t[i];
        if (norm3(e) < 1e-6) {  /* target straight along the pole: bend the elbow backward */
            double back[3];
            transposed_times(frame, backward, back);
            along = einsum_dot3(back, t);
            for (int i = 0; i < 3; i++) e[i] = back[i] - along * t[i];
        }
        double scale = norm3(e);
        for (int i = 0; i < 3; i++) e[i] = e[i] / scale;
        cross3(t, e, side_q + 3 * r);
        double (*hand)[3] = (double (*)[3])(to_hand + 9 * r);
        const double (*asked)[3] = (const double (*)[3])(hands + 9 * r);
        /* the frame's transpose times the hand, as numpy's matmul gives it (BLAS: fused
         * multiply-adds in turn) */
        for (int i = 0; i < 3; i++)
            for (int j = 0; j < 3; j++)
                hand[i][j] = fma(frame[2][i], asked[2][j],
                                 fma(frame[1][i], asked[1][j], frame[0][i] * asked[0][j]));
    }
}

/* Rotations (N, 4) of one joint through its limits (box), each row as apply_limits clamps
 * it (clamp_rows of limits.c; a free joint's rows as they are): for an arm solve's four
 * joints without apply_limits' checks and report, which the solver does not use. */
void limit_rows(const ArmConstants *k, const JointBox *box, const double *quats, int64_t rows,
                double *out) {
    for (int64_t r = 0; r < rows; r++) limited(k, box, quats + 4 * r, out + 4 * r);
}
