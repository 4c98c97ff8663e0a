/* The compile-time sizes of the firmware core: the MPC's prediction horizon N2 and control
   horizon Nu, as the paper's experiments use them (Section 6: N2 = 6, Nu = 3). A blob exported for other
   horizons is refused at init (QT_CORE_WRONG_HORIZON); rebuild with other values to fly them. */
#ifndef QT_CORE_CONFIG_H
#define QT_CORE_CONFIG_H
#ifndef QT_CORE_N2
#define QT_CORE_N2 6
#endif
#ifndef QT_CORE_NU
#define QT_CORE_NU 3
#endif
/* The most faces the constrained MPC's tilt polygon may have (controller.outer.tilt_faces); the default 16. */
#ifndef QT_CORE_MAX_TILT_FACES
#define QT_CORE_MAX_TILT_FACES 16
#endif
/* Keeps a function out of its caller's frame, so that the MPC's step and the inner law, called one after
   the other, do not add their stack frames (the Crazyflie's controller task has about 1.8 KB of stack). */
#ifndef QT_CORE_NOINLINE
#if defined(__GNUC__) || defined(__clang__)
#define QT_CORE_NOINLINE __attribute__((noinline))
#else
#define QT_CORE_NOINLINE
#endif
#endif
#endif
