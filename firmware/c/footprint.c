/* footprint.c - the controller alone: a minimal firmware that initialises
 * DIARC (paper gains) and calls diarc_step in a loop on synthetic
 * measurements, so that arm-none-eabi-size of this image is the
 * controller's flash and RAM, and the painted stack's high-water mark is
 * the controller's stack (scripts/c-firmware.sh). No rig, no metrics, no
 * formatting are linked (--gc-sections). */
#include "board.h"
#include "diarc.h"

#ifndef PERIODS
#define PERIODS 2000u
#endif

static _Alignas(DIARC_CONTROLLER_ALIGN) uint8_t controller_storage[DIARC_CONTROLLER_SIZE];

int main(void)
{
    stack_paint();
    systick_start();
    /* Depth below main's stack pointer: what the controller's calls use. */
    uint32_t sp = board_sp();
    if (diarc_init_paper(controller_storage, sizeof controller_storage) != DIARC_STATUS_OK) return 1;
    DiarcController *ctl = (DiarcController *)controller_storage;
    uint32_t init_depth = sp - stack_lowest();
    stack_paint();
    uint64_t ticks = 0;
    DiarcMeasurement m = {
        .x = {0.0f, 0.0f},
        .xdot = {0.0f, 0.0f},
        .pa = {3.5e5f, 3.5e5f},
        .pb = {3.5e5f, 3.5e5f},
        .p_supply = 6.0e5f,
    };
    float u[DIARC_AXES] = {5.0f, 5.0f};
    for (uint32_t k = 0; k < PERIODS; k++) {
        /* A slow synthetic motion: ramps in position, velocity and pressure. */
        float s = (float)(k % 1000u) * 1e-3f;
        DiarcReference r = {.x = 0.05f * s, .xdot = 0.05f, .xddot = 0.0f, .xdddot = 0.0f};
        m.x[0] = 0.05f * s - 1e-4f;
        m.x[1] = 0.05f * s + 1e-4f;
        m.xdot[0] = m.xdot[1] = 0.05f;
        m.pa[0] = 3.5e5f + 1e5f * s;
        m.pb[1] = 3.5e5f - 1e5f * s;
        uint32_t t0 = systick_now();
        DiarcStatus st = diarc_step(ctl, &m, &r, u);
        ticks += systick_elapsed(t0, systick_now());
        if (st != DIARC_STATUS_OK) return 1;
    }
    board_print("footprint: controller handle ");
    board_print_u32((uint32_t)diarc_controller_size());
    board_print(" bytes (storage DIARC_CONTROLLER_SIZE ");
    board_print_u32(DIARC_CONTROLLER_SIZE);
    board_print(")\nstack peak: diarc_init_paper ");
    board_print_u32(init_depth);
    board_print(" bytes, diarc_step ");
    board_print_u32(sp - stack_lowest());
    board_print(" bytes (below main's frame)\ninstructions diarc_step (synthetic): avg=");
    board_print_u32((uint32_t)(ticks * INSTRUCTIONS_PER_TICK / PERIODS));
    board_print(" per period\n");
    return 0;
}
