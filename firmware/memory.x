/* ARM MPS2 AN386 (Cortex-M4) as QEMU models it: 4 MiB code memory at 0x0,
   4 MiB SRAM at 0x20000000. */
MEMORY
{
  FLASH : ORIGIN = 0x00000000, LENGTH = 4M
  RAM   : ORIGIN = 0x20000000, LENGTH = 4M
}
