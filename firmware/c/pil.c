/* pil.c - processor in the loop: the controller runs here, on the
 * Cortex-M4F under QEMU; the simulated rig runs on the host
 * (crates/diarc-ffi/examples/pil_host.rs), in lockstep over UART0 (CMSDK
 * APB UART at 0x40004000, QEMU -serial tcp:...).
 *
 * Frames (little endian), both with CRC-16/CCITT-FALSE over type..payload:
 *   host -> fw, 61 bytes: A5 5A | type (1 = measurement, 3 = end) | seq u32 |
 *                         DiarcMeasurement (9 f32) | DiarcReference (4 f32) | crc16
 *   fw -> host, 18 bytes: A5 5A | type (2 = command, 4 = end) | seq u32 |
 *                         flags u8 | u[2] f32 (end: safe periods u32, periods u32) | crc16
 * flags: 0 normal, 1 CRC error, 2 timeout (no complete frame within
 * TIMEOUT_MS), 3 wrong sequence number; 8 is or-ed in when the controller
 * itself had a fault period. On flags 1-3 the firmware applies its safe
 * command (the valve centre) through the controller's own fault path (a
 * period with a non-finite reference: the controller keeps its state and
 * remembers the centre as the applied command) and reports it. */
#include "board.h"
#include "diarc.h"

#define UART0 ((volatile uint32_t *)0x40004000u) /* DATA, STATE, CTRL, INTSTATUS, BAUDDIV */
#define TIMEOUT_MS 300u
#define TICKS_PER_MS 25000u /* SysTick at the 25 MHz core clock */
#define M_LEN 61
#define R_LEN 18

static _Alignas(DIARC_CONTROLLER_ALIGN) uint8_t controller_storage[DIARC_CONTROLLER_SIZE];

static void uart_init(void)
{
    UART0[4] = 16u; /* BAUDDIV (QEMU ignores the rate, but wants >= 16) */
    UART0[2] = 3u;  /* CTRL: TX and RX enable */
}

static void uart_put(uint8_t b)
{
    while (UART0[1] & 1u) {} /* TX full */
    UART0[0] = b;
}

/* A byte, or -1 when the deadline (SysTick ticks from *elapsed) passed.
 * deadline 0 = wait forever. */
static int uart_get(uint32_t *last, uint64_t *elapsed, uint64_t deadline)
{
    for (;;) {
        if (UART0[1] & 2u) return (int)(UART0[0] & 0xFFu); /* RX full */
        uint32_t now = systick_now();
        *elapsed += systick_elapsed(*last, now);
        *last = now;
        if (deadline && *elapsed > deadline) return -1;
    }
}

static uint16_t crc16(const uint8_t *p, size_t n)
{
    uint16_t c = 0xFFFFu;
    for (size_t i = 0; i < n; i++) {
        c ^= (uint16_t)p[i] << 8;
        for (int b = 0; b < 8; b++) c = (c & 0x8000u) ? (uint16_t)((c << 1) ^ 0x1021u) : (uint16_t)(c << 1);
    }
    return c;
}

enum { OK = 0, BAD_CRC = 1, TIMEOUT = 2, BAD_SEQ = 3 };

/* Read one frame into f (M_LEN bytes). */
static int read_frame(uint8_t *f, int forever)
{
    uint32_t last = systick_now();
    uint64_t elapsed = 0, deadline = forever ? 0 : (uint64_t)TIMEOUT_MS * TICKS_PER_MS;
    int b, prev = -1;
    for (;;) { /* sync */
        if ((b = uart_get(&last, &elapsed, deadline)) < 0) return TIMEOUT;
        if (prev == 0xA5 && b == 0x5A) break;
        prev = b;
    }
    f[0] = 0xA5;
    f[1] = 0x5A;
    for (int i = 2; i < M_LEN; i++) {
        if ((b = uart_get(&last, &elapsed, deadline)) < 0) return TIMEOUT;
        f[i] = (uint8_t)b;
    }
    uint16_t c = (uint16_t)(f[M_LEN - 2] | (f[M_LEN - 1] << 8));
    return crc16(f + 2, M_LEN - 4) == c ? OK : BAD_CRC;
}

static uint32_t get_u32(const uint8_t *p) { return (uint32_t)p[0] | (uint32_t)p[1] << 8 | (uint32_t)p[2] << 16 | (uint32_t)p[3] << 24; }

static void send_reply(uint8_t type, uint32_t seq, uint8_t flags, const void *payload8)
{
    uint8_t f[R_LEN];
    f[0] = 0xA5;
    f[1] = 0x5A;
    f[2] = type;
    for (int i = 0; i < 4; i++) f[3 + i] = (uint8_t)(seq >> (8 * i));
    f[7] = flags;
    __builtin_memcpy(f + 8, payload8, 8);
    uint16_t c = crc16(f + 2, R_LEN - 4);
    f[R_LEN - 2] = (uint8_t)c;
    f[R_LEN - 1] = (uint8_t)(c >> 8);
    for (int i = 0; i < R_LEN; i++) uart_put(f[i]);
}

int main(void)
{
    systick_start();
    uart_init();
    if (diarc_init_paper(controller_storage, sizeof controller_storage) != DIARC_STATUS_OK) return 1;
    DiarcController *ctl = (DiarcController *)controller_storage;
    DiarcMeasurement last_m;
    __builtin_memset(&last_m, 0, sizeof last_m);
    uint32_t expected = 0, safe[4] = {0, 0, 0, 0}, periods = 0;
    uint8_t f[M_LEN];
    for (;;) {
        int st = read_frame(f, expected == 0);
        uint32_t seq = get_u32(f + 3);
        if (st == OK && f[2] == 3) break; /* end */
        if (st == OK && (f[2] != 1 || seq != expected)) st = BAD_SEQ;
        DiarcMeasurement m;
        DiarcReference r;
        if (st == OK) {
            __builtin_memcpy(&m, f + 7, sizeof m);
            __builtin_memcpy(&r, f + 7 + sizeof m, sizeof r);
            last_m = m;
        } else {
            /* The safe command through the controller's fault path. */
            m = last_m;
            r.x = r.xdot = r.xddot = r.xdddot = __builtin_nanf("");
            safe[st]++;
        }
        float u[DIARC_AXES];
        DiarcStatus ds = diarc_step(ctl, &m, &r, u);
        uint8_t flags = (uint8_t)st;
        if (st == OK && ds == DIARC_STATUS_FAULT_PERIOD) flags |= 8u;
        send_reply(2, expected, flags, u);
        expected++;
        periods++;
    }
    uint32_t total = safe[BAD_CRC] + safe[TIMEOUT] + safe[BAD_SEQ];
    uint32_t counts[2] = {total, periods};
    send_reply(4, expected, 0, counts);
    board_print("pil firmware: periods=");
    board_print_u32(periods);
    board_print(" safe_command_periods=");
    board_print_u32(total);
    board_print(" (crc=");
    board_print_u32(safe[BAD_CRC]);
    board_print(" timeout=");
    board_print_u32(safe[TIMEOUT]);
    board_print(" seq=");
    board_print_u32(safe[BAD_SEQ]);
    board_print(")\n");
    return 0;
}
