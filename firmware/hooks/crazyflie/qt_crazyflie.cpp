// The Crazyflie out-of-tree controller hook over qt_core (qt_crazyflie.h).
#include "qt_crazyflie.h"

#include <string.h>

namespace {

bool ready(const qt_cf_hook_t* h) {
  return (h->output == QT_CF_FORCE_TORQUE || h->output == QT_CF_FORCE) && qt_core_outer_due(&h->core, 0) >= 0;
}

int axis_mode(int cf_mode) {
  return cf_mode == QT_CF_MODE_ABS ? QT_HOOK_AXIS_POSITION : cf_mode == QT_CF_MODE_VELOCITY ? QT_HOOK_AXIS_VELOCITY : QT_HOOK_AXIS_OFF;
}

void zero(qt_cf_control_t* c, int output) {
  memset(c, 0, sizeof *c);
  c->mode = output;
}

}  // namespace

extern "C" {

int qt_cf_init(qt_cf_hook_t* h, const void* blob, size_t n, int output) {
  if (!h) return QT_CORE_NULL_ARGUMENT;
  memset(h, 0, sizeof *h);  // output 0: not ready until everything below passed
  const int e = qt_core_init(&h->core, blob, n);
  if (e != QT_CORE_OK) return e;
  uint32_t inner_us = 0, outer_us = 0;
  qt_core_periods(&h->core, &inner_us, &outer_us);
  if ((output != QT_CF_FORCE_TORQUE && output != QT_CF_FORCE) || inner_us % QT_CF_TICK_US != 0) return QT_CORE_BAD_VALUE;
  if (output == QT_CF_FORCE) {
    float lo[4], hi[4];
    if (qt_core_rotor_limits(&h->core, lo, hi) != QT_CORE_OK) return QT_CORE_NO_MIXER;
  }
  h->inner_ticks = inner_us / QT_CF_TICK_US;
  h->needs_reset = 1;
  h->output = output;
  return QT_CORE_OK;
}

int qt_cf_test(const qt_cf_hook_t* h) { return h && ready(h) ? 1 : 0; }

void qt_cf_estimate_of(const qt_cf_state_t* s, const qt_cf_sensors_t* g, qt_estimate* e) {
  for (int i = 0; i < 3; ++i) e->position_m[i] = s->position_m[i], e->velocity_mps[i] = s->velocity_mps[i];
  e->euler_rad[0] = qt_hook_deg_to_rad(s->roll_deg);
  e->euler_rad[1] = -qt_hook_deg_to_rad(s->pitch_deg);  // the legacy CF2 frame's pitch is negated
  e->euler_rad[2] = qt_hook_deg_to_rad(s->yaw_deg);
  const float w[3] = {qt_hook_deg_to_rad(g->gyro_dps[0]), qt_hook_deg_to_rad(g->gyro_dps[1]), qt_hook_deg_to_rad(g->gyro_dps[2])};
  qt_hook_euler_rates(e->euler_rad, w, e->euler_rate_radps);
}

void qt_cf_motor_forces(const float f[4], const float max[4], float m[4]) {
  // M1..M4 = rotors 2, 3, 4, 1 of the table (front-right, back-right, back-left, front-left).
  static const int kRotorOfMotor[4] = {1, 2, 3, 0};
  for (int i = 0; i < 4; ++i) {
    const int r = kRotorOfMotor[i];
    const float v = max[r] > 0.0f ? f[r] / max[r] : 0.0f;
    m[i] = v < 0.0f ? 0.0f : v > 1.0f ? 1.0f : v;
  }
}

int qt_cf_update(qt_cf_hook_t* h, qt_cf_control_t* control, const qt_cf_setpoint_t* sp, const qt_cf_sensors_t* sensors,
                 const qt_cf_state_t* state, uint32_t tick) {
  if (!h || !control || !sp || !sensors || !state) {
    if (control) zero(control, QT_CF_FORCE_TORQUE);
    return -QT_CORE_NULL_ARGUMENT;
  }
  if (!ready(h)) {
    zero(control, QT_CF_FORCE_TORQUE);
    return -QT_CORE_NOT_INITIALISED;
  }
  if (tick % h->inner_ticks != 0) return QT_CF_SKIPPED;
  const int modes[4] = {axis_mode(sp->mode_x), axis_mode(sp->mode_y), axis_mode(sp->mode_z), axis_mode(sp->mode_yaw)};
  if (modes[0] == QT_HOOK_AXIS_OFF || modes[1] == QT_HOOK_AXIS_OFF || modes[2] == QT_HOOK_AXIS_OFF) {
    h->needs_reset = 1;
    zero(control, h->output);
    return QT_CF_IDLE;
  }
  qt_cf_estimate_of(state, sensors, &h->estimate);
  if (h->needs_reset) {
    qt_core_reset(&h->core, &h->estimate);
    for (qt_hook_axis& a : h->axis) a.mode = QT_HOOK_AXIS_OFF;
    h->allocation = 0;
    h->needs_reset = 0;
  }
  const float dt = 1e-6f * float(h->inner_ticks * QT_CF_TICK_US);
  qt_setpoint& r = h->setpoint;
  for (int i = 0; i < 3; ++i) {
    r.position_m[i] = qt_hook_axis_step(&h->axis[i], modes[i], sp->position_m[i], sp->velocity_mps[i], state->position_m[i], dt);
    r.velocity_mps[i] = sp->velocity_mps[i];
    r.acceleration_mps2[i] = modes[i] == QT_HOOK_AXIS_POSITION ? sp->acceleration_mps2[i] : 0.0f;
  }
  // Yaw: absolute, or its rate flown from where the vehicle points; without a yaw mode, a zero rate (held).
  const int yaw_mode = modes[3] == QT_HOOK_AXIS_OFF ? QT_HOOK_AXIS_VELOCITY : modes[3];
  const float yaw_rate = modes[3] == QT_HOOK_AXIS_VELOCITY ? qt_hook_deg_to_rad(sp->yaw_rate_dps) : 0.0f;
  r.yaw_rad = qt_hook_axis_step(&h->axis[3], yaw_mode, qt_hook_deg_to_rad(sp->yaw_deg), yaw_rate, h->estimate.euler_rad[2], dt);
  r.yaw_rate_radps = yaw_rate;
  r.yaw_acceleration_radps2 = 0.0f;
  const int64_t t_us = int64_t(tick) * QT_CF_TICK_US;
  // The setpoint carries no preview and no jerk: the MPC and the lead see the present acceleration held.
  qt_hook_hold_acceleration(r.acceleration_mps2, qt_core_outer_due(&h->core, t_us) == 1, r.preview_acceleration_mps2,
                            QT_CORE_N2, r.lead_acceleration_mps2, QT_CORE_NU);
  qt_core_allocation_result(&h->core, h->allocation);
  qt_core_update(&h->core, &h->estimate, &r, t_us, &h->command);
  control->mode = h->output;
  if (h->output == QT_CF_FORCE_TORQUE) {
    // The firmware's power distribution clips each motor at 0 and shifts all four down at the cap, and
    // reports nothing back: with a rotor table the hook gives it the wrench the core's priority mixer
    // delivers, which its rotors can give (so the clipping does not bite), and the core what the mixer gave
    // up, as in Force mode. Without a table (the paper's wrench mode) the command goes as it is.
    float thrust = h->command.thrust_n, torque[3] = {h->command.torque_body_nm[0], h->command.torque_body_nm[1],
                                                    h->command.torque_body_nm[2]};
    if (qt_core_mix_wrench(&h->core, &h->command, &thrust, torque, &h->allocation) != QT_CORE_OK) h->allocation = 0;
    control->thrust_n = thrust;
    for (int i = 0; i < 3; ++i) control->torque_nm[i] = torque[i];
    for (float& f : control->normalized_force) f = 0.0f;
  } else {
    float f[4], lo[4], hi[4];
    qt_core_mix(&h->core, &h->command, f, &h->allocation);
    qt_core_rotor_limits(&h->core, lo, hi);
    qt_cf_motor_forces(f, hi, control->normalized_force);
    control->thrust_n = 0.0f;
    for (float& t : control->torque_nm) t = 0.0f;
  }
  return QT_CF_UPDATED;
}

}  // extern "C"
