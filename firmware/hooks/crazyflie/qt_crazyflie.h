/* quadtrack's firmware core behind the Crazyflie's out-of-tree controller hook (bitcraze crazyflie-firmware,
   CONFIG_CONTROLLER_OOT), without the firmware's sources: the structs below are this hook's own, declared
   from the firmware's documented layouts and units. A user's controllerOutOfTree* functions copy the
   firmware's state_t, sensorData_t and setpoint_t into them field by field (docs/EMBEDDED.md has the
   table) and copy qt_cf_control_t back into control_t.

     static qt_cf_hook_t hook;                   in .bss: no heap
     controllerOutOfTreeInit:  qt_cf_init(&hook, blob, blob_size, QT_CF_FORCE_TORQUE or QT_CF_FORCE);
     controllerOutOfTreeTest:  return qt_cf_test(&hook);
     controllerOutOfTree:      qt_cf_update(&hook, &control, &setpoint, &sensors, &state, tick);

   Conventions it converts (each has a test in tests/test_flight_hooks.cpp that flips it and fails):
   - attitude in degrees, with the pitch NEGATED (the firmware's legacy CF2 frame: a nose-up attitude has a
     positive state pitch, where the core's right-handed θ about body y-left is negative): θ = −pitch;
   - gyro in deg/s about the body's x forward, y left, z up, not flipped; the core takes Euler rates W⁻¹·ω;
   - position and velocity in SI units, z up: as the core has them; yaw in degrees, not flipped;
   - output ForceTorque: thrust [N] and right-handed body torques [N m] (not the legacy mode, whose yaw is
     negated); with a rotor table in the blob, the wrench the core's priority mixer delivers (its rotors
     can give it, so the firmware's clipping power distribution does not bite) and what it gave up fed
     to the core's anti-windup, as in Force mode; output Force: each motor's thrust as a fraction of that rotor's maximum in the blob's rotor
     table, from the core's own priority mixer, in the firmware's motor order M1..M4 = the crazyflie2
     preset's rotors 2, 3, 4, 1 (front-right, back-right, back-left, front-left).
   Rate gating: the stabilizer calls at 1 kHz, tick 1, 2, ...; the core runs at the ticks where
   tick % (inner period / 1 ms) == 0 (as RATE_DO_EXECUTE does) with t = tick ms, and runs the MPC itself at
   the first of those in each MPC period. On the other ticks the control is left as it was. */
#ifndef QT_CRAZYFLIE_H
#define QT_CRAZYFLIE_H

#include <stddef.h>
#include <stdint.h>

#include <qt_core.h>

#include "../common/qt_hook_frames.h"

#ifdef __cplusplus
extern "C" {
#endif

/* The firmware's stabilizer tick: 1 kHz. */
#define QT_CF_TICK_US 1000

/* The per-axis setpoint modes (the firmware's stab_mode_t by name: modeDisable, modeAbs, modeVelocity; map
   them by name, not by value). */
enum qt_cf_mode { QT_CF_MODE_DISABLE = 0, QT_CF_MODE_ABS = 1, QT_CF_MODE_VELOCITY = 2 };

/* state_t: the estimate. */
typedef struct {
  float roll_deg, pitch_deg, yaw_deg; /* attitude: pitch negated (legacy CF2 frame) */
  float position_m[3];                /* x, y, z: world frame, z up */
  float velocity_mps[3];
} qt_cf_state_t;

/* sensorData_t: the gyro only (the accelerometer is not read). */
typedef struct {
  float gyro_dps[3]; /* body rates about x forward, y left, z up [deg/s] */
} qt_cf_sensors_t;

/* setpoint_t: the modes of x, y, z and yaw, with position, velocity and acceleration, yaw and its rate. */
typedef struct {
  int mode_x, mode_y, mode_z, mode_yaw;  /* qt_cf_mode */
  float position_m[3], velocity_mps[3], acceleration_mps2[3];
  float yaw_deg;       /* attitude.yaw, read in modeAbs */
  float yaw_rate_dps;  /* attitudeRate.yaw, read in modeVelocity */
} qt_cf_setpoint_t;

/* The two output modes: controlModeForceTorque and controlModeForce. */
enum qt_cf_output { QT_CF_FORCE_TORQUE = 1, QT_CF_FORCE = 2 };

/* control_t. */
typedef struct {
  int mode;                    /* qt_cf_output */
  float thrust_n;              /* thrustSi, ForceTorque */
  float torque_nm[3];          /* torqueX, torqueY, torqueZ: right-handed body torques, ForceTorque */
  float normalized_force[4];   /* Force: M1..M4, each its rotor's thrust over its maximum, in [0, 1] */
} qt_cf_control_t;

enum qt_cf_result {
  QT_CF_SKIPPED = 0, /* not a tick of the inner rate: control left as it was */
  QT_CF_UPDATED = 1, /* control written from the core */
  QT_CF_IDLE = 2     /* x, y or z has no setpoint (modeDisable): zero thrust and torques; the core is reset
                        from the estimate when a setpoint returns */
};

/* The hook's instance: the core and its working memory (kept here, not on the stabilizer task's stack). */
typedef struct {
  qt_core_t core;
  int output;
  uint32_t inner_ticks; /* the core's inner period in stabilizer ticks */
  int needs_reset;
  qt_hook_axis axis[4]; /* x, y, z, yaw */
  qt_estimate estimate;
  qt_setpoint setpoint;
  qt_command command;
  uint32_t allocation; /* what the core's mixer gave up at the last update (with a rotor table) */
} qt_cf_hook_t;

/* Loads the blob (qt_core_init) for an output mode. Errors: qt_core's, QT_CORE_BAD_VALUE for an unknown
   output or an inner period that is not a whole number of 1 ms ticks, QT_CORE_NO_MIXER for Force mode
   without a rotor table in the blob. On an error the hook stays unusable (qt_cf_test says 0). */
int qt_cf_init(qt_cf_hook_t* h, const void* blob, size_t blob_size, int output);
/* 1 when qt_cf_init succeeded (controllerOutOfTreeTest), else 0. */
int qt_cf_test(const qt_cf_hook_t* h);
/* One stabilizer tick: a qt_cf_result, or −error (a null argument, or not initialised: control is then
   zeroed, motors off). */
int qt_cf_update(qt_cf_hook_t* h, qt_cf_control_t* control, const qt_cf_setpoint_t* setpoint,
                 const qt_cf_sensors_t* sensors, const qt_cf_state_t* state, uint32_t tick);

/* The pure parts, for the tests: the core's estimate of the firmware's state and gyro; the firmware's
   motor order and normalisation of the core's rotor thrusts [N] (rotor table order) by the rotors' maxima. */
void qt_cf_estimate_of(const qt_cf_state_t* state, const qt_cf_sensors_t* sensors, qt_estimate* estimate);
void qt_cf_motor_forces(const float rotor_thrust_n[4], const float rotor_max_n[4], float normalized_m1_m4[4]);

#ifdef __cplusplus
}
#endif
#endif
