// The flight stacks' hooks over the core: the Crazyflie's out-of-tree controller entry points and a PX4
// module's update, over inputs a driver would fill. Built with both (qt_hooks_f405.elf), so that the hooks
// are known to compile together for the Cortex-M4F and to link no soft-double, heap or exception code
// (tests/firmware/check_image.sh reads its symbols), and with one each (QT_IMAGE_CRAZYFLIE or QT_IMAGE_PX4
// defined 0: qt_crazyflie_f405.elf, qt_px4_f405.elf), as a stack's firmware links its own: the flash and
// RAM a stack gets (docs/EMBEDDED.md; each hook instance holds a core).
#ifndef QT_IMAGE_CRAZYFLIE
#define QT_IMAGE_CRAZYFLIE 1
#endif
#ifndef QT_IMAGE_PX4
#define QT_IMAGE_PX4 1
#endif
#if QT_IMAGE_CRAZYFLIE
#include <crazyflie/qt_crazyflie.h>
#endif
#if QT_IMAGE_PX4
#include <px4/qt_px4.h>
#endif

namespace {
__attribute__((section(".qt_params"), used, aligned(4))) const unsigned char params[QT_CORE_BLOB_BYTES] = {0};
#if QT_IMAGE_CRAZYFLIE
qt_cf_hook_t cf;
volatile qt_cf_state_t cf_state;
volatile qt_cf_sensors_t cf_sensors;
volatile qt_cf_setpoint_t cf_setpoint;
volatile qt_cf_control_t cf_control;
volatile uint32_t which;
#endif
#if QT_IMAGE_PX4
qt_px4_hook_t px4;
volatile qt_px4_local_position px4_position;
volatile qt_px4_attitude px4_attitude;
volatile qt_px4_angular_velocity px4_rate;
volatile qt_px4_trajectory_setpoint px4_setpoint;
volatile qt_px4_thrust_setpoint px4_thrust;
volatile qt_px4_torque_setpoint px4_torque;
#endif
}  // namespace

int main() {
#if QT_IMAGE_CRAZYFLIE
  const int output = which & 1u ? QT_CF_FORCE : QT_CF_FORCE_TORQUE;
  if (qt_cf_init(&cf, params, qt_core_blob_bytes(), output) != QT_CORE_OK || !qt_cf_test(&cf)) for (;;) {}
#endif
#if QT_IMAGE_PX4
  if (qt_px4_init(&px4, params, qt_core_blob_bytes(), nullptr) != QT_CORE_OK) for (;;) {}
#endif
  for (uint32_t tick = 1;; ++tick) {
#if QT_IMAGE_CRAZYFLIE
    qt_cf_state_t st = const_cast<const qt_cf_state_t&>(cf_state);
    qt_cf_sensors_t se = const_cast<const qt_cf_sensors_t&>(cf_sensors);
    qt_cf_setpoint_t sp = const_cast<const qt_cf_setpoint_t&>(cf_setpoint);
    qt_cf_control_t c;
    if (qt_cf_update(&cf, &c, &sp, &se, &st, tick) == QT_CF_UPDATED) const_cast<qt_cf_control_t&>(cf_control) = c;
#else
    (void)tick;
#endif
#if QT_IMAGE_PX4
    qt_px4_local_position p = const_cast<const qt_px4_local_position&>(px4_position);
    qt_px4_attitude a = const_cast<const qt_px4_attitude&>(px4_attitude);
    qt_px4_angular_velocity w = const_cast<const qt_px4_angular_velocity&>(px4_rate);
    qt_px4_trajectory_setpoint s = const_cast<const qt_px4_trajectory_setpoint&>(px4_setpoint);
    qt_px4_thrust_setpoint t;
    qt_px4_torque_setpoint q;
    if (qt_px4_update(&px4, &p, &a, &w, &s, &t, &q) == QT_PX4_PUBLISHED) {
      const_cast<qt_px4_thrust_setpoint&>(px4_thrust) = t;
      const_cast<qt_px4_torque_setpoint&>(px4_torque) = q;
    }
#endif
  }
}
