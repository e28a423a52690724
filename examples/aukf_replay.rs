//! Replays a recorded run (a `paper_scenarios.py` CSV: columns in.* = what the FMU saw,
//! truth.*) through the estimator and prints the AUKF's adaptation statistics (divergence
//! rate, ρ, Q̂, NIS) and muAukf's error per paper segment. The plant does not read the
//! estimator, so the replay equals the co-simulation.
//!
//! ```text
//! cargo run --release --example aukf_replay -- RUN.csv [name=value ...] [--trace OUT.csv]
//! ```
//! `name=value` sets an FMU parameter by name (e.g. filterType=0; the paper runs' force
//! mode needs minTireUtilisation=0.1, `roadsim.paper.setup`). The rack table is the force
//! mode's; muAukf does not read it. `--trace` writes per sample μ, ρ, Q̂, NIS, ỹ and the
//! wheel μ's. (`ukf_trajectory.rs` reads a different CSV: bare input names, no truth.)

use std::error::Error;

use test_kit::cli::set_param;
use test_kit::input_csv;

use RoadAdhesionEstimator::estimator::{Estimator, Inputs, Params, RackTable};

const DT: f64 = 1.0e-3;

struct Row {
    t: f64,
    mu: f64,
    u: Inputs,
}

fn read(path: &str) -> Result<Vec<Row>, Box<dyn Error>> {
    let rows = input_csv::read(path, "in.", &["truth.time", "truth.mu"])?;
    Ok(rows
        .into_iter()
        .map(|r| Row {
            t: r.extra[0],
            mu: r.extra[1],
            u: r.inputs,
        })
        .collect())
}

#[derive(Default)]
struct Stats {
    n: usize,
    abs_err: f64,
    fused_err: f64,
    updates: usize,
    diverged: usize,
    rho_sum: f64,
    q_ratio_sum: f64,
    q_ratio_max: f64,
    nis_sum: f64,
}

fn main() -> Result<(), Box<dyn Error>> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let path = args
        .first()
        .ok_or("usage: aukf_replay RUN.csv [name=value ...] [--trace OUT.csv]")?;
    let mut params = Params::default();
    let mut trace_path = None;
    let mut table_path = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/resources/rack_table_force.json"
    )
    .to_string();
    let mut i = 1;
    while i < args.len() {
        if args[i] == "--trace" || args[i] == "--table" {
            let v = args
                .get(i + 1)
                .cloned()
                .ok_or("--trace and --table need a path")?;
            if args[i] == "--trace" {
                trace_path = Some(v);
            } else {
                table_path = v;
            }
            i += 2;
            continue;
        }
        set_param(&mut params, &args[i])?;
        i += 1;
    }
    let table = RackTable::from_json_str(&std::fs::read_to_string(&table_path)?)?;
    let q_nominal = params.process_noise_mu;
    let mut est = Estimator::new(params, table)?;
    let rows = read(path)?;
    // The paper's segments: 1 s straight, then 6 s per level; metrics over the last 2 s.
    let windows = [("small", 5.0, 7.0), ("large", 11.0, 13.0)];
    let mut stats: [Stats; 2] = Default::default();
    let mut trace = String::from(
        "t,mu,muAukf,updated,diverged,rho,qHatTrace,qHatCommon,nis,ex,ey,er,fl,fr,rl,rr\n",
    );
    let mut last_k = 0;
    let mut violations = 0;
    for row in &rows {
        let out = est.step(&row.u, DT);
        violations += (out.valid && (out.mu - row.mu).abs() > 0.1 * row.mu) as usize;
        let f = est.filter();
        let updated = f.k != last_k;
        last_k = f.k;
        let q_ratio = f.q_hat.trace() / (4.0 * q_nominal);
        if trace_path.is_some() {
            trace += &format!(
                "{:.3},{},{:.6},{},{},{:.4},{:.4},{:.4},{:.4},{:.5},{:.5},{:.5},{:.4},{:.4},{:.4},{:.4}\n",
                row.t, row.mu, out.mu_aukf, updated as u8, f.diverged as u8, f.rho, q_ratio,
                f.q_hat.sum() / (4.0 * 4.0 * q_nominal), f.nis,
                f.innovation[0], f.innovation[1], f.innovation[2], f.x[0], f.x[1], f.x[2], f.x[3]
            );
        }
        for (s, (_, t0, t1)) in stats.iter_mut().zip(windows) {
            if row.t >= t0 && row.t < t1 {
                s.n += 1;
                s.abs_err += (out.mu_aukf - row.mu).abs() / row.mu;
                s.fused_err += (out.mu - row.mu).abs() / row.mu;
                if updated {
                    s.updates += 1;
                    s.diverged += f.diverged as usize;
                    s.rho_sum += f.rho;
                    s.nis_sum += f.nis;
                }
                s.q_ratio_sum += q_ratio;
                s.q_ratio_max = s.q_ratio_max.max(q_ratio);
            }
        }
    }
    for (s, (name, _, _)) in stats.iter().zip(windows) {
        let u = s.updates.max(1) as f64;
        println!(
            "{name}: muAukf rel {:.2}% fused {:.2}% | updates {} diverged {:.1}% mean rho {:.2} | Q̂/Q mean {:.2} max {:.2} | NIS {:.2}",
            100.0 * s.abs_err / s.n.max(1) as f64,
            100.0 * s.fused_err / s.n.max(1) as f64,
            s.updates,
            100.0 * s.diverged as f64 / u,
            s.rho_sum / u,
            s.q_ratio_sum / s.n.max(1) as f64,
            s.q_ratio_max,
            s.nis_sum / u
        );
    }
    println!("valid & >10 % off: {violations} samples");
    let e = est.filter().q_hat.symmetric_eigen();
    println!(
        "final Q̂/q_mu eigenvalues {:?}",
        e.eigenvalues.map(|v| v / q_nominal).as_slice()
    );
    if let Some(p) = trace_path {
        std::fs::write(p, trace)?;
    }
    Ok(())
}
