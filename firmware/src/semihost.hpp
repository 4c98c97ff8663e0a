#pragma once
// ARM semihosting (bkpt 0xAB), the channel QEMU gives a bare-metal image: text out, exit with a code.
// Integers only: printing a float through printf would link the soft-double helpers this build forbids.
#include <stdint.h>

namespace qt_fw {

inline int semihost(int op, const void* arg) {
  register int r0 __asm__("r0") = op;
  register const void* r1 __asm__("r1") = arg;
  __asm__ volatile("bkpt 0xAB" : "+r"(r0) : "r"(r1) : "memory");
  return r0;
}

inline void write(const char* s) { semihost(0x04, s); }  // SYS_WRITE0: a NUL-terminated string

inline void write_uint(uint32_t v) {
  char buf[12];
  int i = 11;
  buf[i] = 0;
  do {
    buf[--i] = static_cast<char>('0' + v % 10);
    v /= 10;
  } while (v && i > 0);
  write(buf + i);
}

[[noreturn]] inline void exit(int code) {
  const uint32_t block[2] = {0x20026u, static_cast<uint32_t>(code)};  // ADP_Stopped_ApplicationExit, code
  semihost(0x20, block);                                             // SYS_EXIT_EXTENDED
  for (;;) {}
}

}  // namespace qt_fw
