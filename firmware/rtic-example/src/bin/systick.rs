//! The controller in a 1 kHz SysTick interrupt with plain cortex-m-rt
//! (docs/firmware.md, "Timer interrupt"). Builds for thumbv7em-none-eabihf;
//! the sensor and valve functions are stand-ins for a board's drivers.
#![no_std]
#![no_main]

use core::cell::RefCell;
use cortex_m::interrupt::Mutex;
use cortex_m::peripheral::syst::SystClkSource;
use cortex_m_rt::{entry, exception};
use diarc::trajectory::Sine;
// The device crate supplies the interrupt vectors (cortex-m-rt's `device`
// feature); on a real board this is its PAC.
use diarc::{Controller, DiarcConfig, Fault, Trajectory};
use lm3s6965 as _;
use pneu_rtic_example::{measurement, read_sensors, write_valves, VelocityFilter};

/// Core clock, Hz (e.g. 168 MHz on an STM32F4).
const CORE_HZ: u32 = 168_000_000;

struct Loop {
    ctrl: Controller<f32, 2>,
    vel: [VelocityFilter; 2],
    k: u32,
    fault_periods: u32,
}

static LOOP: Mutex<RefCell<Option<Loop>>> = Mutex::new(RefCell::new(None));

#[entry]
fn main() -> ! {
    let Some(mut cp) = cortex_m::Peripherals::take() else {
        panic!("peripherals taken twice")
    };
    // Build the controller once, outside the ISR (validation, filter
    // discretization: a few 10 000 instructions).
    let ctrl = match Controller::<f32, 2>::new(DiarcConfig::paper()) {
        Ok(c) => c,
        Err(_) => panic!("invalid configuration"),
    };
    cortex_m::interrupt::free(|cs| {
        LOOP.borrow(cs).replace(Some(Loop {
            ctrl,
            vel: [VelocityFilter::default(); 2],
            k: 0,
            fault_periods: 0,
        }));
    });
    // 1 kHz: reload = core clock / 1000 - 1.
    cp.SYST.set_clock_source(SystClkSource::Core);
    cp.SYST.set_reload(CORE_HZ / 1000 - 1);
    cp.SYST.clear_current();
    cp.SYST.enable_interrupt();
    cp.SYST.enable_counter();
    loop {
        cortex_m::asm::wfi();
    }
}

#[exception]
fn SysTick() {
    cortex_m::interrupt::free(|cs| {
        let mut cell = LOOP.borrow(cs).borrow_mut();
        let Some(l) = cell.as_mut() else { return };
        // 1. sample the sensors first (fixed latency), 2. convert.
        let raw = read_sensors();
        let m = measurement(&raw, &mut l.vel);
        // 3. the reference at t = k Ts.
        let r = Sine::<f32>::spec_025().at(l.k as f32 * 1e-3);
        // 4. the law; 5. the valves.
        let out = l.ctrl.update(&m, &r);
        write_valves(&[out.u[0], out.u[1]]);
        // 6. faults: out.u is already the safe command (valve centre).
        if let Some(f) = out.diagnostics.fault {
            if f.is_fault_period() {
                l.fault_periods += 1;
            }
            if f == Fault::AwaitingRearm {
                // Only with Resume::Rearm: clear it once the cause is fixed.
                // l.ctrl.rearm();
            }
        }
        l.k = l.k.wrapping_add(1);
    });
}

#[panic_handler]
fn panic(_: &core::panic::PanicInfo) -> ! {
    // A real firmware: valves to centre (or supply off), then reset.
    write_valves(&[5.0, 5.0]);
    loop {
        cortex_m::asm::bkpt();
    }
}
