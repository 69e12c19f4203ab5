//! The controller as an RTIC 2 hardware task bound to SysTick at 1 kHz
//! (docs/firmware.md, "RTIC"). Builds for thumbv7em-none-eabihf; the
//! device crate is lm3s6965 (RTIC's examples' PAC): on a real board use
//! its PAC. Sensors and valves are stand-ins for a board's drivers.
#![no_std]
#![no_main]

#[rtic::app(device = lm3s6965, peripherals = true, dispatchers = [SSI0])]
mod app {
    use cortex_m::peripheral::syst::SystClkSource;
    use diarc::trajectory::Sine;
    use diarc::{Controller, DiarcConfig, Trajectory};
    use pneu_rtic_example::{measurement, read_sensors, write_valves, VelocityFilter};

    const CORE_HZ: u32 = 168_000_000;

    #[shared]
    struct Shared {
        /// Fault periods so far (read by the logging task).
        fault_periods: u32,
    }

    #[local]
    struct Local {
        ctrl: Controller<f32, 2>,
        vel: [VelocityFilter; 2],
        k: u32,
    }

    #[init]
    fn init(cx: init::Context) -> (Shared, Local) {
        let mut syst = cx.core.SYST;
        syst.set_clock_source(SystClkSource::Core);
        syst.set_reload(CORE_HZ / 1000 - 1);
        syst.clear_current();
        syst.enable_interrupt();
        syst.enable_counter();
        let ctrl = match Controller::<f32, 2>::new(DiarcConfig::paper()) {
            Ok(c) => c,
            Err(_) => panic!("invalid configuration"),
        };
        (
            Shared { fault_periods: 0 },
            Local {
                ctrl,
                vel: [VelocityFilter::default(); 2],
                k: 0,
            },
        )
    }

    /// The control period: highest priority, no allocation, bounded time.
    #[task(binds = SysTick, priority = 2, local = [ctrl, vel, k], shared = [fault_periods])]
    fn control(mut cx: control::Context) {
        let l = cx.local;
        let m = measurement(&read_sensors(), l.vel);
        let r = Sine::<f32>::spec_025().at(*l.k as f32 * 1e-3);
        let out = l.ctrl.update(&m, &r);
        write_valves(&[out.u[0], out.u[1]]);
        if out.diagnostics.fault.is_some_and(|f| f.is_fault_period()) {
            cx.shared.fault_periods.lock(|n| *n += 1);
            // Logging is deferred to a low-priority task.
            let _ = report::spawn();
        }
        *l.k = l.k.wrapping_add(1);
    }

    /// Low priority: e.g. send a fault report over a UART.
    #[task(priority = 1, shared = [fault_periods])]
    async fn report(mut cx: report::Context) {
        let n = cx.shared.fault_periods.lock(|n| *n);
        core::hint::black_box(n);
    }
}

mod panic_handler {
    #[panic_handler]
    fn panic(_: &core::panic::PanicInfo) -> ! {
        pneu_rtic_example::write_valves(&[5.0, 5.0]);
        loop {
            cortex_m::asm::bkpt();
        }
    }
}
