/* board.h - the little the C example firmware needs from the mps2-an386
 * board under QEMU: semihosting output and exit, SysTick as an instruction
 * counter (-icount shift=0: 1 instruction = 1 ns, SysTick at 25 MHz, so one
 * tick = 40 instructions), stack painting. */
#ifndef BOARD_H
#define BOARD_H

#include <stddef.h>
#include <stdint.h>

#define INSTRUCTIONS_PER_TICK 40u
#define SYST_MASK 0x00FFFFFFu

void board_print(const char *s);           /* semihosting, to the host's stdout */
void board_print_u32(uint32_t v);
void board_exit(int ok) __attribute__((noreturn));
void systick_start(void);                   /* free-running, max reload */
static inline uint32_t systick_now(void) { return *(volatile uint32_t *)0xE000E018u; }
static inline uint32_t systick_elapsed(uint32_t t0, uint32_t t1) { return (t0 - t1) & SYST_MASK; }
void stack_paint(void);                     /* fill the free stack (below sp - 64) with a pattern */
uint32_t stack_peak(void);                  /* bytes used at most since stack_paint (from the top of RAM) */
uint32_t stack_lowest(void);                /* the lowest stack address written since stack_paint */
static inline uint32_t board_sp(void)
{
    uint32_t sp;
    __asm__ volatile("mov %0, sp" : "=r"(sp));
    return sp;
}

#endif
