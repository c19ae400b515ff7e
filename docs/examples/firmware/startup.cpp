// SPDX-License-Identifier: Apache-2.0
// Bare-metal start-up for the Cortex-M4 of QEMU's mps2-an386 board: the
// vector table, the reset handler (FPU on, .data copied, .bss cleared,
// static constructors run, firmware_main called) and output and exit through Arm
// semihosting (bkpt 0xAB; qemu-system-arm -semihosting).
#include <cstddef>
#include <cstdint>

int firmware_main();  // main.cpp

extern "C" {
extern std::uint32_t __data_load, __data_start, __data_end, __bss_start, __bss_end, __stack_top;
extern void (*__init_array_start[])();
extern void (*__init_array_end[])();
[[noreturn]] void Reset_Handler();
void Default_Handler();
}

namespace {

int semihost(int op, const void* arg) {
  register int r0 asm("r0") = op;
  register const void* r1 asm("r1") = arg;
  asm volatile("bkpt 0xAB" : "+r"(r0) : "r"(r1) : "memory");
  return r0;
}

[[noreturn]] void semihost_exit(bool ok) {
  semihost(0x18,
           reinterpret_cast<const void*>(ok ? 0x20026u : 0x20023u));  // SYS_EXIT: ApplicationExit / RunTimeErrorUnknown
  for (;;) {
  }
}

}  // namespace

void platform_write(const char* s) { semihost(0x04, s); }  // SYS_WRITE0

extern "C" void Default_Handler() { semihost_exit(false); }

extern "C" [[noreturn]] void Reset_Handler() {
  // CP10 and CP11 (the FPU) full access, before any floating-point instruction.
  *reinterpret_cast<volatile std::uint32_t*>(0xE000ED88u) |= 0xFu << 20;
  asm volatile("dsb\n isb" ::: "memory");
  for (std::uint32_t *src = &__data_load, *dst = &__data_start; dst < &__data_end;) *dst++ = *src++;
  for (std::uint32_t* dst = &__bss_start; dst < &__bss_end;) *dst++ = 0;
  for (auto f = __init_array_start; f < __init_array_end; ++f) (*f)();
  semihost_exit(firmware_main() == 0);
}

// Initial stack pointer, then the reset vector and the fault handlers.
__attribute__((section(".vectors"), used)) void* const vector_table[16] = {&__stack_top,
                                                                           reinterpret_cast<void*>(Reset_Handler),
                                                                           reinterpret_cast<void*>(Default_Handler),
                                                                           reinterpret_cast<void*>(Default_Handler),
                                                                           reinterpret_cast<void*>(Default_Handler),
                                                                           reinterpret_cast<void*>(Default_Handler),
                                                                           reinterpret_cast<void*>(Default_Handler),
                                                                           nullptr,
                                                                           nullptr,
                                                                           nullptr,
                                                                           nullptr,
                                                                           reinterpret_cast<void*>(Default_Handler),
                                                                           reinterpret_cast<void*>(Default_Handler),
                                                                           nullptr,
                                                                           reinterpret_cast<void*>(Default_Handler),
                                                                           reinterpret_cast<void*>(Default_Handler)};
