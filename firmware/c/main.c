/* main.c - the pneu closed loop written in C against the diarc C ABI
 * (crates/diarc-ffi/include/diarc.h), on the Cortex-M4F under QEMU.
 *
 * The same run as the Rust firmware (firmware/src/main.rs, i.e.
 * pneu_sim::run_paper_sine with LoopSetup::FIRMWARE): DIARC with the paper's
 * gains against the simulated rig Rig::<f32, 2>::paper_like().with_seed(1)
 * on the 0.25 Hz sine, PERIODS periods of 1 ms, metrics after SETTLE. The
 * loop is the engine's (pneu_sim::engine::run) order: reference, sensors,
 * controller, metrics (true state before the step; stop on divergence),
 * rig step. It prints the same "metrics f32: ..." line, which
 * scripts/c-firmware.sh compares with the Rust firmware's, bit for bit.
 * It also counts the instructions of diarc_step (SysTick). */
#include "board.h"
#include "diarc.h"

#ifndef PERIODS
#define PERIODS 10000u
#endif
#ifndef SETTLE
#define SETTLE 2000u
#endif
#define SEED 1u

static _Alignas(DIARC_CONTROLLER_ALIGN) uint8_t controller_storage[DIARC_CONTROLLER_SIZE];
static _Alignas(PNEU_RIG_ALIGN) uint8_t rig_storage[PNEU_RIG_SIZE];
static _Alignas(PNEU_METRICS_ALIGN) uint8_t metrics_storage[PNEU_METRICS_SIZE];

static int check(DiarcStatus st, const char *what)
{
    if (st == DIARC_STATUS_OK) return 1;
    board_print("C firmware: ");
    board_print(what);
    board_print(": ");
    board_print(diarc_status_str(st));
    board_print("\n");
    return 0;
}

int main(void)
{
    stack_paint();
    systick_start();

    if (!check(diarc_init_paper(controller_storage, sizeof controller_storage), "diarc_init_paper"))
        return 1;
    DiarcController *ctl = (DiarcController *)controller_storage;
    if (!check(pneu_rig_init_paper_like(rig_storage, sizeof rig_storage, SEED), "rig init"))
        return 1;
    PneuRig *rig = (PneuRig *)rig_storage;
    if (!check(pneu_metrics_init(metrics_storage, sizeof metrics_storage, rig, SETTLE), "metrics init"))
        return 1;
    PneuMetrics *metrics = (PneuMetrics *)metrics_storage;

    uint64_t ctrl_ticks = 0;
    uint32_t ctrl_max = 0, fault_periods = 0, periods = 0;
    for (uint32_t k = 0; k < PERIODS; k++) {
        DiarcReference r;
        DiarcMeasurement m;
        float u[DIARC_AXES];
        /* t = k Ts in double, as the engine computes it. */
        pneu_reference_sine025((double)k * 1e-3, &r);
        pneu_rig_measure(rig, &m);
        uint32_t t0 = systick_now();
        DiarcStatus st = diarc_step(ctl, &m, &r, u);
        uint32_t t1 = systick_now();
        uint32_t dt = systick_elapsed(t0, t1);
        ctrl_ticks += dt;
        if (dt > ctrl_max) ctrl_max = dt;
        if (st == DIARC_STATUS_FAULT_PERIOD) fault_periods++;
        else if (!check(st, "diarc_step")) return 1;
        periods++;
        if (pneu_metrics_push(metrics, k, &r, rig, u) != DIARC_STATUS_OK) break; /* diverged */
        pneu_rig_step(rig, u);
    }
    pneu_metrics_finish(metrics, rig);

    char line[640];
    size_t n = 0;
    if (!check(pneu_metrics_write(metrics, line, sizeof line - 1, &n), "metrics line")) return 1;
    line[n] = '\n';
    line[n + 1] = 0;
    board_print(line);

    /* Average instructions per diarc_step, one decimal. */
    uint64_t tenths = (ctrl_ticks * INSTRUCTIONS_PER_TICK * 10u + periods / 2u) / (periods ? periods : 1u);
    board_print("instructions diarc_step (C): avg=");
    board_print_u32((uint32_t)(tenths / 10u));
    board_print(".");
    board_print_u32((uint32_t)(tenths % 10u));
    board_print(" max=");
    board_print_u32(ctrl_max * INSTRUCTIONS_PER_TICK);
    board_print(" per period (n=");
    board_print_u32(periods);
    board_print(")\nfault periods: ");
    board_print_u32(fault_periods);
    board_print("\nstack peak (C loop, rig included): ");
    board_print_u32(stack_peak());
    board_print(" bytes\n");
    return fault_periods == 0 ? 0 : 1;
}
