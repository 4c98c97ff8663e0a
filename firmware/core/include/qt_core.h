/* quadtrack's firmware core, the C interface: the paper's "MPCxy + underactuated nonlinear H∞"
   controller in float32, for a flight stack's controller hook (docs/EMBEDDED.md).

     qt_core_t c;                                storage sized at compile time: no heap
     qt_core_init(&c, blob, blob_size);          the parameter blob `quadtrack export` wrote; checked
     qt_core_reset(&c, &estimate);               at arming
     every inner period (1 kHz in the paper):
       qt_core_update(&c, &estimate, &setpoint, t_us, &command);
       qt_core_allocation_result(&c, flags);     rotors mode: what the mixer could not deliver

   Every function returns QT_CORE_OK or an error code (qt_core_error_string names it); qt_core_update
   never fails once init succeeded: a non-finite input or result holds the last good command and sets
   QT_CMD_INPUT_REJECTED, leaving the controller's state as it was (the next good input goes on from it). No function allocates, throws, or does I/O. Not thread-safe per instance. */
#ifndef QT_CORE_H
#define QT_CORE_H

#include <stddef.h>
#include <stdint.h>

#include "qt_core/config.h"

#ifdef __cplusplus
extern "C" {
#endif

enum qt_core_error {
  QT_CORE_OK = 0,
  QT_CORE_TOO_SHORT = 1,     /* the blob is shorter than its header or its stated size */
  QT_CORE_BAD_MAGIC = 2,     /* not a quadtrack parameter blob */
  QT_CORE_BAD_VERSION = 3,   /* a blob of another layout version */
  QT_CORE_BAD_SIZE = 4,      /* its size does not match this build's layout */
  QT_CORE_BAD_CHECKSUM = 5,  /* CRC-32 mismatch: corrupted or edited */
  QT_CORE_WRONG_HORIZON = 6, /* exported for other MPC horizons than QT_CORE_N2, QT_CORE_NU */
  QT_CORE_BAD_VALUE = 7,     /* a value not finite, or periods that do not fit the schedule */
  QT_CORE_BAD_FLAGS = 8,     /* flags this build does not know */
  QT_CORE_NOT_INITIALISED = 9,
  QT_CORE_NULL_ARGUMENT = 10,
  QT_CORE_NO_MIXER = 11      /* the blob has no rotor table (wrench mode): the flight stack mixes */
};

/* The state estimate: inertial position and velocity (z up), ZYX Euler angles [φ θ ψ] and their rates. */
typedef struct {
  float position_m[3];
  float velocity_mps[3];
  float euler_rad[3];
  float euler_rate_radps[3];
} qt_estimate;

/* The setpoint at t, and the reference acceleration at t + j·Δt (Δt: the MPC's period) for
   j = 1 … QT_CORE_N2 − 1, which the MPC reads at the updates that run it; entry 0 is not read. With a
   feedforward lead (qt_core_feedforward_lead_s > 0), also the reference acceleration at t + j·Δt + lead for
   j = 0 … QT_CORE_NU − 1 (the direction eq. 35 gives each of the MPC's moves), read at the same updates. */
typedef struct {
  float position_m[3];
  float velocity_mps[3];
  float acceleration_mps2[3];
  float yaw_rad, yaw_rate_radps, yaw_acceleration_radps2;
  float preview_acceleration_mps2[QT_CORE_N2][3];
  float lead_acceleration_mps2[QT_CORE_NU][3];
} qt_setpoint;

enum qt_command_flags {
  QT_CMD_OUTER_UPDATED = 1u << 0,     /* the MPC ran at this update */
  QT_CMD_TILT_CLAMPED = 1u << 1,      /* its request was scaled into the tilt limit */
  QT_CMD_INPUT_REJECTED = 1u << 2,    /* non-finite input or result: the last good command held */
  QT_CMD_LAW_FAILURE_PHI = 1u << 3,   /* |φ| reached π/2: the Euler-angle law cannot go on */
  QT_CMD_LAW_FAILURE_THETA = 1u << 4, /* |θ| reached π/2 */
  QT_CMD_THRUST_LIMITED = 1u << 5,    /* rotors mode: U1 clamped to the collective range */
  QT_CMD_YAW_LIMITED = 1u << 6,       /* rotors mode: the yaw demand cut to the yaw authority */
  QT_CMD_OUTER_LATE = 1u << 7         /* schedule: spread: the MPC's step for this instant had not ended (an
                                         update between was not called); its fallback flew */
};

/* The command: collective thrust U1 [N] and body torques τ_B [N m] for the mixer; the same as the paper's
   generalized forces [U1 τ_φ τ_θ τ_ψ]; the attitude references, for logs. */
typedef struct {
  float thrust_n;
  float torque_body_nm[3];
  float generalized[4];
  float euler_ref_rad[3];
  float euler_ref_unfiltered_rad[2];
  uint32_t flags;
} qt_command;

enum qt_allocation_flags {
  QT_ALLOC_THRUST_LIMITED = 1u << 0,
  QT_ALLOC_ROLL_PITCH_LIMITED = 1u << 1,
  QT_ALLOC_YAW_LIMITED = 1u << 2
};

/* The bytes of a blob of this build: a 40-byte header and its float32 values (qt_core/blob.hpp). */
#define QT_CORE_BLOB_BYTES (40 + 4 * (8 * 16 + 9 + 48 * QT_CORE_N2 + 44 + 4 + 5 + 3 + 1 + 2 * QT_CORE_MAX_TILT_FACES + 2 + 26))

/* QT_CORE_STATE_BYTES: per horizon pair, in qt_core/config.h */
/* Room for the parameters a blob decodes to (qt_core::Params): qt_core_init decodes into the instance,
   not onto the caller's stack, and constructs the controller from there only once the blob is accepted.
   Params holds the blob's values and, for its 40-byte header, flags and periods: 64 bytes more than the
   blob at either supported pair, on the Cortex-M4F and on the host (qt_core.cpp checks that it fits). */
#define QT_CORE_PARAMS_BYTES (QT_CORE_BLOB_BYTES + 128)
#ifdef __cplusplus
#define QT_CORE_ALIGN alignas(32)
#else
#define QT_CORE_ALIGN _Alignas(32)
#endif
typedef struct {
  uint32_t initialised;
  int32_t last_error;
  /* the controller's state and parameters (qt_core::Cascade<float>), opaque; aligned for any vector unit
     Eigen uses (16 bytes for SSE and NEON, 32 for AVX) */
  QT_CORE_ALIGN unsigned char storage[QT_CORE_STATE_BYTES];
  /* working memory: qt_core_init's decoded parameters before a blob is accepted (a refused blob leaves
     storage as it was), then qt_core_update's copy of the setpoint (kept off the caller's stack) */
  QT_CORE_ALIGN unsigned char scratch[QT_CORE_PARAMS_BYTES];
} qt_core_t;

/* Loads a blob of exactly blob_size bytes. On an error only qt_core_last_error changes: a new instance
   stays unusable (QT_CORE_NOT_INITIALISED), one that was flying keeps its parameters and state. */
int qt_core_init(qt_core_t* c, const void* blob, size_t blob_size);
int qt_core_reset(qt_core_t* c, const qt_estimate* estimate);
int qt_core_update(qt_core_t* c, const qt_estimate* estimate, const qt_setpoint* setpoint, int64_t t_us,
                   qt_command* command);
/* Whether the update at t_us runs the MPC (so that a caller can fill the preview only then); 0 or 1,
   or −1 before init. */
int qt_core_outer_due(const qt_core_t* c, int64_t t_us);
int qt_core_allocation_result(qt_core_t* c, uint32_t allocation_flags);
/* The mixer, for a flight stack that has none: the command's [U1, τ_B] as four rotor thrusts [N] in the rotor
   table's order, with the priority collective > roll/pitch > yaw; *allocation_flags (may be null) says
   what it had to give up, for qt_core_allocation_result. QT_CORE_NO_MIXER without a rotor table. */
int qt_core_mix(const qt_core_t* c, const qt_command* command, float rotor_thrust_n[4], uint32_t* allocation_flags);
/* The wrench those rotor thrusts give: the command's [U1, τ_B] with the collective clamped into its range and
   roll/pitch, then yaw, scaled as qt_core_mix does, for a stack that takes thrust and torques and distributes
   them itself (the Crazyflie's controlModeForceTorque), so that its own clipping does not bite and
   *allocation_flags (may be null) tells the core what was given up. QT_CORE_NO_MIXER without a rotor table. */
int qt_core_mix_wrench(const qt_core_t* c, const qt_command* command, float* thrust_n, float torque_body_nm[3],
                       uint32_t* allocation_flags);
/* The blob's inner and outer (MPC) periods [µs]: a flight stack's hook gates its calls by them. */
int qt_core_periods(const qt_core_t* c, uint32_t* inner_period_us, uint32_t* outer_period_us);
/* The rotor table's authority (rotors mode): the largest collective thrust [N] and the largest torque about
   each body axis [N m] that rotors inside their limits give, max over f in [f_min, f_max]^4 of each row of
   the allocation matrix A (the mixer's A^-1 inverted): what a stack that normalises its setpoints (PX4)
   divides by. QT_CORE_NO_MIXER without a rotor table. */
int qt_core_rotor_authority(const qt_core_t* c, float* thrust_max_n, float torque_max_nm[3]);
/* Each rotor's thrust range [N] in the rotor table's order (rotors mode); QT_CORE_NO_MIXER without a table. */
int qt_core_rotor_limits(const qt_core_t* c, float rotor_min_n[4], float rotor_max_n[4]);
/* The blob's feedforward lead [s] (0: none), for qt_setpoint.lead_acceleration_mps2; negative before init. */
float qt_core_feedforward_lead_s(const qt_core_t* c);
int qt_core_last_error(const qt_core_t* c);
const char* qt_core_error_string(int error);
/* The bytes a blob of this build has (its header states it too). */
size_t qt_core_blob_bytes(void);

#ifdef __cplusplus
}
#endif
#endif
