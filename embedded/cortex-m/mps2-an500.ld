/* Memory layout of QEMU's mps2-an500 (Arm MPS2+ with the AN500 Cortex-M7 image): 4 MB of ZBT
   SSRAM1 at 0x0 stands in for the flash (code, constants, .data's initial values), 4 MB of ZBT
   SSRAM 2/3 at 0x20000000 for the RAM. A real Cortex-M7 part has less: put its flash and SRAM
   sizes here and the build fails at link time if the program does not fit (docs/embedded.md).
   RAM holds .data, .bss (the controllers live there, constructed in place) and the main stack
   at the top. No heap: the controllers allocate nothing, constructing included (their members
   have compile-time sizes and the construction works in place in them), so HEAP_SIZE is 0 and
   _sbrk (startup.cpp) refuses every request. The only malloc left in the link is the C++
   runtime's emergency exception pool (libstdc++'s eh_alloc, pulled in by std::set_terminate in
   startup.cpp), which gets nothing and stays empty: this build never throws. A program that
   wants a heap sets -Wl,--defsym=HEAP_SIZE=<bytes>. */
MEMORY
{
  FLASH (rx)  : ORIGIN = 0x00000000, LENGTH = 4M
  RAM   (rwx) : ORIGIN = 0x20000000, LENGTH = 4M
}

STACK_SIZE = DEFINED(STACK_SIZE) ? STACK_SIZE : 64K;
HEAP_SIZE = DEFINED(HEAP_SIZE) ? HEAP_SIZE : 0;

ENTRY(Reset_Handler)

SECTIONS
{
  .isr_vector : { KEEP(*(.isr_vector)) } > FLASH

  .text :
  {
    *(.text .text.*)
    *(.rodata .rodata.*)
    KEEP(*(.init)) KEEP(*(.fini))
    . = ALIGN(4);
  } > FLASH

  /* C++ exception unwinding tables (exceptions are enabled in this build). */
  .ARM.extab : { *(.ARM.extab* .gnu.linkonce.armextab.*) } > FLASH
  .ARM.exidx : { __exidx_start = .; *(.ARM.exidx* .gnu.linkonce.armexidx.*) __exidx_end = .; } > FLASH

  .preinit_array : { __preinit_array_start = .; KEEP(*(.preinit_array*)) __preinit_array_end = .; } > FLASH
  .init_array :
  {
    __init_array_start = .;
    KEEP(*(SORT(.init_array.*))) KEEP(*(.init_array*))
    __init_array_end = .;
  } > FLASH
  .fini_array : { KEEP(*(SORT(.fini_array.*))) KEEP(*(.fini_array*)) } > FLASH

  .data : ALIGN(8)
  {
    __data_start = .;
    *(.data .data.*)
    . = ALIGN(8);
    __data_end = .;
  } > RAM AT > FLASH
  __data_load = LOADADDR(.data);

  .bss (NOLOAD) : ALIGN(8)
  {
    __bss_start = .;
    *(.bss .bss.*) *(COMMON)
    . = ALIGN(8);
    __bss_end = .;
  } > RAM

  .heap (NOLOAD) : ALIGN(8)
  {
    __heap_start = .;
    . += HEAP_SIZE;
    __heap_end = .;
  } > RAM

  .stack (NOLOAD) : ALIGN(8)
  {
    __stack_bottom = .;
    . += STACK_SIZE;
    __stack_top = .;
  } > RAM
  end = __heap_start;
}
