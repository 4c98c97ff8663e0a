/* QEMU's mps2-an386 (Cortex-M4 with FPU): 4 MB of code memory at 0, 4 MB of SRAM at 0x20000000. Only
   for running the core under QEMU; the STM32F405 script (stm32f405.ld) is the one the sizes are read from. */
MEMORY {
  FLASH (rx) : ORIGIN = 0x00000000, LENGTH = 4096K
  SRAM (rwx) : ORIGIN = 0x20000000, LENGTH = 4096K
}
ENTRY(Reset_Handler)
/* 16 KiB, four times the STM32F405 image's 4 KiB budget: the painted high-water mark the PIL image reports is
   then measured, not cut off, when a build (longer horizons) goes past the budget. */
_stack_size = 16K;
SECTIONS {
  .isr_vector : { KEEP(*(.isr_vector)) } > FLASH
  .text : { *(.text*) *(.rodata*) KEEP(*(.init)) KEEP(*(.fini)) . = ALIGN(4); } > FLASH
  .ARM.exidx : { *(.ARM.exidx*) } > FLASH
  .init_array : { PROVIDE_HIDDEN(__init_array_start = .); KEEP(*(SORT(.init_array.*))) KEEP(*(.init_array))
                  PROVIDE_HIDDEN(__init_array_end = .); } > FLASH
  _sidata = LOADADDR(.data);
  .data : { _sdata = .; *(.data*) . = ALIGN(4); _edata = .; } > SRAM AT > FLASH
  .bss : { _sbss = .; *(.bss*) *(COMMON) . = ALIGN(4); _ebss = .; } > SRAM
  end = .; _end = .;
  .stack (NOLOAD) : { . = ALIGN(8); _sstack = .; . += _stack_size; _estack = .; } > SRAM
}
