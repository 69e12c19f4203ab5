/* board.c - vector table, reset, semihosting, SysTick and stack painting
 * for the C example firmware (mps2-an386 under QEMU). */
#include "board.h"

extern uint32_t _sidata, _sdata, _edata, _sbss, _ebss, _stack_top;
int main(void);

/* ---- semihosting (ARM: bkpt 0xAB, operation in r0, argument block in r1) */
static int semihost(int op, void *arg)
{
    register int r0 __asm__("r0") = op;
    register void *r1 __asm__("r1") = arg;
    __asm__ volatile("bkpt 0xAB" : "+r"(r0) : "r"(r1) : "memory");
    return r0;
}

static size_t cstrlen(const char *s)
{
    size_t n = 0;
    while (s[n]) n++;
    return n;
}

static int stdout_fd = -1;

void board_print(const char *s)
{
    if (stdout_fd < 0) {
        /* SYS_OPEN(":tt", mode 4 = "w"): the host's stdout, as
           cortex-m-semihosting's hstdout does. */
        uint32_t open_args[3] = {(uint32_t)":tt", 4u, 3u};
        stdout_fd = semihost(0x01, open_args);
    }
    uint32_t args[3] = {(uint32_t)stdout_fd, (uint32_t)s, (uint32_t)cstrlen(s)};
    semihost(0x05, args); /* SYS_WRITE */
}

void board_print_u32(uint32_t v)
{
    char buf[11];
    int i = 10;
    buf[i] = 0;
    do {
        buf[--i] = (char)('0' + v % 10u);
        v /= 10u;
    } while (v && i > 0);
    board_print(&buf[i]);
}

void board_exit(int ok)
{
    /* SYS_EXIT with ADP_Stopped_ApplicationExit (QEMU exit status 0) or
       ADP_Stopped_RunTimeErrorUnknown (exit status 1). */
    semihost(0x18, (void *)(ok ? 0x20026u : 0x20023u));
    for (;;) __asm__ volatile("bkpt 0");
}

/* ---- SysTick as an instruction counter */
void systick_start(void)
{
    volatile uint32_t *syst = (volatile uint32_t *)0xE000E010u;
    syst[1] = SYST_MASK; /* RVR */
    syst[2] = 0;         /* CVR */
    syst[0] = 5u;        /* CSR: enable, core clock, no interrupt */
}

/* ---- stack painting */
#define PAINT 0xA5A5A5A5u

void __attribute__((noinline)) stack_paint(void)
{
    uint32_t sp;
    __asm__ volatile("mov %0, sp" : "=r"(sp));
    for (volatile uint32_t *p = &_ebss; (uint32_t)p + 64u < sp; p++) *p = PAINT;
}

uint32_t stack_lowest(void)
{
    volatile uint32_t *p = &_ebss;
    while (p < &_stack_top && *p == PAINT) p++;
    return (uint32_t)p;
}

uint32_t stack_peak(void) { return (uint32_t)&_stack_top - stack_lowest(); }

/* ---- reset and exceptions */
void Reset_Handler(void)
{
    /* No floating point before the FPU is on: integer copies only. */
    uint32_t *src = &_sidata;
    for (uint32_t *dst = &_sdata; dst < &_edata;) *dst++ = *src++;
    for (uint32_t *dst = &_sbss; dst < &_ebss;) *dst++ = 0;
    /* CPACR: full access to CP10 and CP11 (the FPU). FPSCR keeps its reset
       value: round to nearest, denormals on (as the Rust firmware). */
    *(volatile uint32_t *)0xE000ED88u |= 0xFu << 20;
    __asm__ volatile("dsb\n isb" ::: "memory");
    board_exit(main() == 0);
}

static void HardFault_Handler(void)
{
    board_print("C firmware HardFault\n");
    board_exit(0);
}

static void Default_Handler(void)
{
    board_print("C firmware: unexpected exception\n");
    board_exit(0);
}

__attribute__((section(".vector_table"), used)) static const void *const vectors[16] = {
    &_stack_top,       Reset_Handler,   Default_Handler, HardFault_Handler,
    Default_Handler,   Default_Handler, Default_Handler, 0,
    0,                 0,               0,               Default_Handler,
    Default_Handler,   0,               Default_Handler, Default_Handler,
};
