# The firmware-grade core for a Cortex-M4F (issue 33): configure with
#   cmake -S firmware -B build/firmware -DCMAKE_TOOLCHAIN_FILE=firmware/cmake/arm-none-eabi.cmake
# It builds the core's update loop into an image linked for the STM32F405's memory (1 MB flash at
# 0x08000000, 128 KB SRAM at 0x20000000, 64 KB CCM at 0x10000000), whose sizes and symbols the host's
# test reads (tests/firmware/check_image.sh).
cmake_minimum_required(VERSION 3.20)
project(qt_firmware C CXX)
set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE MinSizeRel)
endif()
# Eigen is header-only: the host's copy, found outside the cross sysroot.
find_path(EIGEN3_INCLUDE_DIR Eigen/Core PATHS /usr/include/eigen3 NO_CMAKE_FIND_ROOT_PATH REQUIRED)

add_executable(qt_inner_f405.elf src/startup.c src/inner_image.cpp)
target_include_directories(qt_inner_f405.elf PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/core/include ${EIGEN3_INCLUDE_DIR})
# EIGEN_NO_MALLOC: any heap allocation inside Eigen is an assertion failure, never a silent malloc.
target_compile_definitions(qt_inner_f405.elf PRIVATE EIGEN_NO_MALLOC EIGEN_NO_DEBUG)
target_compile_options(qt_inner_f405.elf PRIVATE -Wall -Wextra -Wdouble-promotion -fstack-usage)
target_link_options(qt_inner_f405.elf PRIVATE -T${CMAKE_CURRENT_SOURCE_DIR}/ld/stm32f405.ld
                    -Wl,-Map=${CMAKE_CURRENT_BINARY_DIR}/qt_inner_f405.map)

# The same core under QEMU's mps2-an386 (a Cortex-M4 with FPU), counting instructions per update.
add_executable(qt_inner_bench_an386.elf src/startup.c src/inner_bench.cpp)
target_include_directories(qt_inner_bench_an386.elf PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/core/include ${EIGEN3_INCLUDE_DIR})
target_compile_definitions(qt_inner_bench_an386.elf PRIVATE EIGEN_NO_MALLOC EIGEN_NO_DEBUG)
target_compile_options(qt_inner_bench_an386.elf PRIVATE -Wall -Wextra -Wdouble-promotion)
target_link_options(qt_inner_bench_an386.elf PRIVATE -T${CMAKE_CURRENT_SOURCE_DIR}/ld/mps2_an386.ld)
