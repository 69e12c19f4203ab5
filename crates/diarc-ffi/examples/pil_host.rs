//! Processor in the loop, host side: the simulated rig and the engine
//! (`pneu_sim::run`) on the host, the controller on the Cortex-M4F under
//! QEMU (`firmware/c/pil.c`), in lockstep over QEMU's serial port (TCP).
//!
//! ```text
//! pil_host PORT PERIODS [INJECT_SEED DROP_PER_MILLE CORRUPT_PER_MILLE]
//! ```
//!
//! Each period the engine calls [`PilController::step`]: it sends the
//! measurement and reference frame, waits for the command frame and
//! returns its commands. With an injector seed, frames are dropped or get
//! one bit flipped at the given rates (per mille, from a seeded generator);
//! the firmware must answer each such period with its safe command and
//! count it. Prints the run's metrics line (`pneu_sim::write_metrics`) and,
//! without injection, requires it to equal the host-only run
//! (`pneu_sim::run_paper_sine`) bit for bit. Exit status 0 on success.
use diarc::trajectory::Sine;
use diarc::{Reference, SyncController, Trajectory};
use diarc_ffi::sim::loop_metrics;
use diarc_ffi::{DiarcMeasurement, DiarcReference};
use nalgebra::SVector;
use pneu_model::{convert as c, Measurement, Rig};
use pneu_sim::metrics::{MetricsCore, MetricsSetup};
use pneu_sim::{write_metrics, LoopSetup, NoProbe, Plan, TS};
use std::io::{Read, Write};
use std::net::TcpStream;
use std::process::ExitCode;
use std::time::{Duration, Instant};

const M_LEN: usize = 61;
const R_LEN: usize = 18;

fn crc16(p: &[u8]) -> u16 {
    let mut c: u16 = 0xFFFF;
    for &b in p {
        c ^= (b as u16) << 8;
        for _ in 0..8 {
            c = if c & 0x8000 != 0 {
                (c << 1) ^ 0x1021
            } else {
                c << 1
            };
        }
    }
    c
}

/// splitmix64: the injector's generator.
struct Rng(u64);

impl Rng {
    fn next(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }
    fn per_mille(&mut self, rate: u64) -> bool {
        self.next() % 1000 < rate
    }
}

struct Injector {
    rng: Rng,
    drop: u64,
    corrupt: u64,
}

#[derive(Default, Debug)]
struct Stats {
    dropped: u32,
    corrupted: u32,
    /// Periods the firmware answered with its safe command, by flag.
    safe: [u32; 4],
    controller_faults: u32,
    error: Option<String>,
}

struct PilController {
    stream: TcpStream,
    seq: u32,
    injector: Option<Injector>,
    stats: Stats,
}

fn frame(kind: u8, seq: u32, m: &DiarcMeasurement, r: &DiarcReference) -> [u8; M_LEN] {
    let mut f = [0u8; M_LEN];
    f[0] = 0xA5;
    f[1] = 0x5A;
    f[2] = kind;
    f[3..7].copy_from_slice(&seq.to_le_bytes());
    let vals = [
        m.x[0], m.x[1], m.xdot[0], m.xdot[1], m.pa[0], m.pa[1], m.pb[0], m.pb[1], m.p_supply, r.x,
        r.xdot, r.xddot, r.xdddot,
    ];
    for (i, v) in vals.iter().enumerate() {
        f[7 + 4 * i..11 + 4 * i].copy_from_slice(&v.to_le_bytes());
    }
    let crc = crc16(&f[2..M_LEN - 2]);
    f[M_LEN - 2..].copy_from_slice(&crc.to_le_bytes());
    f
}

impl PilController {
    fn read_reply(&mut self) -> Result<[u8; R_LEN], String> {
        let mut f = [0u8; R_LEN];
        let mut prev = 0u8;
        loop {
            let mut b = [0u8; 1];
            self.stream
                .read_exact(&mut b)
                .map_err(|e| format!("read: {e}"))?;
            if prev == 0xA5 && b[0] == 0x5A {
                break;
            }
            prev = b[0];
        }
        f[0] = 0xA5;
        f[1] = 0x5A;
        self.stream
            .read_exact(&mut f[2..])
            .map_err(|e| format!("read: {e}"))?;
        let crc = u16::from_le_bytes([f[R_LEN - 2], f[R_LEN - 1]]);
        if crc16(&f[2..R_LEN - 2]) != crc {
            return Err("reply with a bad CRC".into());
        }
        Ok(f)
    }

    fn exchange(
        &mut self,
        m: &Measurement<f32, 2>,
        r: &Reference<f32>,
    ) -> Result<[f32; 2], String> {
        let mut f = frame(
            1,
            self.seq,
            &DiarcMeasurement::from_measurement(m),
            &DiarcReference::from_reference(r),
        );
        let mut send = true;
        if let Some(inj) = self.injector.as_mut() {
            if inj.rng.per_mille(inj.drop) {
                send = false;
                self.stats.dropped += 1;
            } else if inj.rng.per_mille(inj.corrupt) {
                let bit = inj.rng.next() as usize % (M_LEN * 8);
                f[bit / 8] ^= 1 << (bit % 8);
                self.stats.corrupted += 1;
            }
        }
        if send {
            self.stream
                .write_all(&f)
                .map_err(|e| format!("write: {e}"))?;
        }
        let reply = self.read_reply()?;
        let seq = u32::from_le_bytes([reply[3], reply[4], reply[5], reply[6]]);
        if reply[2] != 2 || seq != self.seq {
            return Err(format!(
                "reply type {} seq {seq}, expected seq {}",
                reply[2], self.seq
            ));
        }
        let flags = reply[7];
        match flags & 7 {
            0 => {}
            k @ 1..=3 => self.stats.safe[k as usize] += 1,
            k => return Err(format!("unknown flag {k}")),
        }
        if flags & 8 != 0 {
            self.stats.controller_faults += 1;
        }
        self.seq += 1;
        let u0 = f32::from_le_bytes([reply[8], reply[9], reply[10], reply[11]]);
        let u1 = f32::from_le_bytes([reply[12], reply[13], reply[14], reply[15]]);
        Ok([u0, u1])
    }

    fn finish(&mut self) -> Result<(u32, u32), String> {
        let f = frame(
            3,
            self.seq,
            &DiarcMeasurement::default(),
            &DiarcReference::default(),
        );
        self.stream
            .write_all(&f)
            .map_err(|e| format!("write: {e}"))?;
        let reply = self.read_reply()?;
        if reply[2] != 4 {
            return Err("no end reply".into());
        }
        let safe = u32::from_le_bytes([reply[8], reply[9], reply[10], reply[11]]);
        let periods = u32::from_le_bytes([reply[12], reply[13], reply[14], reply[15]]);
        Ok((safe, periods))
    }
}

impl SyncController<f32, 2> for PilController {
    fn step(&mut self, m: &Measurement<f32, 2>, r: &Reference<f32>) -> SVector<f32, 2> {
        if self.stats.error.is_some() {
            return SVector::repeat(f32::NAN); // ends the run as diverged
        }
        match self.exchange(m, r) {
            Ok(u) => SVector::from(u),
            Err(e) => {
                self.stats.error = Some(e);
                SVector::repeat(f32::NAN)
            }
        }
    }
    fn reset(&mut self) {}
}

fn connect(port: u16) -> Result<TcpStream, String> {
    let start = Instant::now();
    loop {
        match TcpStream::connect(("127.0.0.1", port)) {
            Ok(s) => return Ok(s),
            Err(e) if start.elapsed() < Duration::from_secs(20) => {
                let _ = e;
                std::thread::sleep(Duration::from_millis(50));
            }
            Err(e) => return Err(format!("connect to 127.0.0.1:{port}: {e}")),
        }
    }
}

fn run() -> Result<bool, String> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let num = |i: usize, d: u64| -> Result<u64, String> {
        args.get(i).map_or(Ok(d), |s| {
            s.parse().map_err(|_| format!("bad argument {s}"))
        })
    };
    let port = num(0, 4321)? as u16;
    let periods = num(1, 20_000)? as u32;
    let injector = match args.get(2) {
        Some(_) => Some(Injector {
            rng: Rng(num(2, 0)?),
            drop: num(3, 2)?,
            corrupt: num(4, 2)?,
        }),
        None => None,
    };
    let inject = injector.is_some();
    let setup = LoopSetup::FIRMWARE.with_periods(periods);
    let stream = connect(port)?;
    stream.set_nodelay(true).map_err(|e| e.to_string())?;
    stream
        .set_read_timeout(Some(Duration::from_secs(10)))
        .map_err(|e| e.to_string())?;
    let mut ctrl = PilController {
        stream,
        seq: 0,
        injector,
        stats: Stats::default(),
    };

    // The loop of pneu_sim::run_loop, with the controller on the target.
    let mut rig = Rig::<f32, 2>::paper_like().with_seed(setup.seed);
    let valve = rig.config().model.valve;
    let mut core = MetricsCore::<f32, 2>::new(
        MetricsSetup {
            ts: TS,
            settle: setup.settle_s(),
            load_window: None,
            u_min: valve.command_min,
            u_max: valve.command_max,
        },
        &mut [],
    );
    let traj = Sine::<f32>::spec_025();
    let start = Instant::now();
    let outcome = pneu_sim::run(
        &Plan::plain(periods as usize, TS),
        |_, t| Ok::<_, core::convert::Infallible>(traj.at(c(t))),
        &mut ctrl,
        &mut rig,
        &mut core,
        &mut NoProbe,
    );
    let wall = start.elapsed();
    let Ok(outcome) = outcome;
    if let Some(e) = &ctrl.stats.error {
        return Err(format!("link error in period {}: {e}", ctrl.seq));
    }
    let (fw_safe, fw_periods) = ctrl.finish()?;
    let pil = loop_metrics(&core.summary(), outcome.completed());
    let mut line = String::new();
    write_metrics(&mut line, &setup, &pil).map_err(|e| e.to_string())?;
    println!("{line}");
    let s = &ctrl.stats;
    let safe: u32 = s.safe.iter().sum();
    println!(
        "pil: periods={} wall={:.2} s ({:.0} us per period) injected: dropped={} corrupted={}; firmware safe-command periods={} (crc={} timeout={} seq={}), firmware counted {} of {} periods; controller fault periods={}",
        ctrl.seq,
        wall.as_secs_f64(),
        wall.as_secs_f64() * 1e6 / ctrl.seq.max(1) as f64,
        s.dropped,
        s.corrupted,
        safe,
        s.safe[1],
        s.safe[2],
        s.safe[3],
        fw_safe,
        fw_periods,
        s.controller_faults
    );
    let mut ok = outcome.completed() && fw_periods == ctrl.seq && fw_safe == safe;
    if inject {
        // Every injected fault shows as a safe-command period (a corrupted
        // frame is caught by the CRC or, with a broken sync, the timeout).
        ok &= safe == s.dropped + s.corrupted && s.safe[2] >= s.dropped;
        println!("pil: injected faults = firmware safe-command periods: {ok}");
    } else {
        let host =
            pneu_sim::run_paper_sine::<f32, _>(&setup, &mut NoProbe).map_err(|e| e.to_string())?;
        let mut host_line = String::new();
        write_metrics(&mut host_line, &setup, &host).map_err(|e| e.to_string())?;
        println!("{host_line} (host only)");
        let same = host_line == line;
        println!("pil: identical to the host-only run bit for bit: {same}");
        ok &= same && safe == 0;
    }
    Ok(ok)
}

fn main() -> ExitCode {
    match run() {
        Ok(true) => ExitCode::SUCCESS,
        Ok(false) => ExitCode::FAILURE,
        Err(e) => {
            eprintln!("pil_host: {e}");
            ExitCode::FAILURE
        }
    }
}
