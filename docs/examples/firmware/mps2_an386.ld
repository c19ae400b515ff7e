/* SPDX-License-Identifier: Apache-2.0 */
/* Memory map of QEMU's mps2-an386 (Cortex-M4): code in SSRAM1 at 0,
   data and stack in SSRAM2 at 0x20000000. */
MEMORY {
  CODE (rx) : ORIGIN = 0x00000000, LENGTH = 4M
  RAM (rwx) : ORIGIN = 0x20000000, LENGTH = 4M
}
ENTRY(Reset_Handler)
SECTIONS {
  .text : {
    KEEP(*(.vectors))
    *(.text*)
    *(.rodata*)
    . = ALIGN(4);
    __init_array_start = .;
    KEEP(*(SORT(.init_array.*)))
    KEEP(*(.init_array))
    __init_array_end = .;
  } > CODE
  .ARM.exidx : { *(.ARM.exidx*) } > CODE
  __data_load = LOADADDR(.data);
  .data : ALIGN(4) {
    __data_start = .;
    *(.data*)
    . = ALIGN(4);
    __data_end = .;
  } > RAM AT > CODE
  .bss (NOLOAD) : ALIGN(4) {
    __bss_start = .;
    *(.bss*)
    *(COMMON)
    . = ALIGN(4);
    __bss_end = .;
    end = .;  /* newlib's heap start (unused: nothing here allocates) */
  } > RAM
  __stack_top = ORIGIN(RAM) + LENGTH(RAM);
}
