/* The MX-28 servo law of symgait.sim._actuator (MX28Actuators.apply), compiled.

   The same floating-point operations in the same order as the numpy expression, element by
   element, so the forces are bit-identical (compiled without fused multiply-add). clip follows
   numpy's: a NaN propagates, and the bounds are compared as max(x, lo) then min(., hi).
   One call per physics step: reads the step's positions from row `row` of the position log and
   the velocities from `omega`, writes the forces and duties, and copies them into their logs. */

#include <math.h>
#include <stddef.h>

typedef struct {
    long n;                     /* DOFs of the skeleton */
    const double *goal;         /* goal positions (n) */
    const double *omega;        /* this step's joint velocities (n) */
    const double *stall;        /* N m per DOF (0 off the servos) */
    const double *gain;         /* duty per rad of error (0 off the servos) */
    const double *coulomb;      /* N m per DOF */
    double half_play;           /* rad: half the backlash */
    double res, inv_res;        /* encoder resolution (rad) and its inverse; res 0: no encoder */
    double inv_omega_s;         /* 1 / friction smoothing speed */
    double *force, *duty;       /* outputs (n) */
    const double *q_log;        /* rows of n positions */
    double *force_log, *duty_log;
} mx28_servo;

static double clip(double x, double lo, double hi) {
    double m = isnan(x) ? x : (x > lo ? x : lo);
    return isnan(m) ? m : (m < hi ? m : hi);
}

void mx28_apply_row(const mx28_servo *s, long row) {
    const long n = s->n;
    const double *q = s->q_log + row * n;
    double *force_log = s->force_log + row * n, *duty_log = s->duty_log + row * n;
    for (long j = 0; j < n; ++j) {
        double error;
        if (s->res != 0.0) {
            error = nearbyint(q[j] * s->inv_res);
            error = s->goal[j] - error * s->res;
        } else {
            error = s->goal[j] - q[j];
        }
        error -= clip(error, -s->half_play, s->half_play);     /* the dead band of the play */
        double duty = clip(error * s->gain[j], -1.0, 1.0);
        double friction = clip(s->omega[j] * s->inv_omega_s, -1.0, 1.0) * s->coulomb[j];
        double force = s->stall[j] * duty - friction;
        s->force[j] = force_log[j] = force;
        s->duty[j] = duty_log[j] = duty;
    }
}
