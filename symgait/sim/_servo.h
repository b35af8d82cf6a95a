/* The state of the compiled MX-28 servo law (_servo.c) and of its period stepper (_stepper.c):
   addresses of numpy buffers and the law's constants, laid out as symgait.sim._kernel.ServoState. */
#ifndef SYMGAIT_SERVO_H
#define SYMGAIT_SERVO_H

typedef struct {
    long n;                     /* DOFs of the skeleton */
    const double *goal;         /* goal positions (n) */
    double *omega;              /* this step's joint velocities (n) */
    const double *stall;        /* N m per DOF (0 off the servos) */
    const double *gain;         /* duty per rad of error (0 off the servos) */
    const double *coulomb;      /* N m per DOF */
    double half_play;           /* rad: half the backlash */
    double res, inv_res;        /* encoder resolution (rad) and its inverse; res 0: no encoder */
    double inv_omega_s;         /* 1 / friction smoothing speed */
    double *force, *duty;       /* outputs (n) */
    double *q_log;              /* rows of n positions (the stepper writes them) */
    double *force_log, *duty_log;
    /* the period's bookkeeping (mx28_period) */
    const double *damping;      /* N m s/rad per DOF: DART's joint damping */
    double no_load_speed;       /* rad/s */
    double *scratch;            /* rows x n: the power of each step and joint */
    /* the speed terms in the law (model mx28-motor/2; zeros when they are DART's damping) */
    const double *law_damping;  /* N m s/rad per DOF */
    double *omega_log;          /* rows x n: the velocities each step's law read */
    long law_speed;             /* 1: the torque-speed check at the law's speed, 0: at DART's end speed */
    /* the gears' load-dependent friction (model mx28-motor/3): DART joint friction set from budget */
    const double *load_friction;      /* per N m of motor torque, at any speed (0 where none acts) */
    const double *load_friction_low;  /* per N m of motor torque, the low-speed (Stribeck) part */
    double *budget;                   /* out (n): N m of friction the gears can give this step */
    double inv_stribeck_speed, stribeck_exponent;
    long load_on;                     /* 1: compute the budget */
} mx28_servo;

void mx28_apply_row(const mx28_servo *s, long row);
void mx28_period(const mx28_servo *s, long steps, double dt, double *out);

#endif
