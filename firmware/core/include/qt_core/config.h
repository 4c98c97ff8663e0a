/* The compile-time sizes of the firmware core: the MPC's prediction horizon N2 and control
   horizon Nu, by default as the paper's experiments use them (Section 6: N2 = 6, Nu = 3). A blob exported
   for other horizons is refused at init (QT_CORE_WRONG_HORIZON). The supported pairs are (6, 3) and
   (15, 5) (docs/CONSTRAINED_MPC.md's longer horizon): build with -DQT_CORE_N2=15 -DQT_CORE_NU=5 for the
   other (scripts/pil.sh does, into build/firmware-n15-u5); the host's `quadtrack export` and its float32
   controller take either (src/control/core_params.hpp, kCoreHorizons). */
#ifndef QT_CORE_CONFIG_H
#define QT_CORE_CONFIG_H
#ifndef QT_CORE_N2
#define QT_CORE_N2 6
#endif
#ifndef QT_CORE_NU
#define QT_CORE_NU 3
#endif
/* Room for the controller's state (qt_core::Cascade<float, N2, NU>; qt_core.cpp checks that it fits at
   compile time), per supported pair: its largest size, on the Cortex-M4F or on the host, rounded up to
   256 B (at (6, 3) 5,168 B on the Cortex-M4F and 5,184 B on the host; at (15, 5) 10,368 B on both). */
#if QT_CORE_N2 == 6 && QT_CORE_NU == 3
#define QT_CORE_STATE_BYTES 5376
#elif QT_CORE_N2 == 15 && QT_CORE_NU == 5
#define QT_CORE_STATE_BYTES 10496
#else
#error "qt_core: unsupported horizons QT_CORE_N2, QT_CORE_NU (supported: (6, 3), (15, 5))"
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
