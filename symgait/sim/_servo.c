/* The MX-28 servo law of symgait.sim._actuator (MX28Actuators.apply), compiled.

   The same floating-point operations in the same order as the numpy expression, element by
   element, so the forces are bit-identical (compiled without fused multiply-add). clip follows
   numpy's: a NaN propagates, and the bounds are compared as max(x, lo) then min(., hi).
   One call per physics step: reads the step's positions from row `row` of the position log and
   the velocities from `omega`, writes the forces and duties, and copies them (and the velocities it
   read) into their logs. */

#include <math.h>
#include <stddef.h>

#include "_servo.h"

static double clip(double x, double lo, double hi) {
    double m = isnan(x) ? x : (x > lo ? x : lo);
    return isnan(m) ? m : (m < hi ? m : hi);
}

void mx28_apply_row(const mx28_servo *s, long row) {
    const long n = s->n;
    const double *q = s->q_log + row * n;
    double *force_log = s->force_log + row * n, *duty_log = s->duty_log + row * n;
    double *omega_log = s->omega_log + row * n;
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
        force -= s->law_damping[j] * s->omega[j];
        omega_log[j] = s->omega[j];
        s->force[j] = force_log[j] = force;
        s->duty[j] = duty_log[j] = duty;
        if (s->load_on && (s->load_friction[j] != 0.0 || s->load_friction_low[j] != 0.0)) {
            double w = s->omega[j];
            double low = exp(-pow(fabs(w) * s->inv_stribeck_speed, s->stribeck_exponent));
            s->budget[j] = (s->load_friction[j] + s->load_friction_low[j] * low)
                           * fabs(s->stall[j] * (duty - w / s->no_load_speed));
        }
    }
}

/* numpy's pairwise sum of a contiguous float64 array (np.add.reduce: 8 accumulators per block of at
   most 128, halves above), so that the energy is numpy's to the last bit. */
static double pairwise_sum(const double *a, long n) {
    if (n < 8) {
        double sum = 0.0;
        for (long i = 0; i < n; ++i) sum += a[i];
        return sum;
    }
    if (n <= 128) {
        double r[8], sum;
        long i;
        for (int k = 0; k < 8; ++k) r[k] = a[k];
        for (i = 8; i < n - (n % 8); i += 8)
            for (int k = 0; k < 8; ++k) r[k] += a[i + k];
        sum = ((r[0] + r[1]) + (r[2] + r[3])) + ((r[4] + r[5]) + (r[6] + r[7]));
        for (; i < n; ++i) sum += a[i];
        return sum;
    }
    long half = n / 2;
    half -= half % 8;
    return pairwise_sum(a, half) + pairwise_sum(a + half, n - half);
}

/* The bookkeeping of a control period of `steps` physics steps, as the episode's numpy does it:
   out[0] the work sum |tau dq| (tau = force - damping dq/dt, DART's implicit damping at the step's
   end speed), out[1] the largest power tau dq (NaN if any is), out[2] the steps with a servo at full
   duty, out[3] the steps with a joint driving beyond its torque-speed line at the speed the law read
   (law_speed) or DART's end speed (2 % of stall left for the Coulomb term). */
void mx28_period(const mx28_servo *s, long steps, double dt, double *out) {
    const long n = s->n;
    double peak = 0.0;
    long saturated = 0, outside = 0;
    int peak_set = 0, peak_nan = 0;
    for (long row = 0; row < steps; ++row) {
        const double *q0 = s->q_log + row * n, *q1 = q0 + n;
        const double *force = s->force_log + row * n, *duty = s->duty_log + row * n;
        const double *omega_read = s->omega_log + row * n;
        double *power = s->scratch + row * n;
        double duty_max = 0.0;
        int duty_nan = 0, beyond = 0;
        for (long j = 0; j < n; ++j) {
            double dq = q1[j] - q0[j];
            double torque = force[j] - s->damping[j] * (dq / dt);
            double p = torque * dq;
            power[j] = p;
            if (isnan(p)) peak_nan = 1;
            else if (!peak_set || p > peak) { peak = p; peak_set = 1; }
            double d = fabs(duty[j]);
            if (isnan(d)) duty_nan = 1;
            else if (j == 0 || d > duty_max) duty_max = d;
            /* driving: the torque along the speed the law read (its DC motor brakes with more), or
               along the step's motion for DART's damping */
            double omega = s->law_speed ? fabs(omega_read[j]) : fabs(dq) / dt;
            int driving = s->law_speed ? torque * omega_read[j] > 0 : p > 0;
            if (driving && fabs(torque) > s->stall[j] * (1.02 - omega / s->no_load_speed)) beyond = 1;
        }
        if (!duty_nan && duty_max >= 1.0) ++saturated;
        outside += beyond;
    }
    for (long k = 0; k < steps * n; ++k) s->scratch[k] = fabs(s->scratch[k]);
    out[0] = 0.0 + pairwise_sum(s->scratch, steps * n);
    out[1] = peak_nan ? NAN : peak;
    out[2] = (double)saturated;
    out[3] = (double)outside;
}
