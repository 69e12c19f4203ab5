//! The time series of one closed-loop run.

/// Every signal of a two-axis run, one entry per controller period.
///
/// Capacity for the whole run is reserved up front, so recording does not
/// allocate per period. Positions and errors are the rig's true values
/// (metrics judge the motion, not the sensors); pressures are true too.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Record {
    /// Time, s.
    pub t: Vec<f64>,
    /// Reference position x_d, m.
    pub x_d: Vec<f64>,
    /// Reference velocity, m/s.
    pub xdot_d: Vec<f64>,
    /// Positions per axis, m.
    pub x: [Vec<f64>; 2],
    /// Velocities per axis, m/s.
    pub xdot: [Vec<f64>; 2],
    /// Chamber a pressures per axis, Pa.
    pub pa: [Vec<f64>; 2],
    /// Chamber b pressures per axis, Pa.
    pub pb: [Vec<f64>; 2],
    /// Valve commands per axis, V.
    pub u: [Vec<f64>; 2],
    /// Tracking errors e = x - x_d per axis, m.
    pub e: [Vec<f64>; 2],
    /// Synchronization error sigma_1 = e_1 - e_2, m.
    pub sigma: Vec<f64>,
    /// theta1_hat = [b, A_f, -F_L + f_n] per axis (DIARC only; else empty).
    pub theta1: [[Vec<f64>; 3]; 2],
    /// theta2_hat = d_n per axis (DIARC only).
    pub theta2: [Vec<f64>; 2],
    /// Fast compensation dc1_hat per axis (DIARC only).
    pub dc1: [Vec<f64>; 2],
    /// Fast compensation dc2_hat per axis (DIARC only).
    pub dc2: [Vec<f64>; 2],
    /// Load force per axis, N.
    pub load: [Vec<f64>; 2],
    /// Air taken from the supply so far, kg.
    pub air: Vec<f64>,
    /// Controller fault code per period (0 = none).
    pub fault: Vec<u32>,
}

fn reserve(v: &mut Vec<f64>, n: usize) {
    v.reserve_exact(n);
}

impl Record {
    /// An empty record with room for `n` periods.
    pub fn with_capacity(n: usize) -> Self {
        let mut r = Record::default();
        for v in [
            &mut r.t,
            &mut r.x_d,
            &mut r.xdot_d,
            &mut r.sigma,
            &mut r.air,
        ] {
            reserve(v, n);
        }
        for i in 0..2 {
            for v in [
                &mut r.x[i],
                &mut r.xdot[i],
                &mut r.pa[i],
                &mut r.pb[i],
                &mut r.u[i],
                &mut r.e[i],
                &mut r.theta2[i],
                &mut r.dc1[i],
                &mut r.dc2[i],
                &mut r.load[i],
            ] {
                reserve(v, n);
            }
            for v in r.theta1[i].iter_mut() {
                reserve(v, n);
            }
        }
        r.fault.reserve_exact(n);
        r
    }

    /// Number of periods recorded.
    pub fn len(&self) -> usize {
        self.t.len()
    }

    /// Whether nothing was recorded.
    pub fn is_empty(&self) -> bool {
        self.t.is_empty()
    }

    /// Column names of [`Record::write_csv`].
    pub fn csv_header() -> &'static str {
        "t,x_d,xdot_d,x1,x2,xdot1,xdot2,pa1,pa2,pb1,pb2,u1,u2,e1,e2,sigma,\
theta1_b_1,theta1_af_1,theta1_fl_1,theta1_b_2,theta1_af_2,theta1_fl_2,theta2_1,theta2_2,\
dc1_1,dc1_2,dc2_1,dc2_2,load1,load2,air_kg,fault"
    }

    /// Write the record as CSV (header + one row per period).
    pub fn write_csv<W: std::io::Write>(&self, mut w: W) -> std::io::Result<()> {
        writeln!(w, "{}", Self::csv_header())?;
        let get = |v: &Vec<f64>, k: usize| v.get(k).copied().unwrap_or(f64::NAN);
        for k in 0..self.len() {
            let mut row: Vec<f64> = vec![self.t[k], self.x_d[k], self.xdot_d[k]];
            for pair in [&self.x, &self.xdot, &self.pa, &self.pb, &self.u, &self.e] {
                row.push(get(&pair[0], k));
                row.push(get(&pair[1], k));
            }
            row.push(self.sigma[k]);
            for i in 0..2 {
                for j in 0..3 {
                    row.push(get(&self.theta1[i][j], k));
                }
            }
            for pair in [&self.theta2, &self.dc1, &self.dc2, &self.load] {
                row.push(get(&pair[0], k));
                row.push(get(&pair[1], k));
            }
            row.push(self.air[k]);
            let text: Vec<String> = row.iter().map(|v| format!("{v:e}")).collect();
            writeln!(
                w,
                "{},{}",
                text.join(","),
                self.fault.get(k).copied().unwrap_or(0)
            )?;
        }
        Ok(())
    }
}
