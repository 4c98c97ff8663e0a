# The firmware-grade core for a Cortex-M4F: configure with
#   cmake -S firmware -B build/firmware -DCMAKE_TOOLCHAIN_FILE=$PWD/firmware/cmake/arm-none-eabi.cmake
# It builds six images:
#   qt_core_f405.elf        the core behind its C interface, linked for the STM32F405's memory (1 MB flash at
#                           0x08000000, 128 KB SRAM at 0x20000000, 64 KB CCM at 0x10000000): the sizes and
#                           symbols the tests read (tests/firmware/check_image.sh);
#   qt_inner_bench_an386.elf the inner law alone under QEMU's mps2-an386, counting instructions per update;
#   qt_pil_an386.elf        the core processor-in-the-loop under QEMU (scripts/pil.sh, `quadtrack pil`);
#   qt_hooks_f405.elf       the Crazyflie and PX4 hooks (firmware/hooks/) over the core: that they compile for the
#                           Cortex-M4F and link nothing the core must not (tests/firmware/check_image.sh).
#   qt_crazyflie_f405.elf,  one hook over the core each, as a stack's firmware links it: the flash and RAM a
#   qt_px4_f405.elf         stack gets (scripts/pil.sh reads a hook flight's sizes from its hook's image).
# The PIL image flies the core alone or behind either hook (firmware/src/pil_main.cpp). The MPC's horizons are
# this build's: -DQT_CORE_N2=15 -DQT_CORE_NU=5 builds the other supported pair (qt_core/config.h); scripts/pil.sh
# keeps a build folder per pair (build/firmware for the default (6, 3), build/firmware-n15-u5).
cmake_minimum_required(VERSION 3.20)
project(qt_firmware C CXX)
set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
# -O2: measured under QEMU (docs/EMBEDDED.md) it is both smaller and faster than -Os for this code (Eigen's
# fixed-size products need inlining: at -Os the inner update took 3.1x the instructions and the image was
# larger); -g adds debug sections only, nothing that is flashed.
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE RelWithDebInfo)
endif()
# Eigen is header-only: the host's copy, found outside the cross sysroot.
set(QT_CORE_N2 6 CACHE STRING "The MPC's prediction horizon N2 this build is for (qt_core/config.h)")
set(QT_CORE_NU 3 CACHE STRING "The MPC's control horizon Nu this build is for (qt_core/config.h)")
find_path(EIGEN3_INCLUDE_DIR Eigen/Core PATHS /usr/include/eigen3 NO_CMAKE_FIND_ROOT_PATH REQUIRED)

# The core behind its C interface (qt_core.h), linked for the STM32F405: the sizes and symbols the tests read.
add_executable(qt_core_f405.elf src/startup.c src/core_image.cpp core/src/qt_core.cpp)
target_link_options(qt_core_f405.elf PRIVATE -T${CMAKE_CURRENT_SOURCE_DIR}/ld/stm32f405.ld
                    -Wl,-Map=${CMAKE_CURRENT_BINARY_DIR}/qt_core_f405.map)

# The inner law alone under QEMU's mps2-an386 (a Cortex-M4 with FPU), counting instructions per update.
add_executable(qt_inner_bench_an386.elf src/startup.c src/inner_bench.cpp)
target_link_options(qt_inner_bench_an386.elf PRIVATE -T${CMAKE_CURRENT_SOURCE_DIR}/ld/mps2_an386.ld)

# Processor-in-the-loop: the core under QEMU's mps2-an386, fed by the host's plant (scripts/pil.sh).
add_executable(qt_pil_an386.elf src/startup.c src/pil_main.cpp core/src/qt_core.cpp hooks/common/qt_hook_frames.cpp
               hooks/crazyflie/qt_crazyflie.cpp hooks/px4/qt_px4.cpp)
target_link_options(qt_pil_an386.elf PRIVATE -T${CMAKE_CURRENT_SOURCE_DIR}/ld/mps2_an386.ld)

# The flight stacks' hooks over the core, linked for the STM32F405 like the core's image.
add_executable(qt_hooks_f405.elf src/startup.c src/hooks_image.cpp core/src/qt_core.cpp hooks/common/qt_hook_frames.cpp
               hooks/crazyflie/qt_crazyflie.cpp hooks/px4/qt_px4.cpp)
target_link_options(qt_hooks_f405.elf PRIVATE -T${CMAKE_CURRENT_SOURCE_DIR}/ld/stm32f405.ld)
# One hook over the core each (the other compiled out of the same source).
add_executable(qt_crazyflie_f405.elf src/startup.c src/hooks_image.cpp core/src/qt_core.cpp hooks/common/qt_hook_frames.cpp
               hooks/crazyflie/qt_crazyflie.cpp)
target_compile_definitions(qt_crazyflie_f405.elf PRIVATE QT_IMAGE_PX4=0)
add_executable(qt_px4_f405.elf src/startup.c src/hooks_image.cpp core/src/qt_core.cpp hooks/common/qt_hook_frames.cpp
               hooks/px4/qt_px4.cpp)
target_compile_definitions(qt_px4_f405.elf PRIVATE QT_IMAGE_CRAZYFLIE=0)
foreach(t qt_crazyflie_f405.elf qt_px4_f405.elf)
  target_link_options(${t} PRIVATE -T${CMAKE_CURRENT_SOURCE_DIR}/ld/stm32f405.ld)
endforeach()

foreach(t qt_core_f405.elf qt_inner_bench_an386.elf qt_pil_an386.elf qt_hooks_f405.elf qt_crazyflie_f405.elf qt_px4_f405.elf)
  target_include_directories(${t} PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/core/include ${CMAKE_CURRENT_SOURCE_DIR}/hooks
                             ${EIGEN3_INCLUDE_DIR})
  # EIGEN_NO_MALLOC: any heap allocation inside Eigen is an assertion failure, never a silent malloc.
  target_compile_definitions(${t} PRIVATE EIGEN_NO_MALLOC EIGEN_NO_DEBUG QT_CORE_N2=${QT_CORE_N2} QT_CORE_NU=${QT_CORE_NU})
  target_compile_options(${t} PRIVATE -Wall -Wextra -Wdouble-promotion -fstack-usage)
endforeach()
